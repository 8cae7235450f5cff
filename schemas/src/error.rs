//! The one error type of the session-format crate.

use std::path::{Path, PathBuf};

/// Result alias for this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while encoding, writing or reading a session.
///
/// Reader errors name the file exactly once, and where it applies the topic and the byte
/// offset: a caller adds no file name of its own.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A CDR payload does not match its message type.
    #[error("{type_name}: CDR byte offset {offset}: {message}")]
    Cdr {
        /// The ROS type being decoded, e.g. `sensor_msgs/msg/Imu`.
        type_name: &'static str,
        /// Offset within the payload, the 4-byte encapsulation header included.
        offset: usize,
        /// Expected versus got.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done, naming the file.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP library refused a write or a record.
    #[error("{context}: {source}")]
    Mcap {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: mcap::McapError,
    },
    /// The file is not a session this crate can read (bad magic, bad record, bad chunk).
    #[error("{path}: byte offset {offset}: {message}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Offset of the offending record in the file.
        offset: u64,
        /// Expected versus got.
        message: String,
    },
    /// A message payload could not be decoded.
    #[error(
        "{path}: topic {topic}: malformed message in the chunk at byte offset {chunk_offset} \
         (record at offset {record_offset} of the chunk's records): {source}"
    )]
    MalformedMessage {
        /// The file.
        path: PathBuf,
        /// The message's topic.
        topic: String,
        /// File offset of the chunk record holding the message (or of the message itself when
        /// it is not in a chunk, in which case `record_offset` is 0).
        chunk_offset: u64,
        /// Offset of the message record inside the decompressed chunk records.
        record_offset: u64,
        /// The decoding error.
        #[source]
        source: Box<Error>,
    },
    /// The session was written by a newer, incompatible major version of the format.
    #[error(
        "{path}: session format version {found}, this reader supports major versions 1 to {supported_major}"
    )]
    UnsupportedVersion {
        /// The file.
        path: PathBuf,
        /// The version found in the file.
        found: String,
        /// The major version this crate reads.
        supported_major: u32,
    },
    /// A record the format requires is absent.
    #[error("{path}: missing required {what}")]
    MissingRecord {
        /// The file.
        path: PathBuf,
        /// What is missing, e.g. `metadata record imurig.session`.
        what: String,
    },
    /// A topic the caller requires is absent.
    #[error("{path}: missing topic {topic}")]
    MissingTopic {
        /// The file.
        path: PathBuf,
        /// The topic.
        topic: String,
    },
    /// A topic carries a different type than expected.
    #[error("{}topic {topic}: expected type {expected}, got {found}", file_prefix(.path.as_ref()))]
    WrongType {
        /// The file, when read from one (the reader fills it in; `None` for the writer).
        path: Option<PathBuf>,
        /// The topic.
        topic: String,
        /// The type asked for.
        expected: String,
        /// The type on the channel.
        found: String,
    },
    /// A metadata record lacks a key or holds a value that does not parse.
    #[error("{}metadata record {record}: key {key}: {message}", file_prefix(.path.as_ref()))]
    Metadata {
        /// The file, when read from one (the reader fills it in, see [`Error::in_file`]).
        path: Option<PathBuf>,
        /// Record name.
        record: String,
        /// Key.
        key: String,
        /// Expected versus got.
        message: String,
    },
    /// Two different names map to the same ROS 2 topic (e.g. `a-b` and `a_b` are both
    /// `/imu/a_b`): the second one is refused, so that reading maps every topic back to one name.
    #[error("topic {topic}: already written for {first:?}, refusing {second:?} (same ROS 2 name)")]
    NameClash {
        /// The topic.
        topic: String,
        /// The name it was registered for.
        first: String,
        /// The name refused.
        second: String,
    },
    /// The writer was used after `finish()` or after a failed write.
    #[error("session writer: {0}")]
    WriterClosed(&'static str),
}

/// `"<file>: "`, or nothing for an error not tied to a file.
fn file_prefix(path: Option<&PathBuf>) -> String {
    path.map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

impl Error {
    /// Names `path` in an error that does not name a file yet ([`Error::WrongType`],
    /// [`Error::Metadata`]); every other variant is returned unchanged. The reader calls this
    /// so that each of its errors names the file exactly once: callers add no file of their own.
    #[must_use]
    pub fn in_file(mut self, file: &Path) -> Self {
        if let Self::WrongType { path, .. } | Self::Metadata { path, .. } = &mut self
            && path.is_none()
        {
            *path = Some(file.to_owned());
        }
        self
    }

    pub(crate) fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io {
            context: context.into(),
            source,
        }
    }

    pub(crate) fn mcap(context: impl Into<String>, source: mcap::McapError) -> Self {
        Self::Mcap {
            context: context.into(),
            source,
        }
    }
}
