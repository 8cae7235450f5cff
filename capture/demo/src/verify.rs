//! The demo's last stage: close the loop. The pooled calibrations of the sensors that can
//! store one (IRF1) are written into them (read back bit for bit, stored, applied on board),
//! a verification run records the built-in `verify` plan (poses and spin rates the
//! calibration never saw), and each calibration is checked against that independent fit out
//! of sample ([`imurig_pipeline::verify`]); the phone's calibration is applied by the
//! analyzer. One certificate per sensor is written.
//!
//! ```text
//! DIR/verify/verify.mcap          the verification session
//! DIR/verify/fits/                its fit; verification.json
//! DIR/certificates/<sensor>.html  one calibration certificate per sensor
//! ```

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use imurig_capture::config::{ImuProtocol, RigConfig};
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::{SimHandle, SimRigConfig};
use imurig_capture::write_cal::load_fits;
use imurig_pipeline::pipeline::{FitOptions, fit_sessions};
use imurig_pipeline::verify::{
    BankVerification, onboard_applied, read_calibrations, verify_all, write_verification,
};
use imurig_report::certificate::{CertificateRequest, write_certificate};

/// What the verification stage produced.
#[derive(Debug, Clone)]
pub struct Verification {
    /// The verification session.
    pub session: PathBuf,
    /// Per sensor, instrument and range.
    pub banks: Vec<BankVerification>,
    /// Calibrations that could not be verified, and why.
    pub not_verified: Vec<String>,
    /// `DIR/verify/fits/verification.json`.
    pub json: PathBuf,
    /// One certificate per sensor.
    pub certificates: Vec<PathBuf>,
}

fn report_err(e: imurig_report::Error) -> Error {
    Error::Report(e)
}

/// The analyzer's errors in verification read as the report's (`analysis: ...`), as before.
fn pipeline_err(e: imurig_pipeline::Error) -> Error {
    report_err(e.into())
}

/// The calibration files in `fits` of the sensors whose protocol stores a calibration.
fn writable_fits(rig: &RigConfig, fits: &Path) -> Result<Vec<PathBuf>> {
    let set = read_calibrations(fits).map_err(pipeline_err)?;
    Ok(set
        .into_iter()
        .filter(|((sensor, _, _), _)| {
            rig.imu(sensor)
                .is_some_and(|s| s.protocol == ImuProtocol::Irf1)
        })
        .map(|(_, (path, _))| path)
        .collect())
}

/// Records and checks the verification run; `calibration_sessions` are the runs the
/// calibrations in `fits` came from (for the certificates).
pub fn run_verification(
    rig: &RigConfig,
    cfg: &SimRigConfig,
    seed: u64,
    start_unix_s: u64,
    fits: &Path,
    calibration_sessions: &[PathBuf],
    out: &Path,
) -> Result<Verification> {
    let dir = out.join("verify");
    std::fs::create_dir_all(&dir).map_err(|source| imurig_capture::Error::Io {
        context: format!("creating {}", dir.display()),
        source,
    })?;
    let session = dir.join("verify.mcap");
    let mut ro = RecordOptions::new(&session, "verify");
    ro.progress = false;
    ro.quick_fit = false;
    ro.start_unix_s = Some(start_unix_s);
    ro.write_cal = load_fits(&writable_fits(rig, fits)?, rig)?;
    let plan = Plan::resolve("verify")?;
    let o = record(
        rig,
        &plan,
        RigSource::Sim {
            handle: SimHandle::new(cfg.clone(), seed)?,
            realtime: false,
        },
        &ro,
    )?;
    if let Some(f) = o.fault {
        return Err(Error::VerificationFault { fault: f });
    }
    let ver_dir = dir.join("fits");
    let report = fit_sessions(std::slice::from_ref(&session), &FitOptions::default())
        .map_err(pipeline_err)?;
    imurig_pipeline::output::write_outputs(&report, &ver_dir).map_err(pipeline_err)?;
    let applied = onboard_applied(std::slice::from_ref(&session)).map_err(pipeline_err)?;
    let (banks, not_verified) = verify_all(
        &read_calibrations(fits).map_err(pipeline_err)?,
        &read_calibrations(&ver_dir).map_err(pipeline_err)?,
        &applied,
    );
    let json = ver_dir.join("verification.json");
    write_verification(
        &json,
        fits,
        std::slice::from_ref(&session),
        &banks,
        &not_verified,
    )
    .map_err(pipeline_err)?;
    let mut certificates = Vec::new();
    let sensors: std::collections::BTreeSet<&str> =
        banks.iter().map(|b| b.sensor_id.as_str()).collect();
    for sensor in sensors {
        let path = out.join("certificates").join(format!("{sensor}.html"));
        let request = CertificateRequest {
            fits: fits.to_path_buf(),
            sensor: sensor.to_string(),
            sessions: calibration_sessions.to_vec(),
            verification: Some(json.clone()),
        };
        write_certificate(&request, &path).map_err(report_err)?;
        certificates.push(path);
    }
    Ok(Verification {
        session,
        banks,
        not_verified,
        json,
        certificates,
    })
}
