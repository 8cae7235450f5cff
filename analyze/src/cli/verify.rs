//! `imurig-analyze verify`: fit a verification run, then compare each calibration under test
//! with it out of sample ([`imurig_pipeline::verify`]).

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;

use imurig_pipeline::error::SourceError;
use imurig_pipeline::verify::{read_calibrations, verify_all, verify_table};
use imurig_report::{Error, Result};
use imurig_schemas::SessionReader;
use imurig_schemas::exit;
use imurig_schemas::metadata::names;

use crate::cli::fit::{FitArgs, run_fit};

/// Arguments of `verify`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-capture record --sim --plan eleven-position --out cal.mcap\n  \
    imurig-analyze fit cal.mcap --out cal/\n  \
    imurig-capture record --sim --plan verify --write-cal cal/exls3-a_*.json --out ver.mcap\n  \
    imurig-analyze verify ver.mcap --fits cal/ --out ver/\n\n\
    Fits the verification sessions (into --out, like `fit`), then for every calibration in\n\
    --fits compares it with that independent fit: percent error per axis, misalignment and\n\
    residual bias, each against the uncertainty both fits predict. Sensors that applied the\n\
    calibration on board (`record --write-cal`) are checked on their calibrated output;\n\
    the others have the calibration applied here. Writes DIR/verification.json.")]
pub struct VerifyArgs {
    /// The verification fit: sessions, --out and every `fit` option.
    #[command(flatten)]
    pub fit: FitArgs,
    /// Directory of the calibrations under test (`imurig-analyze fit --out`).
    #[arg(long, value_name = "DIR")]
    pub fits: PathBuf,
    /// Exit 1 when a calibration fails its verification.
    #[arg(long)]
    pub strict: bool,
}

/// Which banks each session's sensors applied on board (the recorder's metadata).
fn onboard(sessions: &[PathBuf]) -> Result<BTreeMap<String, Vec<String>>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for p in sessions {
        let r = SessionReader::open(p)?;
        if let Some(m) = r.metadata(names::ONBOARD_CALIBRATION) {
            for (sensor, banks) in m {
                out.entry(sensor.clone())
                    .or_default()
                    .extend(banks.split(',').map(|b| b.trim().to_string()));
            }
        }
    }
    Ok(out)
}

/// Runs `verify`.
pub fn run_verify(a: &VerifyArgs) -> Result<u8> {
    let cal = read_calibrations(&a.fits)?;
    if cal.is_empty() {
        return Err(Error::invalid(
            "--fits",
            "a directory holding calibration files",
            a.fits.display(),
        ));
    }
    let fit_code = run_fit(&a.fit)?;
    let ver = read_calibrations(&a.fit.out)?;
    let applied = onboard(&a.fit.sessions)?;
    let (rows, missing) = verify_all(&cal, &ver, &applied);
    print!(
        "\nverification against {}\n{}",
        a.fits.display(),
        verify_table(&rows)
    );
    for m in &missing {
        tracing::warn!("{m}");
    }
    let path = a.fit.out.join("verification.json");
    let json = serde_json::json!({
        "calibrations": a.fits,
        "sessions": a.fit.sessions,
        "pass_sigma": imurig_pipeline::verify::PASS_SIGMA,
        "banks": rows,
        "not_verified": missing,
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| Error::Output {
        path: path.display().to_string(),
        source: SourceError::new(e),
    })?;
    std::fs::write(&path, text).map_err(|e| Error::Output {
        path: path.display().to_string(),
        source: SourceError::new(e),
    })?;
    tracing::info!("wrote {}", path.display());
    if a.strict && rows.iter().any(|r| !r.pass) {
        return Ok(exit::FAILURE);
    }
    Ok(fit_code)
}
