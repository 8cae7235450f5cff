//! `imurig-capture record`: installs the stop-signal handlers first (a `kill` during the
//! start-up is not lost), records, and maps the outcome to an exit code. "Stopped and
//! disabled" is said only for drives that read it back; a drive that did not is named with
//! what to do, and the exit code is 4 (the rig may still be moving).

use std::fmt::Write as _;
use std::process::ExitCode;

use imurig_cli::Console;
use imurig_cli::output::{print_json, refuse_stdout};
use imurig_schemas::exit;

use super::{RecordArgs, from_cli, load_rig, seed_for};
use crate::error::{Error, Result};
use crate::plan::estimate_duration;
use crate::record::safety::install_signal_handlers;
use crate::record::{RecordOptions, RecordOutcome, RigSource, record};
use crate::sim::SimHandle;

pub(super) fn run(a: &RecordArgs, console: &Console) -> Result<ExitCode> {
    refuse_stdout(
        &a.out,
        "an MCAP session",
        "the writer seeks back to close chunks and write the index",
        "file path",
    )
    .map_err(from_cli)?;
    let stop = install_signal_handlers();
    if a.realtime && !a.rig.sim {
        return Err(Error::RealtimeWithoutSim);
    }
    let rig = load_rig(a.rig.rig.as_ref(), a.rig.sim)?;
    if !a.rig.sim && rig.is_simulated() {
        return Err(Error::SimRigWithoutSim { rig: rig.name });
    }
    let plan = super::load_plan(&a.plan)?;
    let write_cal = crate::write_cal::load_fits(&a.write_cal, &rig)?;
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            context: format!("creating {}", dir.display()),
            source: e,
        })?;
    }
    let source = if a.rig.sim {
        let seed = seed_for(&rig, a.rig.seed)?;
        console.note(&format!(
            "simulated rig {} (seed {seed}, {})",
            rig.name,
            if a.realtime { "real time" } else { "fast" }
        ));
        RigSource::Sim {
            handle: SimHandle::from_rig(&rig, seed)?,
            realtime: a.realtime,
        }
    } else {
        RigSource::Hardware
    };
    let est = estimate_duration(&plan, &rig)?;
    console.note(&format!(
        "recording plan {} ({} poses, estimated {:.0} s of rig time) to {}",
        plan.name,
        plan.poses.len(),
        est.as_secs_f64(),
        a.out.display()
    ));
    let mut opts = RecordOptions::new(&a.out, &a.plan);
    opts.log_serial = a.log_serial;
    // Ground truth exists only in sim mode; there it is written unless --no-truth.
    opts.write_truth = a.write_truth || !a.no_truth;
    opts.quick_fit = !a.no_fit;
    opts.joint_rate_hz = a.joint_rate;
    opts.write_cal = write_cal;
    opts.start_unix_s = a.start_unix_s;
    opts.stop = Some(stop);
    opts.progress = console.progress();
    let out = record(&rig, &plan, source, &opts)?;
    if a.json {
        print_json(&out.summary).map_err(from_cli)?;
    } else {
        console.out(&format!("{}\n", out.summary.render()));
    }
    Ok(ExitCode::from(report(&out, console)))
}

/// Say on stderr how the run ended and what the drives read back; the exit code.
fn report(out: &RecordOutcome, console: &Console) -> u8 {
    let unconfirmed = out.unconfirmed();
    if !unconfirmed.is_empty() {
        let mut text = format!(
            "THE RIG MAY STILL BE MOVING: {}",
            out.fault
                .as_deref()
                .unwrap_or("the safe stop was not confirmed")
        );
        for d in &out.drives {
            let _ = write!(text, "\n  {d}");
        }
        for d in &unconfirmed {
            let _ = write!(
                text,
                "\n  switch off the drive power of axis {} ({}) and check that it has stopped before going near the rig",
                d.axis, d.drive
            );
        }
        let _ = write!(
            text,
            "\n  {} is closed and readable up to the fault",
            out.path.display()
        );
        console.alert(&text);
        return exit::RIG_MAY_BE_MOVING;
    }
    if let Some(f) = &out.fault {
        let axes: Vec<&str> = out.drives.iter().map(|d| d.axis.as_str()).collect();
        console.alert(&format!(
            "recording stopped: {f}\n  every drive ({}) read back at rest and disabled; {} is closed and readable up to the fault",
            axes.join(", "),
            out.path.display()
        ));
        return exit::FAILURE;
    }
    if !out.data_lost.is_empty() {
        console.alert(&format!(
            "completed, but data was lost:\n  {}",
            out.data_lost.join("\n  ")
        ));
        return exit::DATA_LOST;
    }
    exit::OK
}
