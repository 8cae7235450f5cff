//! The rig references of a marker window, from `imurig_schemas::rig`: gravity (static) and
//! rate (spin, static) in the sensor frame, from the pose's encoder angles, the sensor's
//! mounting, local g and latitude.

use imurig_schemas::rig::{self, GimbalChain};
use imurig_schemas::{ImuRecord, SiteRecord};

use crate::replay::geometry::{GeometryColumns, Reference, geometry_columns};
use crate::replay::types::PoseInfo;
use imurig_core::segment::WindowKind;

/// References of one window, or why there are none.
#[derive(Debug, Clone, PartialEq)]
pub struct References {
    /// Specific force, m/s^2 (static windows only).
    pub accel: Option<[f64; 3]>,
    /// Rate, rad/s.
    pub gyro: Option<[f64; 3]>,
    /// Spin windows: how the rate reference moves with a tilt of the spin axis, rad/s per
    /// rad: column `k` is `rate * sensor_from_world * e_k` for the two world directions
    /// `e_1`, `e_2` perpendicular to the nominal axis (`e_1` from world x, `e_2 = axis x e_1`).
    pub gyro_tilt: Option<[[f64; 3]; 2]>,
    /// Spin windows: the part of the rate reference the Z rate sets,
    /// `rate * sensor_from_world * axis`, rad/s (the Earth rate is not in it).
    pub gyro_rate_part: Option<[f64; 3]>,
    /// Spin windows: how the rate reference moves with the base wobble, rad/s per rad of
    /// wobble at 250 deg/s: column `k` is `rate (rate / 250 deg/s)^2 sensor_from_table e_k`
    /// for the table's horizontal axes `e_1`, `e_2` (a base rocking by `A` about an axis
    /// turning with the table adds the rate `A rate` across the spin axis, fixed in the table
    /// frame; the simulator's wobble grows as the rate squared).
    pub gyro_wobble: Option<[[f64; 3]; 2]>,
    /// Static windows: the sensor-frame directions of world x and y (the columns of
    /// `sensor_from_world`): the horizontal Earth rate the reference leaves out (the heading
    /// is unknown) is one world vector, seen through them.
    pub gyro_earth: Option<[[f64; 3]; 2]>,
    /// How the accelerometer reference moves with the rig's geometry errors
    /// ([`crate::replay::geometry`]); `None` for a chain other than the nominal `z, x, y`.
    pub accel_geometry: Option<GeometryColumns>,
    /// The same for the gyroscope reference.
    pub gyro_geometry: Option<GeometryColumns>,
    /// The sensor's nominal mounting, `sensor_from_fixture` (row-major): how a rotation of
    /// the fixture (a pose's pointing error, shared by every IMU on it) turns this sensor's
    /// reference.
    pub sensor_from_fixture: Option<[[f64; 3]; 3]>,
    /// Why one is missing.
    pub note: Option<String>,
}

impl References {
    /// No reference, for the reason `note`.
    pub(crate) fn none(note: impl Into<String>) -> Self {
        Self {
            accel: None,
            gyro: None,
            gyro_tilt: None,
            gyro_rate_part: None,
            gyro_wobble: None,
            gyro_earth: None,
            accel_geometry: None,
            gyro_geometry: None,
            sensor_from_fixture: None,
            note: Some(note.into()),
        }
    }
}

/// Computes the references of a window of `kind` at `pose` spinning at `rate_radps`.
pub fn references(
    kind: WindowKind,
    pose: Option<&PoseInfo>,
    rate_radps: f64,
    chain: Option<&GimbalChain>,
    site: Option<&SiteRecord>,
    imu: Option<&ImuRecord>,
) -> References {
    let Some(pose) = pose else {
        return References::none("no POSE_REACHED event before the window");
    };
    let Some(site) = site else {
        return References::none("no imurig.site record (local g, latitude)");
    };
    let Some(imu) = imu else {
        return References::none("no imurig.imu record for the sensor (mounting)");
    };
    let Some(chain) = chain else {
        return References::none("the imurig.rig joints do not form a gimbal chain");
    };
    if pose.joint_names.len() != pose.encoder_angles_rad.len() {
        return References::none(format!(
            "POSE_REACHED has {} joint names but {} encoder angles",
            pose.joint_names.len(),
            pose.encoder_angles_rad.len()
        ));
    }
    let angles: Vec<(&str, f64)> = pose
        .joint_names
        .iter()
        .map(String::as_str)
        .zip(pose.encoder_angles_rad.iter().copied())
        .collect();
    let wff = match chain.world_from_fixture(&angles) {
        Ok(m) => m,
        Err(e) => return References::none(e.to_string()),
    };
    let mounting = rig::mounting(imu);
    let sfw = rig::sensor_from_world(&mounting, &wff);
    let columns = |what: Reference| {
        nominal_angles(chain, &angles).map(|a| {
            let m = nalgebra::Matrix3::from_fn(|i, j| mounting[i][j]);
            geometry_columns(&m, a, what)
        })
    };
    match kind {
        WindowKind::Static => References {
            accel: Some(rig::static_reference(&sfw, site.gravity_mps2)),
            gyro: Some(rig::static_rate_reference(&sfw, site.latitude_deg)),
            gyro_tilt: None,
            gyro_rate_part: None,
            gyro_wobble: None,
            gyro_earth: Some([0, 1].map(|k| [sfw[0][k], sfw[1][k], sfw[2][k]])),
            accel_geometry: columns(Reference::Gravity(site.gravity_mps2)),
            gyro_geometry: columns(Reference::EarthRate(site.latitude_deg)),
            sensor_from_fixture: Some(mounting),
            note: None,
        },
        WindowKind::Spin => {
            let axis = match chain.spin_axis_world(&angles) {
                Ok(Some(a)) => a,
                Ok(None) => return References::none("the gimbal chain has no z joint to spin"),
                Err(e) => return References::none(e.to_string()),
            };
            References {
                accel: None,
                gyro: Some(rig::spin_reference(
                    &sfw,
                    rate_radps,
                    &axis,
                    site.latitude_deg,
                )),
                gyro_tilt: Some(tilt_jacobian(&sfw, &axis, rate_radps)),
                gyro_rate_part: Some(rig::mat_vec(&sfw, &axis).map(|v| v * rate_radps)),
                gyro_wobble: wobble_columns(chain, &angles, &mounting, rate_radps),
                gyro_earth: None,
                accel_geometry: None,
                gyro_geometry: columns(Reference::Spin(rate_radps, site.latitude_deg)),
                sensor_from_fixture: Some(mounting),
                note: None,
            }
        }
    }
}

/// [`References::gyro_wobble`]: the table's frame is the world's with the Z angle at 0.
fn wobble_columns(
    chain: &GimbalChain,
    angles: &[(&str, f64)],
    mounting: &rig::Mat3,
    rate_radps: f64,
) -> Option<[[f64; 3]; 2]> {
    let at_zero: Vec<(&str, f64)> = angles
        .iter()
        .map(|&(n, a)| (n, if n == "z" { 0.0 } else { a }))
        .collect();
    let table_from_fixture = chain.world_from_fixture(&at_zero).ok()?;
    let sft = rig::sensor_from_world(mounting, &table_from_fixture);
    let c = rate_radps * (rate_radps / 250f64.to_radians()).powi(2);
    Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].map(|e| rig::mat_vec(&sft, &e).map(|v| v * c)))
}

/// The encoder angles `(z, x, y)` when `chain` is the nominal `z, x, y` (the only chain the
/// geometry model knows), else `None`.
fn nominal_angles(chain: &GimbalChain, angles: &[(&str, f64)]) -> Option<[f64; 3]> {
    if chain.names() != ["z", "x", "y"] {
        return None;
    }
    let get = |n: &str| {
        angles
            .iter()
            .find(|(a, _)| a.eq_ignore_ascii_case(n))
            .map(|&(_, v)| v)
    };
    Some([get("z")?, get("x")?, get("y")?])
}

/// Two world directions perpendicular to the unit `axis`: `e_1` from world x (world y when the
/// axis is near x), `e_2 = axis x e_1`.
pub fn tilt_basis(axis: &[f64; 3]) -> [[f64; 3]; 2] {
    let seed = if axis[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let d: f64 = (0..3).map(|i| seed[i] * axis[i]).sum();
    let mut e1 = [0.0; 3];
    for i in 0..3 {
        e1[i] = seed[i] - d * axis[i];
    }
    let n = e1.iter().map(|v| v * v).sum::<f64>().sqrt();
    for v in &mut e1 {
        *v /= n;
    }
    let e2 = [
        axis[1] * e1[2] - axis[2] * e1[1],
        axis[2] * e1[0] - axis[0] * e1[2],
        axis[0] * e1[1] - axis[1] * e1[0],
    ];
    [e1, e2]
}

/// The rate reference's derivative by a tilt of the spin axis (see [`References::gyro_tilt`]).
fn tilt_jacobian(sfw: &rig::Mat3, axis: &[f64; 3], rate_radps: f64) -> [[f64; 3]; 2] {
    tilt_basis(axis).map(|e| rig::mat_vec(sfw, &e).map(|v| v * rate_radps))
}
