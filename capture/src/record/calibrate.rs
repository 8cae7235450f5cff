//! Rig self-calibration of counts per output degree (`imurig-capture calibrate-rig`), by the
//! thesis's procedure: on X and on Y, repeated relative moves of 1000, 5000 and 10000 counts
//! (10 each), each measured with the fork inclinometer; degrees per count, inverted.
//!
//! Details: each series starts below home so that its ten moves, all in the same direction
//! (backlash is taken up once, not at every move), stay symmetric about home and within the
//! inclinometer's range. Each reading is the mean of five single reads. The thesis took the
//! plain mean of the per-move degrees per count; with the same angle noise on every move
//! that mean is dominated by the short moves, so the estimate here is the least-squares
//! slope through the origin (`sum(deg * counts) / sum(counts^2)`), with its standard error
//! from the scatter. [`write_counts_per_degree`] puts the result into the rig file, changing
//! only the two `counts_per_degree` lines (comments and layout kept).

pub mod z_align;
pub mod z_rate;

use std::fmt::Write as _;
use std::time::Duration;

use crate::config::RigConfig;
use crate::drivers::faulhaber::Axis;
use crate::drivers::inclinometer::Inclinometer;
use crate::error::{CalibrateError, Result};
use crate::rig_io::RigDrivers;

/// Step sizes of the thesis, counts.
pub const STEPS_COUNTS: [i64; 3] = [1000, 5000, 10000];
/// Moves per step size.
pub const REPEATS: usize = 10;

/// One measured move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoveMeasurement {
    /// Commanded counts.
    pub counts: i64,
    /// Angle change measured by the inclinometer, degrees.
    pub measured_deg: f64,
}

/// The result for one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisCalibration {
    /// Axis name.
    pub axis: String,
    /// Configured counts per degree before.
    pub configured: f64,
    /// Measured counts per degree (least squares).
    pub counts_per_degree: f64,
    /// Its standard error.
    pub std_error: f64,
    /// The thesis's plain mean of degrees per count, inverted.
    pub thesis_mean: f64,
    /// Every move.
    pub moves: Vec<MoveMeasurement>,
}

impl AxisCalibration {
    fn from_moves(axis: &str, configured: f64, moves: Vec<MoveMeasurement>) -> Result<Self> {
        let sxy: f64 = moves.iter().map(|m| m.measured_deg * m.counts as f64).sum();
        let sxx: f64 = moves.iter().map(|m| (m.counts as f64).powi(2)).sum();
        if sxx <= 0.0 || sxy.abs() < 1e-12 {
            return Err(CalibrateError::NoMotion {
                axis: axis.to_string(),
            }
            .into());
        }
        let slope = sxy / sxx; // deg per count
        let n = moves.len() as f64;
        let rss: f64 = moves
            .iter()
            .map(|m| (m.measured_deg - slope * m.counts as f64).powi(2))
            .sum();
        let slope_se = (rss / (n - 1.0).max(1.0) / sxx).sqrt();
        let mean_dpc = moves
            .iter()
            .map(|m| m.measured_deg / m.counts as f64)
            .sum::<f64>()
            / n;
        Ok(Self {
            axis: axis.to_string(),
            configured,
            counts_per_degree: 1.0 / slope,
            std_error: slope_se / (slope * slope),
            thesis_mean: 1.0 / mean_dpc,
            moves,
        })
    }
}

fn read_axis_deg(inc: &mut Inclinometer, axis: &str) -> Result<f64> {
    let r = inc.read_mean(5)?;
    let (v, ok) = if axis == "x" {
        (r.angle_x_rad, r.x_valid)
    } else {
        (r.angle_y_rad, r.y_valid)
    };
    if !ok {
        return Err(CalibrateError::InclinometerAxis {
            procedure: "calibrate-rig",
            axis: axis.to_string(),
            raw: r.raw_line,
        }
        .into());
    }
    Ok(v.to_degrees())
}

fn move_counts(axis: &Axis, counts: i64, timeout: Duration, settle: Duration) -> Result<()> {
    let cpd = axis.params().counts_per_degree;
    axis.start_move_by(counts as f64 / cpd)?;
    axis.wait_arrival(timeout)?;
    std::thread::sleep(settle);
    Ok(())
}

fn calibrate_axis(
    axis: &Axis,
    inc: &mut Inclinometer,
    rig: &RigConfig,
    settle: Duration,
) -> Result<AxisCalibration> {
    let name = axis.name().to_string();
    let timeout = Duration::from_secs_f64(rig.motion.move_timeout_margin_s + 30.0);
    let mut moves = Vec::new();
    for &step in &STEPS_COUNTS {
        // Start below home so the ten moves end as far above it.
        let half = step * REPEATS as i64 / 2;
        axis.move_to(0.0, timeout)?;
        move_counts(axis, -half - step, timeout, settle)?;
        // One move to take up backlash in the measuring direction.
        move_counts(axis, step, timeout, settle)?;
        let mut before = read_axis_deg(inc, &name)?;
        for _ in 0..REPEATS {
            move_counts(axis, step, timeout, settle)?;
            let after = read_axis_deg(inc, &name)?;
            moves.push(MoveMeasurement {
                counts: step,
                measured_deg: after - before,
            });
            before = after;
        }
    }
    axis.move_to(0.0, timeout)?;
    let configured = axis.params().counts_per_degree;
    AxisCalibration::from_moves(&name, configured, moves)
}

/// Measure counts per degree on X and Y with the loop inclinometer. `settle` is waited after
/// each move (zero on the fast simulator, whose reads already take virtual time).
pub fn calibrate_rig(
    rig: &RigConfig,
    drivers: &mut RigDrivers,
    settle: Duration,
) -> Result<Vec<AxisCalibration>> {
    let name = ready_to_measure(rig, drivers)?;
    let inc = drivers
        .inclinometers
        .get_mut(&name)
        .ok_or_else(|| CalibrateError::InclinometerNotOpened { name: name.clone() })?;
    let x = drivers.x.clone();
    let y = drivers.y.clone();
    let out = (|| -> Result<Vec<AxisCalibration>> {
        let cx = calibrate_axis(&x, inc, rig, settle)?;
        let cy = calibrate_axis(&y, inc, rig, settle)?;
        Ok(vec![cx, cy])
    })();
    let stop = drivers.safe_stop(Duration::from_secs(30));
    let out = out?;
    if let Some(e) = stop.into_iter().next() {
        return Err(e);
    }
    Ok(out)
}

/// The drives initialized and the loop-closing inclinometer polled instead of streaming;
/// its name.
fn ready_to_measure(rig: &RigConfig, drivers: &mut RigDrivers) -> Result<String> {
    let (name, _) = rig
        .loop_inclinometer()
        .ok_or(CalibrateError::NoLoopInclinometer)?;
    let name = name.to_string();
    drivers.init_axes()?;
    drivers
        .inclinometers
        .get_mut(&name)
        .ok_or_else(|| CalibrateError::InclinometerNotOpened { name: name.clone() })?
        .stop_streaming()?;
    Ok(name)
}

/// Measure Z counts per degree by the gyro transfer of [`z_rate`] (fork inclinometer and
/// the fixture's IMUs); the drives are left stopped and disabled.
pub fn calibrate_z(
    rig: &RigConfig,
    drivers: &mut RigDrivers,
    opts: &z_rate::ZRateOptions,
) -> Result<z_rate::ZRateCalibration> {
    let name = ready_to_measure(rig, drivers)?;
    let inc = drivers
        .inclinometers
        .get_mut(&name)
        .ok_or_else(|| CalibrateError::InclinometerNotOpened { name: name.clone() })?;
    let (x, y, z) = (drivers.x.clone(), drivers.y.clone(), drivers.z.clone());
    let mut dev = z_rate::ZRateRig {
        axes: [&x, &y, &z],
        inclinometer: inc,
        imus: &mut drivers.imus,
        timeout: Duration::from_secs_f64(rig.motion.move_timeout_margin_s + 60.0),
    };
    let out = z_rate::calibrate_z_rate(rig, &mut dev, z.params().counts_per_degree, opts);
    let stop = drivers.safe_stop(Duration::from_secs(30));
    let out = out?;
    if let Some(e) = stop.into_iter().next() {
        return Err(e);
    }
    Ok(out)
}

/// A report of the measurement.
pub fn render(results: &[AxisCalibration]) -> String {
    let mut s = String::new();
    for r in results {
        let _ = writeln!(
            s,
            "axis {}: {:.2} +/- {:.2} counts/deg (configured {:.2}; thesis plain mean {:.2}; {} moves)",
            r.axis,
            r.counts_per_degree,
            r.std_error,
            r.configured,
            r.thesis_mean,
            r.moves.len()
        );
    }
    s
}

/// `text` with `counts_per_degree` and `counts_per_degree_std` of each `(axis, value, std)`
/// set in its `[axes.<axis>]` table; every other line is kept as it is. The result is checked
/// by parsing it.
pub fn write_counts_per_degree(text: &str, values: &[(&str, f64, f64)]) -> Result<String> {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for (axis, value, std) in values {
        set_axis_key(
            &mut lines,
            axis,
            "counts_per_degree",
            &format!("{value:.4}"),
        )?;
        set_axis_key(
            &mut lines,
            axis,
            "counts_per_degree_std",
            &format!("{std:.6}"),
        )?;
    }
    let mut out = lines.join("\n");
    if text.ends_with('\n') {
        out.push('\n');
    }
    let cfg = RigConfig::from_toml_str(&out, "<updated rig file>")?;
    for (axis, value, _) in values {
        let got = cfg.axes.get(axis).and_then(|a| a.counts_per_degree);
        if got.is_none_or(|g| (g - value).abs() > 1e-3) {
            return Err(CalibrateError::ReadBack {
                axis: axis.to_string(),
                wrote: *value,
                read: got,
            }
            .into());
        }
    }
    Ok(out)
}

/// Sets `key = value` in the `[axes.<axis>]` table of `lines`: in place (keeping its indent
/// and comment) or after the table's last key.
fn set_axis_key(lines: &mut Vec<String>, axis: &str, key: &str, value: &str) -> Result<()> {
    let header = format!("[axes.{axis}]");
    let start = lines
        .iter()
        .position(|l| l.split('#').next().is_some_and(|h| h.trim() == header))
        .ok_or_else(|| CalibrateError::NoAxisTable {
            axis: axis.to_string(),
        })?;
    let end = lines[start + 1..]
        .iter()
        .position(|l| l.trim_start().starts_with('['))
        .map_or(lines.len(), |p| start + 1 + p);
    let new = format!("{key} = {value}");
    let existing = (start + 1..end).find(|&i| {
        let t = lines[i].trim_start();
        t.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
    });
    if let Some(i) = existing {
        let indent: String = lines[i].chars().take_while(|c| c.is_whitespace()).collect();
        let comment = lines[i]
            .find('#')
            .map(|p| format!(" {}", &lines[i][p..]))
            .unwrap_or_default();
        lines[i] = format!("{indent}{new}{comment}");
    } else {
        let at = (start + 1..end)
            .rev()
            .find(|&i| {
                let t = lines[i].trim();
                !t.is_empty() && !t.starts_with('#')
            })
            .map_or(start + 1, |i| i + 1);
        lines.insert(at, new);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slope_recovers_counts_per_degree() {
        let moves = [1000, 5000, 10000, 1000, 5000, 10000]
            .iter()
            .map(|&c| MoveMeasurement {
                counts: c,
                measured_deg: c as f64 / 1350.0,
            })
            .collect();
        let a = AxisCalibration::from_moves("x", 1357.2, moves).unwrap();
        assert!((a.counts_per_degree - 1350.0).abs() < 1e-9);
        assert!((a.thesis_mean - 1350.0).abs() < 1e-9);
        assert!(a.std_error < 1e-6);
    }

    #[test]
    fn rig_file_update_keeps_comments_and_other_lines() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/rigs/sim.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let out =
            write_counts_per_degree(&text, &[("x", 1350.5, 0.4), ("y", 1361.25, 0.5)]).unwrap();
        let cfg = RigConfig::from_toml_str(&out, "t").unwrap();
        assert_eq!(cfg.axes.x.counts_per_degree, Some(1350.5));
        assert_eq!(cfg.axes.y.counts_per_degree, Some(1361.25));
        assert_eq!(cfg.axes.x.counts_per_degree_std, Some(0.4));
        assert_eq!(cfg.axes.y.counts_per_degree_std, Some(0.5));
        // Only the two lines changed, and the two standard errors were added.
        let kept: Vec<&str> = out
            .lines()
            .filter(|l| !l.starts_with("counts_per_degree_std = "))
            .collect();
        let changed = text.lines().zip(&kept).filter(|(a, b)| a != *b).count();
        assert_eq!(changed, 2);
        assert_eq!(text.lines().count(), kept.len());
        assert_eq!(out.lines().count(), kept.len() + 2);
        // Written again, the standard errors are replaced, not added twice.
        let again = write_counts_per_degree(&out, &[("x", 1350.5, 0.2)]).unwrap();
        assert_eq!(again.lines().count(), out.lines().count());
        let cfg = RigConfig::from_toml_str(&again, "t").unwrap();
        assert_eq!(cfg.axes.x.counts_per_degree_std, Some(0.2));
        // A table without the key gets it inserted.
        let no_key = text.replacen("counts_per_degree = 1357.2\n", "", 1);
        let out = write_counts_per_degree(&no_key, &[("x", 1340.0, 0.3)]).unwrap();
        let cfg = RigConfig::from_toml_str(&out, "t").unwrap();
        assert_eq!(cfg.axes.x.counts_per_degree, Some(1340.0));
    }
}
