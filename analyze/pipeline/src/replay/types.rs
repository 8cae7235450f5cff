//! What a replay produces: windows per sensor with their statistics, pose and references, and
//! per-session totals (samples, dropped, clipped, truncation, notes).

use std::collections::BTreeMap;
use std::path::PathBuf;

use imurig_schemas::{ImuRecord, RigGeometry, SiteRecord, TruncationInfo};
use serde::{Deserialize, Serialize};

use imurig_core::fit::WindowMean;
use imurig_core::segment::{Disagreement, Margins, WindowKind};

/// Where windows come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentSource {
    /// Session events (falls back to signals when a session has none).
    Markers,
    /// The signals alone.
    Signals,
    /// Both, compared (the marker windows are the ones used).
    Both,
}

/// Settings of a replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// Margins cut from marker windows.
    pub margins: Margins,
    /// Where windows come from.
    pub source: SegmentSource,
    /// A reading at or beyond this fraction of the nominal full scale counts as clipped.
    pub clip_fraction: f64,
    /// A static marker window whose accelerometer variance magnitude exceeds this multiple of
    /// the median over the sensor's static windows (same range) is flagged `motion`.
    pub static_motion_multiple: f64,
    /// A spin window whose gyro standard deviation exceeds this fraction of its mean rate is
    /// flagged `motion`.
    pub spin_rel_std: f64,
    /// Moving-window length of the signal segmenter, seconds (converted with the IMU record's
    /// sample rate; 101 samples without one).
    pub signal_window_s: f64,
    /// Boundary shift accepted silently when markers and signals are compared, ns.
    pub compare_tolerance_ns: i64,
    /// Follow the session's marker policy: a session whose `imurig.rig` record states
    /// `spin_settled_s` (the recorder writes `SPIN_BEGIN` after the ramp and that settle
    /// time) gets no spin ramp margin; other sessions get `margins.spin_ramp_ns`. Set to
    /// false when a ramp margin was asked for explicitly (`--ramp-s`).
    pub spin_ramp_from_session: bool,
    /// IMU topics to read (`--topic`, exact names); empty: every `sensor_msgs/msg/Imu` topic.
    pub imu_topics: Vec<String>,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            margins: Margins::default(),
            source: SegmentSource::Markers,
            clip_fraction: 0.995,
            static_motion_multiple: 25.0,
            spin_rel_std: 0.05,
            signal_window_s: 1.0,
            compare_tolerance_ns: 1_500_000_000,
            spin_ramp_from_session: true,
            imu_topics: Vec::new(),
        }
    }
}

/// Where a window was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowOrigin {
    /// From `STATIC_BEGIN`/`END` or `SPIN_BEGIN`/`END`.
    Markers,
    /// From the signal segmenter.
    Signals,
}

/// The pose of the last `POSE_REACHED` event before a window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseInfo {
    /// Pose name.
    pub name: String,
    /// Plan step of the `POSE_REACHED` event.
    pub step_index: u32,
    /// Joint names, chain order.
    pub joint_names: Vec<String>,
    /// Commanded angles, rad.
    pub target_angles_rad: Vec<f64>,
    /// Encoder angles, rad (the achieved pose used for the references).
    pub encoder_angles_rad: Vec<f64>,
    /// Fork inclinometer (x, y), rad; NaN where it cannot read (recorded, not used).
    pub inclinometer_angles_rad: Vec<f64>,
}

/// One window of one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayedWindow {
    /// Session id.
    pub session: String,
    /// Sensor id.
    pub sensor_id: String,
    /// Accelerometer range in use, g (0 = unknown).
    pub accel_range_g: u16,
    /// Gyroscope range in use, deg/s (0 = unknown).
    pub gyro_range_dps: u16,
    /// Markers or signals.
    pub origin: WindowOrigin,
    /// Plan step of the begin marker.
    pub step_index: Option<u32>,
    /// The untrimmed marker span, ns.
    pub marker_span_ns: Option<(i64, i64)>,
    /// Label, kind, trimmed span, statistics, flags.
    pub mean: WindowMean,
    /// Commanded Z rate (rad/s, signed), 0 for static windows.
    pub spin_rate_radps: f64,
    /// Pose at the window.
    pub pose: Option<PoseInfo>,
    /// Accelerometer reference (static windows), m/s^2, sensor frame.
    pub accel_reference: Option<[f64; 3]>,
    /// Gyroscope reference, rad/s, sensor frame.
    pub gyro_reference: Option<[f64; 3]>,
    /// Spin windows: the gyro reference's derivative by a tilt of the spin axis (two
    /// columns, rad/s per rad, sensor frame; see `references::References::gyro_tilt`).
    pub gyro_tilt: Option<[[f64; 3]; 2]>,
    /// Spin windows: the part of the gyro reference the Z rate sets, rad/s, sensor frame
    /// (`references::References::gyro_rate_part`).
    pub gyro_rate_part: Option<[f64; 3]>,
    /// Spin windows: the gyro reference's derivative by the base wobble (two columns;
    /// `references::References::gyro_wobble`).
    pub gyro_wobble: Option<[[f64; 3]; 2]>,
    /// Static windows: the sensor-frame directions of world x and y, which the horizontal
    /// Earth rate is seen through (`references::References::gyro_earth`).
    pub gyro_earth: Option<[[f64; 3]; 2]>,
    /// How the accelerometer reference moves with the rig's geometry errors
    /// (`references::References::accel_geometry`).
    pub accel_geometry: Option<crate::replay::geometry::GeometryColumns>,
    /// The same for the gyroscope reference.
    pub gyro_geometry: Option<crate::replay::geometry::GeometryColumns>,
    /// The sensor's nominal mounting, `sensor_from_fixture`, row-major
    /// (`references::References::sensor_from_fixture`).
    pub sensor_from_fixture: Option<[[f64; 3]; 3]>,
    /// Why there is no reference, when there is none.
    pub reference_note: Option<String>,
    /// Spin marker windows: the raw gyro integrated over the whole untrimmed window, labelled
    /// with the marker's pose name (Ferraris turns such as `x_rot`).
    pub turn: Option<imurig_core::fit::ferraris::RotationIntegral>,
}

impl ReplayedWindow {
    /// Static or spin.
    pub fn kind(&self) -> WindowKind {
        self.mean.kind
    }

    /// Sort key: sensor, start time, kind, label.
    pub(crate) fn sort_key(&self) -> (String, i64, u8, String) {
        (
            self.sensor_id.clone(),
            self.mean.span_ns.0,
            u8::from(self.mean.kind == WindowKind::Spin),
            self.mean.label.clone(),
        )
    }
}

/// Totals of one sensor in one session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SensorTotals {
    /// Samples read.
    pub samples: u64,
    /// Samples missing (sequence gaps).
    pub dropped: u64,
    /// Samples with a clipped axis.
    pub clipped: u64,
    /// Samples whose sequence went backwards.
    pub reordered: u64,
    /// Log times of the sensor's first and last sample, ns (`None` without samples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub span_ns: Option<(i64, i64)>,
}

/// Which segmentation produced a session's windows.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "from")]
pub enum SegmentationUsed {
    /// Session events.
    Markers,
    /// Signals, with the reason (asked for, or no events in the session).
    Signals {
        /// Why.
        reason: String,
    },
}

/// Everything a replay found in one session file.
#[derive(Debug, Clone)]
pub struct SessionReplay {
    /// The file.
    pub path: PathBuf,
    /// `session_id` of the `imurig.session` record.
    pub session_id: String,
    /// Site record, if present.
    pub site: Option<SiteRecord>,
    /// The rig's stated geometry uncertainty and marker policy (`imurig.rig`, format 1.1);
    /// all `None` for 1.0 files, imports and sessions without a rig record.
    pub geometry: RigGeometry,
    /// The Z ratio the session measured in its plan's `[z_rate]` step, with the rig file's
    /// (`imurig.z_rate`); `None` without the step.
    pub z_rate: Option<imurig_core::fit::SessionZRate>,
    /// The rig's name (`imurig.rig`); `None` without a rig record (imports, foreign bags).
    pub rig_name: Option<String>,
    /// IMU records by sensor id.
    pub imus: BTreeMap<String, ImuRecord>,
    /// Datasheet noise per sensor id from the `imurig.imu.<id>` records (absent keys: `None`).
    pub imu_noise: BTreeMap<String, imurig_schemas::ImuNoise>,
    /// Which segmentation the windows come from.
    pub segmentation: SegmentationUsed,
    /// Windows used for fitting (sorted by sensor, start, kind, label).
    pub windows: Vec<ReplayedWindow>,
    /// Signal windows when markers and signals were both asked for.
    pub signal_windows: Vec<ReplayedWindow>,
    /// Disagreements of markers and signals per sensor (only with [`SegmentSource::Both`]).
    pub disagreements: BTreeMap<String, Vec<Disagreement>>,
    /// Totals per sensor.
    pub sensors: BTreeMap<String, SensorTotals>,
    /// Log times of the first and last message of any topic, ns (`None` for no message): the
    /// session's extent, against which each sensor's stream is checked
    /// ([`SessionReplay::stopped_streams`]).
    pub log_span_ns: Option<(i64, i64)>,
    /// Where the file stops, if it is truncated.
    pub truncated: Option<TruncationInfo>,
    /// Things worth telling the operator (faults, unmatched markers, missing records).
    pub notes: Vec<String>,
}

/// A sensor stream that ends more than this before the session's last message has stopped
/// mid-session (the recorder stops the streams last, right before `SESSION_END`), 2 s.
pub const STREAM_END_TOLERANCE_NS: i64 = 2_000_000_000;

impl SessionReplay {
    /// Sensors whose stream ended more than [`STREAM_END_TOLERANCE_NS`] before the session's
    /// last message, one line each naming the sensor, when its stream ended and the session
    /// end (seconds from the first message). Windows after the stop have no samples of it:
    /// data lost (exit code 3).
    pub fn stopped_streams(&self) -> Vec<String> {
        let Some((start, end)) = self.log_span_ns else {
            return Vec::new();
        };
        let secs = |t: i64| (t - start) as f64 * 1e-9;
        self.sensors
            .iter()
            .filter_map(|(id, tot)| {
                let (_, last) = tot.span_ns?;
                (end - last > STREAM_END_TOLERANCE_NS).then(|| {
                    format!(
                        "sensor {id}: stream stopped at {:.1} s, {:.1} s before the session end \
                         ({:.1} s); later windows have no samples of it",
                        secs(last),
                        secs(end) - secs(last),
                        secs(end)
                    )
                })
            })
            .collect()
    }
}
