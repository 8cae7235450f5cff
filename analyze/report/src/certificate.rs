//! The calibration certificate of one sensor: a single self-contained HTML page (print-ready:
//! A4 page rules, no scripts, no external resources) stating who, when, on what, by which
//! method, the results with their uncertainties, the out-of-sample verification, the
//! software version and the SHA-256 of every input file.
//!
//! [`gather`] reads the inputs ([`CertificateInput`]) from the fit files, the sessions and
//! `verification.json` and hashes them; [`render_certificate`] renders.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use imurig_core::fit::Calibration;
use imurig_pipeline::verify::{BankVerification, read_calibrations};
use imurig_schemas::SessionReader;

use crate::error::{Error, Result};
use crate::table::html_escape;

/// Everything a certificate states.
#[derive(Debug, Clone, Default)]
pub struct CertificateInput {
    /// Sensor id.
    pub sensor_id: String,
    /// Model and serial as the sessions recorded them, when known.
    pub model: Option<String>,
    /// Serial number, when known.
    pub serial: Option<String>,
    /// When the certificate was issued (UTC, RFC 3339).
    pub issued: String,
    /// Start times of the calibration sessions.
    pub session_dates: Vec<String>,
    /// Rig name, when known.
    pub rig: Option<String>,
    /// The rig's own calibration state: `(item, value)` rows (counts per degree per axis,
    /// the geometry budget).
    pub rig_state: Vec<(String, String)>,
    /// The sensor's calibrations (one per instrument and range).
    pub calibrations: Vec<Calibration>,
    /// Their out-of-sample verification, when one was run.
    pub verification: Vec<BankVerification>,
    /// Version of the software issuing the certificate.
    pub software_version: String,
    /// `(file, sha256 hex)` of every input.
    pub inputs: Vec<(String, String)>,
}

const CSS: &str = "body{font-family:'DejaVu Sans',Arial,sans-serif;max-width:60em;margin:2em auto;\
padding:0 1em;color:#111}h1{font-size:1.6em;border-bottom:2px solid #0072B2;padding-bottom:.2em}\
h2{font-size:1.15em;margin-top:1.6em}table{border-collapse:collapse;margin:.4em 0 1em;font-size:.85em}\
th,td{border:1px solid #999;padding:3px 7px;text-align:right}th{background:#eef}\
td:first-child,th:first-child{text-align:left}.pass{color:#005a32;font-weight:bold}\
.fail{color:#a50026;font-weight:bold}.mono{font-family:'DejaVu Sans Mono',monospace;font-size:.8em;\
text-align:left}.note{color:#444;font-size:.85em}@page{size:A4;margin:15mm}\
@media print{body{margin:0;max-width:none}}";

fn row(out: &mut String, cells: &[String]) {
    out.push_str("<tr>");
    for c in cells {
        let _ = write!(out, "<td>{c}</td>");
    }
    out.push_str("</tr>\n");
}

fn head(out: &mut String, cells: &[&str]) {
    out.push_str("<tr>");
    for c in cells {
        let _ = write!(out, "<th>{}</th>", html_escape(c));
    }
    out.push_str("</tr>\n");
}

fn pm(v: f64, s: f64, digits: usize) -> String {
    format!("{v:.digits$} &plusmn; {s:.digits$}")
}

fn results(out: &mut String, cals: &[Calibration]) {
    out.push_str(
        "<h2>Results</h2>\n<p class=\"note\">Convention: raw = S &middot; reference + b; \
        calibrated = C &middot; (raw &minus; b), C = S<sup>&minus;1</sup>. Uncertainties are one \
        standard deviation (coverage factor k = 1), total (statistical and systematic).</p>\n",
    );
    for c in cals {
        let _ = writeln!(
            out,
            "<h3>{} {} (method {}, {} windows, residual RMS {:.3e} {})</h3>\n<table>",
            c.instrument.name(),
            html_escape(&c.range),
            html_escape(&format!("{:?}", c.method).to_lowercase()),
            c.windows_used,
            c.residual_rms,
            html_escape(&c.units)
        );
        head(
            out,
            &["row", "S x", "S y", "S z", &format!("b ({})", c.units)],
        );
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            let mut cells = vec![(*axis).to_string()];
            cells.extend((0..3).map(|j| pm(c.s[i][j], c.s_std[i][j], 6)));
            cells.push(pm(c.b[i], c.b_std[i], 6));
            row(out, &cells);
        }
        out.push_str("</table>\n");
        let c_rows: Vec<String> =
            c.c.iter()
                .map(|r| format!("[{:.8}, {:.8}, {:.8}]", r[0], r[1], r[2]))
                .collect();
        let _ = writeln!(
            out,
            "<p class=\"note\">C = [{}]; sessions: {}</p>",
            c_rows.join(", "),
            html_escape(&c.sessions.join(", "))
        );
    }
}

fn verification(out: &mut String, rows: &[BankVerification]) {
    out.push_str("<h2>Verification</h2>\n");
    if rows.is_empty() {
        out.push_str(
            "<p>No verification run was supplied: the results above are not verified out of \
             sample.</p>\n",
        );
        return;
    }
    out.push_str(
        "<p class=\"note\">An independent run on poses and spin rates the calibration did not \
         use, with the calibration applied (on board or by the analyzer). Percent error = 100 \
         (E<sub>ii</sub> &minus; 1) of the calibrated transfer; z = error / predicted standard \
         deviation; pass when every |z| &le; 3.</p>\n<table>",
    );
    head(
        out,
        &[
            "instrument",
            "range",
            "applied",
            "before: raw percent error x / y / z",
            "after: percent error x",
            "y",
            "z",
            "max misalignment (mrad)",
            "max |z|",
            "verdict",
        ],
    );
    for r in rows {
        let mut cells = vec![
            html_escape(&r.instrument),
            html_escape(&r.range),
            if r.onboard { "on board" } else { "analyzer" }.to_string(),
            r.raw_percent_error
                .iter()
                .map(|v| format!("{v:+.3}"))
                .collect::<Vec<_>>()
                .join(" / "),
        ];
        cells.extend(r.percent_error.iter().map(|c| pm(c.value, c.std, 4)));
        let mis = r
            .misalignment_mrad
            .iter()
            .map(|c| c.value.abs())
            .fold(0.0, f64::max);
        cells.push(format!("{mis:.3}"));
        cells.push(format!("{:.2}", r.max_abs_z));
        cells.push(if r.pass {
            "<span class=\"pass\">PASS</span>".to_string()
        } else {
            "<span class=\"fail\">FAIL</span>".to_string()
        });
        row(out, &cells);
    }
    out.push_str("</table>\n");
}

/// The certificate as one HTML document.
pub fn render_certificate(c: &CertificateInput) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>Calibration certificate {id}</title><style>{CSS}</style></head><body>\n\
         <h1>Calibration certificate: {id}</h1>\n<table>",
        id = html_escape(&c.sensor_id)
    );
    let unknown = || "not recorded".to_string();
    let verdict = if c.verification.is_empty() {
        "calibrated, not verified".to_string()
    } else if c.verification.iter().all(|v| v.pass) {
        "<span class=\"pass\">calibrated and verified: PASS</span>".to_string()
    } else {
        "<span class=\"fail\">verification FAILED</span>".to_string()
    };
    for (k, v) in [
        ("Sensor", html_escape(&c.sensor_id)),
        (
            "Model",
            c.model.as_deref().map_or_else(unknown, html_escape),
        ),
        (
            "Serial number",
            c.serial.as_deref().map_or_else(unknown, html_escape),
        ),
        (
            "Calibrated (session start)",
            if c.session_dates.is_empty() {
                unknown()
            } else {
                html_escape(&c.session_dates.join(", "))
            },
        ),
        ("Issued", html_escape(&c.issued)),
        ("Rig", c.rig.as_deref().map_or_else(unknown, html_escape)),
        ("Status", verdict),
    ] {
        let _ = writeln!(
            out,
            "<tr><th>{k}</th><td style=\"text-align:left\">{v}</td></tr>"
        );
    }
    out.push_str("</table>\n<h2>Rig and its own calibration</h2>\n");
    if c.rig_state.is_empty() {
        out.push_str("<p>No session was supplied: the rig's state is not stated.</p>\n");
    } else {
        out.push_str("<table>");
        for (k, v) in &c.rig_state {
            row(&mut out, &[html_escape(k), html_escape(v)]);
        }
        out.push_str("</table>\n");
    }
    results(&mut out, &c.calibrations);
    verification(&mut out, &c.verification);
    let _ = write!(
        out,
        "<h2>Traceability</h2>\n<p>Issued by imurig-analyze {}.</p>\n<table>",
        html_escape(&c.software_version)
    );
    head(&mut out, &["input file", "SHA-256"]);
    for (f, h) in &c.inputs {
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td class=\"mono\">{h}</td></tr>",
            html_escape(f)
        );
    }
    out.push_str("</table>\n</body></html>\n");
    out
}

/// `(item, value)` rows of the certificate's rig table.
pub type Rows = Vec<(String, String)>;

/// The rig's name, its counts per degree (from its attached configuration, and Z's as the
/// session measured it), and geometry budget.
/// `None` and no rows for a session without a rig record.
pub fn rig_state(r: &SessionReader) -> Result<(Option<String>, Rows)> {
    let Ok(rig) = r.rig() else {
        return Ok((None, Vec::new()));
    };
    let mut rows = Vec::new();
    if let Ok(cfg) = rig.config_toml.parse::<toml::Table>() {
        for axis in ["x", "y", "z"] {
            let a = cfg.get("axes").and_then(|a| a.get(axis));
            let v = a.and_then(|a| a.get("counts_per_degree"));
            let std = a
                .and_then(|a| a.get("counts_per_degree_std"))
                .and_then(toml::Value::as_float);
            let value = match (v, std) {
                (None, _) => "nominal (from the gear ratio)".to_string(),
                (Some(v), None) => format!("{v} (standard error not stated)"),
                (Some(v), Some(s)) => format!("{v} +/- {s}"),
            };
            rows.push((format!("axis {axis}: counts per degree"), value));
        }
    }
    if let Some(z) = r.z_rate()? {
        rows.push((
            "axis z: counts per degree measured in the session ([z_rate] step; the spins used it)"
                .to_string(),
            format!(
                "{:.4} +/- {:.4} ({:+.0} ppm from the file's {:.4})",
                z.counts_per_degree,
                z.counts_per_degree * z.std_ppm * 1e-6,
                (z.counts_per_degree / z.configured - 1.0) * 1e6,
                z.configured
            ),
        ));
    }
    let g = r.rig_geometry()?;
    for (k, v) in [
        ("reference frame std (deg)", g.frame_std_deg),
        ("spin axis std (deg)", g.spin_axis_std_deg),
        ("pointing std per pose (deg)", g.pointing_std_deg),
        ("of it each run's own (deg)", g.run_pointing_std_deg),
        ("Z rate std (ppm)", g.z_rate_std_ppm),
    ] {
        rows.push((
            k.to_string(),
            v.map_or_else(|| "not stated".into(), |d| format!("{d}")),
        ));
    }
    Ok((Some(rig.name), rows))
}

/// What to certify: the files [`gather`] reads.
#[derive(Debug, Clone, Default)]
pub struct CertificateRequest {
    /// Directory of the calibrations (`imurig-analyze fit --out`).
    pub fits: PathBuf,
    /// The sensor.
    pub sensor: String,
    /// The calibration sessions (model, serial, date and rig come from them).
    pub sessions: Vec<PathBuf>,
    /// `verification.json` of `imurig-analyze verify`.
    pub verification: Option<PathBuf>,
}

/// Reads and hashes every input of a certificate.
pub fn gather(r: &CertificateRequest) -> Result<CertificateInput> {
    let set = read_calibrations(&r.fits)?;
    let mut input = CertificateInput {
        sensor_id: r.sensor.clone(),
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
        if sensor == &r.sensor {
            input.inputs.push((
                path.display().to_string(),
                imurig_pipeline::fleet::sha256_file(path)?,
            ));
            input.calibrations.push(cal.clone());
        }
    }
    if input.calibrations.is_empty() {
        let known: std::collections::BTreeSet<&str> =
            set.keys().map(|(s, _, _)| s.as_str()).collect();
        return Err(Error::invalid(
            "--sensor",
            &format!("a sensor with calibrations in {}", r.fits.display()),
            format!(
                "{} (there: {})",
                r.sensor,
                known.into_iter().collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    for p in &r.sessions {
        let session = SessionReader::open(p)?;
        input.session_dates.push(session.session()?.start_time);
        if let Some(imu) = session.imu_records()?.remove(&r.sensor) {
            input.model = Some(imu.model);
            input.serial = Some(imu.serial).filter(|s| !s.is_empty());
        }
        if input.rig.is_none() {
            (input.rig, input.rig_state) = rig_state(&session)?;
        }
        input.inputs.push((
            p.display().to_string(),
            imurig_pipeline::fleet::sha256_file(p)?,
        ));
    }
    if let Some(v) = &r.verification {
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
            .filter(|b| b.sensor_id == r.sensor)
            .collect();
        input.inputs.push((
            v.display().to_string(),
            imurig_pipeline::fleet::sha256_file(v)?,
        ));
    }
    Ok(input)
}

/// Gathers, renders and writes the certificate to `out`.
pub fn write_certificate(r: &CertificateRequest, out: &Path) -> Result<()> {
    let html = render_certificate(&gather(r)?);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::output(dir, e))?;
    }
    std::fs::write(out, html).map_err(|e| Error::output(out, e))
}
