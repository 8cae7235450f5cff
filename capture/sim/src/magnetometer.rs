//! Magnetometer of a simulated IMU and the site's magnetic field.
//!
//! Model (tesla, sensor frame): `raw = S * h_sensor + b + noise`, then
//! `counts = round(raw / tesla_per_count)` clipped to the preset's `mag_bits`. `h_sensor` is
//! the site field rotated into the sensor frame with the same `sensor_from_world` the
//! simulator uses for gravity and the rates (the rig passes it in), so the field turns with
//! the gimbal chain exactly like gravity does. `S` is the soft iron (scale, cross-coupling;
//! a full 3x3, not symmetric), `b` the hard iron. Both are drawn per truth seed from their
//! own random stream, and the noise from its own stream, so that the accelerometer and
//! gyroscope truth and noise of a seed are the same with or without the magnetometer.
//!
//! The site field is given as intensity (uT), inclination (deg, positive = pointing down)
//! and declination (deg, east of north). The world frame is the simulator's: x east,
//! y north, z up, so `h_world = F (cos I sin D, cos I cos D, -sin I)`.

use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// The site's magnetic field (`[sim.magnetic_field]`); the default is a plausible
/// mid-latitude European site (about Bologna, 2025).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SiteField {
    /// Total intensity, microtesla.
    pub intensity_ut: f64,
    /// Inclination (dip), degrees, positive when the field points below the horizon.
    pub inclination_deg: f64,
    /// Declination, degrees east of true north (the simulator's world +y).
    pub declination_deg: f64,
}

impl Default for SiteField {
    fn default() -> Self {
        Self {
            intensity_ut: 47.0,
            inclination_deg: 60.0,
            declination_deg: 4.0,
        }
    }
}

impl SiteField {
    /// The field in the world frame (x east, y north, z up), tesla.
    pub fn world_t(&self) -> Vector3<f64> {
        let (i, d) = (
            self.inclination_deg.to_radians(),
            self.declination_deg.to_radians(),
        );
        Vector3::new(i.cos() * d.sin(), i.cos() * d.cos(), -i.sin()) * self.intensity_ut * 1e-6
    }

    /// `Err(message)` naming the field when a value is out of range.
    pub fn check(&self) -> std::result::Result<(), String> {
        if !(self.intensity_ut.is_finite() && (1.0..=100.0).contains(&self.intensity_ut)) {
            return Err(format!(
                "magnetic_field.intensity_ut: expected 1..=100 uT, got {}",
                self.intensity_ut
            ));
        }
        if !(-90.0..=90.0).contains(&self.inclination_deg) {
            return Err(format!(
                "magnetic_field.inclination_deg: expected [-90, 90], got {}",
                self.inclination_deg
            ));
        }
        if !(-180.0..=180.0).contains(&self.declination_deg) {
            return Err(format!(
                "magnetic_field.declination_deg: expected [-180, 180], got {}",
                self.declination_deg
            ));
        }
        Ok(())
    }
}

/// How large the magnetometer errors drawn per seed are (`[sim.imus.<id>.mag]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MagErrorConfig {
    /// Draw hard and soft iron (false: `S = I`, `b = 0`; noise and quantization stay).
    pub errors: bool,
    /// Largest hard iron per axis (uniform +/-), microtesla.
    pub hard_iron_max_ut: f64,
    /// Largest deviation of a soft-iron diagonal entry from 1 (uniform +/-).
    pub soft_iron_scale_max: f64,
    /// Largest soft-iron off-diagonal entry (uniform +/-).
    pub soft_iron_cross_max: f64,
    /// White noise per sample (1-sigma per axis), microtesla.
    pub noise_ut: f64,
}

impl Default for MagErrorConfig {
    fn default() -> Self {
        Self {
            errors: true,
            hard_iron_max_ut: 30.0,
            soft_iron_scale_max: 0.08,
            soft_iron_cross_max: 0.04,
            noise_ut: 0.6,
        }
    }
}

/// Truth of one magnetometer (in `imurig.truth`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MagTruth {
    /// Soft iron `S` (row-major, dimensionless): `raw = S * h_sensor + b`.
    #[serde(rename = "S")]
    pub s: [[f64; 3]; 3],
    /// Hard iron `b`, tesla.
    pub b_t: [f64; 3],
    /// White noise per sample, tesla.
    pub noise_t: f64,
    /// One count, tesla.
    pub tesla_per_count: f64,
    /// ADC bits.
    pub bits: u8,
}

/// The magnetometer physics of one IMU.
#[derive(Debug, Clone)]
pub struct MagModel {
    /// Soft iron.
    pub s: Matrix3<f64>,
    /// Hard iron, tesla.
    pub b: Vector3<f64>,
    noise_t: f64,
    rng: ChaCha8Rng,
}

impl MagModel {
    /// Errors drawn from `truth_rng` as `cfg` says; noise from `noise_rng`.
    pub fn new(cfg: &MagErrorConfig, truth_rng: &mut ChaCha8Rng, noise_rng: ChaCha8Rng) -> Self {
        let r = truth_rng;
        let (s, b) = if cfg.errors {
            let s = Matrix3::from_fn(|i, j| {
                if i == j {
                    1.0 + r.random_range(-1.0..1.0) * cfg.soft_iron_scale_max
                } else {
                    r.random_range(-1.0..1.0) * cfg.soft_iron_cross_max
                }
            });
            let b = Vector3::from_fn(|_, _| r.random_range(-1.0..1.0) * cfg.hard_iron_max_ut);
            (s, b * 1e-6)
        } else {
            (Matrix3::identity(), Vector3::zeros())
        };
        Self {
            s,
            b,
            noise_t: cfg.noise_ut * 1e-6,
            rng: noise_rng,
        }
    }

    /// Noiseless raw reading for the field `h_sensor` (tesla).
    pub fn expected(&self, h_sensor: &Vector3<f64>) -> Vector3<f64> {
        self.s * h_sensor + self.b
    }

    /// One noisy raw reading, tesla (before quantization).
    pub fn sample(&mut self, h_sensor: &Vector3<f64>) -> Vector3<f64> {
        let n = Vector3::from_fn(|_, _| self.rng.sample::<f64, _>(StandardNormal));
        self.expected(h_sensor) + n * self.noise_t
    }

    /// Truth record, with the preset's count size and bits.
    pub fn truth(&self, tesla_per_count: f64, bits: u8) -> MagTruth {
        MagTruth {
            s: [0, 1, 2].map(|r| [self.s[(r, 0)], self.s[(r, 1)], self.s[(r, 2)]]),
            b_t: [self.b.x, self.b.y, self.b.z],
            noise_t: self.noise_t,
            tesla_per_count,
            bits,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn site_field_points_north_and_down() {
        let f = SiteField {
            intensity_ut: 50.0,
            inclination_deg: 60.0,
            declination_deg: 0.0,
        };
        let h = f.world_t();
        assert!((h.norm() - 50e-6).abs() < 1e-15);
        assert!(h.x.abs() < 1e-18 && h.y > 0.0 && h.z < 0.0);
        assert!((h.z / h.norm() + 60f64.to_radians().sin()).abs() < 1e-12);
        let east = SiteField {
            declination_deg: 90.0,
            ..f
        };
        assert!(east.world_t().x > 0.0 && east.world_t().y.abs() < 1e-18);
        assert!(SiteField::default().check().is_ok());
        assert!(
            SiteField {
                intensity_ut: 0.0,
                ..f
            }
            .check()
            .is_err()
        );
    }

    #[test]
    fn errors_are_drawn_within_their_bounds_and_can_be_off() {
        let cfg = MagErrorConfig::default();
        let mut r = ChaCha8Rng::seed_from_u64(3);
        let m = MagModel::new(&cfg, &mut r, ChaCha8Rng::seed_from_u64(4));
        assert!(m.b.amax() <= 30e-6 && m.b.amax() > 0.0);
        assert!((m.s - Matrix3::identity()).amax() <= 0.08);
        let off = MagErrorConfig {
            errors: false,
            ..cfg
        };
        let m = MagModel::new(&off, &mut r, ChaCha8Rng::seed_from_u64(4));
        assert_eq!((m.s, m.b), (Matrix3::identity(), Vector3::zeros()));
    }
}
