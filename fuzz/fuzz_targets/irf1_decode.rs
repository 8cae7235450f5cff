//! The IRF1 stream decoder on arbitrary bytes in arbitrary chunkings.
//!
//! Input: byte 0 seeds the chunk sizes (1..=64 bytes), the rest is the stream. Checks, besides
//! "no panic": the events do not depend on how the stream was chunked (one push of everything
//! gives the same events and counters), what stays buffered after draining is at most one
//! partial frame or text line, every frame re-encodes to bytes that decode to it, and every
//! text line is non-empty printable ASCII of at most `MAX_TEXT` bytes.
#![no_main]

use imurig_capture::protocol::irf1::{
    FRAME_LEN, FrameDecoder, Irf1Event, MAX_TEXT, decode_frame, encode_frame,
};
use libfuzzer_sys::fuzz_target;

fn drain(d: &mut FrameDecoder, events: &mut Vec<Irf1Event>) {
    while let Some(e) = d.next_event() {
        events.push(e);
    }
    // After draining, only a partial frame or a partial text line (with its `\r`) may stay
    // buffered.
    assert!(
        d.pending().len() <= (MAX_TEXT + 1).max(FRAME_LEN),
        "{} bytes left pending",
        d.pending().len()
    );
}

fuzz_target!(|data: &[u8]| {
    let Some((&seed, stream)) = data.split_first() else {
        return;
    };

    // Chunked: sizes from a small LCG seeded by the first byte.
    let mut chunked = FrameDecoder::new();
    let mut events = Vec::new();
    let mut state = u32::from(seed) | 1;
    let mut rest = stream;
    while !rest.is_empty() {
        state = state.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        let n = ((state >> 16) as usize % 64 + 1).min(rest.len());
        let (chunk, tail) = rest.split_at(n);
        chunked.push(chunk);
        drain(&mut chunked, &mut events);
        rest = tail;
    }

    // All at once.
    let mut whole = FrameDecoder::new();
    let mut events_whole = Vec::new();
    whole.push(stream);
    drain(&mut whole, &mut events_whole);

    assert_eq!(events, events_whole, "events depend on the chunking");
    assert_eq!(
        (chunked.bad_frames, chunked.skipped_bytes, chunked.pending()),
        (whole.bad_frames, whole.skipped_bytes, whole.pending()),
        "counters depend on the chunking"
    );
    assert!(whole.skipped_bytes <= stream.len() as u64);

    for e in &events {
        match e {
            Irf1Event::Frame(f) => {
                assert_eq!(decode_frame(&encode_frame(f)), Ok(*f));
                let _ = (f.accel_mps2(), f.gyro_radps(), f.mag_t());
            }
            Irf1Event::Text(t) => {
                assert!(!t.is_empty() && t.len() <= MAX_TEXT, "text {t:?}");
                assert!(t.bytes().all(|b| (0x20..=0x7E).contains(&b) || b == b'\r'));
            }
        }
    }

    // The one-frame decoder on the raw bytes, too.
    let _ = decode_frame(stream);
});
