//! The physical-simulator honesty suite (issue 10): sessions recorded by the real recorder
//! (fast mode) on the simulated rig as shipped (geometry errors, bias instability and random
//! walk, quantization, clock drift), one IMU of each preset of the original rig (`WaveTrack`,
//! `EXLs3` / MPU-9150, Galaxy S4 mini), every range each offers; the `rig` fit of each session
//! is scored against the simulator's truth record as normalized errors
//! `(fit - truth) / reported std`, pooled per class (diagonal `S`, off-diagonal `S`, `b`;
//! accelerometer and gyroscope). An honest error model gives an RMS of 1 in every class.
//!
//! Session `k` starts every IMU at its `k`-th range (accelerometer and gyroscope); an IMU
//! with fewer ranges repeats its last one and that repeat is not scored, so each (preset,
//! range) enters once per seed. The bench (`benches/sim_honesty.rs`) runs >= 50 seeds in
//! release; the test (`tests/sim_honesty.rs`) a few.

use std::fmt::Write as _;
use std::path::Path;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::{Plan, SpinSpec};
use imurig_capture::sim::SimHandle;
use imurig_capture::sim::truth::GroundTruth;
use imurig_core::Instrument;
use imurig_pipeline::pipeline::{FitOptions, FitReport, fit_sessions};
use nalgebra::Matrix3;

/// Ranges of the three presets (g, deg/s), as the simulator's presets offer them.
pub const PRESETS: [(&str, &str, &[u16], &[u16]); 3] = [
    ("wavetrack", "wave_track", &[2, 6, 8], &[250, 500, 2000]),
    ("exls3", "exls3", &[2, 4, 8, 16], &[250, 500, 1000, 2000]),
    ("phone", "galaxy_s4_mini", &[2, 4, 8], &[500, 2000]),
];

/// Number of sessions per seed (the most ranges any preset offers).
pub const SESSIONS_PER_SEED: usize = 4;

/// The class of a fitted parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Class {
    /// Accelerometer diagonal of `S`.
    AccelDiagS,
    /// Accelerometer off-diagonal of `S`.
    AccelOffS,
    /// Accelerometer bias.
    AccelB,
    /// Gyroscope diagonal of `S`.
    GyroDiagS,
    /// Gyroscope off-diagonal of `S`.
    GyroOffS,
    /// Gyroscope bias.
    GyroB,
}

/// Every class, in print order.
pub const CLASSES: [Class; 6] = [
    Class::AccelDiagS,
    Class::AccelOffS,
    Class::AccelB,
    Class::GyroDiagS,
    Class::GyroOffS,
    Class::GyroB,
];

impl Class {
    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Self::AccelDiagS => "accel diag S",
            Self::AccelOffS => "accel off-diag S",
            Self::AccelB => "accel b",
            Self::GyroDiagS => "gyro diag S",
            Self::GyroOffS => "gyro off-diag S",
            Self::GyroB => "gyro b",
        }
    }
}

/// Sum of squares, count and worst |z| of one class.
#[derive(Debug, Clone, Copy, Default)]
pub struct ClassStat {
    /// Sum of z^2.
    pub sum_sq: f64,
    /// Number of z.
    pub n: usize,
    /// Largest |z|.
    pub worst: f64,
}

impl ClassStat {
    /// RMS of z (NaN without data).
    pub fn rms(&self) -> f64 {
        (self.sum_sq / self.n as f64).sqrt()
    }

    fn push(&mut self, z: f64) {
        self.sum_sq += z * z;
        self.n += 1;
        self.worst = self.worst.max(z.abs());
    }
}

/// Scores per class, overall and per (preset, instrument, range).
#[derive(Debug, Clone, Default)]
pub struct Scores {
    /// Per class.
    pub classes: std::collections::BTreeMap<Class, ClassStat>,
    /// Per `preset instrument range` and class.
    pub groups: std::collections::BTreeMap<(String, Class), ClassStat>,
    /// Fits that failed, one line each.
    pub failures: Vec<String>,
    /// Reduced chi-square of each scored fit.
    pub chi2: Vec<(String, f64)>,
    /// The common frame rotation each accelerometer fit returned, about the fixture's
    /// x, y, z axes, degrees: the antisymmetric part of `S_true^-1 (S_fit - S_true)` (what
    /// the frame budget stands for; `docs/RIG_SELF_CALIBRATION.md`).
    pub accel_frame_deg: Vec<[f64; 3]>,
    /// The rig geometry estimate of every fit against the truth, per parameter
    /// ([`imurig_core::fit::rig_geometry::GEOMETRY_NAMES`]): normalized errors.
    pub geometry_fit: [ClassStat; 6],
    /// The same for the estimate fused over all fits of a session (one rig, every IMU,
    /// instrument and range): the joint estimate with the fits' shared errors
    /// (`imurig_core::fit::geometry_fusion`).
    pub geometry_fused: [ClassStat; 6],
    /// The same fused by covariance intersection (the conservative fallback).
    pub geometry_intersection: [ClassStat; 6],
    /// The fused estimates' errors and standard errors, degrees, one entry per session.
    pub geometry_fused_deg: Vec<([f64; 6], [f64; 6])>,
    /// The gyroscope fits' per-window chi-square (its own block, 3 components) summed by
    /// the window's |rate| (`static`, `100 deg/s`, ...), with the number of windows: an
    /// error growing with the rate that the model leaves out (a tilt, a rate scale) shows
    /// as a mean growing with the rate.
    pub gyro_window_chi2: std::collections::BTreeMap<u32, (f64, usize)>,
}

/// The |rate| of a window label (`X+@-200dps` -> 200; a static window's label has no `@`,
/// 0), deg/s.
pub fn label_rate_dps(label: &str) -> Option<u32> {
    match label.split_once('@') {
        None => Some(0),
        Some((_, r)) => {
            let r = r.trim_end_matches("dps");
            r.trim_start_matches(['+', '-'])
                .parse::<f64>()
                .ok()
                .map(|v| v.round() as u32)
        }
    }
}

/// The simulator's geometry in the order of the fit's geometry parameters, rad: the fork
/// inclinometer's offsets with their sign turned (homing levels the fork where it reads 0,
/// so the fork is tilted by minus the offset), the base tilt, the X and Y
/// non-orthogonalities.
pub fn geometry_truth_rad(truth: &GroundTruth) -> Option<[f64; 6]> {
    let r = &truth.rig;
    let fork = r.inclinometer_offsets_deg.get("fork")?;
    let no = |a: &str| r.axes.get(a).map(|x| x.non_orthogonality_deg);
    Some(
        [
            -fork[0],
            -fork[1],
            r.base_tilt_deg[0],
            r.base_tilt_deg[1],
            no("x")?,
            no("y")?,
        ]
        .map(f64::to_radians),
    )
}

impl Scores {
    /// Adds `other` into `self`.
    pub fn merge(&mut self, other: Scores) {
        for (k, v) in other.classes {
            let e = self.classes.entry(k).or_default();
            e.sum_sq += v.sum_sq;
            e.n += v.n;
            e.worst = e.worst.max(v.worst);
        }
        for (k, v) in other.groups {
            let e = self.groups.entry(k).or_default();
            e.sum_sq += v.sum_sq;
            e.n += v.n;
            e.worst = e.worst.max(v.worst);
        }
        self.failures.extend(other.failures);
        self.chi2.extend(other.chi2);
        self.accel_frame_deg.extend(other.accel_frame_deg);
        for i in 0..6 {
            for (mine, theirs) in [
                (&mut self.geometry_fit[i], &other.geometry_fit[i]),
                (&mut self.geometry_fused[i], &other.geometry_fused[i]),
                (
                    &mut self.geometry_intersection[i],
                    &other.geometry_intersection[i],
                ),
            ] {
                mine.sum_sq += theirs.sum_sq;
                mine.n += theirs.n;
                mine.worst = mine.worst.max(theirs.worst);
            }
        }
        self.geometry_fused_deg.extend(other.geometry_fused_deg);
        for (k, (sum, n)) in other.gyro_window_chi2 {
            let e = self.gyro_window_chi2.entry(k).or_default();
            e.0 += sum;
            e.1 += n;
        }
    }

    /// The gyroscope windows' mean chi-square per component at |rate| `rate_dps` (0:
    /// static), `None` when no window was at that rate.
    pub fn gyro_window_chi2_mean(&self, rate_dps: u32) -> Option<f64> {
        self.gyro_window_chi2
            .get(&rate_dps)
            .map(|(sum, n)| sum / (3.0 * (*n).max(1) as f64))
    }

    /// `gyroscope windows' mean chi-square per component by |rate|: static 0.93 (n 120),
    /// 100 deg/s ...` (empty without gyroscope fits).
    pub fn render_rate_pattern(&self) -> String {
        let parts: Vec<String> = self
            .gyro_window_chi2
            .iter()
            .map(|(rate, (_, n))| {
                let name = if *rate == 0 {
                    "static".to_owned()
                } else {
                    format!("{rate} deg/s")
                };
                let mean = self.gyro_window_chi2_mean(*rate).unwrap_or(f64::NAN);
                format!("{name} {mean:.2} (n {n})")
            })
            .collect();
        if parts.is_empty() {
            return String::new();
        }
        format!(
            "gyroscope windows' mean chi-square per component by |rate|: {}\n",
            parts.join(", ")
        )
    }

    /// The RMS of `class` (NaN when not scored).
    pub fn rms(&self, class: Class) -> f64 {
        self.classes.get(&class).map_or(f64::NAN, ClassStat::rms)
    }

    /// A table: per class RMS, worst and count; then per group when `groups`.
    pub fn render(&self, groups: bool) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:<18} {:>8} {:>8} {:>6}",
            "class", "RMS z", "worst", "n"
        );
        for c in CLASSES {
            if let Some(s) = self.classes.get(&c) {
                let _ = writeln!(
                    out,
                    "{:<18} {:>8.3} {:>8.2} {:>6}",
                    c.name(),
                    s.rms(),
                    s.worst,
                    s.n
                );
            }
        }
        if groups {
            let _ = writeln!(out, "\nper preset and range:");
            for ((g, c), s) in &self.groups {
                let _ = writeln!(
                    out,
                    "  {g:<24} {:<18} RMS {:>8.3} worst {:>7.2} n {}",
                    c.name(),
                    s.rms(),
                    s.worst,
                    s.n
                );
            }
        }
        for f in &self.failures {
            let _ = writeln!(out, "FAILED: {f}");
        }
        out
    }
}

/// The shipped simulated rig (`sim.toml`: its geometry errors and default `[geometry]`
/// budget) with one IMU of each preset, every IMU starting at its `k`-th range.
pub fn rig_toml(k: usize) -> String {
    rig_toml_with_truth(k, None)
}

/// [`rig_toml`] with the rig's hardware (sensors, inclinometer offsets, mountings) drawn from
/// `truth_seed` whatever the run seed (`[sim] truth_seed`): repeated runs of one rig.
pub fn rig_toml_with_truth(k: usize, truth_seed: Option<u64>) -> String {
    rig_toml_of(k, truth_seed, RigVariant::default())
}

/// What a suite changes in the shipped rig file.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RigVariant {
    /// The rig file states its Z counts per degree to this relative standard error, ppm
    /// (`[axes.z] counts_per_degree_std`): the simulator draws each rig's true Z ratio from
    /// it, and the sessions tell the fit (0: not stated, the true ratio is the file's).
    pub z_rate_std_ppm: f64,
}

/// [`rig_toml_with_truth`] with `variant` applied.
pub fn rig_toml_of(k: usize, truth_seed: Option<u64>, variant: RigVariant) -> String {
    let head = SIM_RIG_TOML
        .split("[[imus]]")
        .next()
        .unwrap_or(SIM_RIG_TOML);
    let mut text = head.to_owned();
    if variant.z_rate_std_ppm > 0.0 {
        // The shipped file states no Z counts per degree: the gear's 4096 * 14 / 360.
        let std = 4096.0 * 14.0 / 360.0 * variant.z_rate_std_ppm * 1e-6;
        text = text.replacen(
            "[axes.z]\n",
            &format!("[axes.z]\ncounts_per_degree_std = {std}\n"),
            1,
        );
    }
    for (id, model, accel, gyro) in PRESETS {
        let a = accel[k.min(accel.len() - 1)];
        let g = gyro[k.min(gyro.len() - 1)];
        let _ = write!(
            text,
            "[[imus]]\nid = \"{id}\"\nmodel = \"{model}\"\nport = \"sim\"\nprotocol = \"irf1\"\n\
             accel_ranges_g = {accel:?}\ngyro_ranges_dps = {gyro:?}\n\
             accel_range_g = {a}\ngyro_range_dps = {g}\n\n"
        );
    }
    if let Some(t) = truth_seed {
        let _ = write!(text, "[sim]\ntruth_seed = {t}\n");
    }
    text
}

/// The plan's timing: static dwell, spin rates (both directions each) and spin dwell.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanTiming {
    /// Static dwell per pose, s.
    pub dwell_s: f64,
    /// Spin rates, deg/s.
    pub spin_rates_dps: Vec<f64>,
    /// Dwell per spin, s.
    pub spin_dwell_s: f64,
}

impl PlanTiming {
    /// The bench's plan: the eleven-position plan of the end-to-end tests (5 s dwells, spins
    /// at 100 and 200 deg/s for 4 s).
    pub fn full() -> Self {
        Self {
            dwell_s: 5.0,
            spin_rates_dps: vec![100.0, 200.0],
            spin_dwell_s: 4.0,
        }
    }

    /// The test's shorter plan (debug builds): 3 s dwells, spins at 150 deg/s for 3 s.
    pub fn quick() -> Self {
        Self {
            dwell_s: 3.0,
            spin_rates_dps: vec![150.0],
            spin_dwell_s: 3.0,
        }
    }
}

/// Eleven poses (six faces, five 45-degree tilts), spins in both directions at the six faces.
pub fn plan(timing: &PlanTiming) -> Plan {
    let spins = timing
        .spin_rates_dps
        .iter()
        .map(|&rate| SpinSpec {
            rate_dps: Some(rate),
            rate_fraction: None,
            both_directions: true,
            dwell_s: timing.spin_dwell_s,
        })
        .collect();
    crate::sim_session::eleven_poses(
        "honesty-eleven",
        "honesty suite: eleven poses, spins at two rates",
        timing.dwell_s,
        spins,
    )
}

fn mat(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

/// Records session `k` of `seed` into `out` and returns the truth.
///
/// # Panics
/// On a recording error (the suite's rig and plan are fixed and valid).
pub fn record_session(seed: u64, k: usize, out: &Path, timing: &PlanTiming) -> GroundTruth {
    record_run((seed, None), (k, 0), out, timing, RigVariant::default())
}

/// Records session `k` with run seed `seed` on the rig of `truth_seed` (`None`: the run
/// seed's own rig) into `out`, started `run` hours after the suite's start time (pooled runs
/// need distinct session ids), and returns the truth.
///
/// # Panics
/// On a recording error or a fault (the suite's rig and plan are fixed and valid).
#[allow(clippy::expect_used)]
fn record_run(
    (seed, truth_seed): (u64, Option<u64>),
    (k, run): (usize, u64),
    out: &Path,
    timing: &PlanTiming,
    variant: RigVariant,
) -> GroundTruth {
    let rig = RigConfig::from_toml_str(&rig_toml_of(k, truth_seed, variant), "honesty.toml")
        .expect("honesty rig");
    let plan = plan(timing);
    let sim = SimHandle::from_rig(&rig, seed).expect("simulated rig");
    let truth = sim.truth().expect("truth");
    let mut opts = crate::sim_session::fast_options(out, &plan.name);
    opts.start_unix_s = Some(crate::sim_session::START_UNIX_S + 3600 * run);
    let o = crate::sim_session::record_fast(&rig, sim, &plan, &opts);
    assert!(o.fault.is_none(), "{:?}", o.fault);
    truth
}

/// The run seed of run `r` of the rig of `seed` when runs are pooled: run 0 is `seed`
/// itself (the single-run rig), the others are seeds no single-run bench uses.
pub fn run_seed_of(seed: u64, r: usize) -> u64 {
    if r == 0 {
        seed
    } else {
        seed.wrapping_mul(1_000_003).wrapping_add(r as u64)
    }
}

/// The rotation `theta` with `S_fit = S_true (I + [theta]x)` (antisymmetric part), turned
/// from the sensor frame into the fixture frame by the nominal mounting, degrees.
fn frame_rotation_deg(
    s_fit: &Matrix3<f64>,
    s_true: &Matrix3<f64>,
    nominal_sensor_from_fixture: &[[f64; 3]; 3],
) -> [f64; 3] {
    let Some(inv) = s_true.try_inverse() else {
        return [f64::NAN; 3];
    };
    let d = inv * s_fit - Matrix3::identity();
    let a = (d - d.transpose()) * 0.5;
    let theta = nalgebra::Vector3::new(a[(2, 1)], a[(0, 2)], a[(1, 0)]);
    let fix = mat(nominal_sensor_from_fixture).transpose() * theta;
    [0, 1, 2].map(|i| fix[i].to_degrees())
}

/// Scores the fits of session `k` against `truth` (only each preset's `k`-th ranges).
pub fn score(report: &FitReport, truth: &GroundTruth, k: usize) -> Scores {
    let mut s = Scores::default();
    for (id, _, accel, gyro) in PRESETS {
        let want = [
            (
                Instrument::Accelerometer,
                accel.get(k).map(|r| format!("{r}g")),
            ),
            (
                Instrument::Gyroscope,
                gyro.get(k).map(|r| format!("{r}dps")),
            ),
        ];
        for (inst, range) in want {
            let Some(range) = range else { continue };
            let group = format!("{id} {range}");
            let Some(f) = report.fits.iter().find(|f| {
                f.calibration.sensor_id == id
                    && f.calibration.instrument == inst
                    && f.calibration.range == range
            }) else {
                s.failures
                    .push(format!("{group}: no fit ({:?})", report.problems()));
                continue;
            };
            let Some(imu) = truth.imu(id) else {
                s.failures.push(format!("{group}: no truth"));
                continue;
            };
            let ranges = match inst {
                Instrument::Accelerometer => &imu.accel,
                Instrument::Gyroscope => &imu.gyro,
            };
            let Some(rt) = ranges.iter().find(|r| r.label == range) else {
                s.failures.push(format!("{group}: no truth range"));
                continue;
            };
            let c = &f.calibration;
            // The fit knows only the nominal mounting: it sees S * true_from_nominal.
            let eff = mat(&rt.s)
                * mat(&imu.sensor_from_fixture)
                * mat(&imu.nominal_sensor_from_fixture).transpose();
            let (diag, off, b) = match inst {
                Instrument::Accelerometer => (Class::AccelDiagS, Class::AccelOffS, Class::AccelB),
                Instrument::Gyroscope => (Class::GyroDiagS, Class::GyroOffS, Class::GyroB),
            };
            let mut push = |class: Class, z: f64| {
                s.classes.entry(class).or_default().push(z);
                s.groups.entry((group.clone(), class)).or_default().push(z);
            };
            for i in 0..3 {
                for j in 0..3 {
                    let z = (c.s[i][j] - eff[(i, j)]) / c.s_std[i][j];
                    push(if i == j { diag } else { off }, z);
                }
                push(b, (c.b[i] - rt.b[i]) / c.b_std[i]);
            }
            if inst == Instrument::Accelerometer {
                s.accel_frame_deg.push(frame_rotation_deg(
                    &mat(&c.s),
                    &eff,
                    &imu.nominal_sensor_from_fixture,
                ));
            }
            if let Some(r) = f.reduced_chi2 {
                s.chi2.push((group, r));
            }
            if inst == Instrument::Gyroscope {
                for w in &f.residuals {
                    if let Some(rate) = label_rate_dps(&w.label) {
                        let e = s.gyro_window_chi2.entry(rate).or_default();
                        e.0 += w.chi2;
                        e.1 += 1;
                    }
                }
            }
        }
    }
    score_geometry(&mut s, report, truth);
    s
}

/// Scores the rig geometry estimates of every fit in `report`, and their fusion, against the
/// truth.
fn score_geometry(s: &mut Scores, report: &FitReport, truth: &GroundTruth) {
    use imurig_core::fit::rig_geometry::GeometryEstimate;
    let Some(g) = geometry_truth_rad(truth) else {
        return;
    };
    let estimates: Vec<&GeometryEstimate> = report
        .fits
        .iter()
        .filter_map(|f| f.calibration.rig_geometry.as_ref())
        .collect();
    for e in &estimates {
        for (i, truth) in g.iter().enumerate() {
            if e.std_rad[i] > 0.0 {
                s.geometry_fit[i].push((e.value_rad[i] - truth) / e.std_rad[i]);
            }
        }
    }
    let mut fusion = imurig_core::fit::geometry_fusion::GeometryFusion::default();
    let added = estimates.iter().all(|e| fusion.add(e));
    if let Some(f) = fusion.intersection().filter(|_| added) {
        for (i, truth) in g.iter().enumerate() {
            if f.std_rad[i] > 0.0 {
                s.geometry_intersection[i].push((f.value_rad[i] - truth) / f.std_rad[i]);
            }
        }
    }
    if let Some(f) = GeometryEstimate::fuse(&estimates) {
        for (i, truth) in g.iter().enumerate() {
            if f.std_rad[i] > 0.0 {
                s.geometry_fused[i].push((f.value_rad[i] - truth) / f.std_rad[i]);
            }
        }
        s.geometry_fused_deg.push((
            std::array::from_fn(|i| (f.value_rad[i] - g[i]).to_degrees()),
            f.std_rad.map(f64::to_degrees),
        ));
    }
}

/// Records and scores every session of `seed` with the fit options `opts` (in `dir`).
///
/// # Panics
/// On a recording error or a session the analyzer cannot read.
pub fn run_seed(seed: u64, dir: &Path, opts: &FitOptions, timing: &PlanTiming) -> Scores {
    run_seed_pooled(seed, 1, dir, opts, timing)
}

/// Like [`run_seed`], but each session is recorded `runs` times on the same rig (the
/// hardware of `seed`, noise and positioning of [`run_seed_of`]) and the runs are fitted
/// pooled (issue 11); `runs = 1` is [`run_seed`].
///
/// # Panics
/// On a recording error or a session the analyzer cannot read.
pub fn run_seed_pooled(
    seed: u64,
    runs: usize,
    dir: &Path,
    opts: &FitOptions,
    timing: &PlanTiming,
) -> Scores {
    run_seed_on(seed, runs, dir, (opts, timing), RigVariant::default())
}

/// [`run_seed_pooled`] on the rig file changed by `variant`.
///
/// # Panics
/// On a recording error or a session the analyzer cannot read.
#[allow(clippy::expect_used)]
pub fn run_seed_on(
    seed: u64,
    runs: usize,
    dir: &Path,
    (opts, timing): (&FitOptions, &PlanTiming),
    variant: RigVariant,
) -> Scores {
    // HONESTY_SPIN_TILT=0: the gyro fit budgets the spin axis instead of estimating its tilt
    // (the comparison of docs/RIG_SELF_CALIBRATION.md).
    let mut opts = opts.clone();
    if std::env::var("HONESTY_SPIN_TILT").is_ok_and(|v| v == "0") {
        opts.rig_gyro.estimate_spin_tilt = false;
    }
    let opts = &opts;
    let mut all = Scores::default();
    let truth_seed = (runs > 1).then_some(seed);
    for k in 0..SESSIONS_PER_SEED {
        let mut files = Vec::with_capacity(runs);
        let mut truth = None;
        for r in 0..runs.max(1) {
            let out = dir.join(format!("honesty-{seed}-{k}-{r}.mcap"));
            truth = Some(record_run(
                (run_seed_of(seed, r), truth_seed),
                (k, r as u64),
                &out,
                timing,
                variant,
            ));
            files.push(out);
        }
        let report = fit_sessions(&files, opts).expect("fit");
        all.merge(score(&report, &truth.expect("one run at least"), k));
        // HONESTY_KEEP (the bench's knob): the sessions stay for a look.
        if std::env::var_os("HONESTY_KEEP").is_none() {
            for f in files {
                let _ = std::fs::remove_file(f);
            }
        }
    }
    all
}

/// [`run_seed_on`] over `seeds` on two threads (half the seeds each), merged; the
/// recordings go to a temporary directory.
///
/// # Panics
/// On a recording error, a session the analyzer cannot read, or a failed fit.
#[allow(clippy::unwrap_used, clippy::expect_used)]
pub fn scores_on_two_threads(
    seeds: &[u64],
    (opts, timing): (&FitOptions, &PlanTiming),
    variant: RigVariant,
) -> Scores {
    let dir = tempfile::tempdir().expect("temporary directory");
    let total = std::sync::Mutex::new(Scores::default());
    std::thread::scope(|s| {
        for half in seeds.chunks(seeds.len().div_ceil(2).max(1)) {
            let (total, dir) = (&total, dir.path());
            s.spawn(move || {
                for &seed in half {
                    let sc = run_seed_on(seed, 1, dir, (opts, timing), variant);
                    total.lock().unwrap().merge(sc);
                }
            });
        }
    });
    let total = total.into_inner().unwrap();
    assert!(total.failures.is_empty(), "{:?}", total.failures);
    total
}
