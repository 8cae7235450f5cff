//! Magnetometer exports: `ArduPilot` `COMPASS_OFS*`, `COMPASS_DIA*`, `COMPASS_ODI*` and PX4
//! `CAL_MAG<n>_*`, from a [`MagCalibration`] (`calibrated = C * (raw - b)`, tesla).
//!
//! Both autopilots hold a *symmetric* soft-iron matrix `M`: `ArduPilot` corrects
//! `M * (raw + OFS)` (`AP_Compass_Backend::correct_field`: offsets added, then the matrix of
//! `DIA_X/Y/Z` on the diagonal and `ODI_X` = xy, `ODI_Y` = xz, `ODI_Z` = yz), field in
//! milligauss (1 mGauss = 0.1 uT), so `OFS = -b` in mGauss; PX4 corrects
//! `M * (raw - OFF)` (`sensor_calibration::Magnetometer`: `XSCALE`.. on the diagonal,
//! `XODIAG` = xy, `YODIAG` = xz, `ZODIAG` = yz) in gauss (1 G = 100 uT), so `OFF = b` in
//! gauss. `M` is the symmetric factor `P` of the polar decomposition `C = U P` (`U` a
//! rotation): `C (raw - b) = U (P (raw - b))`; the rotation `U` (the misalignment a
//! rig-referenced fit finds) cannot be held and is reported as a warning with its angle. An
//! ellipsoid fit's `C` is symmetric already (`U = I`).

use nalgebra::Matrix3;
use std::fmt::Write as _;

use crate::error::{Error, Result};
use imurig_core::mag::MagCalibration;

/// Milligauss per tesla.
const MGAUSS_PER_T: f64 = 1e7;
/// Gauss per tesla.
const GAUSS_PER_T: f64 = 1e4;

/// `(P, rotation angle of U in degrees)` of `C = U P`.
pub fn symmetric_factor(c: &Matrix3<f64>) -> (Matrix3<f64>, f64) {
    let svd = c.svd(true, true);
    let (Some(w), Some(vt)) = (svd.u, svd.v_t) else {
        return (*c, 0.0);
    };
    let p = vt.transpose() * Matrix3::from_diagonal(&svd.singular_values) * vt;
    let u = w * vt;
    let angle = ((u.trace() - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    (p, angle)
}

fn checked(cal: &MagCalibration) -> Result<(Matrix3<f64>, Vec<String>)> {
    let finite = cal
        .b
        .iter()
        .chain(cal.c.iter().flatten())
        .all(|v| v.is_finite());
    if !finite {
        return Err(Error::invalid(
            "magnetometer calibration",
            "finite b and C",
            "a non-finite value",
        ));
    }
    let (p, angle) = symmetric_factor(&cal.c_matrix());
    let mut warnings = Vec::new();
    if angle > 0.01 {
        warnings.push(format!(
            "the autopilot holds a symmetric soft-iron matrix only: a rotation of {angle:.3} deg \
             in C (misalignment to the rig frame) is dropped"
        ));
    }
    Ok((p, warnings))
}

/// `ArduPilot` parameter names and values for compass `instance` (0..=2).
pub fn ardupilot_params(cal: &MagCalibration, instance: u8) -> Result<Vec<(String, f64)>> {
    if instance > 2 {
        return Err(Error::invalid(
            "instance",
            "0..=2 (ArduPilot has three compass slots)",
            instance,
        ));
    }
    let (p, _) = checked(cal)?;
    let n = if instance == 0 {
        String::new()
    } else {
        (instance + 1).to_string()
    };
    let mut out = Vec::new();
    for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
        out.push((format!("COMPASS_OFS{n}_{a}"), -cal.b[k] * MGAUSS_PER_T));
    }
    for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
        out.push((format!("COMPASS_DIA{n}_{a}"), p[(k, k)]));
    }
    for (a, (i, j)) in ["X", "Y", "Z"].iter().zip([(0, 1), (0, 2), (1, 2)]) {
        out.push((format!("COMPASS_ODI{n}_{a}"), p[(i, j)]));
    }
    Ok(out)
}

/// PX4 parameter names and values for magnetometer `instance` (0..=3).
pub fn px4_params(cal: &MagCalibration, instance: u8) -> Result<Vec<(String, f64)>> {
    if instance > 3 {
        return Err(Error::invalid(
            "instance",
            "0..=3 (PX4 has four magnetometer calibration slots)",
            instance,
        ));
    }
    let (p, _) = checked(cal)?;
    let stem = format!("CAL_MAG{instance}");
    let mut out = Vec::new();
    for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
        out.push((format!("{stem}_{a}OFF"), cal.b[k] * GAUSS_PER_T));
    }
    for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
        out.push((format!("{stem}_{a}SCALE"), p[(k, k)]));
    }
    for (a, (i, j)) in ["X", "Y", "Z"].iter().zip([(0, 1), (0, 2), (1, 2)]) {
        out.push((format!("{stem}_{a}ODIAG"), p[(i, j)]));
    }
    Ok(out)
}

fn header(cal: &MagCalibration, target: &str, applies: &str, warnings: &[String]) -> String {
    let mut text = format!(
        "# {target} parameters: magnetometer {} ({:?} fit, software {})\n\
         # imurig model: {}\n\
         # {target} applies: {applies}\n",
        cal.sensor_id, cal.method, cal.software_version, cal.convention
    );
    for w in warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    text
}

/// The `ArduPilot` file (`NAME,VALUE` lines) and its warnings.
pub fn render_ardupilot(cal: &MagCalibration, instance: u8) -> Result<(String, Vec<String>)> {
    let params = ardupilot_params(cal, instance)?;
    let (_, warnings) = checked(cal)?;
    let mut text = header(
        cal,
        "ArduPilot",
        "M * (raw + OFS), raw and OFS in milligauss, M = [DIA_X ODI_X ODI_Y; ODI_X DIA_Y ODI_Z; \
         ODI_Y ODI_Z DIA_Z]; hence OFS = -b, M = symmetric factor of C",
        &warnings,
    );
    for (name, v) in params {
        let _ = writeln!(text, "{name},{v:.9}");
    }
    Ok((text, warnings))
}

/// The PX4 file (`QGroundControl` format, type 9 = float) and its warnings.
pub fn render_px4(cal: &MagCalibration, instance: u8) -> Result<(String, Vec<String>)> {
    let params = px4_params(cal, instance)?;
    let (_, warnings) = checked(cal)?;
    let mut text = header(
        cal,
        "PX4",
        "M * (raw - OFF), gauss, M = [XSCALE XODIAG YODIAG; XODIAG YSCALE ZODIAG; YODIAG ZODIAG \
         ZSCALE]; hence OFF = b, M = symmetric factor of C. Keep the vehicle's CAL_MAG*_ID and \
         CAL_MAG*_ROT.",
        &warnings,
    );
    text.push_str("#\n# Vehicle-Id\tComponent-Id\tName\tValue\tType\n");
    for (name, v) in params {
        let _ = writeln!(text, "1\t1\t{name}\t{v:.18}\t9");
    }
    Ok((text, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    /// A calibration with soft iron `s` and hard iron `b` (tesla), as the JSON carries it.
    fn cal(s: Matrix3<f64>, b: [f64; 3]) -> MagCalibration {
        let c = s.try_inverse().unwrap();
        let rows = |m: Matrix3<f64>| [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]);
        let v = serde_json::json!({
            "sensor_id": "imu0", "instrument": "magnetometer", "range": "default",
            "method": "ellipsoid", "units": "T", "convention": imurig_core::mag::MAG_CONVENTION,
            "S": rows(s), "C": rows(c), "b": b, "S_std": rows(Matrix3::zeros()), "b_std": [0.0, 0.0, 0.0],
            "residual_rms": 0.0, "windows_used": 100, "sessions": ["s1"],
            "software_version": "test", "covariance": vec![vec![0.0; 12]; 12],
            "field": {"intensity_t": 47e-6, "inclination_deg": null,
                      "inclination_std_deg": null, "azimuth_deg": null, "azimuth_std_deg": null},
        });
        serde_json::from_value(v).unwrap()
    }

    fn symmetric() -> MagCalibration {
        let s = Matrix3::new(1.05, 0.02, -0.01, 0.02, 0.97, 0.015, -0.01, 0.015, 1.02);
        cal(s, [12e-6, -7.5e-6, 21e-6])
    }

    use crate::export::param_check::{parse_ardupilot, parse_px4};

    #[test]
    fn ardupilot_file_parses_back_and_applies_like_our_correction() {
        let c = symmetric();
        let (text, warnings) = render_ardupilot(&c, 0).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        let p = parse_ardupilot(&text);
        let axes = ["X", "Y", "Z"];
        for stem in ["OFS", "DIA", "ODI"] {
            for a in axes {
                assert!(p.contains_key(&format!("COMPASS_{stem}_{a}")), "{stem}_{a}");
            }
        }
        assert_eq!(p.len(), 9);
        let m = Matrix3::new(
            p["COMPASS_DIA_X"],
            p["COMPASS_ODI_X"],
            p["COMPASS_ODI_Y"],
            p["COMPASS_ODI_X"],
            p["COMPASS_DIA_Y"],
            p["COMPASS_ODI_Z"],
            p["COMPASS_ODI_Y"],
            p["COMPASS_ODI_Z"],
            p["COMPASS_DIA_Z"],
        );
        let ofs = Vector3::new(p["COMPASS_OFS_X"], p["COMPASS_OFS_Y"], p["COMPASS_OFS_Z"]);
        // ArduPilot: field (mGauss) = M * (raw + OFS)
        let raw_t = [30e-6, -12e-6, 41e-6];
        let raw_mg = Vector3::from(raw_t) * MGAUSS_PER_T;
        let theirs = m * (raw_mg + ofs);
        let ours = Vector3::from(c.apply(raw_t)) * MGAUSS_PER_T;
        assert!((theirs - ours).amax() < 1e-6, "{theirs:?} {ours:?}");
        let p2 = parse_ardupilot(&render_ardupilot(&c, 1).unwrap().0);
        assert!(p2.contains_key("COMPASS_OFS2_X") && p2.contains_key("COMPASS_ODI2_Z"));
        let p3 = parse_ardupilot(&render_ardupilot(&c, 2).unwrap().0);
        assert!(p3.contains_key("COMPASS_DIA3_Y"));
        assert!(render_ardupilot(&c, 3).is_err());
    }

    #[test]
    fn px4_file_parses_back_and_applies_like_our_correction() {
        let c = symmetric();
        let (text, _) = render_px4(&c, 1).unwrap();
        let p = parse_px4(&text, "CAL_MAG");
        assert_eq!(p.len(), 9);
        let g = |k: &str| p[&format!("CAL_MAG1_{k}")];
        let m = Matrix3::new(
            g("XSCALE"),
            g("XODIAG"),
            g("YODIAG"),
            g("XODIAG"),
            g("YSCALE"),
            g("ZODIAG"),
            g("YODIAG"),
            g("ZODIAG"),
            g("ZSCALE"),
        );
        let off = Vector3::new(g("XOFF"), g("YOFF"), g("ZOFF"));
        // PX4: corrected (gauss) = M * (raw - OFF)
        let raw_t = [-22e-6, 35e-6, 9e-6];
        let theirs = m * (Vector3::from(raw_t) * GAUSS_PER_T - off);
        let ours = Vector3::from(c.apply(raw_t)) * GAUSS_PER_T;
        assert!((theirs - ours).amax() < 1e-9, "{theirs:?} {ours:?}");
        assert!(render_px4(&c, 4).is_err());
    }

    #[test]
    fn a_rotation_in_c_is_dropped_with_a_warning_and_the_symmetric_part_kept() {
        let p = Matrix3::new(1.05, 0.02, 0.0, 0.02, 0.97, 0.0, 0.0, 0.0, 1.0);
        let u = Rotation3::from_euler_angles(0.0, 0.0, 2f64.to_radians());
        // C = U P  <=>  S = P^-1 U^T
        let s = p.try_inverse().unwrap() * u.matrix().transpose();
        let c = cal(s, [0.0; 3]);
        let (q, angle) = symmetric_factor(&c.c_matrix());
        assert!((q - p).amax() < 1e-12, "{q}");
        assert!((angle - 2.0).abs() < 1e-9, "{angle}");
        let (_, w) = render_px4(&c, 0).unwrap();
        assert!(w.iter().any(|w| w.contains("2.000 deg")), "{w:?}");
    }
}
