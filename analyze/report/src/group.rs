//! The report's groups (sensor, instrument, range) and what it keeps of a group's
//! per-session calibrations (their [`Repeatability`], in bounded memory): the types that the
//! analysis, the reading of given calibrations and the rendering share.

use imurig_core::fit::{Calibration, Instrument};

use crate::bounded::{FirstNames, MeanStd, Running};
use crate::input::SessionWindows;

/// Sensor, instrument and range.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GroupKey {
    /// Sensor id.
    pub sensor_id: String,
    /// Instrument (`accelerometer` sorts before `gyroscope`).
    pub instrument: InstrumentOrd,
    /// Range label.
    pub range: String,
}

/// [`Instrument`] with an order (accelerometer first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum InstrumentOrd {
    /// Accelerometer.
    Accelerometer,
    /// Gyroscope.
    Gyroscope,
}

impl From<Instrument> for InstrumentOrd {
    fn from(i: Instrument) -> Self {
        match i {
            Instrument::Accelerometer => Self::Accelerometer,
            Instrument::Gyroscope => Self::Gyroscope,
        }
    }
}

impl GroupKey {
    /// The instrument.
    pub fn instrument(&self) -> Instrument {
        match self.instrument {
            InstrumentOrd::Accelerometer => Instrument::Accelerometer,
            InstrumentOrd::Gyroscope => Instrument::Gyroscope,
        }
    }

    /// `imu0_accelerometer_2g`, used for file names and anchors.
    pub fn slug(&self) -> String {
        crate::table::slug(&format!(
            "{}_{}_{}",
            self.sensor_id,
            self.instrument().name(),
            self.range
        ))
    }

    /// The group of a calibration.
    pub fn of(c: &Calibration) -> Self {
        Self {
            sensor_id: c.sensor_id.clone(),
            instrument: c.instrument.into(),
            range: c.range.clone(),
        }
    }

    /// The group of a session's window means.
    pub fn of_windows(s: &SessionWindows) -> Self {
        Self {
            sensor_id: s.sensor_id.clone(),
            instrument: s.instrument.into(),
            range: s.range.clone(),
        }
    }

    /// `imu0 accelerometer 2g`.
    pub fn title(&self) -> String {
        format!(
            "{} {} {}",
            self.sensor_id,
            self.instrument().name(),
            self.range
        )
    }
}

/// Repeatability of one group over its per-session calibrations, accumulated one
/// calibration at a time in bounded memory ([`Running`] per entry).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Repeatability {
    /// The first session names (sorted) of the calibrations that entered.
    pub sessions: FirstNames,
    /// Per entry of `S`.
    pub s: [[Running; 3]; 3],
    /// Per entry of `C`.
    pub c: [[Running; 3]; 3],
    /// Per entry of `b`, SI.
    pub b: [Running; 3],
}

/// The statistics of a [`Repeatability`]: mean and sample standard deviation per entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RepeatStats {
    /// Per entry of `S`.
    pub s: [[MeanStd; 3]; 3],
    /// Per entry of `C`.
    pub c: [[MeanStd; 3]; 3],
    /// Per entry of `b`, SI.
    pub b: [MeanStd; 3],
}

impl Repeatability {
    /// Adds one per-session calibration.
    pub fn add(&mut self, cal: &Calibration) {
        for s in &cal.sessions {
            self.sessions.add(s);
        }
        for (row, (s, c)) in self.s.iter_mut().zip(&mut self.c).enumerate() {
            for col in 0..3 {
                s[col].push(cal.s[row][col]);
                c[col].push(cal.c[row][col]);
            }
        }
        for (b, v) in self.b.iter_mut().zip(cal.b) {
            b.push(v);
        }
    }

    /// Calibrations added.
    pub fn n(&self) -> usize {
        self.b[0].n()
    }

    /// Mean and sample standard deviation of every entry.
    pub fn stats(&self) -> RepeatStats {
        let mat = |m: &[[Running; 3]; 3]| m.each_ref().map(|r| r.each_ref().map(Running::stats));
        RepeatStats {
            s: mat(&self.s),
            c: mat(&self.c),
            b: self.b.each_ref().map(Running::stats),
        }
    }
}
