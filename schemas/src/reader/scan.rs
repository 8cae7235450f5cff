//! Opening a session: the walk over the top-level records ([`SessionReader::open`] calls
//! `scan` and `check_version`) and the positioned reads it and the message reader share.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};

use mcap::records::{Record, op};

use super::{
    AttachmentInfo, ChannelInfo, MAGIC, MAX_RECORD_BYTES, RECORD_PREFIX, Route, SessionReader,
    TruncationInfo,
};
use crate::error::{Error, Result};
use crate::metadata::{keys, names};
use crate::version::{FORMAT_VERSION, FormatVersion};
use crate::writer::PROFILE;

/// True when an attachment record's body holds its header (two times, name, media type,
/// data length) and a CRC after it. `mcap::parse_record` slices `body[header..len - 4]`
/// without checking that, and panics on a shorter record (found by the `session_reader` fuzz
/// target).
fn attachment_fits(body: &[u8]) -> bool {
    let string_end = |at: usize| -> Option<usize> {
        let len = body.get(at..at.checked_add(4)?)?;
        let len = u32::from_le_bytes(len.try_into().ok()?);
        at.checked_add(4)?.checked_add(usize::try_from(len).ok()?)
    };
    string_end(16)
        .and_then(string_end)
        .and_then(|header_end| header_end.checked_add(8 + 4))
        .is_some_and(|end| end <= body.len())
}

/// Where an uncompressed chunk's records do not tile its declared records field: `None` when
/// every record (opcode, length, body) ends inside it, else what overran. `chunk` is the
/// whole chunk record, prefix included. mcap's `LinearReader` subtracts each record's length
/// from the bytes left unchecked and overflows on a record that runs past the declared
/// records while the chunk record still holds the bytes (found by the `session_reader` fuzz
/// target). Compressed chunks are not walked here: their records are checked against the
/// decompressed size by the decoder.
pub(super) fn uncompressed_chunk_overrun(chunk: &[u8]) -> Option<String> {
    let u64_at = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(
            chunk.get(at..at.checked_add(8)?)?.try_into().ok()?,
        ))
    };
    let body = usize::try_from(RECORD_PREFIX).ok()?;
    // start time, end time, uncompressed size, uncompressed CRC, then the compression string
    let compression_at = body + 8 + 8 + 8 + 4;
    let compression_len = u32::from_le_bytes(
        chunk
            .get(compression_at..compression_at + 4)?
            .try_into()
            .ok()?,
    );
    if compression_len != 0 {
        return None;
    }
    let records_len = u64_at(compression_at + 4)?;
    let records_at = compression_at + 4 + 8;
    let available = (chunk.len() - records_at.min(chunk.len())) as u64;
    if records_len > available {
        return Some(format!(
            "chunk declares {records_len} bytes of records but holds {available}"
        ));
    }
    let mut left = records_len;
    let mut at = records_at;
    while left > 0 {
        if left < RECORD_PREFIX {
            return Some(format!(
                "{left} bytes after the last whole record in the chunk"
            ));
        }
        let len = u64_at(at + 1)?;
        if len > left - RECORD_PREFIX {
            return Some(format!(
                "record at {} in the chunk claims {len} bytes, {} are left",
                at - records_at,
                left - RECORD_PREFIX
            ));
        }
        left -= RECORD_PREFIX + len;
        at += usize::try_from(RECORD_PREFIX + len).ok()?;
    }
    None
}

impl SessionReader {
    pub(super) fn read_at(&mut self, offset: u64, buf: &mut [u8]) -> Result<()> {
        let r = self.read_exact_at(offset, buf);
        r.map_err(|e| self.io_err(offset, e))
    }

    /// Seeks (keeping the read buffer when moving forward within it) and fills `buf`.
    pub(super) fn read_exact_at(&mut self, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
        Self::read_into(&mut self.file, &mut self.file_pos, offset, buf)
    }

    pub(super) fn read_into(
        file: &mut BufReader<File>,
        file_pos: &mut u64,
        offset: u64,
        buf: &mut [u8],
    ) -> std::io::Result<()> {
        let known = *file_pos;
        // On error the position is unknown: force an absolute seek next time.
        *file_pos = u64::MAX;
        if offset != known {
            let ahead = offset
                .checked_sub(known)
                .and_then(|d| i64::try_from(d).ok());
            match ahead {
                Some(d) => file.seek_relative(d)?,
                None => {
                    file.seek(SeekFrom::Start(offset))?;
                }
            }
        }
        file.read_exact(buf)?;
        *file_pos = offset + buf.len() as u64;
        Ok(())
    }

    /// Reads the opcode and length at `offset`.
    pub(super) fn read_prefix(&mut self, offset: u64) -> Result<(u8, u64)> {
        let mut p = [0u8; RECORD_PREFIX as usize];
        self.read_at(offset, &mut p)?;
        let mut len = [0u8; 8];
        len.copy_from_slice(&p[1..]);
        Ok((p[0], u64::from_le_bytes(len)))
    }

    pub(super) fn read_body(&mut self, offset: u64, len: u64) -> Result<Vec<u8>> {
        if len > MAX_RECORD_BYTES {
            return Err(self.malformed(
                offset,
                format!("record of {len} bytes exceeds the {MAX_RECORD_BYTES}-byte limit"),
            ));
        }
        let mut body = vec![0u8; len as usize];
        self.read_at(offset + RECORD_PREFIX, &mut body)?;
        Ok(body)
    }

    pub(super) fn parse<'b>(&self, offset: u64, opcode: u8, body: &'b [u8]) -> Result<Record<'b>> {
        mcap::parse_record(opcode, body)
            .map_err(|e| self.malformed(offset, format!("record opcode {opcode:#04x}: {e}")))
    }

    pub(super) fn truncate(
        &mut self,
        offset: u64,
        complete_chunks: u64,
        reason: impl Into<String>,
    ) {
        self.truncation = Some(TruncationInfo {
            offset,
            file_len: self.file_len,
            complete_chunks,
            reason: reason.into(),
        });
    }

    /// Walks the top-level records: checks the magic and the header, loads the metadata,
    /// attachments, schemas and channels, counts the chunks and finds where the file stops
    /// being complete.
    pub(super) fn scan(&mut self) -> Result<()> {
        let len = self.file_len;
        let mut magic = [0u8; 8];
        let n = len.min(8) as usize;
        self.read_at(0, &mut magic[..n])?;
        if magic[..n] != MAGIC[..n] {
            return Err(self.malformed(0, "not an MCAP file (bad magic)"));
        }
        let mut pos = MAGIC.len() as u64;
        let mut chunks = 0u64;
        let mut data_end = None;
        let mut header_seen = false;
        loop {
            if pos >= len {
                self.truncate(pos, chunks, "the file ends without a footer");
                break;
            }
            if len - pos < RECORD_PREFIX {
                self.truncate(
                    pos,
                    chunks,
                    "the file ends inside a record's opcode and length",
                );
                break;
            }
            let (opcode, rec_len) = self.read_prefix(pos)?;
            if opcode == 0 {
                self.truncate(
                    pos,
                    chunks,
                    "zero bytes where a record should start (unfinished write)",
                );
                break;
            }
            let end = pos
                .checked_add(RECORD_PREFIX)
                .and_then(|p| p.checked_add(rec_len));
            let Some(end) = end.filter(|&e| e <= len) else {
                self.truncate(
                    pos,
                    chunks,
                    format!("record opcode {opcode:#04x} of {rec_len} bytes runs past the end of the file"),
                );
                break;
            };
            if !header_seen && opcode != op::HEADER {
                return Err(self.malformed(
                    pos,
                    format!("expected the header record, got opcode {opcode:#04x}"),
                ));
            }
            match opcode {
                op::HEADER => {
                    if header_seen {
                        return Err(self.malformed(pos, "second header record"));
                    }
                    self.load_record(pos, opcode, rec_len)?;
                    header_seen = true;
                    self.data_start = end;
                }
                op::METADATA | op::ATTACHMENT | op::SCHEMA | op::CHANNEL => {
                    self.load_record(pos, opcode, rec_len)?;
                }
                op::CHUNK => chunks += 1,
                op::DATA_END => {
                    data_end.get_or_insert(pos);
                }
                op::FOOTER => {
                    self.check_closing_magic(end, chunks)?;
                    break;
                }
                _ => {}
            }
            pos = end;
        }
        if !header_seen {
            return Err(Error::MissingRecord {
                path: self.path.clone(),
                what: format!("MCAP header record (file is {len} bytes)"),
            });
        }
        let limit = match (&self.truncation, data_end) {
            (_, Some(d)) => d,
            (Some(t), None) => t.offset,
            (None, None) => return Err(self.malformed(pos, "footer without a data end record")),
        };
        self.data_limit = limit;
        self.chunk_count = chunks;
        self.pos = self.data_start;
        Ok(())
    }

    /// Loads a header, metadata, attachment, schema or channel record at `pos`.
    fn load_record(&mut self, pos: u64, opcode: u8, rec_len: u64) -> Result<()> {
        let body = self.read_body(pos, rec_len)?;
        if opcode == op::ATTACHMENT && !attachment_fits(&body) {
            return Err(self.malformed(
                pos,
                format!(
                    "attachment record of {rec_len} bytes is too short for its header, data length and CRC"
                ),
            ));
        }
        match self.parse(pos, opcode, &body)? {
            Record::Header(h) => {
                self.profile = h.profile;
                self.library = h.library;
            }
            Record::Metadata(m) => self.metadata.push((m.name, m.metadata)),
            Record::Attachment { header, data, .. } => self.attachments.push(AttachmentInfo {
                name: header.name,
                media_type: header.media_type,
                log_time_ns: header.log_time,
                create_time_ns: header.create_time,
                data: data.into_owned(),
            }),
            record @ (Record::Schema { .. } | Record::Channel(_)) => {
                self.register(pos, record.into_owned())?;
            }
            _ => {}
        }
        Ok(())
    }

    /// After the footer at `end`: the closing magic and nothing else.
    fn check_closing_magic(&mut self, end: u64, chunks: u64) -> Result<()> {
        let rest = self.file_len - end;
        if rest < 8 {
            self.truncate(end, chunks, "the file ends inside the closing magic");
            return Ok(());
        }
        let mut m = [0u8; 8];
        self.read_at(end, &mut m)?;
        if &m != MAGIC {
            return Err(self.malformed(end, "bad closing magic after the footer"));
        }
        if rest > 8 {
            return Err(self.malformed(
                end + 8,
                format!("{} bytes after the closing magic", rest - 8),
            ));
        }
        Ok(())
    }

    pub(super) fn register(&mut self, offset: u64, record: Record<'_>) -> Result<()> {
        match record {
            Record::Schema { header, .. } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) => {
                let Some((schema_name, schema_encoding)) = self.schemas.get(&c.schema_id).cloned()
                else {
                    return Err(self.malformed(
                        offset,
                        format!(
                            "channel {} ({}) names unknown schema id {}",
                            c.id, c.topic, c.schema_id
                        ),
                    ));
                };
                let (imu_alias, ignored) = self.imu_role(&c.topic, &schema_name, offset)?;
                let mut info = ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    schema_name,
                    schema_encoding,
                    message_encoding: c.message_encoding,
                    imu_alias,
                    ignored,
                    metadata: c.metadata,
                    route: Route::default(),
                };
                info.refresh_route();
                self.channels.insert(c.id, info);
            }
            _ => {}
        }
        Ok(())
    }

    pub(super) fn check_version(&mut self) -> Result<()> {
        if self.profile != PROFILE {
            return Err(self.malformed(
                8,
                format!("expected MCAP profile {PROFILE:?}, got {:?}", self.profile),
            ));
        }
        let Some(map) = self.metadata(names::SESSION) else {
            return Err(Error::MissingRecord {
                path: self.path.clone(),
                what: format!("metadata record {}", names::SESSION),
            });
        };
        let Some(v) = map.get(keys::session::FORMAT_VERSION) else {
            return Err(Error::MissingRecord {
                path: self.path.clone(),
                what: format!(
                    "key {} in metadata record {}",
                    keys::session::FORMAT_VERSION,
                    names::SESSION
                ),
            });
        };
        let parsed = FormatVersion::parse(v).filter(|v| v.is_readable());
        let Some(version) = parsed else {
            return Err(Error::UnsupportedVersion {
                path: self.path.clone(),
                found: v.clone(),
                supported_major: FORMAT_VERSION.major,
            });
        };
        let origin = if version.has_epoch_times() {
            match map.get(keys::session::START_TIME_NS) {
                None => 0,
                Some(v) => v.trim().parse::<u64>().map_err(|_| Error::Metadata {
                    path: Some(self.path.clone()),
                    record: names::SESSION.to_owned(),
                    key: keys::session::START_TIME_NS.to_owned(),
                    message: format!("expected Unix epoch nanoseconds, got {v:?}"),
                })?,
            }
        } else {
            0
        };
        self.version = version;
        self.origin_ns = origin;
        for a in &mut self.attachments {
            a.log_time_ns = a.log_time_ns.saturating_sub(origin);
            a.create_time_ns = a.create_time_ns.saturating_sub(origin);
        }
        Ok(())
    }
}
