//! Tolerance spec for the fleet overview, read from TOML, in two kinds of keys (see
//! [`crate::verdict`]): datasheet tolerances of the raw sensor (`max_scale_error_ppm`,
//! `max_misalignment_mrad`, `max_bias_*`: information only) and acceptance limits of the
//! calibration (residual, reduced chi-square, standard errors, repeatability, calibrated
//! error: a value over one of them rejects the calibration).
//!
//! The default is `analyze/report/assets/spec_default.toml` (embedded), which documents every key and
//! its definition. Keys are optional (absent = not checked); unknown keys are an error.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The embedded default spec text.
pub const DEFAULT_SPEC_TOML: &str = include_str!("../assets/spec_default.toml");

/// Accelerometer tolerances (mg for biases and residuals).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelTolerances {
    /// Largest `|S_ii - 1|`, ppm.
    pub max_scale_error_ppm: Option<f64>,
    /// Largest `|S_ij|`, i != j, mrad.
    pub max_misalignment_mrad: Option<f64>,
    /// Largest `|b_i|`, mg.
    pub max_bias_mg: Option<f64>,
    /// Fit residual RMS, mg.
    pub max_residual_mg: Option<f64>,
    /// Reduced chi-square of the fit (when the fit reports one).
    #[serde(default)]
    pub max_reduced_chi2: Option<f64>,
    /// Largest standard error of `S_ii`, ppm.
    #[serde(default)]
    pub max_scale_std_ppm: Option<f64>,
    /// Largest standard error of `b_i`, mg.
    #[serde(default)]
    pub max_bias_std_mg: Option<f64>,
    /// Largest standard deviation of `S_ii` over sessions, ppm.
    pub max_repeatability_scale_ppm: Option<f64>,
    /// Largest standard deviation of `b_i` over sessions, mg.
    pub max_repeatability_bias_mg: Option<f64>,
    /// Largest calibrated percent error, %.
    pub max_calibrated_percent_error: Option<f64>,
    /// Smallest chi-square p-value of the fleet fit (the error model must explain the
    /// residuals), e.g. 1e-3.
    pub min_chi2_p_value: Option<f64>,
}

/// Gyroscope tolerances (deg/s for biases and residuals).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroTolerances {
    /// Largest `|S_ii - 1|`, ppm.
    pub max_scale_error_ppm: Option<f64>,
    /// Largest `|S_ij|`, i != j, mrad.
    pub max_misalignment_mrad: Option<f64>,
    /// Largest `|b_i|`, deg/s.
    pub max_bias_dps: Option<f64>,
    /// Fit residual RMS, deg/s.
    pub max_residual_dps: Option<f64>,
    /// Reduced chi-square of the fit (when the fit reports one).
    #[serde(default)]
    pub max_reduced_chi2: Option<f64>,
    /// Largest standard error of `S_ii`, ppm.
    #[serde(default)]
    pub max_scale_std_ppm: Option<f64>,
    /// Largest standard error of `b_i`, deg/s.
    #[serde(default)]
    pub max_bias_std_dps: Option<f64>,
    /// Largest standard deviation of `S_ii` over sessions, ppm.
    pub max_repeatability_scale_ppm: Option<f64>,
    /// Largest standard deviation of `b_i` over sessions, deg/s.
    pub max_repeatability_bias_dps: Option<f64>,
    /// Largest calibrated percent error, %.
    pub max_calibrated_percent_error: Option<f64>,
    /// Smallest chi-square p-value of the fleet fit, e.g. 1e-3.
    pub min_chi2_p_value: Option<f64>,
}

/// A whole spec file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// `[accelerometer]` section.
    #[serde(default)]
    pub accelerometer: AccelTolerances,
    /// `[gyroscope]` section.
    #[serde(default)]
    pub gyroscope: GyroTolerances,
}

/// Instrument-independent view used by the checks (bias and residual in display units).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    /// ppm.
    pub scale_ppm: Option<f64>,
    /// mrad.
    pub misalignment_mrad: Option<f64>,
    /// mg or deg/s.
    pub bias: Option<f64>,
    /// mg or deg/s.
    pub residual: Option<f64>,
    /// Reduced chi-square.
    pub reduced_chi2: Option<f64>,
    /// Standard error of `S_ii`, ppm.
    pub scale_std_ppm: Option<f64>,
    /// Standard error of `b_i`, mg or deg/s.
    pub bias_std: Option<f64>,
    /// ppm.
    pub repeat_scale_ppm: Option<f64>,
    /// mg or deg/s.
    pub repeat_bias: Option<f64>,
    /// %.
    pub calibrated_percent: Option<f64>,
    /// Smallest accepted chi-square p-value.
    pub min_chi2_p_value: Option<f64>,
}

impl Spec {
    /// Parses spec TOML.
    pub fn from_toml(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::invalid("spec file", "valid spec TOML", e))
    }

    /// The embedded default.
    pub fn default_spec() -> Result<Self> {
        Self::from_toml(DEFAULT_SPEC_TOML)
    }

    /// Limits for an instrument.
    pub fn limits(&self, instrument: imurig_core::fit::Instrument) -> Limits {
        match instrument {
            imurig_core::fit::Instrument::Accelerometer => {
                let a = &self.accelerometer;
                Limits {
                    scale_ppm: a.max_scale_error_ppm,
                    misalignment_mrad: a.max_misalignment_mrad,
                    bias: a.max_bias_mg,
                    residual: a.max_residual_mg,
                    reduced_chi2: a.max_reduced_chi2,
                    scale_std_ppm: a.max_scale_std_ppm,
                    bias_std: a.max_bias_std_mg,
                    repeat_scale_ppm: a.max_repeatability_scale_ppm,
                    repeat_bias: a.max_repeatability_bias_mg,
                    calibrated_percent: a.max_calibrated_percent_error,
                    min_chi2_p_value: a.min_chi2_p_value,
                }
            }
            imurig_core::fit::Instrument::Gyroscope => {
                let g = &self.gyroscope;
                Limits {
                    scale_ppm: g.max_scale_error_ppm,
                    misalignment_mrad: g.max_misalignment_mrad,
                    bias: g.max_bias_dps,
                    residual: g.max_residual_dps,
                    reduced_chi2: g.max_reduced_chi2,
                    scale_std_ppm: g.max_scale_std_ppm,
                    bias_std: g.max_bias_std_dps,
                    repeat_scale_ppm: g.max_repeatability_scale_ppm,
                    repeat_bias: g.max_repeatability_bias_dps,
                    calibrated_percent: g.max_calibrated_percent_error,
                    min_chi2_p_value: g.min_chi2_p_value,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chi_square_gate_is_read_per_instrument() {
        let s = Spec::from_toml("[gyroscope]\nmin_chi2_p_value = 1e-3\n").unwrap();
        let g = s.limits(imurig_core::fit::Instrument::Gyroscope);
        assert!(g.min_chi2_p_value.is_some_and(|p| (p - 1e-3).abs() < 1e-18));
        let a = s.limits(imurig_core::fit::Instrument::Accelerometer);
        assert!(a.min_chi2_p_value.is_none());
        assert!(
            Spec::default_spec()
                .unwrap()
                .gyroscope
                .min_chi2_p_value
                .is_none()
        );
    }

    #[test]
    fn default_parses_and_unknown_keys_fail() {
        let s = Spec::default_spec().unwrap();
        assert_eq!(s.accelerometer.max_bias_mg, Some(100.0));
        assert_eq!(s.gyroscope.max_bias_dps, Some(5.0));
        assert!(Spec::from_toml("[accelerometer]\nmax_bias_dps = 1.0\n").is_err());
        let partial = Spec::from_toml("[gyroscope]\nmax_bias_dps = 1.0\n").unwrap();
        assert_eq!(partial.accelerometer, AccelTolerances::default());
    }
}
