//! `imurig-analyze certificate`: one sensor's calibration certificate
//! ([`imurig_report::certificate`] gathers the inputs, hashes and renders them).

use std::path::PathBuf;

use clap::Args;

use imurig_cli::Console;
use imurig_cli::output::{is_stdout, write_or_stdout};
use imurig_report::Result;
use imurig_report::certificate::{
    CertificateRequest, gather, render_certificate, write_certificate,
};
use imurig_schemas::exit;

/// Arguments of `certificate`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-analyze certificate --fits cal/ --sensor exls3-a --session cal.mcap \\\n      \
    --verification ver/verification.json --out exls3-a-certificate.html\n  \
    imurig-analyze certificate --fits cal/ --sensor exls3-a --session cal.mcap -o - | gzip > c.html.gz\n\n\
    One self-contained HTML page, ready to print (or save as PDF from the browser): sensor,\n\
    model and serial (from the sessions), calibration date, the rig and its own calibration\n\
    state, results with uncertainties, the out-of-sample verification, the software\n\
    version and the SHA-256 of every input file.")]
pub struct CertificateArgs {
    /// Directory of the calibrations (`imurig-analyze fit --out`).
    #[arg(long, value_name = "DIR")]
    pub fits: PathBuf,
    /// The sensor to certify.
    #[arg(long, value_name = "ID")]
    pub sensor: String,
    /// The calibration sessions (model, serial, date and rig come from them).
    #[arg(long, value_name = "SESSION.mcap", num_args = 1..)]
    pub session: Vec<PathBuf>,
    /// `verification.json` of `imurig-analyze verify`.
    #[arg(long, value_name = "FILE")]
    pub verification: Option<PathBuf>,
    /// The certificate to write (HTML; `-`: stdout).
    #[arg(long, short = 'o', value_name = "FILE.html")]
    pub out: PathBuf,
}

/// Runs `certificate`.
pub fn run_certificate(a: &CertificateArgs, console: &Console) -> Result<u8> {
    let request = CertificateRequest {
        fits: a.fits.clone(),
        sensor: a.sensor.clone(),
        sessions: a.session.clone(),
        verification: a.verification.clone(),
    };
    if is_stdout(&a.out) {
        let html = render_certificate(&gather(&request)?);
        write_or_stdout(&a.out, html.as_bytes()).map_err(super::from_cli)?;
    } else {
        write_certificate(&request, &a.out)?;
        console.note(&format!("wrote {}", a.out.display()));
    }
    Ok(exit::OK)
}
