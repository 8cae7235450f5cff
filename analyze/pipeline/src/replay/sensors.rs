//! Per-sensor state during a replay: the ranges in use (from the IMU record, then
//! `RANGE_CHANGE` events), clip limits, sequence-gap counting and totals.

use imurig_schemas::ImuRecord;

use imurig_core::sample::Sample;

/// Standard gravity used to turn a range in g into m/s^2 (the nominal device conversion).
pub use imurig_schemas::units::STANDARD_GRAVITY_MPS2;

/// Range label of an accelerometer range, e.g. `"2g"`; `"unknown"` for 0.
pub fn accel_range_label(g: u16) -> String {
    if g == 0 {
        "unknown".to_owned()
    } else {
        format!("{g}g")
    }
}

/// Range label of a gyroscope range, e.g. `"250dps"`; `"unknown"` for 0.
pub fn gyro_range_label(dps: u16) -> String {
    if dps == 0 {
        "unknown".to_owned()
    } else {
        format!("{dps}dps")
    }
}

/// Maps a sensor's device time stamps (`header.stamp`) onto the session clock: the offset of
/// the first sample (log time minus stamp) is added to every stamp, and the result never goes
/// backwards. Host receive times (MCAP log time) arrive in bursts when a serial driver reads
/// several frames at once (intervals of 0, 10, 16 ms for a 100 Hz sensor), which looks like
/// missing samples to a detector and jitters integrals; the device clock is regular. Used by
/// the signal segmenter, the gravity-norm motions and the Ferraris turn integrals; marker
/// windows select samples by log time, the clock of the events.
#[derive(Debug, Clone, Copy, Default)]
pub struct DeviceClock {
    offset_ns: Option<i64>,
    last_ns: i64,
}

impl DeviceClock {
    /// Session-clock time of a sample with device stamp `stamp_ns` received at `log_ns`.
    pub fn time(&mut self, stamp_ns: i64, log_ns: i64) -> i64 {
        let offset = *self
            .offset_ns
            .get_or_insert_with(|| log_ns.saturating_sub(stamp_ns));
        let t = stamp_ns.saturating_add(offset).max(self.last_ns);
        self.last_ns = t;
        t
    }
}

/// One sensor's running state.
#[derive(Debug, Clone)]
pub struct SensorState {
    /// Sensor id.
    pub id: String,
    /// Accelerometer range in use, g (0 = unknown).
    pub accel_range_g: u16,
    /// Gyroscope range in use, deg/s (0 = unknown).
    pub gyro_range_dps: u16,
    /// Fraction of full scale from which a reading counts as clipped.
    clip_fraction: f64,
    last_sequence: Option<u32>,
    /// Samples read.
    pub samples: u64,
    /// Samples missing according to sequence gaps.
    pub dropped: u64,
    /// Samples with a clipped axis.
    pub clipped: u64,
    /// Samples whose sequence number went backwards (reordered or repeated).
    pub reordered: u64,
    /// Device clock mapped onto the session clock.
    pub clock: DeviceClock,
    /// Log times of the first and last sample, ns.
    pub span_ns: Option<(i64, i64)>,
}

impl SensorState {
    /// Initial state from the IMU record (ranges unknown without one).
    pub fn new(id: &str, record: Option<&ImuRecord>, clip_fraction: f64) -> Self {
        Self {
            id: id.to_owned(),
            accel_range_g: record.map_or(0, |r| r.accel_range_g),
            gyro_range_dps: record.map_or(0, |r| r.gyro_range_dps),
            clip_fraction,
            last_sequence: None,
            samples: 0,
            dropped: 0,
            clipped: 0,
            reordered: 0,
            clock: DeviceClock::default(),
            span_ns: None,
        }
    }

    /// The totals a replay reports.
    pub fn totals(&self) -> super::SensorTotals {
        super::SensorTotals {
            samples: self.samples,
            dropped: self.dropped,
            clipped: self.clipped,
            reordered: self.reordered,
            span_ns: self.span_ns,
        }
    }

    /// Applies a range change (0 = unchanged).
    pub fn set_ranges(&mut self, accel_range_g: u16, gyro_range_dps: u16) {
        if accel_range_g != 0 {
            self.accel_range_g = accel_range_g;
        }
        if gyro_range_dps != 0 {
            self.gyro_range_dps = gyro_range_dps;
        }
    }

    /// Registers a sample's sequence number; returns how many samples are missing before it.
    /// The sequence may wrap; a step back counts as reordered, not as a gap.
    pub fn sequence(&mut self, seq: u32) -> u64 {
        let gap = match self.last_sequence {
            None => 0,
            Some(last) => {
                let d = seq.wrapping_sub(last);
                if d == 0 || d > u32::MAX / 2 {
                    self.reordered += 1;
                    return 0;
                }
                u64::from(d - 1)
            }
        };
        self.last_sequence = Some(seq);
        self.dropped += gap;
        gap
    }

    /// True when any axis is at or beyond `clip_fraction` of the nominal full scale.
    pub fn is_clipped(&self, s: &Sample) -> bool {
        let a_lim = f64::from(self.accel_range_g) * STANDARD_GRAVITY_MPS2 * self.clip_fraction;
        let g_lim = f64::from(self.gyro_range_dps).to_radians() * self.clip_fraction;
        (self.accel_range_g > 0 && s.accel.iter().any(|v| v.abs() >= a_lim))
            || (self.gyro_range_dps > 0 && s.gyro.iter().any(|v| v.abs() >= g_lim))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_wraps_and_reorders() {
        let mut s = SensorState::new("a", None, 0.99);
        assert_eq!(s.sequence(u32::MAX - 1), 0);
        assert_eq!(s.sequence(u32::MAX), 0);
        assert_eq!(s.sequence(2), 2); // 0 and 1 missing
        assert_eq!(s.sequence(1), 0);
        assert_eq!(s.reordered, 1);
        assert_eq!(s.dropped, 2);
    }

    #[test]
    fn device_clock_follows_stamps_from_the_first_offset_and_never_goes_back() {
        let mut c = DeviceClock::default();
        assert_eq!(c.time(1_000, 5_000), 5_000);
        assert_eq!(c.time(11_000, 5_000), 15_000); // burst: same log time, stamp advances
        assert_eq!(c.time(21_000, 31_000), 25_000);
        assert_eq!(c.time(20_000, 31_000), 25_000); // a stamp going back is held
    }

    #[test]
    fn clipping_uses_the_range_in_use() {
        let mut s = SensorState::new("a", None, 0.99);
        let big = Sample::new(0, [0.0, 0.0, 19.7], [0.0; 3]);
        assert!(!s.is_clipped(&big), "unknown range never clips");
        s.set_ranges(2, 250);
        assert!(s.is_clipped(&big));
        s.set_ranges(4, 0);
        assert!(!s.is_clipped(&big));
        assert_eq!(s.gyro_range_dps, 250);
        let fast = Sample::new(0, [0.0; 3], [0.0, 0.0, -250f64.to_radians()]);
        assert!(s.is_clipped(&fast));
        assert_eq!(accel_range_label(4), "4g");
        assert_eq!(gyro_range_label(0), "unknown");
    }
}
