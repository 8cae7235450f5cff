//! The report's groups (sensor, instrument, range) and the per-session values of a
//! calibration it reads: the types that the analysis, the reading of given calibrations and
//! the rendering share.

use imurig_core::fit::{Calibration, Instrument};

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

/// What the report reads of one per-session calibration: `S`, `C`, `b` and the sessions it
/// came from (the repeatability statistics and plot). A whole [`Calibration`] also carries
/// its covariance and texts that the report does not read per session.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionValues {
    /// Sessions the calibration came from.
    pub sessions: Vec<String>,
    /// Scale and misalignment, row-major.
    pub s: [[f64; 3]; 3],
    /// Correction matrix `S^-1`, row-major.
    pub c: [[f64; 3]; 3],
    /// Bias, SI.
    pub b: [f64; 3],
}

impl SessionValues {
    /// The values of a calibration.
    pub fn of(c: &Calibration) -> Self {
        Self {
            sessions: c.sessions.clone(),
            s: c.s,
            c: c.c,
            b: c.b,
        }
    }
}
