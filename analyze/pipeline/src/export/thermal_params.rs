//! Temperature-model exports: PX4 `TC_A<n>_*` / `TC_G<n>_*` and `ArduPilot` `INS_TCAL<n>_*`,
//! from [`ThermalModel`]s (`b(T)` polynomials in `T - reference_c`, SI units). Both
//! autopilots hold bias polynomials only (no temperature scale): a model whose scale varies
//! with temperature gets a warning with the largest change of `S_ii` over its range.
//!
//! - PX4 (`temperature_compensation`): `corrected = raw - offset(T)`,
//!   `offset = X0 + X1 dT + X2 dT^2 + X3 dT^3`, `dT = T - TREF` with `T` clamped to
//!   `[TMIN, TMAX]`; names `TC_A0_X<p>_<axis>` (axis 0..2), `TC_A0_TREF`, `TC_A0_TMIN`,
//!   `TC_A0_TMAX`, `TC_A_ENABLE` (gyroscope `TC_G...`). We write `TREF = reference_c`,
//!   `X<p> = c_p`: the polynomial holds the whole bias `b(T)`, so the vehicle's
//!   `CAL_ACC<n>_xOFF` / `CAL_GYRO<n>_xOFF` should be 0 with it; `TC_A<n>_ID` stays the
//!   vehicle's.
//! - `ArduPilot` (`AP_InertialSensor_TCal`): `v -= P(T - tmid) - P(T_cal - tmid)` with
//!   `P(u) = C1 u + C2 u^2 + C3 u^3`, `tmid = (TMIN + TMAX) / 2`, `T_cal` the
//!   `INS_ACC<n>_CALTEMP` / `INS_GYR<n>_CALTEMP` at which the ordinary offsets were made.
//!   We re-expand `b(T)` about `tmid` (`C_q = sum_p c_p binom(p, q) (tmid - T_ref)^(p - q)`)
//!   and set `CALTEMP = tmid`: the correction is `b(T) - b(tmid)`, to be used with offsets
//!   fitted at `tmid` (the value `b(tmid)` is stated in the file). `ArduPilot` stores the
//!   coefficients multiplied by 10^6 ([`ARDUPILOT_SCALE`], so that they are easy to edit in a
//!   ground station) and divides by it when it evaluates `P`; the file holds the stored
//!   values. It clamps `T` and `T_cal` to `[TMIN, TMAX]` and applies no correction at all
//!   when `tmid <= 0` deg C, so a model whose calibrated range centres at or below 0 deg C is
//!   refused for `ArduPilot`.

use std::fmt::Write as _;

use crate::error::{Error, Result};
use imurig_core::thermal::{Poly, ThermalModel};

/// `ArduPilot`'s factor between the stored `INS_TCAL*_ACC<q>_*` / `GYR<q>_*` values and the
/// polynomial coefficients it evaluates (SI units per deg C^q).
pub const ARDUPILOT_SCALE: f64 = 1.0e6;

fn accel(m: &ThermalModel) -> bool {
    m.instrument == "accelerometer"
}

/// Coefficient `p` of a polynomial (0 above its order).
fn coeff(p: &Poly, k: usize) -> f64 {
    p.coeffs.get(k).copied().unwrap_or(0.0)
}

/// Coefficients of `P(u)`, `u = T - tmid`, for powers 1..=3.
fn about(p: &Poly, shift: f64) -> [f64; 3] {
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    };
    [1, 2, 3].map(|q| {
        (q..=3)
            .map(|p_| coeff(p, p_) * binom(p_, q) * shift.powi((p_ - q) as i32))
            .sum()
    })
}

fn checks(m: &ThermalModel) -> Result<Vec<String>> {
    if m.bias.len() != 3 || m.bias.iter().any(|p| p.order > 3) {
        return Err(Error::invalid(
            "thermal model",
            "three bias polynomials of order <= 3",
            m.bias.len(),
        ));
    }
    let all = m.bias.iter().flat_map(|p| &p.coeffs);
    if !all
        .chain([&m.t_min_c, &m.t_max_c, &m.reference_c])
        .all(|v| v.is_finite())
    {
        return Err(Error::invalid(
            "thermal model",
            "finite values",
            "a non-finite one",
        ));
    }
    let worst = (0..3)
        .map(|i| {
            let s = &m.scale[i];
            let a = s.eval(m.t_min_c - m.reference_c);
            let b = s.eval(m.t_max_c - m.reference_c);
            ((a - b) / s.coeffs[0]).abs()
        })
        .fold(0.0, f64::max);
    Ok(if worst > 1e-6 {
        vec![format!(
            "the autopilot holds no temperature scale: the scale change over {:.1}..{:.1} deg C \
             (largest {:.0} ppm) is not written",
            m.t_min_c,
            m.t_max_c,
            worst * 1e6
        )]
    } else {
        Vec::new()
    })
}

/// PX4 parameters of one model, instance `n` (0..=3).
pub fn px4_params(m: &ThermalModel, n: u8) -> Result<Vec<(String, f64)>> {
    if n > 3 {
        return Err(Error::invalid("instance", "0..=3", n));
    }
    checks(m)?;
    let s = if accel(m) { "A" } else { "G" };
    let mut out = vec![(format!("TC_{s}_ENABLE"), 1.0)];
    for (k, v) in [
        ("TREF", m.reference_c),
        ("TMIN", m.t_min_c),
        ("TMAX", m.t_max_c),
    ] {
        out.push((format!("TC_{s}{n}_{k}"), v));
    }
    for p in 0..=3 {
        for axis in 0..3 {
            out.push((format!("TC_{s}{n}_X{p}_{axis}"), coeff(&m.bias[axis], p)));
        }
    }
    Ok(out)
}

/// The PX4 file (`QGroundControl` format) and its warnings.
pub fn render_px4(m: &ThermalModel, n: u8) -> Result<(String, Vec<String>)> {
    let params = px4_params(m, n)?;
    let warnings = checks(m)?;
    let mut text = format!(
        "# PX4 thermal calibration: {} {} {}\n# imurig model: {}\n\
         # PX4 applies: raw - (X0 + X1 dT + X2 dT^2 + X3 dT^3), dT = T - TREF; the polynomial is the whole b(T): set CAL_*_xOFF to 0; keep TC_*_ID\n",
        m.sensor_id, m.instrument, m.range, m.convention
    );
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    text.push_str("#\n# Vehicle-Id\tComponent-Id\tName\tValue\tType\n");
    for (name, v) in params {
        let _ = writeln!(text, "1\t1\t{name}\t{v:.18}\t9");
    }
    Ok((text, warnings))
}

/// `ArduPilot` parameters of one IMU (its accelerometer and/or gyroscope model), TCAL
/// instance `n` (0..=2: `INS_TCAL1..3`).
pub fn ardupilot_params(models: &[&ThermalModel], n: u8) -> Result<Vec<(String, f64)>> {
    if n > 2 || models.is_empty() {
        return Err(Error::invalid(
            "instance / models",
            "0..=2 and one or two models",
            n,
        ));
    }
    let t_min = models
        .iter()
        .map(|m| m.t_min_c)
        .fold(f64::INFINITY, f64::min);
    let t_max = models
        .iter()
        .map(|m| m.t_max_c)
        .fold(f64::NEG_INFINITY, f64::max);
    let tmid = 0.5 * (t_min + t_max);
    if tmid.is_nan() || tmid <= 0.0 {
        return Err(Error::invalid(
            "temperature range",
            "a calibrated range whose middle (TMIN + TMAX) / 2 is above 0 deg C (ArduPilot applies no temperature correction otherwise)",
            format!("{t_min:.2}..{t_max:.2} deg C"),
        ));
    }
    let k = n + 1;
    let mut out = vec![
        (format!("INS_TCAL{k}_ENABLE"), 1.0),
        (format!("INS_TCAL{k}_TMIN"), t_min),
        (format!("INS_TCAL{k}_TMAX"), t_max),
    ];
    for m in models {
        checks(m)?;
        let stem = if accel(m) { "ACC" } else { "GYR" };
        let c: Vec<[f64; 3]> = m
            .bias
            .iter()
            .map(|p| about(p, tmid - m.reference_c))
            .collect();
        for q in 1..=3 {
            for (a, ca) in ["X", "Y", "Z"].iter().zip(&c) {
                out.push((
                    format!("INS_TCAL{k}_{stem}{q}_{a}"),
                    ca[q - 1] * ARDUPILOT_SCALE,
                ));
            }
        }
        out.push((format!("INS_{stem}{k}_CALTEMP"), tmid));
    }
    Ok(out)
}

/// The `ArduPilot` file and its warnings.
pub fn render_ardupilot(models: &[&ThermalModel], n: u8) -> Result<(String, Vec<String>)> {
    let params = ardupilot_params(models, n)?;
    let mut warnings = Vec::new();
    let mut text = String::from(
        "# ArduPilot thermal calibration (INS_TCAL)\n\
         # ArduPilot applies: v -= P(T - tmid) - P(CALTEMP - tmid), P(u) = (C1 u + C2 u^2 + C3 u^3) * 1e-6, tmid = (TMIN + TMAX) / 2\n\
         # (the C values below are stored times 1e6, as ArduPilot keeps them)\n",
    );
    for m in models {
        warnings.extend(checks(m)?);
        let tmid = params
            .iter()
            .find(|(p, _)| p.ends_with("_CALTEMP"))
            .map_or(m.reference_c, |(_, v)| *v);
        let b = m.b_at(tmid);
        let _ = writeln!(
            text,
            "# {} {} {}: CALTEMP = {tmid:.2} deg C, use offsets b({tmid:.2}) = [{:.9}, {:.9}, {:.9}] {}",
            m.sensor_id, m.instrument, m.range, b.x, b.y, b.z, m.units
        );
    }
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    for (name, v) in params {
        let _ = writeln!(text, "{name},{v:.12}");
    }
    Ok((text, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::param_check::{parse_ardupilot, parse_px4};
    use imurig_core::thermal::THERMAL_CONVENTION;

    fn poly(coeffs: &[f64]) -> Poly {
        Poly {
            order: coeffs.len() - 1,
            coeffs: coeffs.to_vec(),
            coeffs_std: vec![0.0; coeffs.len()],
            covariance: Vec::new(),
            chi2: 0.0,
            dof: 1,
        }
    }

    fn model(instrument: &str) -> ThermalModel {
        ThermalModel {
            sensor_id: "imu0".into(),
            instrument: instrument.into(),
            range: "2g".into(),
            units: "m/s^2".into(),
            convention: THERMAL_CONVENTION.into(),
            reference_c: 25.0,
            t_min_c: 5.0,
            t_max_c: 50.0,
            bias: vec![
                poly(&[0.1, 4e-3, 2e-5]),
                poly(&[-0.05, -1e-3]),
                poly(&[0.2, 2e-3, -1e-5, 3e-8]),
            ],
            scale: vec![poly(&[1.01, 1e-4]), poly(&[0.99]), poly(&[1.0])],
            s_bar: [[1.01, 0.0, 0.0], [0.0, 0.99, 0.0], [0.0, 0.0, 1.0]],
            temperatures_c: vec![5.0, 20.0, 35.0, 50.0],
        }
    }

    #[test]
    fn px4_tc_file_parses_back_and_applies_b_of_t() {
        let m = model("accelerometer");
        let (text, warnings) = render_px4(&m, 1).unwrap();
        assert!(warnings.iter().any(|w| w.contains("no temperature scale")));
        let p = parse_px4(&text, "TC_A");
        assert_eq!(p.len(), 1 + 3 + 12);
        assert!((p["TC_A_ENABLE"] - 1.0).abs() < f64::EPSILON);
        for t in [5.0, 17.0, 50.0] {
            let dt = t - p["TC_A1_TREF"];
            for axis in 0..3 {
                let off: f64 = (0..4)
                    .map(|k| p[&format!("TC_A1_X{k}_{axis}")] * dt.powi(k))
                    .sum();
                assert!((off - m.b_at(t)[axis]).abs() < 1e-12, "{t} {axis}");
            }
        }
        let g = parse_px4(&render_px4(&model("gyroscope"), 0).unwrap().0, "TC_G");
        assert!(g.contains_key("TC_G0_X3_2") && g.contains_key("TC_G_ENABLE"));
        assert!(render_px4(&m, 4).is_err());
    }

    #[test]
    fn ardupilot_tcal_file_parses_back_and_corrects_relative_to_caltemp() {
        let (a, g) = (model("accelerometer"), model("gyroscope"));
        let (text, _) = render_ardupilot(&[&a, &g], 0).unwrap();
        let p = parse_ardupilot(&text);
        assert_eq!(p.len(), 3 + 2 * (9 + 1));
        let (tmin, tmax) = (p["INS_TCAL1_TMIN"], p["INS_TCAL1_TMAX"]);
        let tmid = 0.5 * (tmin + tmax);
        let cal = p["INS_ACC1_CALTEMP"];
        let poly_eval = |stem: &str, axis: &str, u: f64| -> f64 {
            (1..=3)
                .map(|q| p[&format!("INS_TCAL1_{stem}{q}_{axis}")] * u.powi(q))
                .sum::<f64>()
                * 1e-6 // ArduPilot's INV_SCALE_FACTOR
        };
        for t in [5.0, 12.5, 44.0] {
            for (i, axis) in ["X", "Y", "Z"].iter().enumerate() {
                let corr = poly_eval("ACC", axis, t - tmid) - poly_eval("ACC", axis, cal - tmid);
                let want = a.b_at(t)[i] - a.b_at(cal)[i];
                assert!((corr - want).abs() < 1e-9, "{t} {axis}: {corr} vs {want}");
            }
        }
        assert!(p.contains_key("INS_TCAL1_GYR3_Z") && p.contains_key("INS_GYR1_CALTEMP"));
        let p3 = parse_ardupilot(&render_ardupilot(&[&a], 2).unwrap().0);
        assert!(p3.contains_key("INS_TCAL3_ACC1_X") && p3.contains_key("INS_ACC3_CALTEMP"));
        assert!(render_ardupilot(&[&a], 3).is_err());
        // stored times 1e6: the linear x coefficient about tmid = 27.5 deg C
        let c1 = 4e-3 + 2.0 * 2e-5 * (27.5 - 25.0);
        assert!((p["INS_TCAL1_ACC1_X"] - c1 * 1e6).abs() < 1e-6);
        // ArduPilot ignores a calibration whose range centres at or below 0 deg C
        let mut cold = model("accelerometer");
        (cold.t_min_c, cold.t_max_c) = (-30.0, 10.0);
        assert!(render_ardupilot(&[&cold], 0).is_err());
    }
}
