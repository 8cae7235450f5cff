//! `imurig-analyze verify`: fit a verification run, then compare each calibration under test
//! with it out of sample ([`imurig_pipeline::verify`]).

use std::path::PathBuf;

use clap::Args;

use imurig_pipeline::verify::{
    onboard_applied, read_calibrations, verify_all, verify_table, write_verification,
};
use imurig_report::{Error, Result};
use imurig_schemas::exit;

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
    let applied = onboard_applied(&a.fit.sessions)?;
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
    write_verification(&path, &a.fits, &a.fit.sessions, &rows, &missing)?;
    tracing::info!("wrote {}", path.display());
    if a.strict && rows.iter().any(|r| !r.pass) {
        return Ok(exit::FAILURE);
    }
    Ok(fit_code)
}
