//! The calibration result: `raw = S * ref + b`, with `C = S^-1`, uncertainties and provenance,
//! serialised with exactly the JSON fields of `docs/CONTRACTS.md`.

use nalgebra::{Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The convention sentence every result carries.
pub const CONVENTION: &str = "raw = S * ref + b; calibrated = C * (raw - b); C = S^-1";

/// Which instrument a calibration belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Instrument {
    /// Accelerometer (reference in m/s^2).
    Accelerometer,
    /// Gyroscope (reference in rad/s).
    Gyroscope,
}

impl Instrument {
    /// `accelerometer` or `gyroscope`: the name in file names, JSON and tables.
    pub fn name(self) -> &'static str {
        match self {
            Instrument::Accelerometer => "accelerometer",
            Instrument::Gyroscope => "gyroscope",
        }
    }

    /// SI unit of the reference.
    pub fn si_unit(self) -> &'static str {
        match self {
            Instrument::Accelerometer => "m/s^2",
            Instrument::Gyroscope => "rad/s",
        }
    }
}

/// The fitting method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Known references from the rig, weighted linear least squares.
    Rig,
    /// Rig-free: calibrated accelerometer norm equals local g; gyro by integrating between poses.
    GravityNorm,
    /// Six faces plus one full turn about each axis.
    Ferraris,
}

/// Identification of what is being calibrated, passed to every fit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CalibrationMeta {
    /// Sensor id (the MCAP `frame_id`).
    pub sensor_id: String,
    /// Accelerometer or gyroscope.
    pub instrument: Instrument,
    /// Full-scale range, e.g. `"2g"`, `"250dps"`.
    pub range: String,
    /// Unit of the reference (`m/s^2` or `rad/s`); `S` is raw units per reference unit.
    pub units: String,
    /// Sessions the windows came from.
    pub sessions: Vec<String>,
}

impl CalibrationMeta {
    /// Meta with the SI unit of the instrument and no sessions.
    pub fn new(
        sensor_id: impl Into<String>,
        instrument: Instrument,
        range: impl Into<String>,
    ) -> Self {
        Self {
            sensor_id: sensor_id.into(),
            instrument,
            range: range.into(),
            units: instrument.si_unit().to_owned(),
            sessions: Vec::new(),
        }
    }
}

/// The JSON fields every calibration file carries (docs/CONTRACTS.md); a reader may rely on
/// each of them. Methods may add optional fields (e.g. `S_std_stat` of `rig`).
pub const CONTRACT_FIELDS: [&str; 16] = [
    "sensor_id",
    "instrument",
    "range",
    "method",
    "units",
    "convention",
    "S",
    "C",
    "b",
    "S_std",
    "b_std",
    "residual_rms",
    "windows_used",
    "sessions",
    "software_version",
    "covariance",
];

/// One calibration per sensor, instrument and range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Sensor id.
    pub sensor_id: String,
    /// Accelerometer or gyroscope.
    pub instrument: Instrument,
    /// Full-scale range label.
    pub range: String,
    /// Method used.
    pub method: Method,
    /// Unit of the reference.
    pub units: String,
    /// Always [`CONVENTION`].
    pub convention: String,
    /// Scale and misalignment, row-major.
    #[serde(rename = "S")]
    pub s: [[f64; 3]; 3],
    /// Correction matrix `S^-1`, row-major.
    #[serde(rename = "C")]
    pub c: [[f64; 3]; 3],
    /// Bias in raw units.
    pub b: [f64; 3],
    /// Standard errors of `S` (0 for entries fixed by the method's convention).
    #[serde(rename = "S_std")]
    pub s_std: [[f64; 3]; 3],
    /// Standard errors of `b`.
    pub b_std: [f64; 3],
    /// RMS of the fit residuals (raw units for `rig`/`ferraris` accel, see each method).
    pub residual_rms: f64,
    /// Windows (or motions) that entered the fit.
    pub windows_used: usize,
    /// Sessions the data came from.
    pub sessions: Vec<String>,
    /// Version of this crate.
    pub software_version: String,
    /// 12x12 covariance, order: `S` row-major, then `b` (the total uncertainty).
    pub covariance: Vec<Vec<f64>>,
    /// `rig` method: the statistical part of `S_std` (noise, floors, per-pose pointing).
    #[serde(
        rename = "S_std_stat",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub s_std_stat: Option<[[f64; 3]; 3]>,
    /// `rig` method: the systematic part of `S_std` (common reference-frame rotation);
    /// `S_std^2 = S_std_stat^2 + S_std_sys^2`.
    #[serde(rename = "S_std_sys", default, skip_serializing_if = "Option::is_none")]
    pub s_std_sys: Option<[[f64; 3]; 3]>,
    /// `rig` method: the statistical part of `b_std`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_std_stat: Option<[f64; 3]>,
    /// `rig` method: the systematic part of `b_std`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b_std_sys: Option<[f64; 3]>,
    /// `rig` method: chi-square of the whitened residuals, its degrees of freedom, reduced
    /// value and p-value (`None` with zero degrees of freedom).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi2: Option<crate::fit::chi2::Chi2>,
    /// `rig` method: true when the covariance was scaled by the reduced chi-square
    /// (`scale_by_reduced_chi2`, off by default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaled_by_chi2: Option<bool>,
    /// `rig` method: used windows whose noise is below one LSB on some axis (their means
    /// carry the quantization floor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub windows_below_lsb: Option<usize>,
    /// Where the noise parameters of the error model came from (`docs/NOISE.md`, "How the
    /// fit uses noise"): a noise file, the sessions' datasheet values, or none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_source: Option<String>,
    /// `rig` gyroscope fit: the spin-axis tilt estimated jointly with `S` and `b`
    /// ([`crate::fit::spin_tilt`]); absent when it was not estimated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spin_axis_tilt: Option<crate::fit::spin_tilt::SpinAxisTilt>,
    /// `rig` fit with the rig geometry term: what the fit saw of the rig's geometry errors
    /// ([`crate::fit::rig_geometry`]); absent without the term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_geometry: Option<crate::fit::rig_geometry::GeometryEstimate>,
    /// Gyroscope fits: the Z counts per degree each of the fit's sessions measured in its
    /// plan's `[z_rate]` step (the spins' rates, and so this fit's references, came from
    /// it); empty when no session measured one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub z_rate: Vec<SessionZRate>,
}

/// The Z counts per degree one session measured (its `imurig.z_rate` record) and the rig
/// file's it was recorded with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionZRate {
    /// The session's id.
    pub session: String,
    /// Measured counts per degree.
    pub counts_per_degree: f64,
    /// Its relative standard error, ppm.
    pub std_ppm: f64,
    /// The rig file's counts per degree.
    pub configured: f64,
    /// The rig file's relative standard error, ppm (0: the file states none).
    #[serde(default)]
    pub configured_std_ppm: f64,
}

fn stds(cov: &SMatrix<f64, 12, 12>) -> ([[f64; 3]; 3], [f64; 3]) {
    let std = |k: usize| cov[(k, k)].max(0.0).sqrt();
    (
        [
            [std(0), std(1), std(2)],
            [std(3), std(4), std(5)],
            [std(6), std(7), std(8)],
        ],
        [std(9), std(10), std(11)],
    )
}

impl Calibration {
    /// Assembles a result; fails when `S` is singular.
    pub(crate) fn from_parts(
        meta: &CalibrationMeta,
        method: Method,
        s: &Matrix3<f64>,
        b: &Vector3<f64>,
        cov: &SMatrix<f64, 12, 12>,
        residual_rms: f64,
        windows_used: usize,
    ) -> Result<Self> {
        let c = s.try_inverse().ok_or_else(|| Error::Singular {
            what: format!("S of {}", meta.sensor_id),
        })?;
        let (s_std, b_std) = stds(cov);
        Ok(Self {
            sensor_id: meta.sensor_id.clone(),
            instrument: meta.instrument,
            range: meta.range.clone(),
            method,
            units: meta.units.clone(),
            convention: CONVENTION.to_owned(),
            s: to_rows(s),
            c: to_rows(&c),
            b: [b[0], b[1], b[2]],
            s_std,
            b_std,
            residual_rms,
            windows_used,
            sessions: meta.sessions.clone(),
            software_version: env!("CARGO_PKG_VERSION").to_owned(),
            covariance: (0..12)
                .map(|i| (0..12).map(|j| cov[(i, j)]).collect())
                .collect(),
            s_std_stat: None,
            s_std_sys: None,
            b_std_stat: None,
            b_std_sys: None,
            chi2: None,
            scaled_by_chi2: None,
            windows_below_lsb: None,
            noise_source: None,
            spin_axis_tilt: None,
            rig_geometry: None,
            z_rate: Vec::new(),
        })
    }

    /// Records the split of the total covariance into its statistical and systematic parts.
    pub(crate) fn set_budget(&mut self, stat: &SMatrix<f64, 12, 12>, sys: &SMatrix<f64, 12, 12>) {
        let (s, b) = stds(stat);
        self.s_std_stat = Some(s);
        self.b_std_stat = Some(b);
        let (s, b) = stds(sys);
        self.s_std_sys = Some(s);
        self.b_std_sys = Some(b);
    }

    /// `S` as a matrix.
    pub fn s_matrix(&self) -> Matrix3<f64> {
        from_rows(&self.s)
    }

    /// `C = S^-1` as a matrix.
    pub fn c_matrix(&self) -> Matrix3<f64> {
        from_rows(&self.c)
    }

    /// `b` as a vector.
    pub fn b_vector(&self) -> Vector3<f64> {
        Vector3::from(self.b)
    }

    /// Corrects a raw reading: `C * (raw - b)`.
    pub fn apply(&self, raw: [f64; 3]) -> [f64; 3] {
        let v = self.c_matrix() * (Vector3::from(raw) - self.b_vector());
        [v[0], v[1], v[2]]
    }
}

pub(crate) fn to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

pub(crate) fn from_rows(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

/// Parameter names in covariance order.
pub(crate) fn param_name(k: usize) -> String {
    if k < 9 {
        format!("S[{}][{}]", k / 3, k % 3)
    } else if k < 12 {
        format!("b[{}]", k - 9)
    } else {
        format!("spin-axis tilt[{}]", k - 12)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_has_the_contract_fields_and_apply_inverts() {
        let meta = CalibrationMeta::new("imu0", Instrument::Accelerometer, "2g");
        let s = Matrix3::new(1.02, 0.01, 0.0, 0.0, 0.98, -0.02, 0.0, 0.0, 1.0);
        let b = Vector3::new(0.1, -0.2, 0.3);
        let cal = Calibration::from_parts(&meta, Method::Rig, &s, &b, &SMatrix::identity(), 0.0, 6)
            .unwrap();
        let v: serde_json::Value = serde_json::to_value(&cal).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        for k in CONTRACT_FIELDS {
            assert!(keys.contains(&k), "missing {k}");
        }
        assert_eq!(keys.len(), CONTRACT_FIELDS.len());
        assert_eq!(v["method"], "rig");
        assert_eq!(v["instrument"], "accelerometer");
        let truth = Vector3::new(0.0, 0.0, 9.81);
        let raw = s * truth + b;
        let out = cal.apply([raw[0], raw[1], raw[2]]);
        assert!((Vector3::from(out) - truth).norm() < 1e-12);
        let back: Calibration = serde_json::from_value(v).unwrap();
        assert_eq!(back, cal);
    }
}
