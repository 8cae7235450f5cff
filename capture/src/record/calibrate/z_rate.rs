//! Z counts per degree (`imurig-capture calibrate-rig --z-rate`): the gear ratio of the rate
//! table, measured against an angle reference that does not come from the Z encoder.
//!
//! **Why not gravity alone.** Z is the outer axis and vertical: turning it leaves gravity's
//! direction in every inner frame unchanged (up to the base tilt, a fraction of a
//! milliradian), so no inclinometer or accelerometer on the fork sees the Z angle. The
//! reference is therefore transferred through the gyroscopes on the fixture, which see both
//! rotations about the *same sensor axis*:
//!
//! 1. **Gravity-referenced rotation.** At Y = 0 the X axis is the fork's x axis and
//!    horizontal: X moves between `-span` and `+span` are measured by the fork inclinometer's
//!    roll (true angles, independent of every encoder), while each gyroscope integrates them:
//!    `G_x = S u theta_x` with `u` the fork x axis in the sensor frame.
//! 2. **Whole Z turns.** At X = 0, Y = 90 deg the fork's x axis points down along the Z axis.
//!    Z turns `N` whole turns by its encoder (a bounded spin, then the encoder read back);
//!    each gyroscope integrates `G_z = -S u theta_z`.
//! 3. With `d = G_x / |G_x|` (per IMU), `theta_z = theta_x (G_z . d) / (G_x . d)` (sign
//!    checked), and counts per degree = encoder counts moved / `theta_z`. `S` cancels
//!    (scale and cross-axis terms alike), so does the device clock's drift (both integrals
//!    use the same clock).
//!
//! The gyro bias is the mean of the rest periods before and after each move (`rest_s`
//! each); the Earth rate is in that rest reading too, and on the vertical axis it stays
//! constant during the turns (its horizontal part averages out over whole turns and is
//! perpendicular to `d`); the integral is taken between the rests only. Each IMU gives an
//! estimate: the variance of its X gain from the scatter over the X moves (inclinometer
//! noise, angle random walk, bias wander), that of its Z integrals the larger of the
//! white-noise prediction and the scatter between the Z moves. The result is their
//! inverse-variance mean, its standard error scaled up by the IMUs' reduced chi-square when
//! that exceeds 1. Samples are read after each move from the IMU streams' buffers; a gap in
//! a stream (lost samples) is an error.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::Duration;

use super::z_align::unit;
use crate::config::RigConfig;
use crate::drivers::faulhaber::Axis;
use crate::drivers::imu::ImuSource;
use crate::drivers::inclinometer::Inclinometer;
use crate::error::{CalibrateError, Error, Result};

/// How the Z rate calibration moves the rig: the plan's `[z_rate]` table, which
/// `calibrate-rig --z-rate` runs with its defaults (one model of the procedure's settings).
pub type ZRateOptions = crate::plan::ZRatePlan;

/// The result of [`calibrate_z_rate`].
#[derive(Debug, Clone, PartialEq)]
pub struct ZRateCalibration {
    /// Configured Z counts per degree before.
    pub configured: f64,
    /// Measured counts per degree.
    pub counts_per_degree: f64,
    /// Its standard error.
    pub std_error: f64,
    /// IMUs used.
    pub imus: Vec<String>,
    /// Per IMU: its counts per degree and standard error.
    pub per_imu: Vec<(String, f64, f64)>,
    /// Per X move: the inclinometer's angle, degrees.
    pub x_moves: Vec<f64>,
    /// Per Z move: encoder counts moved and the angle from the transfer, degrees.
    pub z_moves: Vec<(i64, f64)>,
    /// X and Y (degrees) of the Z moves.
    pub z_pose_deg: (f64, f64),
    /// RMS over the IMUs of the angle between the Z turns' and the X moves' axes, rad:
    /// at the nominal pose (the probe turn; `None` without alignment) and at `z_pose_deg`.
    pub misalignment_rad: (Option<f64>, Option<f64>),
}

impl ZRateCalibration {
    /// Deviation of the measured from the configured counts per degree, ppm.
    pub fn ppm_vs_configured(&self) -> f64 {
        (self.counts_per_degree / self.configured - 1.0) * 1e6
    }

    /// One line for the operator.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "axis z: {:.4} +/- {:.4} counts/deg (configured {:.4}, {:+.0} ppm; gyro transfer from \
             {} inclinometer-measured X moves and {} Z moves of whole turns, {} IMUs)",
            self.counts_per_degree,
            self.std_error,
            self.configured,
            self.ppm_vs_configured(),
            self.x_moves.len(),
            self.z_moves.len(),
            self.imus.len()
        );
        if let (before, Some(after)) = self.misalignment_rad {
            let before = before.map_or_else(String::new, |b| {
                format!("{:.3} mrad at X 0, Y 90 deg, ", b * 1e3)
            });
            let _ = writeln!(
                s,
                "  Z turns' axis against the X moves': {before}{:.3} mrad at X {:+.4}, Y {:.4} deg",
                after * 1e3,
                self.z_pose_deg.0,
                self.z_pose_deg.1
            );
        }
        s
    }
}

/// Gyro samples of one IMU: device time (s) and rate (rad/s).
pub type Track = Vec<(f64, [f64; 3])>;

/// How long a read waits when only buffered samples are wanted (a zero timeout reads
/// nothing on some transports).
const BUFFERED: Duration = Duration::from_millis(1);

/// Empty reads in a row that end [`buffered`] (one can be a scheduling hiccup).
const EMPTY_READS: usize = 3;

/// Everything `imu` has buffered (until [`EMPTY_READS`] short reads in a row find nothing),
/// appended to `out` when given.
fn buffered(imu: &mut Box<dyn ImuSource>, mut out: Option<&mut Track>) -> Result<()> {
    let mut empty = 0;
    while empty < EMPTY_READS {
        match imu.next_reading(BUFFERED)? {
            Some(r) => {
                empty = 0;
                if let (Some(t), Some(track)) = (r.device_time_ns, out.as_deref_mut()) {
                    track.push((t as f64 * 1e-9, r.gyro_radps));
                }
            }
            None => empty += 1,
        }
    }
    Ok(())
}

fn drain(imus: &mut BTreeMap<String, Box<dyn ImuSource>>) -> Result<()> {
    for imu in imus.values_mut() {
        buffered(imu, None)?;
    }
    Ok(())
}

/// Reads every IMU until its device clock has advanced `duration_s` past its first sample
/// here, appending to `tracks`.
fn read_for(
    imus: &mut BTreeMap<String, Box<dyn ImuSource>>,
    tracks: &mut BTreeMap<String, Track>,
    duration_s: f64,
) -> Result<()> {
    for (id, imu) in imus.iter_mut() {
        let track = tracks.entry(id.clone()).or_default();
        let start = track.last().map(|s| s.0);
        let mut first = None;
        loop {
            let Some(r) = imu.next_reading(Duration::from_millis(500))? else {
                return Err(CalibrateError::ImuStopped { imu: id.clone() }.into());
            };
            let Some(t_ns) = r.device_time_ns else {
                return Err(CalibrateError::NoDeviceTime { imu: id.clone() }.into());
            };
            let t = t_ns as f64 * 1e-9;
            track.push((t, r.gyro_radps));
            let t0 = *first.get_or_insert(start.unwrap_or(t));
            if t - t0 >= duration_s {
                break;
            }
        }
    }
    Ok(())
}

/// One IMU's view of one move.
#[derive(Debug, Clone, Copy)]
struct Integral {
    /// Bias-corrected gyro integral, rad (sensor frame, gyro units).
    angle: [f64; 3],
    /// Predicted variance of any component of `angle` from the white noise of the rests:
    /// the bias error over the move's length plus the angle random walk, rad^2.
    var: f64,
}

/// Bias-corrected gyro integral of one move recorded as `rest | move | rest`: the bias is
/// the mean over both rests.
fn integral(track: &Track, rest_s: f64, id: &str) -> Result<Integral> {
    let (t_first, t_last) = match (track.first(), track.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => {
            return Err(CalibrateError::NoSamples {
                imu: id.to_string(),
            }
            .into());
        }
    };
    let mut dts: Vec<f64> = track.windows(2).map(|w| w[1].0 - w[0].0).collect();
    dts.sort_by(f64::total_cmp);
    let median = dts.get(dts.len() / 2).copied().unwrap_or(0.0);
    if median <= 0.0 || dts.last().is_some_and(|d| *d > 3.0 * median) {
        return Err(CalibrateError::SamplesLost {
            imu: id.to_string(),
            gap_s: dts.last().copied().unwrap_or(0.0),
        }
        .into());
    }
    let rest = |t: f64| t <= t_first + rest_s || t >= t_last - rest_s;
    let (mut bias, mut n) = ([0.0; 3], 0.0_f64);
    for (_, w) in track.iter().filter(|(t, _)| rest(*t)) {
        for a in 0..3 {
            bias[a] += w[a];
        }
        n += 1.0;
    }
    for b in &mut bias {
        *b /= n.max(1.0);
    }
    let mut var_sample = 0.0;
    for (_, w) in track.iter().filter(|(t, _)| rest(*t)) {
        var_sample += (0..3).map(|a| (w[a] - bias[a]).powi(2)).sum::<f64>() / 3.0;
    }
    var_sample /= (n - 1.0).max(1.0);
    // Only between the rests: the rests add nothing but noise to the integral.
    let mut out = [0.0; 3];
    for w in track
        .windows(2)
        .filter(|w| w[1].0 > t_first + rest_s && w[0].0 < t_last - rest_s)
    {
        let dt = w[1].0 - w[0].0;
        for a in 0..3 {
            out[a] += 0.5 * (w[0].1[a] + w[1].1[a] - 2.0 * bias[a]) * dt;
        }
    }
    let span = (t_last - t_first - 2.0 * rest_s).max(0.0);
    Ok(Integral {
        angle: out,
        var: var_sample * (span * span / n.max(1.0) + span * median),
    })
}

/// Records one move: rest, `start` (which commands the move and waits for it), rest; returns
/// each IMU's gyro samples.
fn record_move(
    imus: &mut BTreeMap<String, Box<dyn ImuSource>>,
    rest_s: f64,
    start: impl FnOnce() -> Result<()>,
) -> Result<BTreeMap<String, Track>> {
    drain(imus)?;
    let mut tracks = BTreeMap::new();
    read_for(imus, &mut tracks, rest_s)?;
    start()?;
    // What the streams buffered during the move, then the rest after it.
    for (id, imu) in imus.iter_mut() {
        buffered(imu, Some(tracks.entry(id.clone()).or_default()))?;
    }
    read_for(imus, &mut tracks, rest_s)?;
    Ok(tracks)
}

fn roll_deg(inc: &mut Inclinometer, reads: usize) -> Result<f64> {
    let r = inc.read_mean(reads)?;
    if !r.x_valid {
        return Err(CalibrateError::InclinometerAxis {
            procedure: "calibrate-rig --z-rate",
            axis: "x".to_string(),
            raw: r.raw_line,
        }
        .into());
    }
    Ok(r.angle_x_rad.to_degrees())
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// What the procedure moves and reads: the drivers directly ([`ZRateRig`], for
/// `calibrate-rig`) or the recorder's engine (the plan's `[z_rate]` step, which logs every
/// stream meanwhile).
pub trait ZRateDevices {
    /// Whether any IMU is there to carry the angle over.
    fn has_imus(&self) -> bool;
    /// Starts the IMU streams (before the first move).
    fn start_imus(&mut self) -> Result<()>;
    /// Stops them (after the last move).
    fn stop_imus(&mut self) -> Result<()>;
    /// Moves X and Y to these angles and waits for arrival.
    fn move_xy(&mut self, x_deg: f64, y_deg: f64) -> Result<()>;
    /// The fork inclinometer's roll (its x angle), the mean of `reads` readings, degrees.
    fn roll_deg(&mut self, reads: usize) -> Result<f64>;
    /// The Z encoder's position, counts.
    fn z_counts(&mut self) -> Result<i64>;
    /// Records `rest | motion | rest` (`rest_s` of each IMU's device clock either side):
    /// every IMU's gyro samples over it.
    fn record_move(&mut self, rest_s: f64, motion: Motion) -> Result<BTreeMap<String, Track>>;
}

/// One move of the procedure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// X to this angle, degrees (Y stays).
    X(f64),
    /// Z by `turn_deg` (whole turns) at `rate_dps`: a bounded spin at the rate, then the
    /// positioning move to the whole turns.
    ZTurns {
        /// Rate of the turns, deg/s (signed like the turn).
        rate_dps: f64,
        /// Turn, degrees.
        turn_deg: f64,
    },
}

/// The axes and devices the procedure uses on the bench.
pub struct ZRateRig<'a> {
    /// X, Y, Z.
    pub axes: [&'a Axis; 3],
    /// The fork (loop) inclinometer.
    pub inclinometer: &'a mut Inclinometer,
    /// The IMUs on the fixture (streaming is started and stopped here).
    pub imus: &'a mut BTreeMap<String, Box<dyn ImuSource>>,
    /// Longest wait for one move.
    pub timeout: Duration,
}

impl ZRateDevices for ZRateRig<'_> {
    fn has_imus(&self) -> bool {
        !self.imus.is_empty()
    }

    fn start_imus(&mut self) -> Result<()> {
        self.imus.values_mut().try_for_each(|imu| imu.start())
    }

    fn stop_imus(&mut self) -> Result<()> {
        self.imus.values_mut().try_for_each(|imu| imu.stop())
    }

    fn move_xy(&mut self, x_deg: f64, y_deg: f64) -> Result<()> {
        let [x, y, _] = self.axes;
        x.start_move_to(x_deg)?;
        y.start_move_to(y_deg)?;
        x.wait_arrival(self.timeout)?;
        y.wait_arrival(self.timeout).map(|_| ())
    }

    fn roll_deg(&mut self, reads: usize) -> Result<f64> {
        roll_deg(self.inclinometer, reads)
    }

    fn z_counts(&mut self) -> Result<i64> {
        let z = self.axes[2];
        Ok(z.counts_for(z.position_deg()?))
    }

    fn record_move(&mut self, rest_s: f64, motion: Motion) -> Result<BTreeMap<String, Track>> {
        let [x, _, z] = self.axes;
        let timeout = self.timeout;
        record_move(self.imus, rest_s, || match motion {
            Motion::X(target) => x.move_to(target, timeout).map(|_| ()),
            Motion::ZTurns { rate_dps, turn_deg } => {
                let from = z.position_deg()?;
                z.start_bounded_spin(rate_dps, from, 1.0)?;
                z.start_move_to(from + turn_deg)?;
                z.wait_arrival(timeout).map(|_| ())
            }
        })
    }
}

/// Every IMU's integral of one move.
fn integrals(tracks: &BTreeMap<String, Track>, rest_s: f64) -> Result<BTreeMap<String, Integral>> {
    tracks
        .iter()
        .map(|(id, t)| integral(t, rest_s, id).map(|i| (id.clone(), i)))
        .collect()
}

/// Measures Z counts per degree (see the [module docs](self)); `z_counts_per_degree` is the
/// ratio Z is commanded with now. On the bench the axes must be initialised and the
/// inclinometer stopped streaming.
pub fn calibrate_z_rate(
    rig: &RigConfig,
    dev: &mut impl ZRateDevices,
    z_counts_per_degree: f64,
    opts: &ZRateOptions,
) -> Result<ZRateCalibration> {
    if !dev.has_imus() {
        return Err(CalibrateError::NoImu.into());
    }
    dev.start_imus()?;
    dev.move_xy(-opts.x_span_deg, 0.0)?;
    // Per X move: inclinometer angle (rad) and each IMU's integral.
    let mut x_moves: Vec<(f64, BTreeMap<String, Integral>)> = Vec::new();
    let mut before = dev.roll_deg(opts.inclinometer_reads)?;
    for k in 0..opts.x_moves {
        let target = if k % 2 == 0 {
            opts.x_span_deg
        } else {
            -opts.x_span_deg
        };
        let ints = integrals(
            &dev.record_move(opts.rest_s, Motion::X(target))?,
            opts.rest_s,
        )?;
        let after = dev.roll_deg(opts.inclinometer_reads)?;
        x_moves.push(((after - before).to_radians(), ints));
        before = after;
    }
    let mut pose = (0.0, 90.0);
    dev.move_xy(pose.0, pose.1)?;
    let ids: Vec<String> = x_moves
        .first()
        .map(|(_, ints)| ints.keys().cloned().collect())
        .unwrap_or_default();
    let d_x: BTreeMap<String, [f64; 3]> = ids
        .iter()
        .map(|id| x_direction(id, &x_moves).map(|d| (id.clone(), d)))
        .collect::<Result<_>>()?;
    let mut before = None;
    if opts.align {
        let (_, ints) = z_turns(dev, 1.0, opts)?;
        let d_z = ints
            .iter()
            .map(|(id, i)| (id.clone(), unit(&i.angle.map(|v| -v))))
            .collect();
        if let Some(((cx, cy), b)) = super::z_align::correction(rig, pose, &d_x, &d_z) {
            pose = (cx, 90.0 + cy);
            before = Some(b);
            dev.move_xy(pose.0, pose.1)?;
        }
    }
    let mut z_moves: Vec<(i64, BTreeMap<String, Integral>)> = Vec::new();
    for k in 0..opts.z_moves {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        z_moves.push(z_turns(dev, sign, opts)?);
    }
    dev.stop_imus()?;
    let mut out = estimate(z_counts_per_degree, &d_x, &x_moves, &z_moves)?;
    // What is left of the misalignment at the pose of the Z moves.
    let d_z: BTreeMap<String, [f64; 3]> = ids
        .iter()
        .map(|id| {
            let mut sum = [0.0; 3];
            for (c, ints) in &z_moves {
                if let Some(i) = ints.get(id) {
                    let s = -(*c as f64).signum();
                    (0..3).for_each(|a| sum[a] += s * i.angle[a]);
                }
            }
            (id.clone(), unit(&sum))
        })
        .collect();
    let after = super::z_align::correction(rig, pose, &d_x, &d_z).map(|(_, a)| a);
    out.z_pose_deg = pose;
    out.misalignment_rad = (before, after);
    Ok(out)
}

/// One Z move of `opts.z_turns` whole turns in the direction of `sign`: the encoder counts
/// moved and each IMU's integral.
fn z_turns(
    dev: &mut impl ZRateDevices,
    sign: f64,
    opts: &ZRateOptions,
) -> Result<(i64, BTreeMap<String, Integral>)> {
    let from = dev.z_counts()?;
    let motion = Motion::ZTurns {
        rate_dps: sign * opts.z_rate_dps,
        turn_deg: sign * 360.0 * f64::from(opts.z_turns),
    };
    let ints = integrals(&dev.record_move(opts.rest_s, motion)?, opts.rest_s)?;
    Ok((dev.z_counts()? - from, ints))
}

/// The direction of the fork's X axis in an IMU's raw gyro space: its integrals over the X
/// moves, signed by the inclinometer's angle, summed and normalised.
fn x_direction(id: &str, x_moves: &[(f64, BTreeMap<String, Integral>)]) -> Result<[f64; 3]> {
    let mut d = [0.0; 3];
    for (theta, ints) in x_moves {
        let g = ints
            .get(id)
            .ok_or_else(|| CalibrateError::MissingInMove {
                imu: id.to_string(),
            })?
            .angle;
        for a in 0..3 {
            d[a] += g[a] * theta.signum();
        }
    }
    if dot(&d, &d) == 0.0 {
        return Err(CalibrateError::NoXRotation {
            imu: id.to_string(),
        }
        .into());
    }
    Ok(unit(&d))
}

/// One IMU's estimate of the Z counts per degree and its variance.
fn imu_estimate(
    (id, d): (&str, &[f64; 3]),
    x_moves: &[(f64, BTreeMap<String, Integral>)],
    z_moves: &[(i64, BTreeMap<String, Integral>)],
) -> Result<(f64, f64, Vec<f64>)> {
    let get = |ints: &BTreeMap<String, Integral>| {
        ints.get(id).copied().ok_or_else(|| {
            Error::from(CalibrateError::MissingInMove {
                imu: id.to_string(),
            })
        })
    };
    // Gyro angle along d per true radian (the inclinometer's), and its standard error.
    let gains: Vec<f64> = x_moves
        .iter()
        .map(|(theta, ints)| get(ints).map(|i| dot(&i.angle, d) / theta))
        .collect::<Result<_>>()?;
    let (gain, var_gain) = mean_and_var_of_mean(&gains);
    // Fork x points down the Z axis: a positive Z turn is negative about d.
    let (mut counts, mut theta, mut var_theta) = (0.0, 0.0, 0.0);
    let mut per_move = Vec::new();
    for (c, ints) in z_moves {
        let i = get(ints)?;
        let t = -dot(&i.angle, d) / gain;
        if t * (*c as f64) <= 0.0 {
            return Err(CalibrateError::ZReversed {
                imu: id.to_string(),
                turn_deg: t.to_degrees(),
                counts: *c,
            }
            .into());
        }
        counts += (*c as f64).abs();
        theta += t.abs().to_degrees();
        var_theta += i.var / (gain * gain);
        per_move.push(*c as f64 / t.to_degrees());
    }
    let cpd = counts / theta;
    // Relative variance: the Z integrals' (white noise as predicted, or the scatter between
    // the Z moves when larger: the bias also wanders during a move) plus the gain's (common
    // to every Z move).
    let (_, var_moves) = mean_and_var_of_mean(&per_move);
    let z_rel = (var_theta / theta.to_radians().powi(2)).max(if per_move.len() > 1 {
        var_moves / (cpd * cpd)
    } else {
        0.0
    });
    let rel = z_rel + var_gain / (gain * gain);
    Ok((cpd, cpd * cpd * rel, per_move))
}

fn mean_and_var_of_mean(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var / n)
}

/// Pools the IMUs' estimates (inverse-variance weights; the standard error is scaled up by
/// the IMUs' reduced chi-square about the mean when that exceeds 1).
fn estimate(
    configured: f64,
    d_x: &BTreeMap<String, [f64; 3]>,
    x_moves: &[(f64, BTreeMap<String, Integral>)],
    z_moves: &[(i64, BTreeMap<String, Integral>)],
) -> Result<ZRateCalibration> {
    let ids: Vec<String> = d_x.keys().cloned().collect();
    let per: Vec<(f64, f64, Vec<f64>)> = d_x
        .iter()
        .map(|(id, d)| imu_estimate((id, d), x_moves, z_moves))
        .collect::<Result<_>>()?;
    let wsum: f64 = per.iter().map(|(_, v, _)| 1.0 / v).sum();
    let cpd = per.iter().map(|(c, v, _)| c / v).sum::<f64>() / wsum;
    let chi2: f64 = per.iter().map(|(c, v, _)| (c - cpd).powi(2) / v).sum();
    let dof = per.len().saturating_sub(1).max(1) as f64;
    let std_error = (1.0 / wsum).sqrt() * (chi2 / dof).max(1.0).sqrt();
    let z_out = z_moves
        .iter()
        .enumerate()
        .map(|(k, (c, _))| {
            let w: f64 = per.iter().map(|(_, v, _)| 1.0 / v).sum();
            let m = per.iter().map(|(_, v, pm)| pm[k] / v).sum::<f64>() / w;
            (*c, *c as f64 / m)
        })
        .collect();
    Ok(ZRateCalibration {
        configured,
        counts_per_degree: cpd,
        std_error,
        imus: ids.clone(),
        per_imu: ids
            .iter()
            .zip(&per)
            .map(|(id, (c, v, _))| (id.clone(), *c, v.sqrt()))
            .collect(),
        x_moves: x_moves.iter().map(|(t, _)| t.to_degrees()).collect(),
        z_moves: z_out,
        z_pose_deg: (0.0, 90.0),
        misalignment_rad: (None, None),
    })
}
