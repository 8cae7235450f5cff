//! `SessionReader` over arbitrary bytes (written to a temporary file: the reader opens paths).
//!
//! The seed corpus holds small valid sessions made with `SessionWriter` (see
//! `src/bin/make_seeds.rs`), so mutations start from real MCAP structure (header, metadata,
//! schemas, channels, zstd chunks, summary, footer). Everything the reader offers is called:
//! the metadata records and their typed views, attachments, channels, every message, and
//! every message type's CDR decoder on every payload (typed and untyped). Errors are
//! expected; panics are bugs. Messages are capped at 10,000 per input.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use imurig_schemas::{
    Imu, InclinometerReading, JointState, MagneticField, Message, PlanStep, RawMessage,
    SerialTraffic, SessionEvent, SessionReader, Temperature, decode_imu_sample,
};
use libfuzzer_sys::fuzz_target;

fn path() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("imurig-fuzz-session-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("creating {}: {e}", d.display()));
        d.join("input.mcap")
    })
}

fn decode_as<M: Message>(m: &RawMessage<'_>) {
    let _ = m.decode::<M>();
    let _ = M::from_cdr(m.data);
}

fn decode_all(m: &RawMessage<'_>) {
    let _ = m.imu_sample();
    let _ = decode_imu_sample(m.data);
    decode_as::<Imu>(m);
    decode_as::<MagneticField>(m);
    decode_as::<Temperature>(m);
    decode_as::<JointState>(m);
    decode_as::<InclinometerReading>(m);
    decode_as::<SessionEvent>(m);
    decode_as::<PlanStep>(m);
    decode_as::<SerialTraffic>(m);
}

fuzz_target!(|data: &[u8]| {
    let p = path();
    std::fs::write(p, data).unwrap_or_else(|e| panic!("writing {}: {e}", p.display()));
    let Ok(mut r) = SessionReader::open(p) else {
        return;
    };
    let _ = (
        r.format_version(),
        r.profile(),
        r.library(),
        r.chunk_count(),
    );
    let _ = format!("{:?}", r.truncated());
    let _ = (
        r.session(),
        r.site(),
        r.rig(),
        r.rig_geometry(),
        r.imu_records(),
    );
    for (name, _) in r.metadata_records().to_vec() {
        let _ = r.metadata(&name);
    }
    for a in r.attachments().to_vec() {
        let _ = r.attachment(&a.name);
    }
    let topics: Vec<String> = r.channels().values().map(|c| c.topic.clone()).collect();
    for t in &topics {
        let _ = (r.channel(t), r.require_topic(t));
    }
    for _pass in 0..2 {
        let mut n = 0;
        while let Ok(Some(m)) = r.next_message() {
            decode_all(&m);
            n += 1;
            if n >= 10_000 {
                break;
            }
        }
        r.rewind();
    }
});
