//! The plan's `[z_rate]` step on the engine: the Z gear ratio measured by the gyro transfer
//! of [`crate::record::calibrate::z_rate`] (the same procedure and estimate as
//! `calibrate-rig --z-rate`) while every stream is logged, so the session holds the raw
//! data of the measurement. The measured counts per degree then command every later spin
//! and convert every later Z encoder reading (the joints, the spin events), and the session
//! gets an `imurig.z_rate` record whose standard error replaces the rig file's
//! `z_rate_std_ppm` for the fit.
//!
//! The IMU samples the procedure integrates are tapped from [`Streams::pump`]
//! (`gyro_tap`): the procedure never reads a device itself.
//!
//! [`Streams::pump`]: crate::record::streams::Streams::pump

use std::collections::BTreeMap;

use imurig_schemas::EventKind;
use imurig_schemas::metadata::{ZRateRecord, names};

use super::{Engine, pose};
use crate::error::{CalibrateError, Error, Result};
use crate::plan::ZRatePlan;
use crate::record::calibrate::z_rate::{Motion, Track, ZRateDevices, calibrate_z_rate};

/// The engine as the procedure's devices; remembers the commanded Y (X moves keep it).
struct EngineDevices<'e, 'a> {
    e: &'e mut Engine<'a>,
    y_deg: f64,
}

/// Runs the step: measures, switches Z to the measured ratio, records the result.
pub fn run(e: &mut Engine<'_>, plan: &ZRatePlan) -> Result<()> {
    let configured = e.axes.z.params().counts_per_degree;
    e.event(EventKind::Note, |ev| {
        ev.message = format!("z ratio: measuring (configured {configured:.4} counts/deg)");
    })?;
    let y_deg = e.joints.angle_deg[1];
    let mut dev = EngineDevices { e, y_deg };
    let out = calibrate_z_rate(dev.e.rig, &mut dev, configured, plan);
    let e = dev.e;
    e.streams.gyro_tap = None;
    e.streams.spinning = false;
    let r = out?;
    e.axes.z.set_counts_per_degree(r.counts_per_degree);
    let record = ZRateRecord {
        counts_per_degree: r.counts_per_degree,
        std_ppm: r.std_error / r.counts_per_degree * 1e6,
        configured,
        imus: r.imus.clone(),
    };
    e.writer.write_metadata(names::Z_RATE, &record.to_map())?;
    let text = r.render();
    let line = text.lines().next().unwrap_or_default().to_string();
    e.event(EventKind::Note, |ev| {
        ev.message = format!("z ratio: {line}; later spins use it");
    })?;
    tracing::info!("{}", text.trim_end());
    e.notes.push(format!(
        "z ratio measured: {}",
        text.trim_end().replace('\n', "\n    ")
    ));
    if let Some(w) = disagreement(&record, e.rig.axes.z.counts_per_degree_rel_std()) {
        tracing::warn!("{w}");
        e.warnings.push(w);
    }
    // Z's angle changed with the ratio: the next poll must not see a jump as a rate.
    e.joints = super::JointSample::default();
    e.next_joint_ns = 0;
    e.service()
}

/// A warning when the measured ratio is further from the rig file's than
/// [`imurig_schemas::Z_RATE_DISAGREE_SIGMA`] standard errors of both (the file's relative standard error
/// `file_rel_std`, 0 when it states none; [`ZRateRecord::offset_from_file`]).
fn disagreement(r: &ZRateRecord, file_rel_std: f64) -> Option<String> {
    let (ppm, z) = r.offset_from_file(file_rel_std);
    r.disagrees_with_file(file_rel_std).then(|| {
        format!(
            "z ratio: the rig file's {:.4} counts/deg is {ppm:+.0} ppm off the measured {:.4} \
             ({:.1} standard errors of both); this session's spins used the measured value, \
             `imurig-capture calibrate-rig --z-rate --write` puts it into the rig file",
            r.configured,
            r.counts_per_degree,
            z.abs()
        )
    })
}

impl EngineDevices<'_, '_> {
    /// Keeps logging until every IMU's tapped samples run `rest_s` past where they were
    /// (past their first sample when there was none yet).
    fn rest(&mut self, rest_s: f64) -> Result<()> {
        let ids: Vec<String> = self.e.streams.imus.iter().map(|s| s.id.clone()).collect();
        let last = |s: &Engine<'_>, id: &str| {
            s.streams
                .gyro_tap
                .as_ref()
                .and_then(|t| t.get(id))
                .and_then(|t| Some((t.first()?.0, t.last()?.0)))
        };
        let marks: Vec<Option<f64>> = ids.iter().map(|id| last(self.e, id).map(|l| l.1)).collect();
        let what = format!("every IMU's gyro samples over a {rest_s} s rest");
        self.e.wait_until(&what, 3.0 * rest_s + 10.0, |s| {
            ids.iter().zip(&marks).all(|(id, mark)| {
                last(s, id).is_some_and(|(first, end)| end - mark.unwrap_or(first) >= rest_s)
            })
        })
    }

    /// Z by `turn_deg` at `rate_dps` (bounded spin, then the positioning move to the whole
    /// turns), waiting while logging until the encoders show it at rest on the target.
    fn z_turns(&mut self, rate_dps: f64, turn_deg: f64) -> Result<()> {
        let e = &mut *self.e;
        let z = &e.axes.z;
        let from = z.position_deg()?;
        let target = from + turn_deg;
        let cmd = z.start_bounded_spin(rate_dps, from, 1.0)?;
        z.start_move_to(target)?;
        e.streams.spinning = true;
        let ramp = e.z_ramp_s(cmd);
        let margin = e.rig.motion.move_timeout_margin_s;
        let tol = 12.0 / z.params().counts_per_degree;
        let what = format!("z turning {turn_deg:+.0} deg at {cmd:+.1} deg/s");
        e.next_joint_ns = 0;
        e.wait_until(
            &what,
            turn_deg.abs() / cmd.abs().max(1e-9) + 2.0 * ramp + margin,
            |s| (s.joints.angle_deg[2] - target).abs() <= tol && s.joints.rate_dps[2].abs() < 0.05,
        )?;
        e.axes
            .z
            .wait_arrival(std::time::Duration::from_secs_f64(margin.max(1.0)))?;
        e.streams.spinning = false;
        Ok(())
    }
}

impl ZRateDevices for EngineDevices<'_, '_> {
    fn has_imus(&self) -> bool {
        !self.e.streams.imus.is_empty()
    }

    /// The streams run for the whole session.
    fn start_imus(&mut self) -> Result<()> {
        Ok(())
    }

    fn stop_imus(&mut self) -> Result<()> {
        Ok(())
    }

    fn move_xy(&mut self, x_deg: f64, y_deg: f64) -> Result<()> {
        self.e.move_xy(x_deg, y_deg)?;
        self.y_deg = y_deg;
        Ok(())
    }

    fn roll_deg(&mut self, reads: usize) -> Result<f64> {
        let (name, _) = self
            .e
            .rig
            .loop_inclinometer()
            .ok_or(CalibrateError::NoLoopInclinometer)?;
        let name = name.to_string();
        let sc = pose::screen_now(self.e, &name, false);
        let (mean, _) = pose::read_loop(self.e, "z ratio", reads, &sc)?;
        mean[0].ok_or_else(|| Error::Protocol {
            device: format!("{name} inclinometer"),
            message: format!(
                "z ratio: no valid roll (x angle) at x {:.3} deg, y {:.3} deg",
                self.e.joints.angle_deg[0], self.e.joints.angle_deg[1]
            ),
        })
    }

    fn z_counts(&mut self) -> Result<i64> {
        let z = &self.e.axes.z;
        Ok(z.counts_for(z.position_deg()?))
    }

    fn record_move(&mut self, rest_s: f64, motion: Motion) -> Result<BTreeMap<String, Track>> {
        self.e.service()?;
        self.e.streams.gyro_tap = Some(BTreeMap::new());
        self.rest(rest_s)?;
        match motion {
            Motion::X(x_deg) => self.e.move_xy(x_deg, self.y_deg)?,
            Motion::ZTurns { rate_dps, turn_deg } => self.z_turns(rate_dps, turn_deg)?,
        }
        self.rest(rest_s)?;
        Ok(self.e.streams.gyro_tap.take().unwrap_or_default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(cpd: f64, std_ppm: f64) -> ZRateRecord {
        ZRateRecord {
            counts_per_degree: cpd,
            std_ppm,
            configured: 100.0,
            imus: vec!["a".into()],
        }
    }

    #[test]
    fn a_measured_ratio_off_the_file_by_more_than_three_sigma_is_a_warning() {
        // 100 ppm off, 10 ppm standard error, the file states none: 10 sigma.
        let w = disagreement(&record(100.01, 10.0), 0.0).expect("a warning");
        assert!(
            w.contains("+100 ppm") && w.contains("10.0 standard errors"),
            "{w}"
        );
        // The file states 50 ppm: sqrt(10^2 + 50^2) = 51 ppm, under 2 sigma.
        assert!(disagreement(&record(100.01, 10.0), 50e-6).is_none());
        // 20 ppm off at 10 ppm: 2 sigma, no warning.
        assert!(disagreement(&record(100.002, 10.0), 0.0).is_none());
    }
}
