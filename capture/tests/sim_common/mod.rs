//! Helpers shared by the simulator tests: talk to a line with raw protocol strings.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::time::Duration;

use imurig_capture::sim::{FrameDecoder, ImuFrame, SimPort};

/// Read until `n` CR LF terminated lines arrived (or the timeout); returns the first `n`
/// (a paced simulator that catches up after a slow tick can deliver more in one read).
pub fn read_lines(port: &mut SimPort, n: usize, timeout: Duration) -> Vec<String> {
    port.set_timeout(timeout);
    let mut text = Vec::new();
    let mut buf = [0u8; 256];
    while text.windows(2).filter(|w| w == b"\r\n").count() < n {
        match port.read_timed(&mut buf) {
            Ok((0, _)) | Err(_) => break,
            Ok((k, _)) => text.extend_from_slice(&buf[..k]),
        }
    }
    String::from_utf8_lossy(&text)
        .split("\r\n")
        .filter(|s| !s.is_empty())
        .take(n)
        .map(String::from)
        .collect()
}

/// Send `cmd` (CR appended) and return the one reply line.
pub fn ask(port: &mut SimPort, cmd: &str) -> String {
    port.write_all(format!("{cmd}\r").as_bytes()).unwrap();
    read_lines(port, 1, Duration::from_millis(200))
        .into_iter()
        .next()
        .unwrap_or_default()
}

/// Send `cmd` and expect no reply within 50 ms.
pub fn silent(port: &mut SimPort, cmd: &str) -> Vec<String> {
    port.write_all(format!("{cmd}\r").as_bytes()).unwrap();
    read_lines(port, 1, Duration::from_millis(50))
}

/// Read IRF1 frames for `secs` of virtual time.
pub fn read_frames(port: &mut SimPort, secs: f64) -> (Vec<ImuFrame>, FrameDecoder) {
    let mut dec = FrameDecoder::new();
    let mut frames = Vec::new();
    let end = port.now_ns().unwrap() + (secs * 1e9) as u64;
    port.set_timeout(Duration::from_millis(100));
    let mut buf = [0u8; 4096];
    while port.now_ns().unwrap() < end {
        match port.read_timed(&mut buf) {
            Ok((0, _)) => break,
            Ok((k, _)) => {
                dec.push(&buf[..k]);
                while let Some(f) = dec.next_frame() {
                    frames.push(f);
                }
            }
            Err(_) => {}
        }
    }
    (frames, dec)
}

/// Enable both drives on the xy line in answer mode 2 with the given profile.
pub fn setup_xy(port: &mut SimPort, ac: u32, sp: u32) {
    for node in [1, 2] {
        assert_eq!(ask(port, &format!("{node}ANSW2")), "OK");
        for cmd in [
            "SOR0",
            "EN",
            &format!("AC{ac}"),
            &format!("DEC{ac}"),
            &format!("SP{sp}"),
        ] {
            assert_eq!(ask(port, &format!("{node}{cmd}")), "OK", "{node}{cmd}");
        }
    }
}

/// Move `node` to `counts` and wait for `p`; returns the virtual seconds it took.
pub fn move_to(port: &mut SimPort, node: u8, counts: i64) -> f64 {
    let t0 = port.now_ns().unwrap();
    assert_eq!(ask(port, &format!("{node}LA{counts}")), "OK");
    assert_eq!(ask(port, &format!("{node}NP")), "OK");
    assert_eq!(ask(port, &format!("{node}M")), "OK");
    let l = read_lines(port, 1, Duration::from_secs(120));
    assert_eq!(l, vec!["p".to_string()], "no arrival for {node}LA{counts}");
    (port.now_ns().unwrap() - t0) as f64 * 1e-9
}
