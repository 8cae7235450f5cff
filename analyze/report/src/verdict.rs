//! The verdict of each sensor, instrument and range, in two separate parts:
//!
//! - **datasheet tolerance** (information only): the raw sensor's scale error, misalignment
//!   and bias against the spec's datasheet limits. A sensor outside them is a fact about the
//!   part, which the calibration corrects; it does not fail anything.
//! - **calibration verdict** (`PASS` or `FAIL: reasons`): is the calibration itself good
//!   enough to use? Rejected when there is none, or when its residuals, reduced chi-square,
//!   standard errors, repeatability over sessions or calibrated percent error exceed the
//!   spec's limits. Each reason names the value and the limit.

use crate::analysis::{GroupAnalysis, Repeatability, display_unit, instrument_name, to_display};
use crate::spec::{Limits, Spec};
use crate::table::Table;

/// The fleet metrics of one group, in display units, and its verdicts.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetRow {
    /// Largest `|S_ii - 1|`, ppm.
    pub scale_ppm: Option<f64>,
    /// Largest `|S_ij|`, mrad.
    pub misalignment_mrad: Option<f64>,
    /// Largest `|b_i|`, mg or deg/s.
    pub bias: Option<f64>,
    /// Residual RMS, mg or deg/s.
    pub residual: Option<f64>,
    /// Reduced chi-square of the fit, when known.
    pub reduced_chi2: Option<f64>,
    /// Largest standard error of `S_ii`, ppm.
    pub scale_std_ppm: Option<f64>,
    /// Largest standard error of `b_i`, mg or deg/s.
    pub bias_std: Option<f64>,
    /// Largest std of `S_ii` over sessions, ppm.
    pub repeat_scale_ppm: Option<f64>,
    /// Largest std of `b_i` over sessions, mg or deg/s.
    pub repeat_bias: Option<f64>,
    /// Largest calibrated percent error.
    pub calibrated_percent: Option<f64>,
    /// Datasheet criteria the raw sensor is outside of (information, not a failure).
    pub outside_datasheet: Vec<String>,
    /// Why the calibration is rejected (empty: accepted).
    pub rejected: Vec<String>,
    /// `PASS`, or `FAIL: reasons` (the calibration verdict only).
    pub verdict: String,
}

impl FleetRow {
    /// True when the calibration is accepted.
    pub fn passed(&self) -> bool {
        self.rejected.is_empty()
    }

    /// `within` or `outside: reasons`.
    pub fn datasheet(&self) -> String {
        if self.outside_datasheet.is_empty() {
            "within".to_owned()
        } else {
            format!("outside: {}", self.outside_datasheet.join(", "))
        }
    }
}

/// Groups whose raw sensor is outside a datasheet tolerance.
pub fn outside_count(rows: &[FleetRow]) -> usize {
    rows.iter()
        .filter(|r| !r.outside_datasheet.is_empty())
        .count()
}

fn max_of(it: impl IntoIterator<Item = f64>) -> Option<f64> {
    it.into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |m, v| Some(m.map_or(v, |m: f64| m.max(v))))
}

/// The checks with a value over its limit, as `name value unit > limit unit`.
fn over(checks: &[(&str, Option<f64>, Option<f64>, &str)]) -> Vec<String> {
    checks
        .iter()
        .filter_map(|&(name, value, limit, unit)| match (value, limit) {
            (Some(v), Some(l)) if v > l || v.is_nan() => {
                let sp = if unit.is_empty() { "" } else { " " };
                Some(format!("{name} {v:.3}{sp}{unit} > {l}{sp}{unit}"))
            }
            _ => None,
        })
        .collect()
}

/// Computes a group's fleet metrics and verdicts.
pub fn fleet_row(g: &GroupAnalysis, limits: &Limits) -> FleetRow {
    let i = g.key.instrument();
    let u = display_unit(i);
    let cal = g.fleet_cal.as_ref();
    let scale_ppm = cal.and_then(|c| max_of((0..3).map(|k| (c.s[k][k] - 1.0).abs() * 1e6)));
    let misalignment_mrad = cal.and_then(|c| {
        max_of(
            (0..3)
                .flat_map(|r| (0..3).map(move |k| (r, k)))
                .filter(|(r, k)| r != k)
                .map(|(r, k)| c.s[r][k].abs() * 1e3),
        )
    });
    let bias = cal.and_then(|c| max_of(c.b.iter().map(|b| to_display(i, *b).abs())));
    let residual = cal.map(|c| to_display(i, c.residual_rms));
    let scale_std_ppm = cal.and_then(|c| max_of((0..3).map(|k| c.s_std[k][k] * 1e6)));
    let bias_std = cal.and_then(|c| max_of(c.b_std.iter().map(|s| to_display(i, *s))));
    let rep = g.repeatability.as_ref().map(Repeatability::stats);
    let repeat_scale_ppm =
        rep.and_then(|r| max_of((0..3).filter_map(|k| r.s[k][k].std.map(|s| s * 1e6))));
    let repeat_bias =
        rep.and_then(|r| max_of(r.b.iter().filter_map(|b| b.std.map(|s| to_display(i, s)))));
    let calibrated_percent = max_of(g.percent.iter().filter_map(|r| r.cal).flatten());
    let outside_datasheet = over(&[
        ("scale error", scale_ppm, limits.scale_ppm, "ppm"),
        (
            "misalignment",
            misalignment_mrad,
            limits.misalignment_mrad,
            "mrad",
        ),
        ("bias", bias, limits.bias, u),
    ]);
    let mut rejected = Vec::new();
    if cal.is_none() {
        rejected.push("no calibration".to_owned());
    }
    rejected.extend(over(&[
        ("residual", residual, limits.residual, u),
        ("reduced chi2", g.reduced_chi2, limits.reduced_chi2, ""),
        (
            "scale std error",
            scale_std_ppm,
            limits.scale_std_ppm,
            "ppm",
        ),
        ("bias std error", bias_std, limits.bias_std, u),
        (
            "repeatability scale",
            repeat_scale_ppm,
            limits.repeat_scale_ppm,
            "ppm",
        ),
        ("repeatability bias", repeat_bias, limits.repeat_bias, u),
        (
            "calibrated error",
            calibrated_percent,
            limits.calibrated_percent,
            "%",
        ),
    ]));
    let chi2_p_value = cal.and_then(|c| c.chi2.as_ref()).map(|c| c.p_value);
    if let (Some(p), Some(l)) = (chi2_p_value, limits.min_chi2_p_value)
        && p < l
    {
        rejected.push(format!("chi-square p-value {p:.1e} < {l:.0e}"));
    }
    let verdict = if rejected.is_empty() {
        "PASS".to_owned()
    } else {
        format!("FAIL: {}", rejected.join(", "))
    };
    FleetRow {
        scale_ppm,
        misalignment_mrad,
        bias,
        residual,
        reduced_chi2: g.reduced_chi2,
        scale_std_ppm,
        bias_std,
        repeat_scale_ppm,
        repeat_bias,
        calibrated_percent,
        outside_datasheet,
        rejected,
        verdict,
    }
}

/// The note of the fleet table, said once: what the columns and the two verdicts mean.
pub const FLEET_NOTE: &str = "Parameters of the fit on all sessions (raw = S * ref + b). \
     Scale error = diag(S) - 1, misalignment = off-diagonal S, bias, residual and standard \
     errors in mg (accelerometer) or deg/s (gyroscope); repeatability = sample std over \
     per-session fits; calibrated error = largest calibrated percent error \
     (leave-one-session-out with several sessions, in-sample with one). \"datasheet\" compares \
     the raw sensor with the spec's datasheet tolerances: information only, the calibration \
     corrects it. \"verdict\" judges the calibration: FAIL when its residual, reduced \
     chi-square, standard errors, repeatability or calibrated error exceed the spec. A \
     criterion without a value (e.g. repeatability of a single session) is not checked.";

/// The fleet overview table, one row per sensor, instrument and range.
pub fn fleet_table(groups: &[GroupAnalysis], spec: &Spec) -> (Table, Vec<FleetRow>) {
    let mut t = Table::new(
        "fleet",
        "Fleet overview: every criterion",
        &[
            "sensor",
            "instrument",
            "range",
            "sessions",
            "scale error max [ppm]",
            "misalignment max [mrad]",
            "bias max",
            "residual rms",
            "reduced chi2",
            "scale std error max [ppm]",
            "bias std error max",
            "repeatability scale std max [ppm]",
            "repeatability bias std max",
            "calibrated error max [%]",
            "bias unit",
            "datasheet",
            "verdict",
        ],
    )
    .with_note(FLEET_NOTE);
    let mut rows = Vec::new();
    for g in groups {
        let i = g.key.instrument();
        let r = fleet_row(g, &spec.limits(i));
        t.push(vec![
            g.key.sensor_id.clone(),
            instrument_name(i).to_owned(),
            g.key.range.clone(),
            g.sessions
                .len()
                .max(g.repeatability.as_ref().map_or(0, Repeatability::n))
                .to_string(),
            fmt(r.scale_ppm, 1),
            fmt(r.misalignment_mrad, 3),
            fmt(r.bias, 3),
            fmt(r.residual, 3),
            fmt(r.reduced_chi2, 2),
            fmt(r.scale_std_ppm, 1),
            fmt(r.bias_std, 4),
            fmt(r.repeat_scale_ppm, 1),
            fmt(r.repeat_bias, 3),
            fmt(r.calibrated_percent, 3),
            display_unit(i).to_owned(),
            r.datasheet(),
            r.verdict.clone(),
        ]);
        rows.push(r);
    }
    (t, rows)
}

/// `v` with `digits` decimals, `n/a` when absent.
pub fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "n/a".to_owned(), |v| format!("{v:.digits$}"))
}
