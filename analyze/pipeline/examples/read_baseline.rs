//! The read limit for `benches/run.sh`: reads and decompresses every message of the given
//! MCAP files with the `mcap` crate alone (its sans-io `LinearReader`, zstd chunks
//! decompressed, every message record visited, nothing decoded), files in parallel on as many
//! threads as the analyzer uses (one file per thread at a time, like `imurig-analyze fit`).
//!
//! ```text
//! cargo run --release -p imurig-pipeline --example read_baseline -- [--threads N] [--crc] FILE...
//! ```
//! Prints one JSON object: files, messages, message bytes (uncompressed payloads with their
//! record headers), file bytes, wall seconds, messages per second. `--crc` also checks each
//! chunk's CRC before its messages (as `imurig_schemas::SessionReader` does); without it the
//! baseline does strictly less work than the analyzer.
// A benchmark binary: panicking with a message on bad arguments is the right behaviour.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use mcap::records::op;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

#[derive(Default, Clone, Copy)]
struct Totals {
    messages: u64,
    message_bytes: u64,
    file_bytes: u64,
    checksum: u64,
}

fn read_file(path: &Path, crc: bool) -> Totals {
    let mut file = File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut opts = LinearReaderOptions::default();
    if crc {
        opts = opts.with_prevalidate_chunk_crcs(true);
    }
    let mut reader = LinearReader::new_with_options(opts);
    let mut t = Totals::default();
    while let Some(event) = reader.next_event() {
        match event.unwrap_or_else(|e| panic!("{}: {e}", path.display())) {
            LinearReadEvent::ReadRequest(n) => {
                let buf = reader.insert(n);
                let got = file
                    .read(buf)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                t.file_bytes += got as u64;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { opcode, data } => {
                if opcode == op::MESSAGE {
                    t.messages += 1;
                    t.message_bytes += data.len() as u64;
                    // Touch the payload's last byte so the visit cannot be optimised away.
                    t.checksum = t
                        .checksum
                        .wrapping_add(u64::from(data.last().copied().unwrap_or(0)));
                }
            }
        }
    }
    t
}

fn main() {
    let mut threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    let mut crc = false;
    let mut files: Vec<PathBuf> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => {
                threads = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .expect("--threads N");
            }
            "--crc" => crc = true,
            _ => files.push(a.into()),
        }
    }
    assert!(
        !files.is_empty(),
        "usage: read_baseline [--threads N] [--crc] FILE..."
    );
    let threads = threads.clamp(1, files.len());
    let next = AtomicUsize::new(0);
    let total = Mutex::new(Totals::default());
    let t0 = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(path) = files.get(i) else { break };
                    let t = read_file(path, crc);
                    let mut g = total.lock().unwrap();
                    g.messages += t.messages;
                    g.message_bytes += t.message_bytes;
                    g.file_bytes += t.file_bytes;
                    g.checksum = g.checksum.wrapping_add(t.checksum);
                }
            });
        }
    });
    let wall = t0.elapsed().as_secs_f64();
    let t = *total.lock().unwrap();
    println!(
        "{{\"files\": {}, \"threads\": {threads}, \"crc\": {crc}, \"messages\": {}, \"message_bytes\": {}, \"file_bytes\": {}, \"wall_s\": {wall:.4}, \"messages_per_s\": {:.1}, \"checksum\": {}}}",
        files.len(),
        t.messages,
        t.message_bytes,
        t.file_bytes,
        t.messages as f64 / wall,
        t.checksum
    );
}
