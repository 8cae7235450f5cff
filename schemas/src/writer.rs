//! [`SessionWriter`]: writes a session MCAP file.
//!
//! - profile `ros2`, message encoding `cdr`, schema encoding `ros2msg`;
//! - a schema and a channel per topic, registered on the topic's first message; every
//!   channel carries `offered_qos_profiles` ([`OFFERED_QOS_PROFILES`], as rosbag2's MCAP
//!   storage plugin writes it) and, for topics made from a sensor id or device name, the
//!   original name under [`topics::CHANNEL_NAME_KEY`];
//! - log times (and attachment times) in Unix epoch nanoseconds: the callers give session
//!   times and the writer adds [`SessionRecord::start_time_ns`];
//! - the `imurig.session` metadata record right after the MCAP header (so a truncated file
//!   still says what it is and which format version it uses);
//! - zstd chunks, closed when the log times in the chunk span [`WriterOptions::chunk_span_ns`]
//!   (1 s) or the chunk holds [`WriterOptions::chunk_bytes`] (4 MiB) of uncompressed records,
//!   and then flushed to the operating system (and, for files, `fsync`ed), so a crash loses at
//!   most the open chunk: about a second.
//!
//! The chunk rule uses log time, not the wall clock, so the simulator's output stays
//! deterministic. When no message arrives for a while the open chunk stays open: call
//! [`SessionWriter::flush`] from the recorder's idle or fault path.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use mcap::records::MessageHeader;

use crate::cdr::CdrWriter;
use crate::error::{Error, Result};
use crate::messages::{
    Imu, InclinometerReading, JointState, MagneticField, Message, PlanStep, SerialTraffic,
    SessionEvent, Temperature,
};
use crate::metadata::{MetadataMap, SessionRecord, names};
use crate::topics;

/// MCAP profile written in the header.
pub const PROFILE: &str = "ros2";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "cdr";
/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "ros2msg";

/// Channel metadata key of the `QoS` profiles (the MCAP `ros2` profile requires it).
pub const QOS_KEY: &str = "offered_qos_profiles";

/// The `offered_qos_profiles` value of every channel: one profile, in the YAML form rosbag2
/// (Humble's `rosbag2_storage_mcap`, metadata version 8, read by every later distribution)
/// writes for a topic recorded from a publisher: history and depth unknown to discovery
/// (`3`, `0`), reliable (`1`), volatile (`2`), automatic liveliness (`1`), infinite deadline,
/// lifespan and lease duration (`RMW_DURATION_INFINITE` as seconds and nanoseconds).
pub const OFFERED_QOS_PROFILES: &str = "- history: 3
  depth: 0
  reliability: 1
  durability: 2
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: 1
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false";

/// Tunables of [`SessionWriter`].
#[derive(Debug, Clone)]
pub struct WriterOptions {
    /// Close the chunk once its messages' log times span this many nanoseconds (1 s).
    pub chunk_span_ns: u64,
    /// Close the chunk once it holds this many uncompressed bytes (4 MiB).
    pub chunk_bytes: u64,
    /// zstd level (0 = zstd default).
    pub compression_level: u32,
    /// `fsync` the file after each chunk (only for [`SessionWriter::create`]).
    pub sync_chunks: bool,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            chunk_span_ns: 1_000_000_000,
            chunk_bytes: 4 * 1024 * 1024,
            compression_level: 0,
            sync_chunks: true,
        }
    }
}

#[derive(Debug, Default)]
struct OpenChunk {
    min_log_ns: u64,
    max_log_ns: u64,
    bytes: u64,
    messages: u64,
}

/// Writes one session. Finish it with [`SessionWriter::finish`]; dropping it unfinished tries
/// to finish it (errors are then lost).
pub struct SessionWriter<W: Write + Seek = BufWriter<File>> {
    mcap: Option<mcap::Writer<W>>,
    /// topic -> (channel id, type name, original name)
    channels: BTreeMap<String, (u16, &'static str, Option<String>)>,
    schemas: BTreeMap<&'static str, u16>,
    sequences: BTreeMap<String, u32>,
    chunk: OpenChunk,
    options: WriterOptions,
    sync: Option<File>,
    cdr: CdrWriter,
    what: String,
    /// [`SessionRecord::start_time_ns`], added to every log time.
    origin_ns: u64,
}

impl SessionWriter<BufWriter<File>> {
    /// Creates (truncates) `path` and writes the header and the session record.
    pub fn create(path: impl AsRef<Path>, session: &SessionRecord) -> Result<Self> {
        Self::create_with_options(path, session, WriterOptions::default())
    }

    /// [`Self::create`] with explicit options.
    pub fn create_with_options(
        path: impl AsRef<Path>,
        session: &SessionRecord,
        options: WriterOptions,
    ) -> Result<Self> {
        let path = path.as_ref();
        let what = path.display().to_string();
        let file = File::create(path).map_err(|e| Error::io(format!("creating {what}"), e))?;
        let sync = if options.sync_chunks {
            Some(
                file.try_clone()
                    .map_err(|e| Error::io(format!("cloning handle of {what}"), e))?,
            )
        } else {
            None
        };
        let mut w = Self::with_name(BufWriter::new(file), session, options, what)?;
        w.sync = sync;
        Ok(w)
    }
}

impl<W: Write + Seek> SessionWriter<W> {
    /// Writes a session into any seekable sink (e.g. `Cursor<Vec<u8>>`).
    pub fn new(sink: W, session: &SessionRecord, options: WriterOptions) -> Result<Self> {
        Self::with_name(sink, session, options, "session".to_owned())
    }

    fn with_name(
        sink: W,
        session: &SessionRecord,
        options: WriterOptions,
        what: String,
    ) -> Result<Self> {
        let opts = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(concat!("imurig-schemas ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(options.compression_level)
            // Single-threaded: the output must not depend on the machine's core count.
            .compression_threads(0)
            // Chunks are closed by this writer (time span or size), not by the library.
            .chunk_size(None);
        let mcap = opts
            .create(sink)
            .map_err(|e| Error::mcap(format!("{what}: writing the MCAP header"), e))?;
        let mut w = Self {
            mcap: Some(mcap),
            channels: BTreeMap::new(),
            schemas: BTreeMap::new(),
            sequences: BTreeMap::new(),
            chunk: OpenChunk::default(),
            options,
            sync: None,
            cdr: CdrWriter::new(),
            what,
            origin_ns: session.start_time_ns,
        };
        w.write_metadata(names::SESSION, &session.to_map())?;
        Ok(w)
    }

    fn mcap(&mut self) -> Result<&mut mcap::Writer<W>> {
        self.mcap
            .as_mut()
            .ok_or(Error::WriterClosed("already finished"))
    }

    fn channel<M: Message>(&mut self, topic: &str, name: Option<&str>) -> Result<u16> {
        if let Some((id, ty, first)) = self.channels.get(topic) {
            if let (Some(first), Some(second)) = (first, name)
                && first != second
            {
                return Err(Error::NameClash {
                    topic: topic.to_owned(),
                    first: first.clone(),
                    second: second.to_owned(),
                });
            }
            let (id, ty) = (*id, *ty);
            if ty != M::TYPE_NAME {
                return Err(Error::WrongType {
                    path: None,
                    topic: topic.to_owned(),
                    expected: ty.to_owned(),
                    found: M::TYPE_NAME.to_owned(),
                });
            }
            return Ok(id);
        }
        let what = format!("{}: registering topic {topic}", self.what);
        let schema_id = if let Some(&id) = self.schemas.get(M::TYPE_NAME) {
            id
        } else {
            let id = self
                .mcap()?
                .add_schema(M::TYPE_NAME, SCHEMA_ENCODING, M::SCHEMA_TEXT.as_bytes())
                .map_err(|e| Error::mcap(what.clone(), e))?;
            self.schemas.insert(M::TYPE_NAME, id);
            id
        };
        let mut meta = BTreeMap::new();
        meta.insert(QOS_KEY.to_owned(), OFFERED_QOS_PROFILES.to_owned());
        if let Some(n) = name {
            meta.insert(topics::CHANNEL_NAME_KEY.to_owned(), n.to_owned());
        }
        let id = self
            .mcap()?
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &meta)
            .map_err(|e| Error::mcap(what, e))?;
        self.channels.insert(
            topic.to_owned(),
            (id, M::TYPE_NAME, name.map(str::to_owned)),
        );
        Ok(id)
    }

    /// Writes `msg` on `topic`. `log_time_ns` is the host receive time on the session clock
    /// (ns since the session start; the file holds `start_time_ns` + it); `sequence` is the
    /// device's sequence number (or a per-topic counter for host-generated topics).
    pub fn write<M: Message>(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        sequence: u32,
        msg: &M,
    ) -> Result<()> {
        self.write_named(topic, None, log_time_ns, sequence, msg)
    }

    fn write_named<M: Message>(
        &mut self,
        topic: &str,
        name: Option<&str>,
        log_time_ns: u64,
        sequence: u32,
        msg: &M,
    ) -> Result<()> {
        let channel_id = self.channel::<M>(topic, name)?;
        self.cdr.reset();
        msg.encode(&mut self.cdr);
        let file_time = self.origin_ns.saturating_add(log_time_ns);
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: file_time,
            publish_time: file_time,
        };
        let len = self.cdr.as_bytes().len() as u64;
        let Self {
            mcap, cdr, what, ..
        } = self;
        let mcap = mcap
            .as_mut()
            .ok_or(Error::WriterClosed("already finished"))?;
        mcap.write_to_known_channel(&header, cdr.as_bytes())
            .map_err(|e| Error::mcap(format!("{what}: writing a message on {topic}"), e))?;
        self.note_message(log_time_ns, len)
    }

    fn note_message(&mut self, log_time_ns: u64, len: u64) -> Result<()> {
        let c = &mut self.chunk;
        if c.messages == 0 {
            c.min_log_ns = log_time_ns;
            c.max_log_ns = log_time_ns;
        } else {
            c.min_log_ns = c.min_log_ns.min(log_time_ns);
            c.max_log_ns = c.max_log_ns.max(log_time_ns);
        }
        c.messages += 1;
        // Message record: opcode + length + channel, sequence, two times + data.
        c.bytes += 9 + 2 + 4 + 8 + 8 + len;
        if c.max_log_ns - c.min_log_ns >= self.options.chunk_span_ns
            || c.bytes >= self.options.chunk_bytes
        {
            self.flush()?;
        }
        Ok(())
    }

    fn next_sequence(&mut self, topic: &str) -> u32 {
        let s = self.sequences.entry(topic.to_owned()).or_insert(0);
        let out = *s;
        *s = s.wrapping_add(1);
        out
    }

    /// `/imu/<sensor_id>`; `sequence` = device sequence number.
    pub fn write_imu(
        &mut self,
        sensor_id: &str,
        log_time_ns: u64,
        sequence: u32,
        msg: &Imu,
    ) -> Result<()> {
        self.write_named(
            &topics::imu(sensor_id),
            Some(sensor_id),
            log_time_ns,
            sequence,
            msg,
        )
    }

    /// `/imu/<sensor_id>/mag`.
    pub fn write_mag(
        &mut self,
        sensor_id: &str,
        log_time_ns: u64,
        sequence: u32,
        msg: &MagneticField,
    ) -> Result<()> {
        self.write_named(
            &topics::imu_mag(sensor_id),
            Some(sensor_id),
            log_time_ns,
            sequence,
            msg,
        )
    }

    /// `/imu/<sensor_id>/temperature`.
    pub fn write_temperature(
        &mut self,
        sensor_id: &str,
        log_time_ns: u64,
        sequence: u32,
        msg: &Temperature,
    ) -> Result<()> {
        self.write_named(
            &topics::imu_temperature(sensor_id),
            Some(sensor_id),
            log_time_ns,
            sequence,
            msg,
        )
    }

    /// `/rig/joints`; sequence = per-topic counter.
    pub fn write_joints(&mut self, log_time_ns: u64, msg: &JointState) -> Result<()> {
        let seq = self.next_sequence(topics::RIG_JOINTS);
        self.write(topics::RIG_JOINTS, log_time_ns, seq, msg)
    }

    /// `/rig/inclinometer/<name>`; sequence = per-topic counter.
    pub fn write_inclinometer(
        &mut self,
        name: &str,
        log_time_ns: u64,
        msg: &InclinometerReading,
    ) -> Result<()> {
        let topic = topics::inclinometer(name);
        let seq = self.next_sequence(&topic);
        self.write_named(&topic, Some(name), log_time_ns, seq, msg)
    }

    /// `/session/events`; sequence = per-topic counter.
    pub fn write_event(&mut self, log_time_ns: u64, msg: &SessionEvent) -> Result<()> {
        let seq = self.next_sequence(topics::SESSION_EVENTS);
        self.write(topics::SESSION_EVENTS, log_time_ns, seq, msg)
    }

    /// `/session/plan`; sequence = per-topic counter.
    pub fn write_plan_step(&mut self, log_time_ns: u64, msg: &PlanStep) -> Result<()> {
        let seq = self.next_sequence(topics::SESSION_PLAN);
        self.write(topics::SESSION_PLAN, log_time_ns, seq, msg)
    }

    /// `/serial/<device>`; sequence = per-topic counter.
    pub fn write_serial(&mut self, log_time_ns: u64, msg: &SerialTraffic) -> Result<()> {
        let topic = topics::serial(&msg.device);
        let seq = self.next_sequence(&topic);
        self.write_named(&topic, Some(&msg.device), log_time_ns, seq, msg)
    }

    /// Writes a metadata record (ends the open chunk). Write them before the first message
    /// where possible, so truncated files keep them.
    pub fn write_metadata(&mut self, name: &str, map: &MetadataMap) -> Result<()> {
        let what = format!("{}: writing metadata {name}", self.what);
        self.mcap()?
            .write_metadata(&mcap::records::Metadata {
                name: name.to_owned(),
                metadata: map.clone(),
            })
            .map_err(|e| Error::mcap(what, e))?;
        self.chunk = OpenChunk::default();
        Ok(())
    }

    /// Writes an attachment (ends the open chunk), e.g. [`crate::attachments::RIG_TOML`].
    /// `log_time_ns` is a session time, like a message's.
    pub fn attach(
        &mut self,
        name: &str,
        media_type: &str,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<()> {
        let what = format!("{}: writing attachment {name}", self.what);
        let log_time_ns = self.origin_ns.saturating_add(log_time_ns);
        self.mcap()?
            .attach(&mcap::Attachment {
                log_time: log_time_ns,
                create_time: log_time_ns,
                name: name.to_owned(),
                media_type: media_type.to_owned(),
                data: std::borrow::Cow::Borrowed(data),
            })
            .map_err(|e| Error::mcap(what, e))?;
        self.chunk = OpenChunk::default();
        Ok(())
    }

    /// Closes the open chunk, flushes it to the OS and (for files, by default) `fsync`s it.
    /// After this returns, everything written so far survives a crash.
    pub fn flush(&mut self) -> Result<()> {
        let what = format!("{}: closing a chunk", self.what);
        self.mcap()?
            .flush()
            .map_err(|e| Error::mcap(what.clone(), e))?;
        self.chunk = OpenChunk::default();
        if let Some(f) = &self.sync {
            f.sync_data().map_err(|e| Error::io(what, e))?;
        }
        Ok(())
    }

    /// Writes the last chunk, the summary and the footer, and returns the sink.
    pub fn finish(mut self) -> Result<W> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<W> {
        let mut mcap = self
            .mcap
            .take()
            .ok_or(Error::WriterClosed("already finished"))?;
        mcap.finish()
            .map_err(|e| Error::mcap(format!("{}: finishing", self.what), e))?;
        let mut sink = mcap.into_inner();
        sink.flush()
            .map_err(|e| Error::io(format!("{}: flushing", self.what), e))?;
        if let Some(f) = &self.sync {
            f.sync_all()
                .map_err(|e| Error::io(format!("{}: syncing", self.what), e))?;
        }
        Ok(sink)
    }
}

impl<W: Write + Seek> Drop for SessionWriter<W> {
    fn drop(&mut self) {
        if self.mcap.is_some() {
            // Best effort: a dropped writer (e.g. on an error path) still leaves a complete
            // file when the sink allows it. Errors cannot be reported from here.
            let _ = self.finish_inner();
        }
    }
}
