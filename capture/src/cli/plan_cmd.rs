//! `imurig-capture plan`.

use std::process::ExitCode;

use imurig_cli::Console;

use super::{PlanArgs, load_rig};
use crate::error::Result;
use crate::plan::render_plan;

pub(super) fn run(a: &PlanArgs, console: &Console) -> Result<ExitCode> {
    let rig = load_rig(a.rig.as_ref(), true)?;
    let plan = super::load_plan(&a.name)?;
    console.out(&render_plan(&plan, &rig)?);
    Ok(ExitCode::SUCCESS)
}
