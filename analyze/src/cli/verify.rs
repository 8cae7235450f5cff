//! `imurig-analyze verify`: fit a verification run, then compare each calibration under test
//! with it out of sample ([`imurig_pipeline::verify`]).

use std::path::PathBuf;

use clap::Args;

use imurig_pipeline::verify::{
    onboard_applied, read_calibrations, verify_all, verify_table, write_verification,
};
use imurig_report::{Error, Result};
use imurig_schemas::exit;

use imurig_cli::Console;

use crate::cli::fit::{FitArgs, fit_and_write};
use crate::cli::from_cli;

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
    the others have the calibration applied here. Writes DIR/verification.json; with --json\n\
    prints {\"fit\": <fit --json>, \"verification\": <verification.json>} instead of the tables.")]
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
pub fn run_verify(a: &VerifyArgs, console: &Console) -> Result<u8> {
    let cal = read_calibrations(&a.fits)?;
    if cal.is_empty() {
        return Err(Error::invalid(
            "--fits",
            "a directory holding calibration files",
            a.fits.display(),
        ));
    }
    let done = fit_and_write(&a.fit, console)?;
    if !a.fit.json
        && let Some(r) = &done.report
    {
        console.out(&imurig_pipeline::output::fit_table(r));
    }
    let fit_code = done.code;
    let ver = read_calibrations(&a.fit.out)?;
    let applied = onboard_applied(&a.fit.sessions)?;
    let (rows, missing) = verify_all(&cal, &ver, &applied);
    if !a.fit.json {
        console.out(&format!(
            "\nverification against {}\n{}",
            a.fits.display(),
            verify_table(&rows)
        ));
    }
    for m in &missing {
        tracing::warn!("{m}");
    }
    let path = a.fit.out.join("verification.json");
    write_verification(&path, &a.fits, &a.fit.sessions, &rows, &missing)?;
    tracing::info!("wrote {}", path.display());
    if a.fit.json {
        let text = std::fs::read_to_string(&path).map_err(|e| Error::output(&path, e))?;
        let verification: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| Error::output(&path, e))?;
        let doc = serde_json::json!({ "fit": done.json(&a.fit.out), "verification": verification });
        imurig_cli::output::print_json(&doc).map_err(from_cli)?;
    }
    if a.strict && rows.iter().any(|r| !r.pass) {
        return Ok(exit::FAILURE);
    }
    Ok(fit_code)
}
