//! Kinematics of the 3-gimbal chain: world (z up, x east, y north) <- base (tilted, wobbles
//! while Z spins) <- Z (outer, velocity axis) <- X <- Y (inner; carries the fork and the
//! fixture). Axis directions include the rig's small non-orthogonality.

use nalgebra::{Rotation3, Unit, Vector3};

use super::rig_config::SimRigConfig;

/// Earth rotation rate, rad/s (the one constant of [`imurig_schemas::rig`]).
pub use imurig_schemas::rig::EARTH_RATE_RADPS;

/// Joint angles (rad) and rates (rad/s) of the chain, output side.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointState {
    /// Angles x, y, z, rad.
    pub angle_rad: [f64; 3],
    /// Rates x, y, z, rad/s.
    pub rate_radps: [f64; 3],
    /// Angular acceleration of Z, rad/s^2.
    pub z_accel_radps2: f64,
}

/// The fixed geometry of the rig.
#[derive(Debug, Clone)]
pub struct GimbalChain {
    world_from_base_level: Rotation3<f64>,
    z_axis: Unit<Vector3<f64>>,
    x_axis: Unit<Vector3<f64>>,
    y_axis: Unit<Vector3<f64>>,
    wobble_rad_at_250: f64,
    wobble_axis_rad: f64,
    gravity_mps2: f64,
    earth_rate_world: Vector3<f64>,
}

fn tilted(nominal: Vector3<f64>, toward: Vector3<f64>, deg: f64) -> Unit<Vector3<f64>> {
    let a = deg.to_radians();
    Unit::new_normalize(nominal * a.cos() + toward * a.sin())
}

impl GimbalChain {
    /// Geometry from the rig configuration.
    pub fn new(cfg: &SimRigConfig) -> Self {
        let [tx, ty] = cfg.base_tilt_deg;
        let world_from_base_level = Rotation3::from_axis_angle(&Vector3::x_axis(), tx.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), ty.to_radians());
        let lat = cfg.latitude_deg.to_radians();
        Self {
            world_from_base_level,
            z_axis: tilted(Vector3::z(), Vector3::y(), cfg.z.non_orthogonality_deg),
            x_axis: tilted(Vector3::x(), Vector3::z(), cfg.x.non_orthogonality_deg),
            y_axis: tilted(Vector3::y(), Vector3::x(), cfg.y.non_orthogonality_deg),
            wobble_rad_at_250: cfg.wobble_deg_at_250dps.to_radians(),
            wobble_axis_rad: cfg.wobble_axis_deg.to_radians(),
            gravity_mps2: cfg.gravity_mps2,
            earth_rate_world: Vector3::new(0.0, lat.cos(), lat.sin()) * EARTH_RATE_RADPS,
        }
    }

    /// Axis directions (z in base, x in Z frame, y in X frame), unit vectors.
    pub fn axes(&self) -> [[f64; 3]; 3] {
        let v = |u: &Unit<Vector3<f64>>| [u.x, u.y, u.z];
        [v(&self.x_axis), v(&self.y_axis), v(&self.z_axis)]
    }

    /// Earth rotation in the world frame, rad/s.
    pub fn earth_rate_world(&self) -> Vector3<f64> {
        self.earth_rate_world
    }

    /// Local gravity, m/s^2.
    pub fn gravity_mps2(&self) -> f64 {
        self.gravity_mps2
    }

    /// `world_from_base`, including the wobble excited by the Z rate.
    pub fn world_from_base(&self, j: &JointState) -> Rotation3<f64> {
        let rate_ratio = j.rate_radps[2] / 250f64.to_radians();
        let amp = self.wobble_rad_at_250 * rate_ratio * rate_ratio;
        if amp == 0.0 {
            return self.world_from_base_level;
        }
        let th = j.angle_rad[2] + self.wobble_axis_rad;
        let axis = Unit::new_normalize(Vector3::new(th.cos(), th.sin(), 0.0));
        self.world_from_base_level * Rotation3::from_axis_angle(&axis, amp)
    }

    /// `world_from_fork`: orientation of the inner gimbal (fork, fixture).
    pub fn world_from_fork(&self, j: &JointState) -> Rotation3<f64> {
        let [x, y, z] = j.angle_rad;
        self.world_from_base(j)
            * Rotation3::from_axis_angle(&self.z_axis, z)
            * Rotation3::from_axis_angle(&self.x_axis, x)
            * Rotation3::from_axis_angle(&self.y_axis, y)
    }

    /// Angular velocity of the fork in the world frame (without Earth rotation), rad/s.
    pub fn fork_rate_world(&self, j: &JointState) -> Vector3<f64> {
        let [x, _, z] = j.angle_rad;
        let [xd, yd, zd] = j.rate_radps;
        let base_from_z = Rotation3::from_axis_angle(&self.z_axis, z);
        let z_from_x = Rotation3::from_axis_angle(&self.x_axis, x);
        let in_base = self.z_axis.into_inner() * zd
            + base_from_z
                * (self.x_axis.into_inner() * xd + z_from_x * (self.y_axis.into_inner() * yd));
        self.world_from_base(j) * in_base
    }

    /// Specific force at a point `lever_fork_m` (fork frame) in the world frame, m/s^2:
    /// gravity reaction plus centripetal and tangential acceleration.
    pub fn specific_force_world(
        &self,
        j: &JointState,
        world_from_fork: &Rotation3<f64>,
        omega_world: &Vector3<f64>,
        lever_fork_m: &Vector3<f64>,
    ) -> Vector3<f64> {
        let zw = self.world_from_base(j) * self.z_axis.into_inner();
        let alpha = zw * j.z_accel_radps2;
        self.specific_force_at(world_from_fork, omega_world, &alpha, lever_fork_m)
    }

    /// Specific force (world frame) at `lever_fork_m` given the fork orientation, angular
    /// velocity and angular acceleration (world frame).
    pub fn specific_force_at(
        &self,
        world_from_fork: &Rotation3<f64>,
        omega_world: &Vector3<f64>,
        alpha_world: &Vector3<f64>,
        lever_fork_m: &Vector3<f64>,
    ) -> Vector3<f64> {
        let p = world_from_fork * lever_fork_m;
        let accel = omega_world.cross(&omega_world.cross(&p)) + alpha_world.cross(&p);
        accel + Vector3::new(0.0, 0.0, self.gravity_mps2)
    }

    /// Everything the sensors need about the chain at one joint state, computed once.
    pub fn kinematics(&self, j: &JointState) -> Kinematics {
        let [x, y, z] = j.angle_rad;
        let [xd, yd, zd] = j.rate_radps;
        let world_from_base = self.world_from_base(j);
        let base_from_z = Rotation3::from_axis_angle(&self.z_axis, z);
        let z_from_x = Rotation3::from_axis_angle(&self.x_axis, x);
        let x_from_fork = Rotation3::from_axis_angle(&self.y_axis, y);
        let base_from_x = base_from_z * z_from_x;
        let in_base = self.z_axis.into_inner() * zd
            + base_from_z
                * (self.x_axis.into_inner() * xd + z_from_x * (self.y_axis.into_inner() * yd));
        let z_world = world_from_base * self.z_axis.into_inner();
        Kinematics {
            world_from_base,
            world_from_fork: world_from_base * base_from_x * x_from_fork,
            omega_world: world_from_base * in_base,
            alpha_world: z_world * j.z_accel_radps2,
        }
    }
}

/// The chain evaluated at one joint state.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// `world_from_base` (with wobble).
    pub world_from_base: Rotation3<f64>,
    /// `world_from_fork`.
    pub world_from_fork: Rotation3<f64>,
    /// Angular velocity of the fork, world frame, rad/s (without Earth rotation).
    pub omega_world: Vector3<f64>,
    /// Angular acceleration of the fork (Z only), world frame, rad/s^2.
    pub alpha_world: Vector3<f64>,
}

/// Rotation from roll, pitch, yaw in degrees (R = Rz(yaw) * Ry(pitch) * Rx(roll)).
pub fn rotation_from_rpy_deg(rpy: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_euler_angles(
        rpy[0].to_radians(),
        rpy[1].to_radians(),
        rpy[2].to_radians(),
    )
}

/// Two-axis inclinometer angles (deg) of a frame whose up direction is `up` in its own
/// coordinates: `X = asin(up_y)` (roll), `Y = asin(-up_x)` (pitch). None for an axis that the
/// device cannot read (beyond `range_deg`, or upside down). The nominal reading model of
/// [`imurig_schemas::rig::inclinometer_angles_deg`], which the planner predicts with too.
pub fn inclinometer_angles_deg(up: &Vector3<f64>, range_deg: f64) -> [Option<f64>; 2] {
    imurig_schemas::rig::inclinometer_angles_deg(&[up.x, up.y, up.z], range_deg)
}

#[cfg(test)]
mod tests {
    use super::super::rig_config::AxisConfig as AxisConfigT;
    use super::*;

    fn ideal() -> GimbalChain {
        let d = SimRigConfig::default();
        let c = SimRigConfig {
            base_tilt_deg: [0.0, 0.0],
            x: AxisConfigT {
                non_orthogonality_deg: 0.0,
                ..d.x.clone()
            },
            y: AxisConfigT {
                non_orthogonality_deg: 0.0,
                ..d.y.clone()
            },
            wobble_deg_at_250dps: 0.0,
            ..d
        };
        GimbalChain::new(&c)
    }

    #[test]
    fn home_pose_is_identity_and_x90_turns_up_to_minus_y() {
        let g = ideal();
        let j = JointState::default();
        assert!((g.world_from_fork(&j).matrix() - nalgebra::Matrix3::identity()).norm() < 1e-12);
        let j = JointState {
            angle_rad: [90f64.to_radians(), 0.0, 0.0],
            ..JointState::default()
        };
        let up_in_fork = g.world_from_fork(&j).inverse() * Vector3::z();
        assert!(
            (up_in_fork - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-12,
            "{up_in_fork}"
        );
        let j = JointState {
            angle_rad: [0.0, 180f64.to_radians(), 0.0],
            ..JointState::default()
        };
        let up_in_fork = g.world_from_fork(&j).inverse() * Vector3::z();
        assert!((up_in_fork + Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn spinning_gives_centripetal_w2r() {
        let g = ideal();
        let w = 250f64.to_radians();
        let j = JointState {
            rate_radps: [0.0, 0.0, w],
            ..JointState::default()
        };
        let r = g.world_from_fork(&j);
        let om = g.fork_rate_world(&j);
        let f = g.specific_force_world(&j, &r, &om, &Vector3::new(0.02, 0.0, 0.0));
        assert!((f.x + w * w * 0.02).abs() < 1e-9, "{f}");
        assert!((f.z - 9.8036).abs() < 1e-12);
        assert!((w * w * 0.02 / 9.80665 - 0.0389).abs() < 1e-3);
    }

    #[test]
    fn inclinometer_reads_roll_and_overflows() {
        let a = 30f64.to_radians();
        let up = Vector3::new(0.0, a.sin(), a.cos());
        let [x, y] = inclinometer_angles_deg(&up, 70.0);
        assert!((x.unwrap() - 30.0).abs() < 1e-9);
        assert!(y.unwrap().abs() < 1e-9);
        let a = 80f64.to_radians();
        let up = Vector3::new(0.0, a.sin(), a.cos());
        assert_eq!(inclinometer_angles_deg(&up, 70.0)[0], None);
    }
}
