//! Read-ahead for [`SessionReader`]: the chunks after the one being read are decompressed,
//! CRC-checked and split into records on rayon's pool while the caller works through the
//! current one; the caller still sees every record in file order.
//!
//! The reading thread reads a chunk record from the file (a plain copy), hands it to a
//! [`Slot`] and spawns a task that decodes it; at most [`read_ahead`] chunks are in flight,
//! so memory stays bounded by a few chunks whatever the session length. When the reader
//! needs a chunk whose task has not started (the pool is busy, e.g. with other files), it
//! takes the job back and decodes it itself, so nothing waits on a queued task and the
//! result is the same with any number of threads. Errors of a chunk (bad CRC, a record the
//! decoder rejects, a failed read) are kept in its place in the queue and returned when the
//! reader gets there, as the sequential read did.

use std::collections::VecDeque;
use std::sync::{Arc, Condvar, Mutex, PoisonError};

use mcap::records::op;
use mcap::sans_io::{LinearReadEvent, LinearReader};

use super::RECORD_PREFIX;
use crate::error::Error;

/// Chunks decoded ahead of the reader: one per thread of rayon's pool, at most 8.
pub(super) fn read_ahead() -> usize {
    rayon::current_num_threads().clamp(1, 8)
}

/// Buffers of a finished chunk, reused for a later one: the decoded records of a chunk are
/// megabytes, and fresh allocations of that size cost page faults every time.
#[derive(Debug, Default)]
pub(super) struct Buffers {
    data: Vec<u8>,
    entries: Vec<Entry>,
}

/// The uncompressed size a chunk record declares (0 when it is too short to say).
pub(super) fn declared_size(chunk: &[u8]) -> usize {
    // opcode, length, start time, end time, then the uncompressed size
    let at = RECORD_PREFIX as usize + 16;
    chunk
        .get(at..at + 8)
        .and_then(|b| b.try_into().ok())
        .and_then(|b| usize::try_from(u64::from_le_bytes(b)).ok())
        .unwrap_or(0)
}

/// One record of a decoded chunk: a message, schema or channel (others are dropped).
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    /// Record opcode.
    pub opcode: u8,
    /// Body in [`DecodedChunk::data`].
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
    /// Record bodies, back to back.
    pub data: Vec<u8>,
    /// The records, in chunk order.
    pub entries: Vec<Entry>,
    /// Next entry to hand out.
    pub next: usize,
    /// What stopped the decoder after the last entry (returned after the entries).
    pub error: Option<String>,
}

impl DecodedChunk {
    /// Runs mcap's decoder over a chunk record already inserted into `reader`; `hint` is
    /// the uncompressed size the chunk declares.
    fn decode(offset: u64, mut reader: LinearReader, buffers: Buffers, hint: usize) -> Self {
        let Buffers {
            mut data,
            mut entries,
        } = buffers;
        data.clear();
        entries.clear();
        // The declared size is untrusted: reserve it only up to the reader's record limit.
        data.reserve(hint.min(super::MAX_RECORD_BYTES as usize));
        let mut out = Self {
            offset,
            data,
            entries,
            next: 0,
            error: None,
        };
        let mut record_offset = 0u64;
        let mut eof_sent = false;
        while let Some(event) = reader.next_event() {
            match event {
                Err(e) => {
                    out.error = Some(format!("bad chunk: {e}"));
                    break;
                }
                Ok(LinearReadEvent::ReadRequest(_)) => {
                    if eof_sent {
                        out.error = Some("chunk reader asked for data past the chunk".to_owned());
                        break;
                    }
                    // The whole chunk record was given; anything more is past its end.
                    reader.notify_read(0);
                    eof_sent = true;
                }
                Ok(LinearReadEvent::Record { opcode, data }) => {
                    let at = record_offset;
                    record_offset += RECORD_PREFIX + data.len() as u64;
                    if matches!(opcode, op::MESSAGE | op::SCHEMA | op::CHANNEL) {
                        let start = out.data.len();
                        out.data.extend_from_slice(data);
                        out.entries.push(Entry {
                            opcode,
                            start,
                            end: out.data.len(),
                            record_offset: at,
                        });
                    }
                }
            }
        }
        out
    }

    /// The buffers, for reuse.
    pub fn into_buffers(self) -> Buffers {
        Buffers {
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

/// A chunk to decode: offset, decoder holding the chunk record, buffers, declared size.
type Job = (u64, LinearReader, Buffers, usize);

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

    fn run((offset, reader, buffers, hint): Job) -> Outcome {
        // A panic inside the decoder is handed to the reader's thread, as it would have
        // surfaced there before the read-ahead.
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            DecodedChunk::decode(offset, reader, buffers, hint)
        }))
    }

    /// The pool task: decodes the chunk unless the reader took it back or dropped it.
    fn work(&self) {
        if let Some(job) = self.take_job() {
            let outcome = Self::run(job);
            *self.lock() = State::Done(outcome);
            self.done.notify_all();
        }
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

    /// Queues a chunk record inserted into `reader` and spawns its decode; `hint` is the
    /// uncompressed size it declares ([`declared_size`]).
    pub fn push_chunk(&mut self, offset: u64, hint: usize, reader: LinearReader) {
        let buffers = self.spare.pop().unwrap_or_default();
        let slot = Arc::new(Slot {
            state: Mutex::new(State::Queued(Box::new((offset, reader, buffers, hint)))),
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
            Ahead::Chunk(handle) => Ok(handle.0.wait()),
            Ahead::Failed(e) => Err(e),
        })
    }
}
