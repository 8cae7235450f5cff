//! The Faulhaber reply parser, alone and behind a `FaulhaberLine`.
//!
//! Input: byte 0 = number of operations `n`, bytes 1..=n = operations, the rest = what the
//! drives "send". Two parts:
//! 1. every line of the input (split like the driver: on `\n`, a trailing `\r` removed) goes
//!    through `Reply::classify`, and a value through the `GST` bit field's `Display`;
//! 2. a `FaulhaberLine` over an in-memory transport that replays the bytes runs the
//!    operations (queries, commands, moves, waits for `p`/`v` with the polling fallback)
//!    against them. Timeouts end at once (the transport says its timeouts are exact), so a
//!    run takes microseconds. Errors are expected; panics are bugs.
//!
//! Found by this target and fixed: a drive value near the i64 limits overflowed
//! `(gv - rpm).abs()` and `(pos - target).abs()` in `faulhaber/notify.rs` and
//! `last_target + delta` in `FaulhaberLine::start_relative`; the inputs are kept in
//! `fuzz/known/faulhaber_reply/` and in the seed corpus, so every run replays them.
#![no_main]

use std::io::{self, Read, Write};
use std::time::Duration;

use imurig_capture::drivers::faulhaber::{
    DriveSetup, DriveStatus, FaulhaberLine, LineOptions, Reply,
};
use imurig_capture::drivers::transport::BoxedTransport;
use libfuzzer_sys::fuzz_target;

/// Replays `data` in small reads, then reports a read timeout; swallows writes.
struct Replay {
    data: Vec<u8>,
    pos: usize,
}

impl Read for Replay {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let rest = &self.data[self.pos..];
        if rest.is_empty() {
            return Err(io::Error::new(io::ErrorKind::WouldBlock, "no more bytes"));
        }
        let n = rest.len().min(buf.len()).min(13);
        buf[..n].copy_from_slice(&rest[..n]);
        self.pos += n;
        Ok(n)
    }
}

impl Write for Replay {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn classify_lines(bytes: &[u8]) {
    for line in bytes.split(|&b| b == b'\n') {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let line = String::from_utf8_lossy(line);
        match Reply::classify(&line) {
            Reply::Empty => assert!(line.trim().is_empty()),
            Reply::Value(v) => {
                assert_eq!(v, line.trim());
                if let Ok(bits) = v.parse::<u32>() {
                    let _ = DriveStatus(bits).to_string();
                }
            }
            Reply::Error(e) => assert_eq!(e, line.trim()),
            Reply::Ok | Reply::PositionReached | Reply::VelocityReached | Reply::Garbled(_) => {}
        }
    }
}

fuzz_target!(|data: &[u8]| {
    classify_lines(data);

    let Some((&n, rest)) = data.split_first() else {
        return;
    };
    let n = usize::from(n % 16).min(rest.len());
    let (ops, replies) = rest.split_at(n);

    let transport = BoxedTransport::with_timeout_setter(
        Box::new(Replay {
            data: replies.to_vec(),
            pos: 0,
        }),
        Box::new(|_| Ok(())),
    );
    let opts = LineOptions {
        reply_timeout: Duration::from_millis(20),
        retries: 1,
        poll_grace: Duration::ZERO,
        poll_interval: Duration::ZERO,
        ..LineOptions::default()
    };
    let mut line = FaulhaberLine::new(Box::new(transport), "fuzz", opts);
    for &op in ops {
        let node = 1 + (op / 16) % 2;
        let _ = match op % 16 {
            0 => line.position(node).map(drop),
            1 => line.status(node).map(drop),
            2 => line.version(node).map(drop),
            3 => line.enable(node),
            4 => line.start_absolute(node, 1000),
            5 => line.wait_arrival(node, Duration::ZERO).map(drop),
            6 => line.start_relative(node, -500),
            7 => line
                .notify_velocity(node, 100)
                .and_then(|()| line.wait_velocity(node, Duration::ZERO).map(drop)),
            8 => line.velocity_rpm(node).map(drop),
            9 => line.target_position(node).map(drop),
            10 => line.home(node, Some(-7)),
            11 => line.set_velocity(node, 0),
            12 => line.disable(node),
            13 => line.query_int(node, "GN").map(drop),
            14 => line.init_drive(
                node,
                &DriveSetup {
                    continuous: op & 32 != 0,
                    ac: 100,
                    dec: 100,
                    sp: 3000,
                    limits_counts: Some((-1000, 1000)),
                },
            ),
            _ => line.set_answer_mode(node),
        };
    }
    let _ = line.stray_notifications();
});
