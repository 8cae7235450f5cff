//! `imurig-capture write-cal`: check the fit files against the rig, then (unless
//! `--dry-run`) write, read back, store and apply them through [`crate::write_cal`].

use std::process::ExitCode;

use imurig_cli::Console;

use super::{WriteCalArgs, load_rig, seed_for};
use crate::error::{Error, Result};
use crate::rig_io::RigDrivers;
use crate::sim::SimHandle;
use crate::write_cal::{load_fits, render_dry_run, write_all};

pub(super) fn run(a: &WriteCalArgs, console: &Console) -> Result<ExitCode> {
    let rig = load_rig(a.rig.rig.as_ref(), a.rig.sim)?;
    let writes = load_fits(&a.fits, &rig)?;
    if a.dry_run {
        console.out(&render_dry_run(&writes));
        console.out("dry run: no device opened, nothing written\n");
        return Ok(ExitCode::SUCCESS);
    }
    let mut drivers = if a.rig.sim {
        let seed = seed_for(&rig, a.rig.seed)?;
        let sim = SimHandle::from_rig(&rig, seed)?;
        RigDrivers::open_sim(&rig, &sim, None)?
    } else {
        if rig.is_simulated() {
            return Err(Error::SimRigWithoutSim { rig: rig.name });
        }
        RigDrivers::open(&rig, None)?
    };
    // Nothing here moves a motor; the drives are opened only because the rig's lines are.
    let done = write_all(&mut drivers.imus, &writes)?;
    for s in &done {
        console.out(&format!(
            "{}: wrote, read back (bit-exact), stored and applied {}\n",
            s.sensor,
            s.banks.join(", ")
        ));
    }
    Ok(ExitCode::SUCCESS)
}
