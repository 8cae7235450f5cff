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
