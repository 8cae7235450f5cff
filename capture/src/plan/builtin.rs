//! Built-in plans: the thesis's six-position and eleven-position tests, and `long-static`,
//! one long static dwell for the noise analysis (`imurig-analyze noise`).
//!
//! Angles are gimbal angles `(x_deg, y_deg)` for the default chain `z, x, y` (see
//! [`kinematics`](super::kinematics)) and a sensor with identity mounting; "X+" means the
//! sensor's +x axis points up (it reads +1 g).
//!
//! | pose | `x_deg` | `y_deg` | up in fixture |
//! |---|---|---|---|
//! | Z+ (home) | 0 | 0 | +z |
//! | X+ | 0 | -90 | +x |
//! | Z- | 0 | 180 | -z |
//! | X- | 0 | 90 | -x |
//! | Y- | -90 | 0 | -y |
//! | Y+ | 90 | 0 | +y |
//!
//! The eleven-position test adds five poses tilted 45 deg, chosen so that every axis pair is
//! excited in both signs of z and all three axes at once:
//!
//! | pose | `x_deg` | `y_deg` | up in fixture (x, y, z) |
//! |---|---|---|---|
//! | tilt-xz | 0 | -45 | (+0.71, 0, +0.71) |
//! | tilt-yz | 45 | 0 | (0, +0.71, +0.71) |
//! | tilt-x-z | 0 | 135 | (-0.71, 0, -0.71) |
//! | tilt-y-z | 45 | 180 | (0, +0.71, -0.71) |
//! | tilt-xyz | 45 | -45 | (+0.5, +0.71, +0.5) |
//!
//! The verification plan (`verify`) records what the calibration plans never visit: seven
//! poses at 20-60 deg tilts with every sign of every axis up, four of them spinning at half
//! the gyroscope range (not the 80 % of the calibration plans), both directions:
//!
//! | pose | `x_deg` | `y_deg` | up in fixture (x, y, z) | spins |
//! |---|---|---|---|---|
//! | v-x30 | 0 | -30 | (+0.50, 0, +0.87) | yes |
//! | v-y60 | 60 | 0 | (0, +0.87, +0.50) | yes |
//! | v-30-120 | 30 | 120 | (-0.75, +0.50, -0.43) | yes |
//! | v-30-60 | -30 | -60 | (+0.75, -0.50, +0.43) | no |
//! | v-60-150 | -60 | 150 | (-0.25, -0.87, -0.43) | yes |
//! | v-20-45 | 20 | 45 | (-0.66, +0.34, +0.66) | no |
//! | v-20-100 | -20 | 100 | (-0.93, -0.34, -0.16) | no |
//!
//! Spins: at each of the six faces, Z spins at 80 % of the gyroscope range in force (staying
//! below full scale, so no sample clips), both directions, 10 s each; static dwell 10 s.
//!
//! `long-static` homes, moves to Z+ (0, 0) and records one static window of
//! [`LONG_STATIC_DEFAULT_S`] (2 h), no spins, then homes. `long-static:SECONDS` (e.g.
//! `long-static:1800`) is the same plan with another dwell (up to the plan limit of one day).
//! Two hours resolve white noise, a bias instability with a correlation time of about a
//! minute and, above it, rate random walk; the Allan deviation needs a record about 10 times
//! longer than the longest tau it should read well (docs/NOISE.md).

use super::model::{Plan, PoseSpec, SpinSpec};
use crate::error::{Error, Result};

// `resolve` lives here, not in `model`, so that the plan model does not import the built-ins
// (the built-ins are made of the model).
impl Plan {
    /// A built-in plan name (`six-position`, `eleven-position`, `long-static`,
    /// `long-static:SECONDS`) or a plan file path.
    pub fn resolve(name_or_path: &str) -> Result<Self> {
        match builtin(name_or_path) {
            Some(p) => {
                p.validate().map_err(|problem| Error::Plan {
                    plan: name_or_path.to_string(),
                    problem,
                })?;
                Ok(p)
            }
            None if name_or_path.starts_with("long-static") => Err(Error::PlanName {
                given: name_or_path.to_string(),
            }),
            None => Self::load(name_or_path),
        }
    }
}

/// The six faces in thesis order.
pub const SIX_POSES: [(&str, f64, f64); 6] = [
    ("Z+", 0.0, 0.0),
    ("X+", 0.0, -90.0),
    ("Z-", 0.0, 180.0),
    ("X-", 0.0, 90.0),
    ("Y-", -90.0, 0.0),
    ("Y+", 90.0, 0.0),
];

/// The five 45-degree tilts of the eleven-position test.
pub const TILT_POSES: [(&str, f64, f64); 5] = [
    ("tilt-xz", 0.0, -45.0),
    ("tilt-yz", 45.0, 0.0),
    ("tilt-x-z", 0.0, 135.0),
    ("tilt-y-z", 45.0, 180.0),
    ("tilt-xyz", 45.0, -45.0),
];

/// The verification plan's poses and whether each spins.
pub const VERIFY_POSES: [(&str, f64, f64, bool); 7] = [
    ("v-x30", 0.0, -30.0, true),
    ("v-y60", 60.0, 0.0, true),
    ("v-30-120", 30.0, 120.0, true),
    ("v-30-60", -30.0, -60.0, false),
    ("v-60-150", -60.0, 150.0, true),
    ("v-20-45", 20.0, 45.0, false),
    ("v-20-100", -20.0, 100.0, false),
];

/// Names of the built-in plans.
pub const BUILTIN_NAMES: [&str; 4] = ["six-position", "eleven-position", "long-static", "verify"];

/// Default dwell of the `long-static` plan, s (2 h).
pub const LONG_STATIC_DEFAULT_S: f64 = 7200.0;

/// `long-static` or `long-static:SECONDS`: one static window at Z+.
fn long_static(name: &str) -> Option<Plan> {
    let dwell_s = match name.strip_prefix("long-static") {
        Some("") => LONG_STATIC_DEFAULT_S,
        Some(rest) => rest.strip_prefix(':')?.trim().parse::<f64>().ok()?,
        None => return None,
    };
    let mut z = pose("Z+", 0.0, 0.0, Some(Vec::new()));
    z.dwell_s = Some(dwell_s);
    Some(Plan {
        name: name.to_string(),
        description: format!(
            "One static dwell of {dwell_s} s at Z+ for the noise analysis (Allan deviation)"
        ),
        accel_ranges_g: Vec::new(),
        gyro_ranges_dps: Vec::new(),
        dwell_s,
        spins: Vec::new(),
        home_at_end: true,
        poses: vec![z],
        temperature: None,
        z_rate: None,
    })
}

fn default_spin() -> SpinSpec {
    SpinSpec {
        rate_dps: None,
        rate_fraction: Some(0.8),
        both_directions: true,
        dwell_s: 10.0,
    }
}

/// A pose at the gimbal angles `x`, `y` (degrees) with the plan's spins (`None`) or its own
/// (`Some(vec![])`: none).
pub fn pose(name: &str, x: f64, y: f64, spins: Option<Vec<SpinSpec>>) -> PoseSpec {
    PoseSpec {
        name: name.to_string(),
        x_deg: Some(x),
        y_deg: Some(y),
        up: None,
        up_vector: None,
        dwell_s: None,
        spins,
    }
}

/// The six faces as poses, each spinning with the plan's spins.
fn six_face_poses() -> Vec<PoseSpec> {
    SIX_POSES
        .iter()
        .map(|&(n, x, y)| pose(n, x, y, None))
        .collect()
}

/// The eleven-position test's poses: the six faces (spinning with the plan's spins), then the
/// five tilts (no spins).
pub fn eleven_position_poses() -> Vec<PoseSpec> {
    let mut poses = six_face_poses();
    poses.extend(
        TILT_POSES
            .iter()
            .map(|&(n, x, y)| pose(n, x, y, Some(Vec::new()))),
    );
    poses
}

/// The built-in plan called `name` (`long-static:SECONDS` included; a dwell outside the
/// plan limits is caught by [`Plan::validate`] where the plan is used).
pub fn builtin(name: &str) -> Option<Plan> {
    if name.starts_with("long-static") {
        return long_static(name);
    }
    let (poses, description) = match name {
        "six-position" => (
            six_face_poses(),
            "Six faces (thesis order Z+, X+, Z-, X-, Y-, Y+), spins at each",
        ),
        "eleven-position" => (
            eleven_position_poses(),
            "Six faces plus five 45-degree tilts; spins at the six faces",
        ),
        "verify" => return Some(verify_plan()),
        _ => return None,
    };
    Some(Plan {
        name: name.to_string(),
        description: description.to_string(),
        accel_ranges_g: Vec::new(),
        gyro_ranges_dps: Vec::new(),
        dwell_s: 10.0,
        spins: vec![default_spin()],
        home_at_end: true,
        poses,
        temperature: None,
        z_rate: None,
    })
}

/// The verification plan: poses and spin rates the calibration plans do not use.
fn verify_plan() -> Plan {
    let spin = SpinSpec {
        rate_fraction: Some(0.5),
        ..default_spin()
    };
    Plan {
        name: "verify".to_string(),
        description: "Verification: seven 20-60 degree tilts the calibration plans never \
                      visit; spins at half the gyroscope range at four of them"
            .to_string(),
        accel_ranges_g: Vec::new(),
        gyro_ranges_dps: Vec::new(),
        dwell_s: 10.0,
        spins: vec![spin],
        home_at_end: true,
        poses: VERIFY_POSES
            .iter()
            .map(|&(n, x, y, spins)| pose(n, x, y, if spins { None } else { Some(Vec::new()) }))
            .collect(),
        temperature: None,
        z_rate: None,
    }
}
