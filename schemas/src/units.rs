//! Units and physical constants shared by the recorder and the analyzer.
//!
//! Inside imurig everything is SI (m/s^2, rad/s, T, s, rad); degrees and g appear only at
//! the edges (configuration, plans, command-line options, reports). These are the one set of
//! constants and conversions for those edges.

/// Standard gravity, m/s^2: the definition of the unit g (not local gravity).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// Degrees to radians (`PI / 180`, the factor [`f64::to_radians`] uses).
pub const DEG_TO_RAD: f64 = std::f64::consts::PI / 180.0;

/// Multiples of standard gravity to m/s^2.
pub fn g_to_mps2(g: f64) -> f64 {
    g * STANDARD_GRAVITY_MPS2
}

/// m/s^2 to multiples of standard gravity.
pub fn mps2_to_g(mps2: f64) -> f64 {
    mps2 / STANDARD_GRAVITY_MPS2
}

/// Degrees per second to radians per second.
pub fn dps_to_radps(dps: f64) -> f64 {
    dps * DEG_TO_RAD
}

/// Radians per second to degrees per second.
pub fn radps_to_dps(radps: f64) -> f64 {
    radps.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::float_cmp)] // exact: each conversion is one multiplication
    fn conversions_are_one_multiplication() {
        assert_eq!(g_to_mps2(1.0), 9.806_65);
        assert_eq!(mps2_to_g(STANDARD_GRAVITY_MPS2), 1.0);
        assert_eq!(dps_to_radps(90.0), 90f64.to_radians());
        assert!((radps_to_dps(std::f64::consts::PI) - 180.0).abs() < 1e-12);
    }
}
