//! The demo's closing summary: per sensor, instrument and range, the pooled fit's diagonal
//! of `S` and its `b` (with the fit's standard errors) next to the simulator's truth, and the
//! run-to-run standard deviation of the per-run fits (repeatability).
//!
//! The truth compared with is what the fit can see: the fit knows only the nominal mounting,
//! so the effective `S` is `S_true * sensor_from_fixture_true * nominal^T` (the mounting
//! error, 0.1 deg per axis, appears as misalignment; it changes the diagonal only to second
//! order).

use std::fmt::Write as _;

use imurig_core::Instrument;
use imurig_pipeline::output::display::{B_DECIMALS, S_DECIMALS, bias_unit, value_pm};
use imurig_pipeline::pipeline::FitReport;
use nalgebra::Matrix3;

use imurig_capture::sim::GroundTruth;

/// One compared entry (a diagonal element of `S` or a component of `b`).
#[derive(Debug, Clone, PartialEq)]
pub struct EntryCompare {
    /// `S_xx`, `b_x`, ... (the names of `imurig_pipeline::output::display`).
    pub name: String,
    /// Pooled fit, SI.
    pub fit: f64,
    /// Its reported standard error, SI.
    pub std: f64,
    /// The simulator's value (effective `S`, true `b`), SI.
    pub truth: f64,
    /// Sample standard deviation of the per-run fits (None with fewer than two runs), SI.
    pub run_std: Option<f64>,
}

impl EntryCompare {
    /// `|fit - truth|` in reported standard errors.
    pub fn z(&self) -> f64 {
        if self.std > 0.0 {
            (self.fit - self.truth).abs() / self.std
        } else {
            f64::INFINITY
        }
    }
}

/// One sensor, instrument and range.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupCompare {
    /// Sensor id.
    pub sensor_id: String,
    /// Instrument.
    pub instrument: Instrument,
    /// Range label.
    pub range: String,
    /// Windows in the pooled fit.
    pub windows: usize,
    /// Runs with a per-run fit of this group.
    pub runs: usize,
    /// `S_xx, S_yy, S_zz, b_x, b_y, b_z`.
    pub entries: Vec<EntryCompare>,
}

fn mat(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

fn sample_std(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    Some((v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// Compares the pooled fits with the truth and the per-run fits with each other. Groups
/// without a truth entry (a sensor the simulator does not know) are left out.
pub fn compare(
    pooled: &FitReport,
    per_run: &[FitReport],
    truth: &GroundTruth,
) -> Vec<GroupCompare> {
    let mut out = Vec::new();
    for f in &pooled.fits {
        let c = &f.calibration;
        let Some(imu) = truth.imu(&c.sensor_id) else {
            continue;
        };
        let ranges = match c.instrument {
            Instrument::Accelerometer => &imu.accel,
            Instrument::Gyroscope => &imu.gyro,
        };
        let Some(rt) = ranges.iter().find(|r| r.label == c.range) else {
            continue;
        };
        let eff = mat(&rt.s)
            * mat(&imu.sensor_from_fixture)
            * mat(&imu.nominal_sensor_from_fixture).transpose();
        let runs: Vec<_> = per_run
            .iter()
            .filter_map(|r| r.fits.iter().find(|g| g.key == f.key))
            .map(|g| &g.calibration)
            .collect();
        let mut entries = Vec::with_capacity(6);
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let vals: Vec<f64> = runs.iter().map(|r| r.s[k][k]).collect();
            entries.push(EntryCompare {
                name: format!("S_{axis}{axis}"),
                fit: c.s[k][k],
                std: c.s_std[k][k],
                truth: eff[(k, k)],
                run_std: sample_std(&vals),
            });
        }
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let vals: Vec<f64> = runs.iter().map(|r| r.b[k]).collect();
            entries.push(EntryCompare {
                name: format!("b_{axis}"),
                fit: c.b[k],
                std: c.b_std[k],
                truth: rt.b[k],
                run_std: sample_std(&vals),
            });
        }
        out.push(GroupCompare {
            sensor_id: c.sensor_id.clone(),
            instrument: c.instrument,
            range: c.range.clone(),
            windows: c.windows_used,
            runs: runs.len(),
            entries,
        });
    }
    out
}

/// The summary as text: one block per group, one line per entry, in the printed unit style
/// of `imurig-analyze fit` ([`imurig_pipeline::output::display`]: `S` dimensionless, `b` in
/// mg or deg/s, `value +/- standard error`, the unit labelled on every line).
pub fn render(groups: &[GroupCompare]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "fitted (pooled over the runs, +/- reported standard error) vs the simulator's truth; \
         run-to-run = std of the per-run fits"
    );
    for g in groups {
        let inst = g.instrument.name();
        let _ = writeln!(
            s,
            "{} {inst} {}: {} windows, {} run(s)",
            g.sensor_id, g.range, g.windows, g.runs
        );
        let _ = writeln!(
            s,
            "  {:<5} {:>26} {:>12} {:>8} {:>12}",
            "", "fitted", "true", "|d|/std", "run-to-run"
        );
        let (scale, unit) = bias_unit(g.instrument);
        for e in &g.entries {
            let (k, u, d) = if e.name.starts_with('S') {
                (1.0, "1", S_DECIMALS)
            } else {
                (scale, unit, B_DECIMALS)
            };
            let run = e
                .run_std
                .map_or_else(|| "-".to_owned(), |v| format!("{:.d$}", v * k));
            let fitted = value_pm(e.fit * k, e.std * k, d);
            let _ = writeln!(
                s,
                "  {:<5} {fitted:>26} {:>+12.d$} {:>8.1} {run:>12} {u}",
                e.name,
                e.truth * k,
                e.z()
            );
        }
    }
    let _ = writeln!(
        s,
        "the standard errors hold white noise, quantization, the sensors' slow bias processes \
         (bias instability and random walk from the datasheet values in the session) and the \
         rig's geometry errors from its stated tolerances (inclinometer offsets, spin axis, \
         non-orthogonalities, mapped through every pose; they matter most for the off-diagonal \
         entries, not shown); see docs/NOISE.md, How the fit uses noise and Rig geometry"
    );
    s
}
