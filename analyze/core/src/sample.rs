//! The one input record of the numeric core: a timestamped IMU sample.

/// One IMU sample as the segmenter and the accumulators see it.
///
/// Units are whatever the caller feeds (SI from a session replay, raw counts from an
/// archived log); every threshold in the configuration is in the same units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time stamp, nanoseconds on the session clock.
    pub t_ns: i64,
    /// Accelerometer reading (x, y, z).
    pub accel: [f64; 3],
    /// Gyroscope reading (x, y, z).
    pub gyro: [f64; 3],
}

impl Sample {
    /// Builds a sample.
    pub fn new(t_ns: i64, accel: [f64; 3], gyro: [f64; 3]) -> Self {
        Self { t_ns, accel, gyro }
    }
}

/// Absolute limits beyond which a reading counts as clipped (saturated).
///
/// A reading is clipped when any axis reaches `min` or `max` (inclusive), e.g. the full-scale
/// codes of the range in use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipLimits {
    /// Accelerometer lower and upper limit, per axis the same.
    pub accel: (f64, f64),
    /// Gyroscope lower and upper limit.
    pub gyro: (f64, f64),
}

impl ClipLimits {
    /// True when any axis of the sample touches a limit.
    pub fn is_clipped(&self, s: &Sample) -> bool {
        s.accel
            .iter()
            .any(|&v| v <= self.accel.0 || v >= self.accel.1)
            || s.gyro.iter().any(|&v| v <= self.gyro.0 || v >= self.gyro.1)
    }
}
