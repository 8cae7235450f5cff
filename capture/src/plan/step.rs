//! Plan expansion into a flat list of steps.

use std::fmt;

use super::kinematics::angles_for_up;
use super::model::{Plan, PoseSpec, SpinSpec, ZRatePlan};
use crate::config::RigConfig;
use crate::config::mounting::signed_axis;
use crate::error::{Error, Result};

/// One thing the recorder does.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Move X and Y to 0 (home, Z+ for identity mounting) and settle.
    Home,
    /// Move X and Y to a pose and settle (inclinometer correction included).
    Move {
        /// Pose name.
        pose: String,
        /// Target X, degrees.
        x_deg: f64,
        /// Target Y, degrees.
        y_deg: f64,
    },
    /// Record a static window.
    Static {
        /// Pose name.
        pose: String,
        /// Dwell, s.
        dwell_s: f64,
        /// Accelerometer range in force, g (`None`: the initial ranges).
        accel_range_g: Option<u16>,
    },
    /// Ramp Z up to a rate, record at steady rate, ramp down.
    Spin {
        /// Pose name.
        pose: String,
        /// Signed rate, deg/s.
        rate_dps: f64,
        /// Steady-rate dwell, s.
        dwell_s: f64,
        /// Gyroscope range in force, deg/s (`None`: the initial ranges).
        gyro_range_dps: Option<u16>,
    },
    /// Set the temperature chamber and wait until every IMU's temperature has settled.
    Chamber {
        /// Set point, deg C.
        set_c: f64,
        /// Settled when the readings of the last `stable_s` span at most this, deg C.
        band_c: f64,
        /// Window of the settling test, s.
        stable_s: f64,
        /// Settled only with the readings' mean this close to the set point, deg C.
        near_c: f64,
        /// Longest wait, s.
        timeout_s: f64,
    },
    /// Measure Z counts per degree (the gyro transfer of `calibrate-rig --z-rate`) and
    /// command the later spins with it.
    ZRate(ZRatePlan),
    /// Change the IMUs' ranges (each `None`: unchanged).
    Range {
        /// New accelerometer range, g.
        accel_range_g: Option<u16>,
        /// New gyroscope range, deg/s.
        gyro_range_dps: Option<u16>,
    },
}

impl Step {
    /// The `PlanStep.kind` string: `home`, `pose`, `static`, `spin`, `chamber`, `z_rate`,
    /// `range`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Chamber { .. } => "chamber",
            Self::Home => "home",
            Self::Move { .. } => "pose",
            Self::Static { .. } => "static",
            Self::Spin { .. } => "spin",
            Self::ZRate(_) => "z_rate",
            Self::Range { .. } => "range",
        }
    }

    /// Pose name or short description.
    pub fn name(&self) -> String {
        match self {
            Self::Home => "home".into(),
            Self::Move { pose, .. } | Self::Static { pose, .. } | Self::Spin { pose, .. } => {
                pose.clone()
            }
            Self::Chamber { set_c, .. } => format!("{set_c} C"),
            Self::ZRate(_) => "z ratio".into(),
            Self::Range {
                accel_range_g,
                gyro_range_dps,
            } => match (accel_range_g, gyro_range_dps) {
                (Some(a), Some(g)) => format!("{a}g {g}dps"),
                (Some(a), None) => format!("{a}g"),
                (None, Some(g)) => format!("{g}dps"),
                (None, None) => "unchanged".into(),
            },
        }
    }
}

impl fmt::Display for Step {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Home => write!(f, "home (x 0, y 0)"),
            Self::Move { pose, x_deg, y_deg } => {
                write!(f, "move to {pose} (x {x_deg:.2} deg, y {y_deg:.2} deg)")
            }
            Self::Static {
                pose,
                dwell_s,
                accel_range_g,
            } => {
                write!(f, "static {pose} for {dwell_s} s")?;
                if let Some(r) = accel_range_g {
                    write!(f, " at {r} g")?;
                }
                Ok(())
            }
            Self::Spin {
                pose,
                rate_dps,
                dwell_s,
                gyro_range_dps,
            } => {
                write!(f, "spin {pose} at {rate_dps:+.1} deg/s for {dwell_s} s")?;
                if let Some(r) = gyro_range_dps {
                    write!(f, " at {r} deg/s range")?;
                }
                Ok(())
            }
            Self::Chamber {
                set_c,
                band_c,
                stable_s,
                ..
            } => write!(
                f,
                "chamber to {set_c} deg C, wait until settled ({band_c} deg C over {stable_s} s)"
            ),
            Self::ZRate(z) => write!(
                f,
                "measure z counts/deg ({} x moves of +-{} deg, {} z moves of {} turns at {} deg/s)",
                z.x_moves, z.x_span_deg, z.z_moves, z.z_turns, z.z_rate_dps
            ),
            Self::Range { .. } => write!(f, "set ranges {}", self.name()),
        }
    }
}

fn invalid(plan: &Plan, message: impl std::fmt::Display) -> Error {
    Error::Plan {
        plan: plan.name.clone(),
        problem: message.to_string(),
    }
}

/// `Err(Limit)` naming `axis` when `v` is outside `[lo, hi]` (1e-9 deg of slack).
fn within(axis: impl FnOnce() -> String, v: f64, (lo, hi): (f64, f64)) -> Result<()> {
    if v >= lo - 1e-9 && v <= hi + 1e-9 {
        return Ok(());
    }
    Err(Error::Limit {
        axis: axis(),
        target_deg: v,
        min_deg: lo,
        max_deg: hi,
    })
}

/// The X and Y limits of `rig`, degrees (defaults where the rig file states none).
fn xy_limits(rig: &RigConfig) -> ((f64, f64), (f64, f64)) {
    (
        rig.limits_deg("x").unwrap_or((-90.0, 90.0)),
        rig.limits_deg("y").unwrap_or((-90.0, 180.0)),
    )
}

/// The largest Z rate a plan may ask for, deg/s.
fn max_z_rate_dps(rig: &RigConfig) -> f64 {
    rig.axes
        .z
        .max_rate_dps
        .unwrap_or_else(|| rig.axes.z.sp_rate_dps())
}

/// Gimbal angles of a pose on this rig (limits checked).
pub fn pose_angles(plan: &Plan, pose: &PoseSpec, rig: &RigConfig) -> Result<(f64, f64)> {
    let (xl, yl) = xy_limits(rig);
    let up = match (&pose.up, pose.up_vector, pose.x_deg, pose.y_deg) {
        (Some(s), _, _, _) => Some(
            signed_axis(s).map_err(|m| invalid(plan, format!("pose {}: up: {m}", pose.name)))?,
        ),
        (None, Some(v), _, _) => Some(v),
        (None, None, Some(x), Some(y)) => {
            for (axis, v, l) in [("x", x, xl), ("y", y, yl)] {
                within(
                    || format!("{axis} (plan {}, pose {})", plan.name, pose.name),
                    v,
                    l,
                )?;
            }
            return Ok((x, y));
        }
        _ => None,
    };
    let up = up.ok_or_else(|| {
        invalid(
            plan,
            format!("pose {}: no angles and no up axis", pose.name),
        )
    })?;
    angles_for_up(&rig.chain.order, up, xl, yl).ok_or_else(|| {
        invalid(
            plan,
            format!(
                "pose {}: no gimbal angles within x {xl:?} and y {yl:?} put {up:?} up",
                pose.name
            ),
        )
    })
}

fn spin_rates(
    plan: &Plan,
    spin: &SpinSpec,
    range: Option<u16>,
    rig: &RigConfig,
) -> Result<Vec<f64>> {
    let rate = match (spin.rate_dps, spin.rate_fraction) {
        (Some(r), _) => r,
        (None, Some(f)) => {
            let range = match range {
                Some(r) => f64::from(r),
                None => rig
                    .imu_specs
                    .iter()
                    .map(|s| f64::from(s.gyro_range_dps))
                    .reduce(f64::min)
                    .ok_or_else(|| {
                        invalid(plan, "rate_fraction needs a gyro range: the rig has no IMUs and the plan lists no gyro_ranges_dps")
                    })?,
            };
            f * range
        }
        (None, None) => return Err(invalid(plan, "spin without a rate")),
    };
    let max = max_z_rate_dps(rig);
    within(|| format!("z rate (plan {})", plan.name), rate, (-max, max))?;
    Ok(if spin.both_directions {
        vec![rate, -rate]
    } else {
        vec![rate]
    })
}

/// Refuses a plan range that no IMU of the rig offers (`accel_ranges_g`, `gyro_ranges_dps`):
/// the range change would fail mid-run on every sensor.
fn check_ranges_offered(plan: &Plan, rig: &RigConfig) -> Result<()> {
    type Offered = fn(&crate::config::ImuSpec) -> &[u16];
    let lists: [(&str, &str, &[u16], Offered); 2] = [
        ("accel_ranges_g", "g", &plan.accel_ranges_g, |s| {
            &s.accel_ranges_g
        }),
        ("gyro_ranges_dps", "deg/s", &plan.gyro_ranges_dps, |s| {
            &s.gyro_ranges_dps
        }),
    ];
    for (field, unit, wanted, offered) in lists {
        for r in wanted {
            if !rig.imu_specs.iter().any(|s| offered(s).contains(r)) {
                let have: Vec<String> = rig
                    .imu_specs
                    .iter()
                    .map(|s| format!("{} {:?}", s.id, offered(s)))
                    .collect();
                return Err(invalid(
                    plan,
                    format!(
                        "{field}: no IMU of rig {} offers {r} {unit} (offered: {})",
                        rig.name,
                        if have.is_empty() {
                            "no IMUs".to_owned()
                        } else {
                            have.join(", ")
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Expand `plan` into steps for `rig`: home; for each pose a move, its static windows (one
/// per accelerometer range) and its spins (per gyroscope range, both directions), the whole
/// pose list once per temperature set point after a chamber step when the plan has a
/// `[temperature]` schedule; home at the end. A `[z_rate]` table adds the Z ratio
/// measurement right after the first home, before any spin. Range steps appear only where
/// a range changes. Every target is checked against the rig's limits here, before anything
/// moves.
pub fn expand(plan: &Plan, rig: &RigConfig) -> Result<Vec<Step>> {
    plan.validate().map_err(|m| invalid(plan, m))?;
    check_ranges_offered(plan, rig)?;
    let mut steps = vec![Step::Home];
    if let Some(z) = &plan.z_rate {
        check_z_rate(plan, z, rig)?;
        steps.push(Step::ZRate(z.clone()));
    }
    let mut ranges = RangesNow::default();
    match &plan.temperature {
        None => push_poses(plan, rig, &mut steps, &mut ranges)?,
        Some(t) => {
            for &set_c in &t.set_points_c {
                steps.push(Step::Chamber {
                    set_c,
                    band_c: t.band_c,
                    stable_s: t.stable_s,
                    near_c: t.near_c,
                    timeout_s: t.timeout_s,
                });
                push_poses(plan, rig, &mut steps, &mut ranges)?;
            }
        }
    }
    if plan.home_at_end {
        steps.push(Step::Home);
    }
    Ok(steps)
}

/// The Z ratio step's moves against the rig: X span within the X limits and the
/// inclinometer's range, Y 90 deg within the Y limits, the turn rate within Z's.
fn check_z_rate(plan: &Plan, z: &ZRatePlan, rig: &RigConfig) -> Result<()> {
    let (xl, yl) = xy_limits(rig);
    let label = |axis: &str| format!("{axis} (plan {}, z_rate)", plan.name);
    for (axis, v, l) in [
        ("x", -z.x_span_deg, xl),
        ("x", z.x_span_deg, xl),
        ("y", 90.0, yl),
    ] {
        within(|| label(axis), v, l)?;
    }
    let range = rig.loop_inclinometer().map(|(_, c)| c.range_deg);
    if let Some(r) = range.filter(|r| z.x_span_deg > *r) {
        return Err(invalid(
            plan,
            format!(
                "z_rate.x_span_deg: {} deg is beyond the loop inclinometer's range ({r} deg)",
                z.x_span_deg
            ),
        ));
    }
    let max = max_z_rate_dps(rig);
    within(|| label("z rate"), z.z_rate_dps, (-max, max))
}

/// The ranges in force while steps are appended (`None`: the initial ones).
#[derive(Default)]
struct RangesNow {
    accel: Option<u16>,
    gyro: Option<u16>,
}

/// Append every pose of `plan`: a move, its static windows (one per accelerometer range)
/// and its spins (per gyroscope range, both directions), with range steps where a range
/// changes.
fn push_poses(
    plan: &Plan,
    rig: &RigConfig,
    steps: &mut Vec<Step>,
    now: &mut RangesNow,
) -> Result<()> {
    let accel_list: Vec<Option<u16>> = if plan.accel_ranges_g.is_empty() {
        vec![None]
    } else {
        plan.accel_ranges_g.iter().copied().map(Some).collect()
    };
    let gyro_list: Vec<Option<u16>> = if plan.gyro_ranges_dps.is_empty() {
        vec![None]
    } else {
        plan.gyro_ranges_dps.iter().copied().map(Some).collect()
    };
    for pose in &plan.poses {
        let (x_deg, y_deg) = pose_angles(plan, pose, rig)?;
        steps.push(Step::Move {
            pose: pose.name.clone(),
            x_deg,
            y_deg,
        });
        let dwell = pose.dwell_s.unwrap_or(plan.dwell_s);
        if dwell > 0.0 {
            for &r in &accel_list {
                if r.is_some() && r != now.accel {
                    steps.push(Step::Range {
                        accel_range_g: r,
                        gyro_range_dps: None,
                    });
                    now.accel = r;
                }
                steps.push(Step::Static {
                    pose: pose.name.clone(),
                    dwell_s: dwell,
                    accel_range_g: r,
                });
            }
        }
        let spins = pose.spins.as_ref().unwrap_or(&plan.spins);
        if spins.is_empty() {
            continue;
        }
        for &r in &gyro_list {
            if r.is_some() && r != now.gyro {
                steps.push(Step::Range {
                    accel_range_g: None,
                    gyro_range_dps: r,
                });
                now.gyro = r;
            }
            for spin in spins {
                for rate in spin_rates(plan, spin, r, rig)? {
                    steps.push(Step::Spin {
                        pose: pose.name.clone(),
                        rate_dps: rate,
                        dwell_s: spin.dwell_s,
                        gyro_range_dps: r,
                    });
                }
            }
        }
    }
    Ok(())
}
