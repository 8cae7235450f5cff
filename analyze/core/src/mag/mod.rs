//! Magnetometer calibration: `raw = S * h_sensor + b` (tesla), `calibrated = C * (raw - b)`,
//! `C = S^-1`. `b` is the hard iron, `S` the soft iron (scale, cross-coupling and, for the
//! rig fit, the misalignment to the frame the rig references are in).
//!
//! - [`rig`]: rig-referenced. The orientation of every static window is known from the rig
//!   (`sensor_from_world`, from the encoder angles and the nominal mounting), the local field
//!   `h` in the rig's world frame is estimated (inclination and azimuth; its intensity is
//!   given), so `raw_k = S * R_k * h + b` determines a full `S` (9), `b` (3) and the field
//!   direction (2) by weighted least squares with covariance.
//! - [`ellipsoid`]: rig-free, for hand-held or imported data without orientations: the
//!   readings lie on the ellipsoid `|C (raw - b)| = F`; it determines `b` and a symmetric `S`
//!   (an orthogonal factor of `S` is not observable without orientations).
//!
//! Both need the site's field intensity `F` (from a geomagnetic model, e.g. WMM, for the
//! site): with it `S` is absolute; the field direction needs no input. Internally the fits
//! work in microtesla for conditioning; results are in tesla ([`MagCalibration`]).

pub mod calibration;
pub mod ellipsoid;
pub mod rig;

use nalgebra::{Matrix3, Vector3};

pub use calibration::{MAG_CONVENTION, MagCalibration, MagMethod};

/// One static window of magnetometer readings.
#[derive(Debug, Clone, PartialEq)]
pub struct MagObservation {
    /// Window label.
    pub label: String,
    /// Mean raw reading, tesla.
    pub mean_t: Vector3<f64>,
    /// Covariance of the mean (sample covariance / n), tesla^2.
    pub cov_of_mean: Matrix3<f64>,
    /// Samples in the window.
    pub count: u64,
    /// `sensor_from_world` of the window from the rig (identity when unknown; the
    /// ellipsoid fit ignores it).
    pub sensor_from_world: Matrix3<f64>,
}

/// Microtesla per tesla.
pub(crate) const UT: f64 = 1e6;
