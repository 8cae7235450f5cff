//! Read-ahead for [`SessionReader`](super::SessionReader): the chunks after the one being
//! read are decompressed, CRC-checked and split into records on rayon's pool while the caller
//! works through the current one; the caller still sees every record in file order.
//!
//! The reading thread reads a chunk record from the file (a plain copy), hands it to a
//! [`Slot`] and spawns a task that decodes it; at most [`read_ahead`] chunks are in flight,
//! so memory stays bounded by a few chunks whatever the session length. When the reader
//! needs a chunk whose task has not started (the pool is busy, e.g. with other files), it
//! takes the job back and decodes it itself, so nothing waits on a queued task and the
//! result is the same with any number of threads; while a task decodes the chunk it needs,
//! the reader decodes later chunks no task has started, so its core does not idle (one
//! session then keeps both cores busy). Errors of a chunk (bad CRC, a record
//! running past the chunk, a failed read) are kept in its place in the queue and returned
//! when the reader gets there, as the sequential read did.
//!
//! A chunk is decoded here rather than by mcap's `LinearReader`: zstd decompresses straight
//! into a buffer reused from chunk to chunk, the CRC is checked over it (as the
//! `LinearReader` option `prevalidate_chunk_crcs` did), and the records are indexed in place,
//! so a message is never copied (the `LinearReader` zero-fills and copies its buffers for
//! every chunk). Every length is checked against what the chunk holds; the `session_reader`
//! fuzz target covers this decoder.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, PoisonError};

use mcap::records::op;

use super::{MAX_RECORD_BYTES, RECORD_PREFIX};
use crate::error::Error;

/// Chunks decoded ahead of the reader: two per thread of rayon's pool (at most 16). With one
/// per thread, on a loaded 2-core machine the pool rarely started a chunk before the reader
/// needed it and took it back (one core used); two give the pool a chunk's time of lead.
pub(super) fn read_ahead() -> usize {
    2 * rayon::current_num_threads().clamp(1, 8)
}

/// Buffers of a finished chunk, reused for a later one: the decoded records of a chunk are
/// megabytes, and fresh allocations of that size cost page faults every time.
#[derive(Debug, Default)]
pub(super) struct Buffers {
    /// The chunk record as read from the file.
    pub raw: Vec<u8>,
    data: Vec<u8>,
    entries: Vec<Entry>,
}

thread_local! {
    /// One zstd context per thread, reused for every chunk it decodes.
    static ZSTD: RefCell<Option<zstd::bulk::Decompressor<'static>>> = const { RefCell::new(None) };
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

/// Decompresses `src` (one zstd frame or more) into `out` (cleared), which must come out
/// exactly `size` bytes long.
fn unzstd(src: &[u8], size: usize, out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    out.reserve(size);
    let written = ZSTD.with(|z| {
        let mut z = z.borrow_mut();
        if z.is_none() {
            *z = Some(zstd::bulk::Decompressor::new().map_err(|e| e.to_string())?);
        }
        match z.as_mut() {
            Some(d) => d.decompress_to_buffer(src, out).map_err(|e| e.to_string()),
            None => Err("no zstd context".to_owned()),
        }
    });
    let written = written.map_err(|e| format!("zstd: {e}"))?;
    if written != size {
        return Err(format!(
            "decompressed to {written} bytes, the chunk declares {size}"
        ));
    }
    Ok(())
}

/// One record of a decoded chunk: a message, schema or channel (others are dropped).
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    /// Record opcode.
    pub opcode: u8,
    /// Start of the body in [`DecodedChunk::data`].
    pub start: usize,
    /// End of the body in [`DecodedChunk::data`].
    pub end: usize,
    /// Offset of the record within the chunk's decompressed records.
    pub record_offset: u64,
}

/// A chunk's records after decompression and the CRC check.
#[derive(Debug, Default)]
pub(super) struct DecodedChunk {
    /// File offset of the chunk record.
    pub offset: u64,
    /// The chunk record as read (kept for reuse).
    raw: Vec<u8>,
    /// The chunk's records, decompressed.
    pub data: Vec<u8>,
    /// The records, in chunk order.
    pub entries: Vec<Entry>,
    /// Next entry to hand out.
    pub next: usize,
    /// What stopped the decoder after the last entry (returned after the entries).
    pub error: Option<String>,
}

impl DecodedChunk {
    /// Decodes a chunk record (`raw`, opcode and length included): decompresses it into
    /// the reused buffers, checks its CRC and indexes its records. A failure is kept in
    /// [`Self::error`] after the records indexed before it.
    fn decode(offset: u64, buffers: Buffers) -> Self {
        let Buffers {
            raw,
            mut data,
            mut entries,
        } = buffers;
        entries.clear();
        let error = Self::decompress(&raw, &mut data)
            .and_then(|()| Self::index(&data, &mut entries))
            .err()
            .map(|why| format!("bad chunk: {why}"));
        Self {
            offset,
            raw,
            data,
            entries,
            next: 0,
            error,
        }
    }

    /// The chunk's records, decompressed into `data` and CRC-checked.
    fn decompress(raw: &[u8], data: &mut Vec<u8>) -> Result<(), String> {
        let body = raw.get(RECORD_PREFIX as usize..).unwrap_or_default();
        let short = || {
            format!(
                "chunk record of {} bytes is too short for its header",
                body.len()
            )
        };
        // start time, end time, uncompressed size, uncompressed CRC, compression, records
        let size = u64_at(body, 16).ok_or_else(short)?;
        let crc = u32_at(body, 24).ok_or_else(short)?;
        let name_len = u32_at(body, 28).ok_or_else(short)? as usize;
        let name = body.get(32..32 + name_len).ok_or_else(short)?;
        let records_len = u64_at(body, 32 + name_len).ok_or_else(short)?;
        let at = 40 + name_len;
        let records = usize::try_from(records_len)
            .ok()
            .and_then(|n| body.get(at..at.checked_add(n)?))
            .ok_or_else(|| {
                format!(
                    "chunk declares {records_len} bytes of records but holds {}",
                    body.len().saturating_sub(at)
                )
            })?;
        if size > MAX_RECORD_BYTES {
            return Err(format!(
                "{size} uncompressed bytes exceed the {MAX_RECORD_BYTES}-byte limit"
            ));
        }
        match name {
            b"" => {
                data.clear();
                data.extend_from_slice(records);
            }
            b"zstd" => unzstd(records, size as usize, data)?,
            other => {
                return Err(format!(
                    "unsupported compression {:?}",
                    String::from_utf8_lossy(other)
                ));
            }
        }
        if crc != 0 {
            let calculated = crc32fast::hash(data);
            if calculated != crc {
                return Err(format!(
                    "CRC mismatch: the chunk says {crc:#010x}, its records give {calculated:#010x}"
                ));
            }
        }
        Ok(())
    }

    /// Indexes the message, schema and channel records of `data` (the others are skipped).
    fn index(data: &[u8], entries: &mut Vec<Entry>) -> Result<(), String> {
        let prefix = RECORD_PREFIX as usize;
        let mut at = 0usize;
        while at < data.len() {
            let left = data.len() - at;
            if left < prefix {
                return Err(format!(
                    "{left} bytes after the last whole record in the chunk"
                ));
            }
            let opcode = data[at];
            let len = u64_at(data, at + 1).unwrap_or(u64::MAX);
            let end = usize::try_from(len)
                .ok()
                .and_then(|n| (at + prefix).checked_add(n))
                .filter(|&e| e <= data.len())
                .ok_or_else(|| {
                    format!(
                        "record at {at} in the chunk claims {len} bytes, {} are left",
                        left - prefix
                    )
                })?;
            if matches!(opcode, op::MESSAGE | op::SCHEMA | op::CHANNEL) {
                entries.push(Entry {
                    opcode,
                    start: at + prefix,
                    end,
                    record_offset: at as u64,
                });
            }
            at = end;
        }
        Ok(())
    }

    /// The buffers, for reuse.
    pub fn into_buffers(self) -> Buffers {
        Buffers {
            raw: self.raw,
            data: self.data,
            entries: self.entries,
        }
    }

    /// The next record, if any.
    pub fn next_entry(&mut self) -> Option<Entry> {
        let e = self.entries.get(self.next).copied()?;
        self.next += 1;
        Some(e)
    }
}

type Outcome = std::thread::Result<DecodedChunk>;

/// A chunk to decode: its offset and the buffers holding its record.
type Job = (u64, Buffers);

enum State {
    Queued(Box<Job>),
    Running,
    Done(Outcome),
    Taken,
}

/// A chunk being decoded: whoever takes the job first (a pool task or the reader) runs it.
struct Slot {
    state: Mutex<State>,
    done: Condvar,
}

impl Slot {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Takes the job if nobody has.
    fn take_job(&self) -> Option<Job> {
        let mut s = self.lock();
        match std::mem::replace(&mut *s, State::Running) {
            State::Queued(job) => Some(*job),
            other => {
                *s = other;
                None
            }
        }
    }

    fn run((offset, buffers): Job) -> Outcome {
        // A panic inside the decoder is handed to the reader's thread, as it would have
        // surfaced there before the read-ahead.
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            DecodedChunk::decode(offset, buffers)
        }))
    }

    /// The pool task: decodes the chunk unless the reader took it back or dropped it.
    fn work(&self) {
        if let Some(job) = self.take_job() {
            self.finish(Self::run(job));
        }
    }

    /// Stores the outcome of a job taken here and wakes the reader.
    fn finish(&self, outcome: Outcome) {
        *self.lock() = State::Done(outcome);
        self.done.notify_all();
    }

    /// True while a pool task decodes the chunk.
    fn running(&self) -> bool {
        matches!(*self.lock(), State::Running)
    }

    /// The reader: the decoded chunk, decoding it here when no task has started it.
    fn wait(&self) -> DecodedChunk {
        let outcome = if let Some(job) = self.take_job() {
            Self::run(job)
        } else {
            let mut s = self.lock();
            loop {
                match std::mem::replace(&mut *s, State::Taken) {
                    State::Done(outcome) => break outcome,
                    other => *s = other,
                }
                s = self.done.wait(s).unwrap_or_else(PoisonError::into_inner);
            }
        };
        outcome.unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    }

    /// Drops the job if it has not started (the reader rewound or was dropped).
    fn cancel(&self) {
        let mut s = self.lock();
        if matches!(*s, State::Queued(..)) {
            *s = State::Taken;
        }
    }
}

/// The reader's handle on a queued chunk; dropping it cancels a job not started yet.
struct Handle(Arc<Slot>);

impl Drop for Handle {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// A queued chunk, or an error to return at that place in the file.
enum Ahead {
    Chunk(Handle),
    Failed(Error),
}

/// The chunks dispatched ahead of the reader, in file order.
#[derive(Default)]
pub(super) struct Queue {
    items: VecDeque<Ahead>,
    spare: Vec<Buffers>,
}

impl Queue {
    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn clear(&mut self) {
        self.items.clear();
    }

    /// Keeps a finished chunk's buffers for a later chunk.
    pub fn recycle(&mut self, chunk: DecodedChunk) {
        if self.spare.len() <= read_ahead() {
            self.spare.push(chunk.into_buffers());
        }
    }

    /// Buffers for the next chunk (reused when a finished chunk left some).
    pub fn buffers(&mut self) -> Buffers {
        self.spare.pop().unwrap_or_default()
    }

    /// Queues the chunk record at `offset` (in `buffers.raw`) and spawns its decode.
    pub fn push_chunk(&mut self, offset: u64, buffers: Buffers) {
        let slot = Arc::new(Slot {
            state: Mutex::new(State::Queued(Box::new((offset, buffers)))),
            done: Condvar::new(),
        });
        let task = Arc::clone(&slot);
        rayon::spawn(move || task.work());
        self.items.push_back(Ahead::Chunk(Handle(slot)));
    }

    /// Queues an error, returned once everything before it was read.
    pub fn push_error(&mut self, e: Error) {
        self.items.push_back(Ahead::Failed(e));
    }

    /// The oldest queued chunk, decoded (waiting for or running its decode), or its error.
    pub fn pop(&mut self) -> Option<Result<DecodedChunk, Error>> {
        Some(match self.items.pop_front()? {
            Ahead::Chunk(handle) => {
                self.help_while_running(&handle.0);
                Ok(handle.0.wait())
            }
            Ahead::Failed(e) => Err(e),
        })
    }

    /// While a pool task decodes `front`, the reader decodes later chunks nobody has started
    /// instead of waiting idle (their outcomes go to their slots, as a task's would).
    fn help_while_running(&self, front: &Slot) {
        while front.running() {
            let later = self.items.iter().find_map(|a| match a {
                Ahead::Chunk(h) => h.0.take_job().map(|job| (&h.0, job)),
                Ahead::Failed(_) => None,
            });
            let Some((slot, job)) = later else { return };
            slot.finish(Slot::run(job));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chunk record (prefix included) holding `records`, compressed with `name`.
    fn chunk(records: &[u8], name: &str, crc: u32, size: u64) -> Vec<u8> {
        let stored = match name {
            "zstd" => zstd::bulk::compress(records, 3).unwrap_or_default(),
            _ => records.to_vec(),
        };
        let mut body = Vec::new();
        body.extend_from_slice(&1u64.to_le_bytes());
        body.extend_from_slice(&2u64.to_le_bytes());
        body.extend_from_slice(&size.to_le_bytes());
        body.extend_from_slice(&crc.to_le_bytes());
        body.extend_from_slice(&(name.len() as u32).to_le_bytes());
        body.extend_from_slice(name.as_bytes());
        body.extend_from_slice(&(stored.len() as u64).to_le_bytes());
        body.extend_from_slice(&stored);
        let mut raw = vec![op::CHUNK];
        raw.extend_from_slice(&(body.len() as u64).to_le_bytes());
        raw.extend_from_slice(&body);
        raw
    }

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }

    /// A message record, a record of another kind (skipped) and a second message.
    fn records() -> Vec<u8> {
        let mut r = record(op::MESSAGE, &[7u8; 30]);
        r.extend(record(0x42, &[1, 2, 3]));
        r.extend(record(op::MESSAGE, &[9u8; 25]));
        r
    }

    fn decode(raw: Vec<u8>) -> DecodedChunk {
        DecodedChunk::decode(
            100,
            Buffers {
                raw,
                ..Buffers::default()
            },
        )
    }

    #[test]
    fn plain_and_zstd_chunks_index_the_same_records() {
        let recs = records();
        let crc = crc32fast::hash(&recs);
        for name in ["", "zstd"] {
            let mut c = decode(chunk(&recs, name, crc, recs.len() as u64));
            assert_eq!(c.error, None, "{name:?}");
            let e = c.next_entry().unwrap();
            assert_eq!((e.opcode, e.record_offset), (op::MESSAGE, 0));
            assert_eq!(&c.data[e.start..e.end], &[7u8; 30]);
            let e = c.next_entry().unwrap();
            assert_eq!(e.record_offset, 39 + 12);
            assert_eq!(&c.data[e.start..e.end], &[9u8; 25]);
            assert!(c.next_entry().is_none());
            // CRC 0: not checked.
            assert_eq!(decode(chunk(&recs, name, 0, recs.len() as u64)).error, None);
        }
    }

    #[test]
    fn bad_chunks_are_errors_after_the_records_before_the_fault() {
        let recs = records();
        let n = recs.len() as u64;
        let crc = crc32fast::hash(&recs);
        let err = |c: DecodedChunk| c.error.unwrap_or_default();
        assert!(err(decode(chunk(&recs, "", crc ^ 1, n))).contains("CRC mismatch"));
        assert!(err(decode(chunk(&recs, "zstd", crc ^ 1, n))).contains("CRC mismatch"));
        assert!(err(decode(chunk(&recs, "zstd", crc, n + 1))).contains("decompressed to"));
        assert!(err(decode(chunk(&recs, "zstd", crc, n - 1))).contains("zstd"));
        assert!(err(decode(chunk(&recs, "lz4", crc, n))).contains("unsupported compression"));
        let too_big = MAX_RECORD_BYTES + 1;
        assert!(err(decode(chunk(&recs, "zstd", crc, too_big))).contains("limit"));
        // The last record claims a byte more than the chunk holds: the first is kept.
        let mut bad = recs.clone();
        let last = recs.len() - 25 - 9;
        bad[last + 1..last + 9].copy_from_slice(&26u64.to_le_bytes());
        let mut c = decode(chunk(&bad, "", 0, n));
        assert_eq!(c.next_entry().map(|e| e.record_offset), Some(0));
        assert!(c.next_entry().is_none());
        assert!(err(c).contains("claims 26 bytes, 25 are left"));
        // Every cut of the chunk record is an error, never a panic.
        let whole = chunk(&recs, "zstd", crc, n);
        for cut in 0..whole.len() {
            let c = decode(whole[..cut].to_vec());
            assert!(c.error.is_some(), "cut at {cut}");
        }
    }
}
