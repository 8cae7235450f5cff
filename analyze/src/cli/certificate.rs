//! `imurig-analyze certificate`: gather one sensor's calibrations, its verification and the
//! sessions' provenance, hash every input, and render the certificate
//! ([`imurig_report::certificate`]).

use std::path::{Path, PathBuf};

use clap::Args;
use sha2::{Digest, Sha256};

use imurig_pipeline::error::SourceError;
use imurig_pipeline::verify::{BankVerification, read_calibrations};
use imurig_report::certificate::{CertificateInput, render_certificate};
use imurig_report::{Error, Result};
use imurig_schemas::SessionReader;
use imurig_schemas::exit;

/// Arguments of `certificate`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-analyze certificate --fits cal/ --sensor exls3-a --session cal.mcap \\\n      \
    --verification ver/verification.json --out exls3-a-certificate.html\n\n\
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
    /// The certificate to write (HTML).
    #[arg(long, short = 'o', value_name = "FILE.html")]
    pub out: PathBuf,
}

fn io(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::Output {
        path: path.display().to_string(),
        source: SourceError::new(e),
    }
}

fn sha256(path: &Path) -> Result<String> {
    let mut f = std::fs::File::open(path).map_err(|e| {
        Error::invalid(
            "input file",
            "a readable file",
            format!("{}: {e}", path.display()),
        )
    })?;
    let mut h = Sha256::new();
    std::io::copy(&mut f, &mut h).map_err(|e| io(path, e))?;
    Ok(format!("{:x}", h.finalize()))
}

/// `(item, value)` rows of the certificate's rig table.
type Rows = Vec<(String, String)>;

/// The rig's name, its counts per degree (from its attached configuration) and geometry budget.
fn rig_state(r: &SessionReader) -> Result<(Option<String>, Rows)> {
    let Ok(rig) = r.rig() else {
        return Ok((None, Vec::new()));
    };
    let mut rows = Vec::new();
    if let Ok(cfg) = rig.config_toml.parse::<toml::Table>() {
        for axis in ["x", "y", "z"] {
            let v = cfg
                .get("axes")
                .and_then(|a| a.get(axis))
                .and_then(|a| a.get("counts_per_degree"));
            rows.push((
                format!("axis {axis}: counts per degree"),
                v.map_or_else(
                    || "nominal (from the gear ratio)".to_string(),
                    ToString::to_string,
                ),
            ));
        }
    }
    let g = r.rig_geometry()?;
    for (k, v) in [
        ("reference frame std (deg)", g.frame_std_deg),
        ("spin axis std (deg)", g.spin_axis_std_deg),
        ("pointing std per pose (deg)", g.pointing_std_deg),
    ] {
        rows.push((
            k.to_string(),
            v.map_or_else(|| "not stated".into(), |d| format!("{d}")),
        ));
    }
    Ok((Some(rig.name), rows))
}

/// Runs `certificate`.
pub fn run_certificate(a: &CertificateArgs) -> Result<u8> {
    let set = read_calibrations(&a.fits)?;
    let mut input = CertificateInput {
        sensor_id: a.sensor.clone(),
        software_version: env!("CARGO_PKG_VERSION").to_string(),
        issued: std::env::var("SOURCE_DATE_EPOCH")
            .ok()
            .and_then(|s| s.parse().ok())
            .or_else(|| {
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .ok()
                    .map(|d| d.as_secs())
            })
            .map_or_else(String::new, imurig_schemas::time::rfc3339),
        ..CertificateInput::default()
    };
    for ((sensor, _, _), (path, cal)) in &set {
        if sensor == &a.sensor {
            input
                .inputs
                .push((path.display().to_string(), sha256(path)?));
            input.calibrations.push(cal.clone());
        }
    }
    if input.calibrations.is_empty() {
        let known: std::collections::BTreeSet<&str> =
            set.keys().map(|(s, _, _)| s.as_str()).collect();
        return Err(Error::invalid(
            "--sensor",
            &format!("a sensor with calibrations in {}", a.fits.display()),
            format!(
                "{} (there: {})",
                a.sensor,
                known.into_iter().collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    for p in &a.session {
        let r = SessionReader::open(p)?;
        input.session_dates.push(r.session()?.start_time);
        if let Some(imu) = r.imu_records()?.remove(&a.sensor) {
            input.model = Some(imu.model);
            input.serial = Some(imu.serial).filter(|s| !s.is_empty());
        }
        if input.rig.is_none() {
            (input.rig, input.rig_state) = rig_state(&r)?;
        }
        input.inputs.push((p.display().to_string(), sha256(p)?));
    }
    if let Some(v) = &a.verification {
        let text = std::fs::read_to_string(v).map_err(|e| {
            Error::invalid(
                "--verification",
                "a readable verification.json",
                format!("{}: {e}", v.display()),
            )
        })?;
        let parsed: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            Error::invalid(
                "--verification",
                "the JSON of `imurig-analyze verify`",
                format!("{}: {e}", v.display()),
            )
        })?;
        let banks: Vec<BankVerification> = serde_json::from_value(parsed["banks"].clone())
            .map_err(|e| {
                Error::invalid(
                    "--verification",
                    "a `banks` list",
                    format!("{}: {e}", v.display()),
                )
            })?;
        input.verification = banks
            .into_iter()
            .filter(|b| b.sensor_id == a.sensor)
            .collect();
        input.inputs.push((v.display().to_string(), sha256(v)?));
    }
    let html = render_certificate(&input);
    if let Some(dir) = a.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    }
    std::fs::write(&a.out, html).map_err(|e| io(&a.out, e))?;
    println!("wrote {}", a.out.display());
    Ok(exit::OK)
}
