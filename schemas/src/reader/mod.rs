//! [`SessionReader`]: streams a session file with memory bounded by one chunk.
//!
//! Opening a file walks its top-level records (opcode and length only, seeking past chunks) to
//! find the header, the metadata and attachment records, the schema and channel records of
//! the summary section, and where the file stops being complete. Reading messages then loads
//! each chunk into mcap's sans-io [`LinearReader`](mcap::sans_io::LinearReader), which checks
//! the chunk's CRC before yielding its records; the next few chunks are decompressed on
//! rayon's pool while the caller reads the current one ([`ahead`]), and the caller sees every
//! record in file order, the same on any number of threads. Nothing is memory-mapped; memory
//! use is a few chunks (compressed and decompressed, see [`ahead::read_ahead`]) plus the
//! metadata and attachments, whatever the session length.
//!
//! A file whose last record is incomplete (a crash, a power cut, a copy in progress) is read up
//! to its last complete record, i.e. every complete chunk, and [`SessionReader::truncated`]
//! says where it stops. Everything else that is wrong stops with an [`Error`] naming the file,
//! the byte offset and, for messages, the topic.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use mcap::records::op;

use crate::error::{Error, Result};
use crate::messages::{ImuSample, Message, decode_imu_sample};
use crate::metadata::{
    ImuRecord, MetadataMap, RigGeometry, RigRecord, SessionRecord, SiteRecord, ZRateRecord, names,
};
use crate::topics::{self, TopicKind};
use crate::version::{FORMAT_VERSION, FormatVersion};
use crate::writer::MESSAGE_ENCODING;

mod ahead;
mod foreign;
mod scan;

pub use foreign::ReadOptions;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// Largest record (or chunk) this reader loads. Our writer's chunks are about 4 MiB.
pub const MAX_RECORD_BYTES: u64 = 256 * 1024 * 1024;
/// Opcode, length.
const RECORD_PREFIX: u64 = 9;
/// channel id, sequence, log time, publish time.
const MESSAGE_HEADER: usize = 2 + 4 + 8 + 8;

/// Where and why a truncated file stops.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TruncationInfo {
    /// Byte offset of the first byte that is not part of a complete record.
    pub offset: u64,
    /// Size of the file.
    pub file_len: u64,
    /// Complete chunks before `offset` (all of them are read).
    pub complete_chunks: u64,
    /// What was found at `offset`.
    pub reason: String,
}

/// A channel: topic, type and encoding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// MCAP channel id.
    pub id: u16,
    /// Topic name.
    pub topic: String,
    /// ROS type name (the schema name), e.g. `sensor_msgs/msg/Imu`.
    pub schema_name: String,
    /// Schema encoding, `ros2msg` for our files.
    pub schema_encoding: String,
    /// Message encoding, `cdr` for our files.
    pub message_encoding: String,
    /// A `sensor_msgs/msg/Imu` topic outside `/imu/<id>` in a file not written by imurig
    /// ([`SessionReader::open_any`]): the sensor id it is read as (`/camera/imu` ->
    /// `camera_imu`).
    pub imu_alias: Option<String>,
    /// An IMU topic left out by [`ReadOptions::imu_topics`]: [`Self::kind`] is `None`.
    pub ignored: bool,
    /// The channel's metadata (2.0: `offered_qos_profiles` and, for topics made from a
    /// name, [`topics::CHANNEL_NAME_KEY`]).
    pub metadata: BTreeMap<String, String>,
    /// [`Self::kind`] and the type check of IMU samples, worked out once per channel instead
    /// of once per message.
    route: Route,
}

/// What a channel's messages are, computed when the channel is registered.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
struct Route {
    /// The topic kind with an empty name, and the name apart.
    kind: Option<(TopicKind<'static>, String)>,
    /// `sensor_msgs/msg/Imu` in CDR: [`RawMessage::imu_sample`] needs no type check.
    imu_cdr: bool,
}

/// `kind` with its name replaced by `name`.
fn with_name<'a>(kind: TopicKind<'_>, name: &'a str) -> TopicKind<'a> {
    match kind {
        TopicKind::Imu(_) => TopicKind::Imu(name),
        TopicKind::ImuMag(_) => TopicKind::ImuMag(name),
        TopicKind::ImuTemperature(_) => TopicKind::ImuTemperature(name),
        TopicKind::Inclinometer(_) => TopicKind::Inclinometer(name),
        TopicKind::Serial(_) => TopicKind::Serial(name),
        TopicKind::RigJoints => TopicKind::RigJoints,
        TopicKind::SessionEvents => TopicKind::SessionEvents,
        TopicKind::SessionPlan => TopicKind::SessionPlan,
    }
}

impl ChannelInfo {
    /// The sensor id or device name kept for this topic (format 2.0), if any.
    pub fn original_name(&self) -> Option<&str> {
        self.metadata
            .get(topics::CHANNEL_NAME_KEY)
            .map(String::as_str)
    }

    /// What the topic is, with the original name put back (see [`topics::parse_channel`]),
    /// or the IMU alias of a foreign topic; `None` for an ignored or unknown topic.
    pub fn kind(&self) -> Option<TopicKind<'_>> {
        self.route
            .kind
            .as_ref()
            .map(|(kind, name)| with_name(*kind, name))
    }

    /// The uncached [`Self::kind`].
    fn parse_kind(&self) -> Option<TopicKind<'_>> {
        if self.ignored {
            return None;
        }
        if let Some(alias) = &self.imu_alias {
            return Some(TopicKind::Imu(alias));
        }
        topics::parse_channel(&self.topic, self.original_name())
    }

    /// Works out [`Self::route`] again (after a change of `imu_alias` or `ignored`).
    fn refresh_route(&mut self) {
        let kind = self.parse_kind().map(|k| {
            let name = topics::name_of_builder(k).unwrap_or_default().to_owned();
            (with_name(k, ""), name)
        });
        self.route = Route {
            kind,
            imu_cdr: self.schema_name == <crate::messages::Imu as Message>::TYPE_NAME
                && self.message_encoding == MESSAGE_ENCODING,
        };
    }
}

/// An attachment, loaded at open.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AttachmentInfo {
    /// Name, e.g. `rig.toml`.
    pub name: String,
    /// Media type, e.g. `application/toml`.
    pub media_type: String,
    /// Log time on the session clock, ns (the file holds `start_time_ns` + it).
    pub log_time_ns: u64,
    /// Creation time on the session clock, ns.
    pub create_time_ns: u64,
    /// Content.
    pub data: Vec<u8>,
}

/// One message, borrowed from the reader until the next call to
/// [`SessionReader::next_message`].
#[derive(Debug, Clone, Copy)]
pub struct RawMessage<'a> {
    /// The channel (topic and type).
    pub channel: &'a ChannelInfo,
    /// Host receive time on the session clock: ns since the session start (the file's log
    /// time minus [`SessionReader::start_time_ns`]; for 1.x files the file's log time).
    pub log_time_ns: u64,
    /// Publish time on the session clock (equal to the log time in our files).
    pub publish_time_ns: u64,
    /// The log time as stored in the file: Unix epoch ns for 2.x files.
    pub file_log_time_ns: u64,
    /// MCAP sequence: the device's sequence number.
    pub sequence: u32,
    /// The CDR payload, encapsulation header included.
    pub data: &'a [u8],
    /// File offset of the chunk holding the message (or of the message record itself).
    pub chunk_offset: u64,
    /// Offset of the message record within the chunk's decompressed records.
    pub record_offset: u64,
    path: &'a Path,
}

impl<'a> RawMessage<'a> {
    /// The topic.
    pub fn topic(&self) -> &'a str {
        &self.channel.topic
    }

    /// What the topic is, with the original name put back ([`ChannelInfo::kind`]).
    pub fn kind(&self) -> Option<TopicKind<'a>> {
        self.channel.kind()
    }

    fn check_type(&self, type_name: &str) -> Result<()> {
        if self.channel.schema_name != type_name {
            return Err(Error::WrongType {
                path: Some(self.path.to_owned()),
                topic: self.channel.topic.clone(),
                expected: type_name.to_owned(),
                found: self.channel.schema_name.clone(),
            });
        }
        if self.channel.message_encoding != MESSAGE_ENCODING {
            return Err(self.malformed(Error::WrongType {
                path: None,
                topic: self.channel.topic.clone(),
                expected: format!("message encoding {MESSAGE_ENCODING}"),
                found: self.channel.message_encoding.clone(),
            }));
        }
        Ok(())
    }

    fn malformed(&self, source: Error) -> Error {
        Error::MalformedMessage {
            path: self.path.to_owned(),
            topic: self.channel.topic.clone(),
            chunk_offset: self.chunk_offset,
            record_offset: self.record_offset,
            source: Box::new(source),
        }
    }

    /// Decodes the payload as `M`, checking the channel's type first.
    pub fn decode<M: Message>(&self) -> Result<M> {
        self.check_type(M::TYPE_NAME)?;
        M::from_cdr(self.data).map_err(|e| self.malformed(e))
    }

    /// Decodes an IMU sample without allocating (on success).
    pub fn imu_sample(&self) -> Result<ImuSample<'a>> {
        if !self.channel.route.imu_cdr {
            self.check_type(<crate::messages::Imu as Message>::TYPE_NAME)?;
        }
        decode_imu_sample(self.data).map_err(|e| self.malformed(e))
    }
}

/// Where the current message's record lies.
#[derive(Clone, Copy)]
enum Body {
    /// In the current chunk's data.
    Chunk(usize, usize),
    /// In `SessionReader::msg` (a message record outside chunks).
    Top,
}

struct Pending {
    channel_id: u16,
    sequence: u32,
    log_time_ns: u64,
    publish_time_ns: u64,
    chunk_offset: u64,
    record_offset: u64,
    body: Body,
}

/// Reads one session file. See the module documentation.
pub struct SessionReader {
    path: PathBuf,
    file: BufReader<File>,
    /// Logical position of `file`, so forward moves can reuse its buffer.
    file_pos: u64,
    file_len: u64,
    profile: String,
    library: String,
    version: FormatVersion,
    origin_ns: u64,
    metadata: Vec<(String, MetadataMap)>,
    attachments: Vec<AttachmentInfo>,
    schemas: BTreeMap<u16, (String, String)>,
    channels: BTreeMap<u16, ChannelInfo>,
    truncation: Option<TruncationInfo>,
    chunk_count: u64,
    data_start: u64,
    data_limit: u64,
    /// The next top-level record not handed to the read-ahead or read yet.
    pos: u64,
    /// Chunks dispatched ahead of the one being read.
    queue: ahead::Queue,
    /// The chunk being read.
    chunk: Option<ahead::DecodedChunk>,
    msg: Vec<u8>,
    options: ReadOptions,
    foreign: bool,
}

impl std::fmt::Debug for SessionReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SessionReader")
            .field("path", &self.path)
            .field("version", &self.version)
            .field("truncation", &self.truncation)
            .finish_non_exhaustive()
    }
}

impl SessionReader {
    /// Opens a session: checks the header, the profile and the format version, loads the
    /// metadata and attachments, and finds where the file stops being complete.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let mut r = Self::load(path.as_ref(), ReadOptions::default())?;
        r.check_version()?;
        Ok(r)
    }

    /// Opens the file and walks its records (no version check).
    fn load(path: &Path, options: ReadOptions) -> Result<Self> {
        let path = path.to_owned();
        let file =
            File::open(&path).map_err(|e| Error::io(format!("opening {}", path.display()), e))?;
        let file_len = file
            .metadata()
            .map_err(|e| Error::io(format!("reading the size of {}", path.display()), e))?
            .len();
        let mut r = Self {
            path,
            file: BufReader::with_capacity(64 * 1024, file),
            file_pos: 0,
            file_len,
            profile: String::new(),
            library: String::new(),
            version: FORMAT_VERSION,
            origin_ns: 0,
            metadata: Vec::new(),
            attachments: Vec::new(),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            truncation: None,
            chunk_count: 0,
            data_start: MAGIC.len() as u64,
            data_limit: 0,
            pos: MAGIC.len() as u64,
            queue: ahead::Queue::default(),
            chunk: None,
            msg: Vec::new(),
            options,
            foreign: false,
        };
        r.scan()?;
        Ok(r)
    }

    fn malformed(&self, offset: u64, message: impl Into<String>) -> Error {
        Error::Malformed {
            path: self.path.clone(),
            offset,
            message: message.into(),
        }
    }

    fn io_err(&self, offset: u64, e: std::io::Error) -> Error {
        Error::io(
            format!("{}: reading at byte offset {offset}", self.path.display()),
            e,
        )
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The format version found in the file (same major as [`FORMAT_VERSION`]).
    pub fn format_version(&self) -> FormatVersion {
        self.version
    }

    /// The session start as Unix epoch ns (`start_time_ns` of `imurig.session`), which the
    /// reader subtracts from every log time; 0 for 1.x files.
    pub fn start_time_ns(&self) -> u64 {
        self.origin_ns
    }

    /// The MCAP header's `profile` field (always `ros2` once opened).
    pub fn profile(&self) -> &str {
        &self.profile
    }

    /// The MCAP header's `library` field (who wrote the file).
    pub fn library(&self) -> &str {
        &self.library
    }

    /// `Some` when the file is incomplete; every complete chunk is still read.
    pub fn truncated(&self) -> Option<&TruncationInfo> {
        self.truncation.as_ref()
    }

    /// Complete chunk records in the file.
    pub fn chunk_count(&self) -> u64 {
        self.chunk_count
    }

    /// All metadata records, in file order.
    pub fn metadata_records(&self) -> &[(String, MetadataMap)] {
        &self.metadata
    }

    /// The first metadata record called `name`.
    pub fn metadata(&self, name: &str) -> Option<&MetadataMap> {
        self.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    /// The `imurig.session` record, parsed.
    pub fn session(&self) -> Result<SessionRecord> {
        SessionRecord::from_map(self.required(names::SESSION)?).map_err(|e| e.in_file(&self.path))
    }

    fn required(&self, name: &str) -> Result<&MetadataMap> {
        self.metadata(name).ok_or_else(|| Error::MissingRecord {
            path: self.path.clone(),
            what: format!("metadata record {name}"),
        })
    }

    /// The `imurig.site` record, parsed.
    pub fn site(&self) -> Result<SiteRecord> {
        SiteRecord::from_map(self.required(names::SITE)?).map_err(|e| e.in_file(&self.path))
    }

    /// The `imurig.rig` record, parsed.
    pub fn rig(&self) -> Result<RigRecord> {
        RigRecord::from_map(self.required(names::RIG)?).map_err(|e| e.in_file(&self.path))
    }

    /// The optional geometry keys of the `imurig.rig` record (format 1.1); all `None` for a
    /// 1.0 file or a session without a rig record. When the session measured its Z ratio
    /// (an `imurig.z_rate` record), that measurement's standard error is `z_rate_std_ppm`.
    pub fn rig_geometry(&self) -> Result<RigGeometry> {
        let mut g = self
            .metadata(names::RIG)
            .map_or_else(|| Ok(RigGeometry::default()), RigGeometry::from_map)
            .map_err(|e| e.in_file(&self.path))?;
        if let Some(z) = self.z_rate()? {
            g.z_rate_std_ppm = Some(z.std_ppm);
        }
        Ok(g)
    }

    /// The `imurig.z_rate` record, parsed; `None` when the session did not measure its Z
    /// ratio.
    pub fn z_rate(&self) -> Result<Option<ZRateRecord>> {
        self.metadata(names::Z_RATE)
            .map(ZRateRecord::from_map)
            .transpose()
            .map_err(|e| e.in_file(&self.path))
    }

    /// Every `imurig.imu.<sensor_id>` record, parsed, by sensor id.
    pub fn imu_records(&self) -> Result<BTreeMap<String, ImuRecord>> {
        let mut out = BTreeMap::new();
        for (name, map) in &self.metadata {
            if let Some(id) = name.strip_prefix(names::IMU_PREFIX) {
                let record = ImuRecord::from_map(id, map).map_err(|e| e.in_file(&self.path))?;
                out.insert(id.to_owned(), record);
            }
        }
        Ok(out)
    }

    /// All attachments, in file order.
    pub fn attachments(&self) -> &[AttachmentInfo] {
        &self.attachments
    }

    /// The first attachment called `name`.
    pub fn attachment(&self, name: &str) -> Option<&AttachmentInfo> {
        self.attachments.iter().find(|a| a.name == name)
    }

    /// Channels by id. Complete at open for a finished file (from its summary section); for a
    /// truncated file, channels are added as their chunks are read.
    pub fn channels(&self) -> &BTreeMap<u16, ChannelInfo> {
        &self.channels
    }

    /// The channel of `topic`, if known.
    pub fn channel(&self, topic: &str) -> Option<&ChannelInfo> {
        self.channels.values().find(|c| c.topic == topic)
    }

    /// Fails with [`Error::MissingTopic`] unless `topic` is known (see [`Self::channels`]).
    pub fn require_topic(&self, topic: &str) -> Result<&ChannelInfo> {
        self.channel(topic).ok_or_else(|| Error::MissingTopic {
            path: self.path.clone(),
            topic: topic.to_owned(),
        })
    }

    /// Starts reading messages from the beginning again.
    pub fn rewind(&mut self) {
        self.pos = self.data_start;
        self.queue.clear();
        self.chunk = None;
    }

    /// The next message in file order, or `None` at the end of the (complete part of the) file.
    pub fn next_message(&mut self) -> Result<Option<RawMessage<'_>>> {
        let Some(p) = self.advance()? else {
            return Ok(None);
        };
        let Some(channel) = self.channels.get(&p.channel_id) else {
            return Err(self.malformed(
                p.chunk_offset,
                format!(
                    "message (record offset {} in the chunk) on unknown channel id {}",
                    p.record_offset, p.channel_id
                ),
            ));
        };
        let record = match (p.body, &self.chunk) {
            (Body::Chunk(start, end), Some(c)) => &c.data[start..end],
            _ => &self.msg[..],
        };
        Ok(Some(RawMessage {
            channel,
            log_time_ns: p.log_time_ns.saturating_sub(self.origin_ns),
            publish_time_ns: p.publish_time_ns.saturating_sub(self.origin_ns),
            file_log_time_ns: p.log_time_ns,
            sequence: p.sequence,
            data: &record[MESSAGE_HEADER..],
            chunk_offset: p.chunk_offset,
            record_offset: p.record_offset,
            path: &self.path,
        }))
    }

    /// Calls `f` on every remaining message.
    pub fn for_each_message(
        &mut self,
        mut f: impl FnMut(RawMessage<'_>) -> Result<()>,
    ) -> Result<()> {
        while let Some(m) = self.next_message()? {
            f(m)?;
        }
        Ok(())
    }

    /// The message header of `record` (a message record's body).
    fn pending(
        &self,
        record: &[u8],
        chunk_offset: u64,
        record_offset: u64,
        body: Body,
    ) -> Result<Pending> {
        let m = record;
        if m.len() < MESSAGE_HEADER {
            return Err(self.malformed(
                chunk_offset,
                format!(
                    "message record at {record_offset} is {} bytes, shorter than its header",
                    m.len()
                ),
            ));
        }
        let u64_at = |i: usize| {
            let mut b = [0u8; 8];
            b.copy_from_slice(&m[i..i + 8]);
            u64::from_le_bytes(b)
        };
        Ok(Pending {
            channel_id: u16::from_le_bytes([m[0], m[1]]),
            sequence: u32::from_le_bytes([m[2], m[3], m[4], m[5]]),
            log_time_ns: u64_at(6),
            publish_time_ns: u64_at(14),
            chunk_offset,
            record_offset,
            body,
        })
    }

    /// One record of the current chunk: `Some` when it was a message; the chunk is closed
    /// (and its decoder's error returned) after its last record.
    fn chunk_step(&mut self) -> Result<Option<Pending>> {
        let Some(cur) = &mut self.chunk else {
            return Ok(None);
        };
        let chunk_offset = cur.offset;
        let Some(e) = cur.next_entry() else {
            let error = cur.error.take();
            if let Some(done) = self.chunk.take() {
                self.queue.recycle(done);
            }
            return match error {
                Some(why) => Err(self.malformed(chunk_offset, why)),
                None => Ok(None),
            };
        };
        let Some(cur) = &self.chunk else {
            return Ok(None);
        };
        let data = &cur.data[e.start..e.end];
        if e.opcode == op::MESSAGE {
            let body = Body::Chunk(e.start, e.end);
            return self
                .pending(data, chunk_offset, e.record_offset, body)
                .map(Some);
        }
        let record = mcap::parse_record(e.opcode, data)
            .map_err(|err| Error::Malformed {
                path: self.path.clone(),
                offset: chunk_offset,
                message: format!("record at {} in the chunk: {err}", e.record_offset),
            })?
            .into_owned();
        self.register(chunk_offset, record)?;
        Ok(None)
    }

    /// Reads the chunk record at `pos` (`total` bytes) and queues it, checked as far as can
    /// be before decompression.
    fn load_chunk(&mut self, pos: u64, len: u64, total: u64) -> Result<()> {
        if total > MAX_RECORD_BYTES {
            return Err(self.malformed(
                pos,
                format!("chunk of {len} bytes exceeds the {MAX_RECORD_BYTES}-byte limit"),
            ));
        }
        let mut buffers = self.queue.buffers();
        let raw = &mut buffers.raw;
        // Only the part of a reused buffer it did not have is zero-filled.
        raw.truncate(total as usize);
        raw.resize(total as usize, 0);
        Self::read_into(&mut self.file, &mut self.file_pos, pos, raw).map_err(|e| {
            Error::io(
                format!(
                    "{}: reading the chunk at byte offset {pos}",
                    self.path.display()
                ),
                e,
            )
        })?;
        if let Some(why) = scan::uncompressed_chunk_overrun(raw) {
            return Err(self.malformed(pos, format!("bad chunk: {why}")));
        }
        self.queue.push_chunk(pos, buffers);
        Ok(())
    }

    /// Hands the chunks from `self.pos` on to the read-ahead until it holds
    /// [`ahead::read_ahead`] of them or a record that must be read in order (a message,
    /// schema or channel outside chunks) or the end is reached. A failure is queued in its
    /// place and stops the walk (it is tried again once the reader gets there).
    fn fill_queue(&mut self) {
        let want = ahead::read_ahead();
        while self.queue.len() < want && self.pos < self.data_limit {
            let pos = self.pos;
            let (opcode, len) = match self.read_prefix(pos) {
                Ok(p) => p,
                Err(e) => {
                    self.queue.push_error(e);
                    return;
                }
            };
            let total = RECORD_PREFIX + len; // the scan checked it fits in the file
            match opcode {
                op::CHUNK => {
                    if let Err(e) = self.load_chunk(pos, len, total) {
                        self.queue.push_error(e);
                        return;
                    }
                }
                op::MESSAGE | op::SCHEMA | op::CHANNEL => return,
                _ => {}
            }
            self.pos = pos + total;
        }
    }

    /// Moves to the next message record (in the current chunk or copied into `self.msg`).
    fn advance(&mut self) -> Result<Option<Pending>> {
        loop {
            if self.chunk.is_some() {
                if let Some(p) = self.chunk_step()? {
                    return Ok(Some(p));
                }
                continue;
            }
            self.fill_queue();
            if let Some(next) = self.queue.pop() {
                self.chunk = Some(next?);
                continue;
            }
            if self.pos >= self.data_limit {
                return Ok(None);
            }
            // A record outside chunks, read in order.
            let pos = self.pos;
            let (opcode, len) = self.read_prefix(pos)?;
            let total = RECORD_PREFIX + len;
            match opcode {
                op::MESSAGE => {
                    self.msg = self.read_body(pos, len)?;
                    self.pos = pos + total;
                    return self.pending(&self.msg, pos, 0, Body::Top).map(Some);
                }
                op::SCHEMA | op::CHANNEL => {
                    let body = self.read_body(pos, len)?;
                    let record = self.parse(pos, opcode, &body)?.into_owned();
                    self.register(pos, record)?;
                }
                _ => {}
            }
            self.pos = pos + total;
        }
    }
}
