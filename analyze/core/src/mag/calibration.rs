//! The magnetometer calibration result, serialised like the accelerometer and gyroscope
//! calibrations (the contract fields of `docs/CONTRACTS.md`, `instrument = "magnetometer"`,
//! units tesla) plus the field the fit used or found.

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::calibration::{from_rows, to_rows};
use crate::fit::chi2::Chi2;

/// The convention sentence every magnetometer result carries.
pub const MAG_CONVENTION: &str =
    "raw = S * h_sensor + b; calibrated = C * (raw - b); C = S^-1; tesla";

/// How a magnetometer calibration was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MagMethod {
    /// Orientations from the rig, field direction estimated.
    Rig,
    /// Rig-free ellipsoid fit (symmetric `S`).
    Ellipsoid,
}

/// The local field the fit used (intensity) and found (direction, rig fit only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FieldEstimate {
    /// Intensity given to the fit, tesla.
    pub intensity_t: f64,
    /// Inclination (positive down), degrees; `None` for the ellipsoid fit.
    pub inclination_deg: Option<f64>,
    /// Its standard error, degrees.
    pub inclination_std_deg: Option<f64>,
    /// Azimuth of the horizontal field from the rig's world +y towards +x, degrees (the
    /// declination when the rig's y axis points to true north).
    pub azimuth_deg: Option<f64>,
    /// Its standard error, degrees.
    pub azimuth_std_deg: Option<f64>,
}

/// One magnetometer calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MagCalibration {
    /// Sensor id.
    pub sensor_id: String,
    /// Always `magnetometer`.
    pub instrument: String,
    /// Range label (`default`: the magnetometers we read have one range).
    pub range: String,
    /// Method.
    pub method: MagMethod,
    /// `T`.
    pub units: String,
    /// Always [`MAG_CONVENTION`].
    pub convention: String,
    /// Soft iron, row-major, dimensionless.
    #[serde(rename = "S")]
    pub s: [[f64; 3]; 3],
    /// `S^-1`, row-major.
    #[serde(rename = "C")]
    pub c: [[f64; 3]; 3],
    /// Hard iron, tesla.
    pub b: [f64; 3],
    /// Standard errors of `S`.
    #[serde(rename = "S_std")]
    pub s_std: [[f64; 3]; 3],
    /// Standard errors of `b`, tesla.
    pub b_std: [f64; 3],
    /// RMS of the residuals, tesla (rig: per axis of the window means; ellipsoid: radial).
    pub residual_rms: f64,
    /// Windows (rig) or readings (ellipsoid) used.
    pub windows_used: usize,
    /// Sessions the data came from.
    pub sessions: Vec<String>,
    /// Version of this crate.
    pub software_version: String,
    /// 12x12 covariance, order `S` row-major then `b` (tesla).
    pub covariance: Vec<Vec<f64>>,
    /// The field.
    pub field: FieldEstimate,
    /// Chi-square of the whitened residuals (rig fit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chi2: Option<Chi2>,
}

impl MagCalibration {
    /// Assembles a result from `S`, `b` (tesla) and their 12x12 covariance.
    pub(crate) fn from_parts(
        sensor_id: &str,
        method: MagMethod,
        s: &Matrix3<f64>,
        b: &Vector3<f64>,
        cov: &DMatrix<f64>,
        field: FieldEstimate,
    ) -> Result<Self> {
        let c = s.try_inverse().ok_or_else(|| Error::Singular {
            what: format!("magnetometer S of {sensor_id}"),
        })?;
        let std = |k: usize| cov[(k, k)].max(0.0).sqrt();
        Ok(Self {
            sensor_id: sensor_id.to_owned(),
            instrument: "magnetometer".to_owned(),
            range: "default".to_owned(),
            method,
            units: "T".to_owned(),
            convention: MAG_CONVENTION.to_owned(),
            s: to_rows(s),
            c: to_rows(&c),
            b: [b.x, b.y, b.z],
            s_std: [0, 1, 2].map(|r| [0, 1, 2].map(|c| std(3 * r + c))),
            b_std: [std(9), std(10), std(11)],
            residual_rms: 0.0,
            windows_used: 0,
            sessions: Vec::new(),
            software_version: env!("CARGO_PKG_VERSION").to_owned(),
            covariance: (0..12)
                .map(|i| (0..12).map(|j| cov[(i, j)]).collect())
                .collect(),
            field,
            chi2: None,
        })
    }

    /// `S` as a matrix.
    pub fn s_matrix(&self) -> Matrix3<f64> {
        from_rows(&self.s)
    }

    /// `C` as a matrix.
    pub fn c_matrix(&self) -> Matrix3<f64> {
        from_rows(&self.c)
    }

    /// `b` as a vector, tesla.
    pub fn b_vector(&self) -> Vector3<f64> {
        Vector3::from(self.b)
    }

    /// Corrects a raw reading (tesla): `C * (raw - b)`.
    pub fn apply(&self, raw: [f64; 3]) -> [f64; 3] {
        (self.c_matrix() * (Vector3::from(raw) - self.b_vector())).into()
    }
}
