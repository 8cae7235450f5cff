//! Sessions recorded by the real recorder on the simulated rig, the preamble the end-to-end
//! tests share: fast mode (virtual time), no progress bar, no quick fit, a fixed start time
//! (so session ids and log times are reproducible), and poses of the built-in plans.

use std::fmt::Write as _;
use std::path::Path;

use imurig_capture::config::RigConfig;
use imurig_capture::plan::builtin::{SIX_POSES, TILT_POSES, pose};
use imurig_capture::plan::{Plan, PoseSpec, SpinSpec};
use imurig_capture::record::{RecordOptions, RecordOutcome, RigSource, record};
use imurig_capture::sim::{GroundTruth, SimHandle};

/// The session start every recorded test session states (2027-01-15T08:00:00Z).
pub const START_UNIX_S: u64 = 1_800_000_000;

/// Recorder options for a test: fast, quiet, no quick fit, started at [`START_UNIX_S`].
pub fn fast_options(out: &Path, plan_label: &str) -> RecordOptions {
    let mut opts = RecordOptions::new(out, plan_label);
    opts.progress = false;
    opts.quick_fit = false;
    opts.start_unix_s = Some(START_UNIX_S);
    opts
}

/// Records `plan` on the simulated `sim` with `opts` in fast mode.
///
/// # Panics
/// On a recording error (test rigs and plans are valid).
#[allow(clippy::expect_used)]
pub fn record_fast(
    rig: &RigConfig,
    sim: SimHandle,
    plan: &Plan,
    opts: &RecordOptions,
) -> RecordOutcome {
    record(
        rig,
        plan,
        RigSource::Sim {
            handle: sim,
            realtime: false,
        },
        opts,
    )
    .expect("recording on the simulated rig")
}

/// Records `plan` on `rig` simulated with `seed` into `out` ([`fast_options`]), checks that
/// it ended without a fault, and returns the simulator's truth.
///
/// # Panics
/// On a recording error or a fault.
#[allow(clippy::expect_used)]
pub fn record_seeded(rig: &RigConfig, seed: u64, plan: &Plan, out: &Path) -> GroundTruth {
    let sim = SimHandle::from_rig(rig, seed).expect("simulated rig");
    let truth = sim.truth().expect("truth");
    let o = record_fast(rig, sim, plan, &fast_options(out, &plan.name));
    assert!(o.fault.is_none(), "{:?}", o.fault);
    truth
}

/// The eleven static poses (six faces, five 45-degree tilts) with `spins` at the six faces
/// (none at the tilts), `dwell_s` each.
pub fn eleven_poses(name: &str, description: &str, dwell_s: f64, spins: Vec<SpinSpec>) -> Plan {
    let mut poses: Vec<PoseSpec> = SIX_POSES
        .iter()
        .map(|&(n, x, y)| pose(n, x, y, None))
        .collect();
    poses.extend(
        TILT_POSES
            .iter()
            .map(|&(n, x, y)| pose(n, x, y, Some(Vec::new()))),
    );
    Plan {
        name: name.into(),
        description: description.into(),
        accel_ranges_g: Vec::new(),
        gyro_ranges_dps: Vec::new(),
        dwell_s,
        spins,
        home_at_end: true,
        poses,
        temperature: None,
        z_rate: None,
    }
}

/// `toml` without the table `header` (its header line and the key lines after it, up to the
/// next blank line, comment or table).
fn without_table(toml: &str, header: &str) -> String {
    let mut out = String::with_capacity(toml.len());
    let mut skipping = false;
    for line in toml.lines() {
        let t = line.trim();
        if t == header {
            skipping = true;
            continue;
        }
        if skipping && (t.is_empty() || t.starts_with('[') || t.starts_with('#')) {
            skipping = false;
        }
        if !skipping {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

/// The shipped simulated rig's file (`sim_toml`) with ideal geometry appended: level base,
/// orthogonal axes, no backlash, no inclinometer zero offsets, and the geometry budget to
/// match (no pointing or spin-axis error, a frame known to the fork inclinometer's 0.01 deg
/// resolution: 1-sigma 0.01 / sqrt(12) = 0.003 deg). `extra_sim` goes into the `[sim]` table
/// (e.g. `truth_seed = 7`); each IMU of `imus` gets `bias_drift = false` and `imu_extra`
/// lines (e.g. a `[sim.imus.<id>.thermal]` table, with `{id}` replaced by the IMU id).
pub fn ideal_geometry_toml(
    sim_toml: &str,
    extra_sim: &str,
    imus: &[&str],
    imu_extra: &str,
) -> String {
    let sim_toml = without_table(sim_toml, "[geometry]");
    let mut s = format!(
        "{sim_toml}
[geometry]
inclinometer_accuracy_deg = 0.0
non_orthogonality_std_deg = 0.0
frame_std_deg = 0.003
spin_axis_std_deg = 0.0
pointing_std_deg = 0.0
[sim]
{extra_sim}base_tilt_deg = [0.0, 0.0]
wobble_deg_at_250dps = 0.0
[sim.inclinometer]
offset_std_deg = 0.0
[sim.axes.x]
non_orthogonality_deg = 0.0
backlash_deg = 0.0
[sim.axes.y]
non_orthogonality_deg = 0.0
backlash_deg = 0.0
[sim.axes.z]
non_orthogonality_deg = 0.0
"
    );
    for id in imus {
        let _ = write!(s, "[sim.imus.{id}]\nbias_drift = false\n");
        s.push_str(&imu_extra.replace("{id}", id));
    }
    s
}
