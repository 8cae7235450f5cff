//! The imurig session format: topics, message types, `ros2msg` schema text, a ROS 2 CDR codec,
//! metadata keys, the format version, and an MCAP session writer and streaming reader.
//!
//! This crate is the only place that defines these things; the recorder (`imurig-capture`)
//! writes sessions with [`SessionWriter`] and the analyzer (`imurig-analyze`) reads them with
//! [`SessionReader`]. The format itself is described in `schemas/README.md` for people writing
//! their own readers or writers.
//!
//! # Why a hand-written CDR codec
//! The analyzer decodes millions of IMU samples per session. [`decode_imu_sample`] borrows the
//! frame id from the payload and returns plain numbers, so the hot path does not allocate
//! (a test with a counting allocator proves it). The `cdr` crate goes through serde with owned
//! `String`s and is no longer maintained; the subset of CDR that ROS 2 messages need (aligned
//! little-endian primitives, strings, sequences, fixed arrays) is small, and golden-byte tests
//! pin our wire format.
//!
//! # Example
//! ```
//! use imurig_schemas::{
//!     Header, Imu, Message, SessionReader, SessionRecord, SessionWriter, Source,
//!     decode_imu_sample, topics,
//! };
//!
//! # fn main() -> imurig_schemas::Result<()> {
//! let session = SessionRecord {
//!     session_id: "demo".into(),
//!     start_time: "2026-01-01T00:00:00Z".into(),
//!     start_time_ns: 1_767_225_600_000_000_000,
//!     software: "doc".into(),
//!     software_version: "0".into(),
//!     plan: "none".into(),
//!     run_index: 0,
//!     source: Source::Sim,
//! };
//! let dir = std::env::temp_dir().join(format!("imurig-doc-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir).map_err(|e| imurig_schemas::Error::Io { context: "mkdir".into(), source: e })?;
//! let path = dir.join("demo.mcap");
//! let mut w = SessionWriter::create(&path, &session)?;
//! let imu = Imu::new(Header::new(1_000, "imu0"), [0.0, 0.0, 9.81], [0.0, 0.0, 0.1]);
//! w.write_imu("imu0", 5_000, 17, &imu)?;
//! w.finish()?;
//!
//! let mut r = SessionReader::open(&path)?;
//! assert!(r.truncated().is_none());
//! let msg = r.next_message()?.expect("one message");
//! assert_eq!(msg.topic(), topics::imu("imu0"));
//! assert_eq!(msg.sequence, 17);
//! let sample = msg.imu_sample()?; // no allocation
//! assert_eq!(sample.accel_mps2, [0.0, 0.0, 9.81]);
//! assert_eq!(sample.frame_id, "imu0");
//!
//! // The same decoder works on any CDR payload.
//! assert_eq!(decode_imu_sample(&imu.to_cdr())?.gyro_radps[2], 0.1);
//! # let _ = std::fs::remove_dir_all(&dir);
//! # Ok(())
//! # }
//! ```

pub mod attachments;
pub mod cdr;
mod error;
pub mod exit;
pub mod messages;
pub mod metadata;
pub mod reader;
pub mod rig;
pub mod schema_text;
pub mod time;
pub mod topics;
pub use imurig_units as units;
mod version;
pub mod writer;

pub use cdr::{CdrReader, CdrWriter};
pub use error::{Error, Result};
pub use messages::{
    Direction, EventKind, Header, Imu, ImuSample, InclinometerReading, JointState, MagneticField,
    Message, PlanStep, Quaternion, SerialTraffic, SessionEvent, Temperature, Time, Vector3,
    decode_imu_sample, decode_imu_sample_full,
};
pub use metadata::{
    ImuNoise, ImuRecord, MetadataMap, NoiseTerms, RigGeometry, RigRecord, SessionRecord,
    SiteRecord, Source, Z_RATE_DISAGREE_SIGMA, ZRateRecord,
};
pub use reader::{
    AttachmentInfo, ChannelInfo, RawMessage, ReadOptions, SessionReader, TruncationInfo,
};
pub use version::{FORMAT_VERSION, FormatVersion};
pub use writer::{SessionWriter, WriterOptions};
