//! `imurig-capture record`.

use std::process::ExitCode;

use super::{EXIT_DATA_LOST, EXIT_FAILURE, RecordArgs, load_rig, seed_for};
use crate::error::{Error, Result};
use crate::plan::estimate_duration;
use crate::record::{RecordOptions, RigSource, record};
use crate::sim::SimHandle;

pub(super) fn run(a: &RecordArgs) -> Result<ExitCode> {
    if a.realtime && !a.rig.sim {
        return Err(Error::Invalid(
            "--realtime paces the simulator: it needs --sim".into(),
        ));
    }
    let rig = load_rig(a.rig.rig.as_ref(), a.rig.sim)?;
    if !a.rig.sim && rig.is_simulated() {
        return Err(Error::Invalid(format!(
            "rig {} has `sim` ports: add --sim to record on the simulator",
            rig.name
        )));
    }
    let plan = super::load_plan(&a.plan)?;
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            context: format!("creating {}", dir.display()),
            source: e,
        })?;
    }
    let source = if a.rig.sim {
        let seed = seed_for(&rig, a.rig.seed)?;
        eprintln!(
            "simulated rig {} (seed {seed}, {})",
            rig.name,
            if a.realtime { "real time" } else { "fast" }
        );
        RigSource::Sim {
            handle: SimHandle::from_rig(&rig, seed)?,
            realtime: a.realtime,
        }
    } else {
        RigSource::Hardware
    };
    let est = estimate_duration(&plan, &rig)?;
    eprintln!(
        "recording plan {} ({} poses, estimated {:.0} s of rig time) to {}",
        plan.name,
        plan.poses.len(),
        est.as_secs_f64(),
        a.out.display()
    );
    let mut opts = RecordOptions::new(&a.out, &a.plan);
    opts.log_serial = a.log_serial;
    // Ground truth exists only in sim mode; there it is written unless --no-truth.
    opts.write_truth = a.write_truth || !a.no_truth;
    opts.quick_fit = !a.no_fit;
    opts.joint_rate_hz = a.joint_rate;
    let out = record(&rig, &plan, source, &opts)?;
    println!("{}", out.summary.render());
    if let Some(f) = &out.fault {
        eprintln!(
            "imurig-capture: recording stopped: {f}\n  the rig was stopped and its drives disabled; {} is closed and readable up to the fault",
            out.path.display()
        );
        return Ok(ExitCode::from(EXIT_FAILURE));
    }
    if !out.data_lost.is_empty() {
        eprintln!(
            "imurig-capture: completed, but data was lost:\n  {}",
            out.data_lost.join("\n  ")
        );
        return Ok(ExitCode::from(EXIT_DATA_LOST));
    }
    Ok(ExitCode::SUCCESS)
}
