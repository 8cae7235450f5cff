//! Aligning the Z turns' rotation axis with the X moves' (`calibrate-rig --z-rate`).
//!
//! The gyro transfer of [`super::z_rate`] compares a gyroscope's integral of rotations about
//! two axes that are nominally the same sensor direction: the X axis at Y = 0 and the Z axis
//! at X = 0, Y = 90 deg. The rig's geometry errors (the Y zero homing leaves, the X-Y
//! non-orthogonality, the pointing error of the pose) tilt one against the other by a few
//! tenths of a milliradian. Projected through a gyroscope's `S` (cross-axis terms and scale
//! differences of a per cent) that tilt changes the gain by its product with them: 5-10
//! ppm on the simulated `EXLs3`, twice its standard error. The tilt itself is visible: the
//! directions of the two integrals in the sensor frame differ by it. So one probe turn at the
//! nominal pose measures it, and X and Y are moved by the small angles that turn the Z axis
//! onto the X moves' direction (the sensitivities from the nominal kinematics and each IMU's
//! nominal mounting; `S` is taken as the identity there, which leaves 1-2 % of the tilt).

use std::collections::BTreeMap;

use crate::config::RigConfig;
use crate::plan::kinematics::up_in_fixture;
use imurig_schemas::rig::mat_vec;

/// Unit vector of `v` (zero stays zero).
pub fn unit(v: &[f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|c| c / n) } else { *v }
}

/// The direction a positive Z turn at gimbal angles `(x, y)` (degrees) turns an IMU mounted
/// `sensor_from_fixture` about, negated so that at the nominal pose it is the X axis's
/// (sensor frame).
fn z_direction(rig: &RigConfig, m: &[[f64; 3]; 3], x_deg: f64, y_deg: f64) -> [f64; 3] {
    let up = up_in_fixture(&rig.chain.order, x_deg, y_deg);
    mat_vec(m, &up.map(|c| -c))
}

/// The X and Y corrections (degrees) that bring the Z turns' axis onto the X moves', from
/// each IMU's X direction `d_x` and the direction of its probe turn `d_z` (both unit, sensor
/// frame; a positive turn's negated integral) at `(x_deg, y_deg)`; and the RMS misalignment
/// over the IMUs before, rad. IMUs without a mounting in `rig` are left out.
pub fn correction(
    rig: &RigConfig,
    (x_deg, y_deg): (f64, f64),
    d_x: &BTreeMap<String, [f64; 3]>,
    d_z: &BTreeMap<String, [f64; 3]>,
) -> Option<((f64, f64), f64)> {
    let h = 0.01;
    let (mut ata, mut atb, mut sq, mut n) = ([[0.0; 2]; 2], [0.0; 2], 0.0, 0.0);
    for (id, dz) in d_z {
        let (Some(dx), Some(spec)) = (d_x.get(id), rig.imu(id)) else {
            continue;
        };
        let m = &spec.sensor_from_fixture;
        let at = z_direction(rig, m, x_deg, y_deg);
        let cols = [(h, 0.0), (0.0, h)].map(|(ex, ey)| {
            let p = z_direction(rig, m, x_deg + ex, y_deg + ey);
            std::array::from_fn::<f64, 3, _>(|k| (p[k] - at[k]) / h.to_radians())
        });
        let e: [f64; 3] = std::array::from_fn(|k| dz[k] - dx[k]);
        for (i, ci) in cols.iter().enumerate() {
            for (j, cj) in cols.iter().enumerate() {
                ata[i][j] += (0..3).map(|k| ci[k] * cj[k]).sum::<f64>();
            }
            atb[i] -= (0..3).map(|k| ci[k] * e[k]).sum::<f64>();
        }
        sq += e.iter().map(|v| v * v).sum::<f64>();
        n += 1.0;
    }
    let det = ata[0][0] * ata[1][1] - ata[0][1] * ata[1][0];
    if n == 0.0 || det.abs() < 1e-12 {
        return None;
    }
    let dx = (atb[0] * ata[1][1] - atb[1] * ata[0][1]) / det;
    let dy = (ata[0][0] * atb[1] - ata[1][0] * atb[0]) / det;
    Some(((dx.to_degrees(), dy.to_degrees()), (sq / n).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An IMU whose Z turns' axis is off the X moves' by known small X and Y angles: the
    /// correction is those angles back.
    #[test]
    fn correction_undoes_a_known_pose_error() {
        let rig =
            RigConfig::from_toml_str(include_str!("../../../examples/rigs/sim.toml"), "sim.toml")
                .unwrap();
        let (ex, ey) = (0.02, -0.03);
        let mut d_x = BTreeMap::new();
        let mut d_z = BTreeMap::new();
        for spec in &rig.imu_specs {
            let m = &spec.sensor_from_fixture;
            d_x.insert(spec.id.clone(), unit(&z_direction(&rig, m, 0.0, 90.0)));
            d_z.insert(spec.id.clone(), unit(&z_direction(&rig, m, ex, 90.0 + ey)));
        }
        let ((cx, cy), before) = correction(&rig, (0.0, 90.0), &d_x, &d_z).unwrap();
        assert!(
            (cx + ex).abs() < 1e-4 && (cy + ey).abs() < 1e-4,
            "{cx} {cy}"
        );
        assert!((before - 0.036_f64.to_radians()).abs() < 2e-5, "{before}");
    }
}
