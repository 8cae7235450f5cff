//! The one-screen summary shown at the end of a session: samples and drops per IMU, the
//! achieved poses (target versus encoder versus inclinometer), the quick fit per sensor with
//! its residuals and standard errors (the printed unit style of
//! `imurig_pipeline::output::display`, shared with `imurig-analyze fit` and the demo), and
//! warnings (saturation during a spin, a base that is not level, an IMU
//! that stopped, data lost).
//!
//! Line faults on the inclinometers (lines rejected as damaged, readings rejected as
//! implausible) are counted per inclinometer and shown as one note each
//! ([`inclinometer_line_note`]); a line so noisy that the positioning loop cannot get valid
//! readings is a FAULT, not a note.

use std::fmt::Write as _;

use imurig_core::Calibration;
use imurig_pipeline::output::display::calibration_block;
use serde::Serialize;

use super::positioning::PoseResult;

/// Per-IMU figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImuSummary {
    /// Sensor id.
    pub id: String,
    /// Samples written.
    pub samples: u64,
    /// Samples missing by the sequence numbers.
    pub missing: u64,
    /// Frames or lines rejected.
    pub bad_frames: u64,
    /// Saturated samples while spinning.
    pub saturated_in_spin: u64,
    /// Saturated samples while static.
    pub saturated_static: u64,
    /// Longest time without a sample, s.
    pub longest_gap_s: f64,
    /// Samples expected from the nominal rate over the session.
    pub expected: f64,
}

impl ImuSummary {
    /// Fraction of samples lost by the sequence numbers.
    pub fn lost_fraction(&self) -> f64 {
        self.missing as f64 / (self.samples + self.missing).max(1) as f64
    }

    /// The stream stopped (no samples at all, or a gap over 1 s).
    pub fn stopped(&self) -> bool {
        self.samples == 0 || self.longest_gap_s > 1.0
    }
}

/// Everything the summary shows (`record --json` prints it as one JSON document).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    /// Session file.
    pub path: String,
    /// Plan label.
    pub plan: String,
    /// Session time, s.
    pub session_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Steps run / planned.
    pub steps_run: usize,
    /// Steps planned.
    pub steps_planned: usize,
    /// Per IMU.
    pub imus: Vec<ImuSummary>,
    /// Poses reached.
    pub poses: Vec<PoseResult>,
    /// Mean base inclinometer reading while static, degrees.
    pub base_mean_deg: Option<[f64; 2]>,
    /// Largest base reading while spinning, degrees.
    pub base_spin_max_deg: Option<f64>,
    /// The quick fit's calibrations (rig method, SI, with standard errors).
    pub fits: Vec<Calibration>,
    /// Quick-fit problems (skipped windows, failed fits).
    pub fit_problems: Vec<String>,
    /// Notes from the run.
    pub notes: Vec<String>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// The fault that ended the run.
    pub fault: Option<String>,
}

/// The start of the note of inclinometer `name` (to find and replace it).
pub fn inclinometer_note_prefix(name: &str) -> String {
    format!("inclinometer {name}: line faults: ")
}

/// The summary note of inclinometer `name`: readings logged, lines rejected as not
/// matching the device format (with the last one, escaped), readings rejected as
/// implausible against the encoders.
pub fn inclinometer_line_note(
    name: &str,
    readings: u64,
    rejected_lines: u64,
    implausible: u64,
    last_rejected: Option<&str>,
) -> String {
    let last = last_rejected.map_or_else(String::new, |l| format!(" (last `{l}`)"));
    format!(
        "{}{rejected_lines} damaged line(s) rejected{last}, {implausible} implausible reading(s) rejected; {readings} readings logged",
        inclinometer_note_prefix(name)
    )
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "n/a".to_string(), |v| format!("{v:+.prec$}"))
}

impl Summary {
    /// Add the warnings derived from the figures (`level_tol_deg`: base level tolerance).
    pub fn derive_warnings(&mut self, level_tol_deg: f64, lost_threshold: f64) {
        for i in &self.imus {
            if i.saturated_in_spin > 0 {
                self.warnings.push(format!(
                    "{}: {} saturated samples while spinning (spin below full scale, or check the range)",
                    i.id, i.saturated_in_spin
                ));
            }
            if i.samples == 0 {
                self.warnings
                    .push(format!("{}: no samples at all (IMU not streaming)", i.id));
            } else if i.longest_gap_s > 1.0 {
                self.warnings.push(format!(
                    "{}: stopped streaming for {:.1} s (longest gap between samples)",
                    i.id, i.longest_gap_s
                ));
            }
            if i.lost_fraction() > lost_threshold {
                self.warnings.push(format!(
                    "{}: {:.2} % of samples lost ({} missing by sequence, {} received of about {:.0} expected)",
                    i.id,
                    100.0 * i.lost_fraction(),
                    i.missing,
                    i.samples,
                    i.expected
                ));
            }
        }
        if let Some([x, y]) = self.base_mean_deg
            && (x.abs() > level_tol_deg || y.abs() > level_tol_deg)
        {
            self.warnings.push(format!(
                "base not level: base inclinometer reads x {x:+.3} deg, y {y:+.3} deg (tolerance {level_tol_deg} deg)"
            ));
        }
        for p in &self.poses {
            if !p.within_tolerance {
                self.warnings.push(format!(
                    "pose {} not within tolerance: {}",
                    p.name,
                    p.describe()
                ));
            }
        }
    }

    /// The IMUs that lost more than `threshold` of their samples (exit code 3).
    pub fn data_lost(&self, threshold: f64) -> Vec<String> {
        self.imus
            .iter()
            .filter(|i| i.lost_fraction() > threshold || i.stopped())
            .map(|i| {
                if i.stopped() {
                    format!(
                        "{}: stream stopped ({} samples, longest gap {:.1} s)",
                        i.id, i.samples, i.longest_gap_s
                    )
                } else {
                    format!(
                        "{}: {:.2} % of samples lost ({} missing)",
                        i.id,
                        100.0 * i.lost_fraction(),
                        i.missing
                    )
                }
            })
            .collect()
    }

    /// The text shown to the operator.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "session {}: plan {}, {}/{} steps, {:.1} s of session time in {:.1} s",
            self.path, self.plan, self.steps_run, self.steps_planned, self.session_s, self.wall_s
        );
        if let Some(f) = &self.fault {
            let _ = writeln!(s, "FAULT: {f}");
        }
        let _ = writeln!(
            s,
            "\n{:<12} {:>9} {:>7} {:>5} {:>9} {:>8}",
            "imu", "samples", "dropped", "bad", "sat.spin", "max gap"
        );
        for i in &self.imus {
            let _ = writeln!(
                s,
                "{:<12} {:>9} {:>7} {:>5} {:>9} {:>7.2}s",
                i.id, i.samples, i.missing, i.bad_frames, i.saturated_in_spin, i.longest_gap_s
            );
        }
        let _ = writeln!(
            s,
            "\n{:<10} {:>16} {:>18} {:>18} {:>4}",
            "pose", "target x,y deg", "encoder x,y deg", "incl err x,y deg", "corr"
        );
        for p in &self.poses {
            let e = p.incl_error_deg();
            let _ = writeln!(
                s,
                "{:<10} {:>7.2},{:>8.2} {:>8.3},{:>9.3} {:>8},{:>9} {:>4}",
                p.name,
                p.target_deg[0],
                p.target_deg[1],
                p.encoder_deg[0],
                p.encoder_deg[1],
                opt(e[0], 3),
                opt(e[1], 3),
                p.corrections
            );
        }
        if let Some([x, y]) = self.base_mean_deg {
            let _ = writeln!(
                s,
                "base inclinometer (static mean): x {x:+.3} deg, y {y:+.3} deg; while spinning max {:.3} deg",
                self.base_spin_max_deg.unwrap_or(0.0)
            );
        }
        if !self.fits.is_empty() {
            let _ = writeln!(
                s,
                "\nquick fit (rig method): S (diagonal) and b, +/- standard error"
            );
            for c in &self.fits {
                s.push_str(&calibration_block(c));
            }
        }
        for p in &self.fit_problems {
            let _ = writeln!(s, "  fit: {p}");
        }
        if !self.notes.is_empty() {
            let _ = writeln!(s, "\nnotes:");
            for n in &self.notes {
                let _ = writeln!(s, "  - {n}");
            }
        }
        if self.warnings.is_empty() {
            let _ = writeln!(s, "\nno warnings");
        } else {
            let _ = writeln!(s, "\nwarnings:");
            for w in &self.warnings {
                let _ = writeln!(s, "  ! {w}");
            }
        }
        s
    }
}
