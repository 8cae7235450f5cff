//! Serving the simulated devices on pseudo-terminals: a client opens `/dev/pts/N`, talks
//! raw protocol bytes (CR is not translated) and gets the same answers as in-process.
// Tests: exact float values are set, not computed; scenario tests read top to bottom.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::float_cmp,
    clippy::too_many_lines,
    clippy::field_reassign_with_default
)]

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::time::{Duration, Instant};

use imurig_capture::sim::{FrameDecoder, SimRigConfig, serve_on_ptys};

fn open(path: &std::path::Path) -> File {
    OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .unwrap()
}

/// Read from a blocking pty in a helper thread until `pred` holds or 5 s pass.
fn read_until(f: &File, pred: impl Fn(&[u8]) -> bool + Send + 'static) -> Vec<u8> {
    let mut f = f.try_clone().unwrap();
    let h = std::thread::spawn(move || {
        let mut got = Vec::new();
        let mut buf = [0u8; 1024];
        let t0 = Instant::now();
        while !pred(&got) && t0.elapsed() < Duration::from_secs(5) {
            match f.read(&mut buf) {
                Ok(n) if n > 0 => got.extend_from_slice(&buf[..n]),
                _ => break,
            }
        }
        got
    });
    h.join().unwrap()
}

#[test]
fn devices_answer_on_pseudo_terminals() {
    let server = serve_on_ptys(SimRigConfig::default(), 5).unwrap();
    let names: Vec<&str> = server.paths().iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "xy",
            "z",
            "incl_fork",
            "incl_base",
            "wavetrack",
            "exls3",
            "s4mini"
        ]
    );
    for (_, p) in server.paths() {
        assert!(
            p.to_string_lossy().starts_with("/dev/pts/"),
            "{}",
            p.display()
        );
    }
    let snippet = server.rig_toml_snippet();
    assert!(snippet.contains(&format!(
        "port = \"{}\"",
        server.path("xy").unwrap().display()
    )));
    let parsed: toml::Table = toml::from_str(snippet).unwrap();
    assert!(parsed.contains_key("lines") && parsed.contains_key("imus"));

    let mut xy = open(server.path("xy").unwrap());
    xy.write_all(b"1ANSW2\r2VER\r").unwrap();
    let got = read_until(&xy, |g| g.windows(2).filter(|w| w == b"\r\n").count() >= 2);
    assert_eq!(String::from_utf8_lossy(&got), "OK\r\nMCBL2805 3.0 sim\r\n");

    let mut imu = open(server.path("exls3").unwrap());
    imu.write_all(b"GO\r").unwrap();
    let got = read_until(&imu, |g| g.len() >= 4 + 46 * 20);
    assert!(got.starts_with(b"OK\r\n"), "{:?}", &got[..got.len().min(8)]);
    let mut d = FrameDecoder::new();
    d.push(&got[4..]);
    let mut n = 0;
    while d.next_frame().is_some() {
        n += 1;
    }
    assert!(
        n >= 20 && d.bad_frames == 0,
        "{n} frames, {} bad",
        d.bad_frames
    );
    // real time: 20 frames at 200 Hz took about 0.1 s of virtual time
    let t = server.handle().now_ns().unwrap();
    assert!(t < 10_000_000_000, "paced, not fast: {t}");
    server.stop();
}
