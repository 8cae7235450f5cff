//! `imurig-capture calibrate-rig`.

use std::process::ExitCode;
use std::time::Duration;

use imurig_cli::Console;

use super::{CalibrateArgs, load_rig, seed_for};
use crate::error::{Error, Result};
use crate::record::calibrate::z_rate::ZRateOptions;
use crate::record::calibrate::{calibrate_rig, calibrate_z, render, write_counts_per_degree};
use crate::rig_io::RigDrivers;
use crate::sim::SimHandle;

pub(super) fn run(a: &CalibrateArgs, console: &Console) -> Result<ExitCode> {
    let rig = load_rig(a.rig.rig.as_ref(), a.rig.sim)?;
    if a.write && a.rig.rig.is_none() {
        return Err(Error::WriteWithoutRigFile);
    }
    let (mut drivers, settle) = if a.rig.sim {
        let seed = seed_for(&rig, a.rig.seed)?;
        let sim = SimHandle::from_rig(&rig, seed)?;
        (RigDrivers::open_sim(&rig, &sim, None)?, Duration::ZERO)
    } else {
        if rig.is_simulated() {
            return Err(Error::SimRigWithoutSim { rig: rig.name });
        }
        (
            RigDrivers::open(&rig, None)?,
            Duration::from_secs_f64(rig.motion.settle_s),
        )
    };
    console.note(
        "calibrate-rig: 3 x 10 relative moves on X and on Y, measured with the fork inclinometer",
    );
    let results = calibrate_rig(&rig, &mut drivers, settle)?;
    console.out(&render(&results));
    let mut values: Vec<(&str, f64, f64)> = results
        .iter()
        .map(|r| (r.axis.as_str(), r.counts_per_degree, r.std_error))
        .collect();
    if a.z_rate {
        let z = calibrate_z(&rig, &mut drivers, &ZRateOptions::default())?;
        console.out(&z.render());
        values.push(("z", z.counts_per_degree, z.std_error));
    }
    if a.write {
        let text = write_counts_per_degree(&rig.source_text, &values)?;
        std::fs::write(&rig.source_path, text).map_err(|e| Error::Io {
            context: format!("writing {}", rig.source_path.display()),
            source: e,
        })?;
        console.note(&format!(
            "wrote counts_per_degree and its standard error (counts_per_degree_std) into {}",
            rig.source_path.display()
        ));
    }
    Ok(ExitCode::SUCCESS)
}
