//! `imurig-demo`: a simulated fleet recorded and reported in one go.
//!
//! Its own crate (not part of the recorder): it sits on top of the recorder, the simulator
//! and the analyzer with its report, so that `imurig-capture` links none of the report's
//! plotting.
//!
//! The built-in simulated rig (`capture/examples/rigs/sim.toml`: four IMUs of three models)
//! runs the demo plan ([`plan::demo_plan`]: eleven positions, spins at two rates) `runs`
//! times in fast mode, then the analyzer fits and reports the sessions:
//!
//! ```text
//! DIR/sessions/run-<k>.mcap   one session per run (ground truth in `imurig.truth`)
//! DIR/fits/                   pooled fit over all runs (imurig-analyze fit's files)
//! DIR/fits/run-<k>/           the fit of each run alone
//! DIR/report/report.html      imurig-analyze report over the sessions (and report.md,
//!                             tables/, plots/)
//! DIR/verify/                 the pooled calibrations written into the sensors, a
//!                             verification run and its out-of-sample check ([`verify`])
//! DIR/certificates/           one calibration certificate per sensor
//! ```
//!
//! **Same sensors in every run.** The rig is built with a fixed truth seed
//! ([`imurig_capture::sim::SimRigConfig::truth_seed`] = `seed`): the IMUs keep their true `S`, `b`,
//! mounting errors and clock drifts and the inclinometers their zero offsets across runs,
//! while each run's own seed (`seed * 1000 + k`) draws new noise and positioning errors,
//! as repeated runs of one fleet on a real rig would. [`run_demo`] checks that every run's
//! ground truth holds the same sensors.
//!
//! ```no_run
//! use imurig_demo::{DemoOptions, run_demo};
//! let out = run_demo(&DemoOptions::new("out/demo"))?;
//! println!("{}", out.html.display());
//! # Ok::<(), imurig_demo::Error>(())
//! ```

pub mod error;
pub mod plan;
pub mod summary;
pub mod verify;

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use imurig_pipeline::pipeline::{FitOptions, FitReport, fit_replays};
use imurig_pipeline::replay::{ReplayOptions, replay_sessions};
use imurig_report::{ReportArgs, ReportSummary, run_report};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::estimate_duration;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::{GroundTruth, SimHandle, SimRigConfig};

pub use error::{Error, Result};
pub use summary::{EntryCompare, GroupCompare};

/// Settings of a demo.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DemoOptions {
    /// Output directory.
    pub out: PathBuf,
    /// Runs of the fleet.
    pub runs: usize,
    /// Truth seed of the fleet (run `k` uses `seed * 1000 + k` for its noise).
    pub seed: u64,
    /// Shorter dwells (4 s instead of 10 s).
    pub quick: bool,
    /// Progress on stderr.
    pub progress: bool,
}

impl DemoOptions {
    /// Three full runs with seed 1 into `out`.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            runs: 3,
            seed: 1,
            quick: false,
            progress: true,
        }
    }
}

/// One recorded run.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRun {
    /// Session file.
    pub path: PathBuf,
    /// Run seed.
    pub seed: u64,
    /// Session time, s.
    pub session_s: f64,
    /// Wall time of the recording, s.
    pub wall_s: f64,
    /// IMU samples written (all sensors).
    pub samples: u64,
    /// Samples missing (sequence gaps, all sensors).
    pub missing: u64,
}

/// What a demo produced.
#[derive(Debug, Clone)]
pub struct DemoOutcome {
    /// The runs.
    pub runs: Vec<DemoRun>,
    /// The fleet's ground truth (the same in every run).
    pub truth: GroundTruth,
    /// The pooled fit over all runs.
    pub pooled: FitReport,
    /// Each run's own fit.
    pub per_run: Vec<FitReport>,
    /// Fitted versus true, with repeatability, per sensor, instrument and range.
    pub compare: Vec<GroupCompare>,
    /// Where the fits are.
    pub fits_dir: PathBuf,
    /// The report.
    pub report: ReportSummary,
    /// `DIR/report/report.html`.
    pub html: PathBuf,
    /// The verification run and its check.
    pub verification: verify::Verification,
    /// Faults of runs that stopped early (exit code 1).
    pub faults: Vec<String>,
    /// Data lost or skipped (exit code 3), one line each.
    pub data_lost: Vec<String>,
    /// Wall time spent recording, s.
    pub record_wall_s: f64,
    /// Wall time spent fitting and reporting, s.
    pub analyze_wall_s: f64,
}

impl DemoOutcome {
    /// The closing summary (without the report path).
    pub fn render(&self) -> String {
        let mut s = String::new();
        let total_s: f64 = self.runs.iter().map(|r| r.session_s).sum();
        let _ = writeln!(
            s,
            "demo: {} run(s) of {} IMUs, {:.0} s of rig time recorded in {:.1} s, fitted and reported in {:.1} s",
            self.runs.len(),
            self.truth.imus.len(),
            total_s,
            self.record_wall_s,
            self.analyze_wall_s
        );
        s.push_str(&summary::render(&self.compare));
        let _ = writeln!(
            s,
            "report: {} group(s), {} pass, {} fail against the default spec",
            self.report.groups, self.report.passed, self.report.failed
        );
        for (g, v) in &self.report.verdicts {
            let _ = writeln!(s, "  {g}: {v}");
        }
        let v = &self.verification;
        let _ = write!(
            s,
            "verification: calibrations written into the IRF1 sensors (read back, stored, applied \
             on board), then a run on poses and spin rates the calibration never saw:\n{}",
            imurig_pipeline::verify::verify_table(&v.banks)
        );
        for n in &v.not_verified {
            let _ = writeln!(s, "  not verified: {n}");
        }
        let _ = writeln!(s, "fits: {}", self.fits_dir.display());
        if let Some(dir) = v.certificates.first().and_then(|c| c.parent()) {
            let _ = writeln!(s, "certificates: {}", dir.display());
        }
        s
    }
}

fn io(context: String) -> impl FnOnce(std::io::Error) -> Error {
    move |source| imurig_capture::Error::Io { context, source }.into()
}

fn bar(runs: usize, show: bool) -> ProgressBar {
    let target = if show && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let pb = ProgressBar::with_draw_target(Some(runs as u64), target);
    if let Ok(style) = ProgressStyle::with_template("{msg:<24} [{bar:30}] {pos}/{len} runs") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

/// A progress line: above the bar when it is drawn, else plain stderr.
fn line(pb: &ProgressBar, show: bool, text: &str) {
    if !show {
        return;
    }
    if pb.is_hidden() {
        eprintln!("{text}");
    } else {
        pb.println(text);
    }
}

/// The rig the demo records on: the built-in simulated rig with a fixed truth seed.
pub fn demo_rig(seed: u64) -> Result<(RigConfig, SimRigConfig)> {
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "<built-in sim.toml>")?;
    let mut cfg = SimRigConfig::from_rig_config(&rig)?;
    cfg.truth_seed = Some(seed);
    Ok((rig, cfg))
}

/// The noise seed of run `k` (1-based).
pub fn run_seed(seed: u64, k: usize) -> u64 {
    seed.wrapping_mul(1000).wrapping_add(k as u64)
}

/// Records the runs, fits them, writes the report. Errors before anything was recorded
/// (bad options, an output directory that cannot be made) and analysis failures are errors;
/// faults of single runs are listed in [`DemoOutcome::faults`].
// Long on purpose: record, check, fit, report, in that order, read top to bottom.
#[allow(clippy::too_many_lines)]
pub fn run_demo(opts: &DemoOptions) -> Result<DemoOutcome> {
    if opts.runs == 0 {
        return Err(Error::NoRuns);
    }
    let sessions_dir = opts.out.join("sessions");
    std::fs::create_dir_all(&sessions_dir)
        .map_err(io(format!("creating {}", sessions_dir.display())))?;
    let (rig, cfg) = demo_rig(opts.seed)?;
    let plan = plan::demo_plan(opts.quick);
    let est = estimate_duration(&plan, &rig)?.as_secs();
    let base_unix = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let show = opts.progress;
    if show {
        eprintln!(
            "demo: {} run(s) of plan {} ({} poses, about {est} s of rig time each) on the simulated rig {} ({} IMUs), truth seed {}",
            opts.runs,
            plan.name,
            plan.poses.len(),
            rig.name,
            cfg.imus.len(),
            opts.seed
        );
    }
    let pb = bar(opts.runs, show);
    let t_record = Instant::now();
    let mut runs = Vec::with_capacity(opts.runs);
    let mut truth: Option<GroundTruth> = None;
    let mut faults = Vec::new();
    let mut data_lost = Vec::new();
    for k in 1..=opts.runs {
        pb.set_message(format!("recording run {k}/{}", opts.runs));
        let seed = run_seed(opts.seed, k);
        let handle = SimHandle::new(cfg.clone(), seed)?;
        let t = handle.truth()?;
        match &truth {
            None => truth = Some(t),
            Some(first) if first.imus != t.imus || first.rig != t.rig => {
                return Err(Error::TruthNotRepeated { run: k });
            }
            Some(_) => {}
        }
        let path = sessions_dir.join(format!("run-{k}.mcap"));
        let mut ro = RecordOptions::new(&path, &plan.name);
        ro.progress = false;
        ro.quick_fit = false;
        ro.write_truth = true;
        // Distinct session ids (they are made of the start second): one run an hour.
        ro.start_unix_s = Some(base_unix + (k as u64 - 1) * 3600);
        let o = record(
            &rig,
            &plan,
            RigSource::Sim {
                handle,
                realtime: false,
            },
            &ro,
        )?;
        let samples = o.summary.imus.iter().map(|i| i.samples).sum();
        let missing = o.summary.imus.iter().map(|i| i.missing).sum();
        line(
            &pb,
            show,
            &format!(
                "run {k}/{}: {} ({:.0} s of rig time in {:.1} s, {samples} IMU samples, {missing} missing, seed {seed})",
                opts.runs,
                path.display(),
                o.summary.session_s,
                o.summary.wall_s
            ),
        );
        if let Some(f) = &o.fault {
            faults.push(format!("run {k}: {f}"));
        }
        data_lost.extend(o.data_lost.iter().map(|d| format!("run {k}: {d}")));
        runs.push(DemoRun {
            path,
            seed,
            session_s: o.summary.session_s,
            wall_s: o.summary.wall_s,
            samples,
            missing,
        });
        pb.inc(1);
    }
    pb.finish_and_clear();
    let record_wall_s = t_record.elapsed().as_secs_f64();
    let truth = truth.ok_or(Error::NoRunRecorded)?;

    let t_analyze = Instant::now();
    let paths: Vec<PathBuf> = runs.iter().map(|r| r.path.clone()).collect();
    if show {
        eprintln!("fitting {} session(s) ...", paths.len());
    }
    let fit_opts = FitOptions::default();
    let replays = replay_sessions(&paths, &ReplayOptions::default())
        .into_iter()
        .collect::<imurig_pipeline::Result<Vec<_>>>()?;
    let fits_dir = opts.out.join("fits");
    let per_run: Vec<FitReport> = replays
        .iter()
        .map(|r| fit_replays(vec![r.clone()], &fit_opts))
        .collect();
    for (k, r) in per_run.iter().enumerate() {
        imurig_pipeline::output::write_outputs(r, &fits_dir.join(format!("run-{}", k + 1)))?;
    }
    let pooled = fit_replays(replays, &fit_opts);
    imurig_pipeline::output::write_outputs(&pooled, &fits_dir)?;
    data_lost.extend(pooled.problems());
    let compare = summary::compare(&pooled, &per_run, &truth);

    if show {
        eprintln!("verifying: write-back, a verification run, certificates ...");
    }
    let verification = verify::run_verification(
        &rig,
        &cfg,
        run_seed(opts.seed, opts.runs + 1),
        base_unix + opts.runs as u64 * 3600,
        &fits_dir,
        &paths,
        &opts.out,
    )?;
    if show {
        eprintln!("reporting ...");
    }
    let mut inputs = paths;
    inputs.push(verification.json.clone());
    let report = run_report(&ReportArgs {
        inputs,
        out: opts.out.join("report"),
        spec: None,
        quiet: !show,
    })?;
    for p in &report.problems {
        let line = format!("report: {p}");
        if !data_lost.contains(&line) {
            data_lost.push(line);
        }
    }
    let html = report.html.clone();
    Ok(DemoOutcome {
        runs,
        truth,
        pooled,
        per_run,
        compare,
        fits_dir,
        report,
        html,
        verification,
        faults,
        data_lost,
        record_wall_s,
        analyze_wall_s: t_analyze.elapsed().as_secs_f64(),
    })
}
