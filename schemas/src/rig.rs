//! Nominal gimbal kinematics shared by the recorder and the analyzer: the chain, the fixture's
//! orientation from joint angles, and the references a calibration fit compares against.
//!
//! # Conventions
//! - World frame: z up. Rotations are `a_from_b` matrices (row-major `[[f64; 3]; 3]`), so
//!   `v_a = a_from_b * v_b`.
//! - The chain lists the gimbals from the outermost to the innermost (metadata `imurig.rig`
//!   key `joints`; default `z, x, y`). Each gimbal is named for its rotation axis (`x`, `y` or
//!   `z`) and turns, right-handed, about that coordinate axis of its parent's frame; at zero
//!   angle every frame coincides with the world frame. So for the default chain
//!   `world_from_fixture = Rz(z) * Rx(x) * Ry(y)`, the same product the simulator uses (without
//!   its small axis non-orthogonality and base tilt, which a calibration cannot know).
//! - The IMU's mounting is `sensor_from_fixture` (metadata `imurig.imu.<id>` key `mounting`, 9
//!   numbers row-major), so `sensor_from_world = sensor_from_fixture * world_from_fixture^T`.
//!
//! # References
//! - Static window: the specific force `sensor_from_world * (0, 0, +g_local)`.
//! - Spin window: `sensor_from_world * (rate * z_axis_world + earth_rate)`, where
//!   `z_axis_world` is the `z` gimbal's axis in the world frame (world z when it is the outer
//!   gimbal) and `rate` is signed (right-handed about that axis).
//! - Earth rate: only its vertical part, `7.292115e-5 * sin(latitude)` rad/s along world z,
//!   is known. The horizontal part (`7.292115e-5 * cos(latitude)`, about 5.2e-5 rad/s at 45 deg)
//!   points north, and the rig's heading is not recorded, so it is left out of the reference:
//!   it is an error of up to that size in every gyroscope reference (static and spin), which
//!   the analyzer adds to its error budget (see `imurig-analyze`).
//!
//! # Example
//! ```
//! use imurig_schemas::rig::{GimbalChain, IDENTITY, sensor_from_world, static_reference};
//!
//! let chain = GimbalChain::nominal(); // z, x, y
//! // X at +90 deg: gravity, seen by a sensor mounted square on the fixture, moves to +y.
//! let wff = chain.world_from_fixture(&[("z", 0.0), ("x", 90f64.to_radians()), ("y", 0.0)])?;
//! let sfw = sensor_from_world(&IDENTITY, &wff);
//! let f = static_reference(&sfw, 9.81);
//! assert!((f[1] - 9.81).abs() < 1e-12 && f[2].abs() < 1e-12);
//! # Ok::<(), imurig_schemas::rig::RigError>(())
//! ```

use crate::metadata::{ImuRecord, RigRecord};

/// A 3x3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// The identity matrix.
pub const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Earth rotation rate, rad/s.
pub const EARTH_RATE_RADPS: f64 = 7.292_115e-5;

/// The default chain, outermost first.
pub const DEFAULT_CHAIN: [&str; 3] = ["z", "x", "y"];

/// Why a chain or a set of joint angles cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// A gimbal name that is not one of `x`, `y`, `z`.
    #[error("gimbal chain: expected joint names x, y or z, got {0:?}")]
    UnknownAxis(String),
    /// A joint named twice in the chain.
    #[error("gimbal chain: joint {0:?} appears twice")]
    DuplicateJoint(String),
    /// Angles given for a joint that is not in the chain.
    #[error("joint angles: expected only joints of the chain {chain:?}, got {joint:?}")]
    NotInChain {
        /// The chain.
        chain: Vec<String>,
        /// The unexpected joint.
        joint: String,
    },
    /// No angle for a joint of the chain.
    #[error("joint angles: expected an angle for joint {0:?}, got none")]
    MissingAngle(String),
    /// A non-finite angle.
    #[error("joint angles: expected a finite angle for joint {joint:?}, got {value}")]
    NotFinite {
        /// The joint.
        joint: String,
        /// The value.
        value: f64,
    },
}

/// A coordinate axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl Axis {
    /// From a gimbal name (`x`, `y`, `z`, any case).
    pub fn from_name(name: &str) -> Result<Self, RigError> {
        match name.trim().to_ascii_lowercase().as_str() {
            "x" => Ok(Self::X),
            "y" => Ok(Self::Y),
            "z" => Ok(Self::Z),
            _ => Err(RigError::UnknownAxis(name.to_owned())),
        }
    }

    /// The unit vector.
    pub fn unit(self) -> [f64; 3] {
        match self {
            Self::X => [1.0, 0.0, 0.0],
            Self::Y => [0.0, 1.0, 0.0],
            Self::Z => [0.0, 0.0, 1.0],
        }
    }
}

/// Right-handed rotation by `angle_rad` about a coordinate axis.
pub fn axis_rotation(axis: Axis, angle_rad: f64) -> Mat3 {
    let (s, c) = angle_rad.sin_cos();
    match axis {
        Axis::X => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        Axis::Y => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        Axis::Z => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// `a * b`.
pub fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

/// `a^T`.
pub fn transpose(a: &Mat3) -> Mat3 {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[j][i];
        }
    }
    out
}

/// `a * v`.
pub fn mat_vec(a: &Mat3, v: &[f64; 3]) -> [f64; 3] {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

/// `a . b`.
pub fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a x b`.
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The nominal chain product: `R_j0(a0) * R_j1(a1) * ...` for joints `(axis, angle_rad)`
/// given outermost first (the identity for none). [`GimbalChain::world_from_fixture`] and
/// the recorder's planner both evaluate the chain with this function.
pub fn chain_product<I: IntoIterator<Item = (Axis, f64)>>(joints: I) -> Mat3 {
    let mut r = IDENTITY;
    for (axis, angle) in joints {
        r = mat_mul(&r, &axis_rotation(axis, angle));
    }
    r
}

/// Two-axis inclinometer angles (degrees) of a device whose up direction is `up` (unit
/// vector) in its own frame: `X = asin(up_y)` (roll), `Y = asin(-up_x)` (pitch), so a
/// right-handed tilt about the device x axis reads +X. `None` for an axis the device cannot
/// read: beyond `range_deg`, or upside down (`up_z <= 0`).
pub fn inclinometer_angles_deg(up: &[f64; 3], range_deg: f64) -> [Option<f64>; 2] {
    let read = |s: f64| {
        let a = s.clamp(-1.0, 1.0).asin().to_degrees();
        (up[2] > 0.0 && a.abs() <= range_deg).then_some(a)
    };
    [read(up[1]), read(-up[0])]
}

/// The 9 row-major numbers of a metadata `mounting` as a matrix.
pub fn mat_from_row_major(m: &[f64; 9]) -> Mat3 {
    [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
}

/// `sensor_from_fixture` of an IMU record.
pub fn mounting(imu: &ImuRecord) -> Mat3 {
    mat_from_row_major(&imu.mounting)
}

/// The nominal gimbal chain, outermost first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GimbalChain {
    joints: Vec<(String, Axis)>,
}

impl Default for GimbalChain {
    fn default() -> Self {
        Self::nominal()
    }
}

impl GimbalChain {
    /// The default chain `z, x, y`.
    pub fn nominal() -> Self {
        Self {
            joints: vec![
                ("z".to_owned(), Axis::Z),
                ("x".to_owned(), Axis::X),
                ("y".to_owned(), Axis::Y),
            ],
        }
    }

    /// A chain from joint names, outermost first; each name must be `x`, `y` or `z`.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, RigError> {
        let mut joints: Vec<(String, Axis)> = Vec::with_capacity(names.len());
        for n in names {
            let n = n.as_ref().trim();
            let axis = Axis::from_name(n)?;
            if joints.iter().any(|(_, a)| *a == axis) {
                return Err(RigError::DuplicateJoint(n.to_owned()));
            }
            joints.push((n.to_owned(), axis));
        }
        Ok(Self { joints })
    }

    /// The chain of a rig record (`joints`); the default chain when the list is empty.
    pub fn from_rig(rig: &RigRecord) -> Result<Self, RigError> {
        if rig.joints.is_empty() {
            Ok(Self::nominal())
        } else {
            Self::from_names(&rig.joints)
        }
    }

    /// Joint names, outermost first.
    pub fn names(&self) -> Vec<&str> {
        self.joints.iter().map(|(n, _)| n.as_str()).collect()
    }

    fn angles_in_order(&self, angles: &[(&str, f64)]) -> Result<Vec<f64>, RigError> {
        for (name, _) in angles {
            if !self
                .joints
                .iter()
                .any(|(n, _)| n.eq_ignore_ascii_case(name))
            {
                return Err(RigError::NotInChain {
                    chain: self.joints.iter().map(|(n, _)| n.clone()).collect(),
                    joint: (*name).to_owned(),
                });
            }
        }
        self.joints
            .iter()
            .map(|(n, _)| {
                let v = angles
                    .iter()
                    .find(|(a, _)| a.eq_ignore_ascii_case(n))
                    .map(|&(_, v)| v)
                    .ok_or_else(|| RigError::MissingAngle(n.clone()))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(RigError::NotFinite {
                        joint: n.clone(),
                        value: v,
                    })
                }
            })
            .collect()
    }

    /// `world_from_fixture` for the given joint angles (rad). Every joint of the chain needs an
    /// angle; names outside the chain are an error (nothing is guessed).
    pub fn world_from_fixture(&self, angles: &[(&str, f64)]) -> Result<Mat3, RigError> {
        let a = self.angles_in_order(angles)?;
        Ok(chain_product(
            self.joints.iter().map(|(_, axis)| *axis).zip(a),
        ))
    }

    /// The `z` gimbal's rotation axis in the world frame at these angles (the joints outside it
    /// turn it; world z when `z` is the outermost gimbal). `None` if the chain has no `z`.
    pub fn spin_axis_world(&self, angles: &[(&str, f64)]) -> Result<Option<[f64; 3]>, RigError> {
        let a = self.angles_in_order(angles)?;
        let mut r = IDENTITY;
        for ((_, axis), angle) in self.joints.iter().zip(a) {
            if *axis == Axis::Z {
                return Ok(Some(mat_vec(&r, &Axis::Z.unit())));
            }
            r = mat_mul(&r, &axis_rotation(*axis, angle));
        }
        Ok(None)
    }
}

/// `sensor_from_world = sensor_from_fixture * world_from_fixture^T`.
pub fn sensor_from_world(sensor_from_fixture: &Mat3, world_from_fixture: &Mat3) -> Mat3 {
    mat_mul(sensor_from_fixture, &transpose(world_from_fixture))
}

/// Vertical (world z) component of the Earth rate at `latitude_deg`, rad/s.
pub fn earth_rate_vertical_radps(latitude_deg: f64) -> f64 {
    EARTH_RATE_RADPS * latitude_deg.to_radians().sin()
}

/// Horizontal magnitude of the Earth rate at `latitude_deg`, rad/s: the part the references
/// leave out because the rig's heading is unknown.
pub fn earth_rate_horizontal_radps(latitude_deg: f64) -> f64 {
    EARTH_RATE_RADPS * latitude_deg.to_radians().cos().abs()
}

/// Static reference: the specific force `sensor_from_world * (0, 0, +g)`, m/s^2.
pub fn static_reference(sensor_from_world: &Mat3, gravity_mps2: f64) -> [f64; 3] {
    mat_vec(sensor_from_world, &[0.0, 0.0, gravity_mps2])
}

/// Gyro reference of a static window: the vertical Earth rate in the sensor frame, rad/s.
pub fn static_rate_reference(sensor_from_world: &Mat3, latitude_deg: f64) -> [f64; 3] {
    mat_vec(
        sensor_from_world,
        &[0.0, 0.0, earth_rate_vertical_radps(latitude_deg)],
    )
}

/// Spin reference: `sensor_from_world * (rate * z_axis_world + earth_rate_vertical)`, rad/s.
pub fn spin_reference(
    sensor_from_world: &Mat3,
    rate_radps: f64,
    z_axis_world: &[f64; 3],
    latitude_deg: f64,
) -> [f64; 3] {
    let e = earth_rate_vertical_radps(latitude_deg);
    let w = [
        rate_radps * z_axis_world[0],
        rate_radps * z_axis_world[1],
        rate_radps * z_axis_world[2] + e,
    ];
    mat_vec(sensor_from_world, &w)
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    fn deg(d: f64) -> f64 {
        d.to_radians()
    }

    fn reference(z: f64, x: f64, y: f64) -> [f64; 3] {
        let c = GimbalChain::nominal();
        let wff = c
            .world_from_fixture(&[("z", deg(z)), ("x", deg(x)), ("y", deg(y))])
            .unwrap();
        static_reference(&sensor_from_world(&IDENTITY, &wff), G)
    }

    #[test]
    fn home_sees_plus_g_on_z() {
        assert!(close(reference(0.0, 0.0, 0.0), [0.0, 0.0, G]));
        // Z alone never moves gravity.
        assert!(close(reference(123.0, 0.0, 0.0), [0.0, 0.0, G]));
    }

    #[test]
    fn x_and_y_tilts_follow_the_simulator_convention() {
        // world_from_fork = Rx(90): sensor_from_world = Rx(-90), (0,0,g) -> (0, +g, 0).
        assert!(close(reference(0.0, 90.0, 0.0), [0.0, G, 0.0]));
        assert!(close(reference(0.0, -90.0, 0.0), [0.0, -G, 0.0]));
        // Ry(90)^T (0,0,g) = (-g, 0, 0).
        assert!(close(reference(0.0, 0.0, 90.0), [-G, 0.0, 0.0]));
        assert!(close(reference(0.0, 0.0, 180.0), [0.0, 0.0, -G]));
        // Inner y after outer x: Ry(-90) Rx(-90) (0,0,g) = Ry(-90) (0,g,0) = (0,g,0).
        assert!(close(reference(0.0, 90.0, 90.0), [0.0, G, 0.0]));
        let r = reference(0.0, 45.0, 0.0);
        assert!((r[1] - G / 2f64.sqrt()).abs() < 1e-12 && (r[2] - G / 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn mounting_rotates_the_reference_into_the_sensor() {
        // Sensor x along fixture z: sensor_from_fixture maps fixture z to sensor x.
        let m = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];
        let sfw = sensor_from_world(&m, &IDENTITY);
        assert!(close(static_reference(&sfw, G), [G, 0.0, 0.0]));
        let mut rec9 = [0.0; 9];
        for i in 0..9 {
            rec9[i] = m[i / 3][i % 3];
        }
        assert_eq!(mat_from_row_major(&rec9), m);
    }

    #[test]
    fn spin_reference_includes_the_vertical_earth_rate() {
        let c = GimbalChain::nominal();
        let angles = [("z", 0.3), ("x", deg(90.0)), ("y", 0.0)];
        let axis = c.spin_axis_world(&angles).unwrap().unwrap();
        assert!(close(axis, [0.0, 0.0, 1.0]));
        let wff = c.world_from_fixture(&angles).unwrap();
        let sfw = sensor_from_world(&IDENTITY, &wff);
        let w = spin_reference(&sfw, 2.0, &axis, 90.0);
        // At the pole the Earth rate is all vertical; with X at 90 deg the world z shows on
        // sensor +y (as gravity does).
        assert!(close(w, [0.0, 2.0 + EARTH_RATE_RADPS, 0.0]));
        assert!(earth_rate_horizontal_radps(90.0) < 1e-20);
        assert!((earth_rate_vertical_radps(30.0) - EARTH_RATE_RADPS / 2.0).abs() < 1e-15);
        // An inner z gimbal is turned by the outer ones.
        let c2 = GimbalChain::from_names(&["x", "z"]).unwrap();
        let a2 = c2
            .spin_axis_world(&[("x", deg(90.0)), ("z", 0.0)])
            .unwrap()
            .unwrap();
        assert!(close(a2, [0.0, -1.0, 0.0]));
    }

    #[test]
    fn bad_chains_and_angles_are_errors() {
        assert_eq!(
            GimbalChain::from_names(&["z", "q"]),
            Err(RigError::UnknownAxis("q".into()))
        );
        assert!(matches!(
            GimbalChain::from_names(&["z", "Z"]),
            Err(RigError::DuplicateJoint(_))
        ));
        let c = GimbalChain::nominal();
        assert_eq!(
            c.world_from_fixture(&[("z", 0.0), ("x", 0.0)]),
            Err(RigError::MissingAngle("y".into()))
        );
        assert!(matches!(
            c.world_from_fixture(&[("z", 0.0), ("x", 0.0), ("y", 0.0), ("w", 1.0)]),
            Err(RigError::NotInChain { .. })
        ));
        assert!(matches!(
            c.world_from_fixture(&[("z", 0.0), ("x", f64::NAN), ("y", 0.0)]),
            Err(RigError::NotFinite { .. })
        ));
        let rig = RigRecord {
            name: "r".into(),
            joints: vec![],
            config_toml: String::new(),
        };
        assert_eq!(GimbalChain::from_rig(&rig).unwrap(), GimbalChain::nominal());
    }
}
