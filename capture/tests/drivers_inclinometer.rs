//! Inclinometer driver and parsers against a fake device on a Unix socket pair.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::time::Duration;

use imurig_capture::Error;
use imurig_capture::drivers::inclinometer::{
    AutoParser, DefaultParser, FallbackParser, Inclinometer, LineParser, parser_by_name,
};

fn device(parser: Box<dyn LineParser>) -> (Inclinometer, UnixStream) {
    let (host, dev) = UnixStream::pair().unwrap();
    let inc = Inclinometer::new(
        Box::new(host),
        "fork",
        parser,
        Duration::from_millis(100),
        2,
    );
    (inc, dev)
}

fn close(a: f64, b_deg: f64) -> bool {
    (a - b_deg.to_radians()).abs() < 1e-12
}

#[test]
fn default_format_parses_to_radians() {
    let r = DefaultParser.parse("X=+01.23 Y=-00.12 T=+24.6").unwrap();
    assert!(close(r.angle_x_rad, 1.23) && close(r.angle_y_rad, -0.12));
    assert!(r.x_valid && r.y_valid);
    assert_eq!(r.temperature_c, Some(24.6));
    assert_eq!(r.raw_line, "X=+01.23 Y=-00.12 T=+24.6");
}

#[test]
fn ovr_marks_the_axis_invalid_and_keeps_the_other() {
    let r = DefaultParser.parse("X=OVR Y=+45.00 T=+20.0").unwrap();
    assert!(!r.x_valid && r.angle_x_rad.is_nan());
    assert!(r.y_valid && close(r.angle_y_rad, 45.0));
}

#[test]
fn default_parser_rejects_non_readings() {
    for line in ["OK", "ERR", "X=1.0", "X=abc Y=1", "hello world", ""] {
        assert!(DefaultParser.parse(line).is_none(), "{line:?}");
    }
}

#[test]
fn fallback_accepts_csv_and_key_value() {
    let r = FallbackParser.parse("1.5,-2.25,30.1").unwrap();
    assert!(close(r.angle_x_rad, 1.5) && close(r.angle_y_rad, -2.25));
    assert_eq!(r.temperature_c, Some(30.1));
    let r = FallbackParser.parse("roll=3.0; pitch=-4.0").unwrap();
    assert!(close(r.angle_x_rad, 3.0) && close(r.angle_y_rad, -4.0));
    assert_eq!(r.temperature_c, None);
    let r = FallbackParser.parse("x:1, y:OVR").unwrap();
    assert!(r.x_valid && !r.y_valid);
    assert!(FallbackParser.parse("OK").is_none());
    assert!(FallbackParser.parse("1.0").is_none());
    // Auto tries the default first, then the fallback.
    assert!(AutoParser.parse("X=+00.50 Y=+00.25 T=+21.0").is_some());
    assert!(AutoParser.parse("0.5;0.25").is_some());
    assert!(parser_by_name("auto").is_some() && parser_by_name("nope").is_none());
}

/// Every parser name a rig file accepts has a parser in the drivers.
#[test]
fn every_rig_file_parser_name_has_a_parser() {
    for name in imurig_capture::config::INCLINOMETER_PARSERS {
        assert!(parser_by_name(name).is_some(), "{name}");
    }
}

#[test]
fn single_read_sends_r_and_skips_junk() {
    let (mut inc, mut dev) = device(Box::new(DefaultParser));
    dev.write_all(b"\r\nbanner v1\r\nX=+10.00 Y=-05.00 T=+25.0\r\n")
        .unwrap();
    let r = inc.read_once().unwrap();
    assert!(close(r.angle_x_rad, 10.0) && close(r.angle_y_rad, -5.0));
    assert_eq!(inc.unparsed_lines(), 1);
    let mut buf = [0u8; 2];
    dev.read_exact(&mut buf).unwrap();
    assert_eq!(&buf, b"R\r");
}

#[test]
fn single_read_times_out_after_bounded_retries() {
    let (mut inc, mut dev) = device(Box::new(DefaultParser));
    let err = inc.read_once().unwrap_err();
    assert!(
        matches!(&err, Error::Timeout { device, timeout_ms: 100, .. } if device == "fork"),
        "{err:?}"
    );
    dev.set_nonblocking(true).unwrap();
    let mut buf = [0u8; 64];
    let n = dev.read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"R\rR\rR\r", "1 attempt + 2 retries");
}

#[test]
fn err_answer_is_a_protocol_error() {
    let (mut inc, mut dev) = device(Box::new(DefaultParser));
    dev.write_all(b"ERR\r\n").unwrap();
    let err = inc.read_once().unwrap_err();
    assert!(matches!(err, Error::Protocol { .. }), "{err:?}");
}

#[test]
fn streaming_reads_and_zero() {
    let (mut inc, mut dev) = device(Box::new(AutoParser));
    inc.start_streaming(20).unwrap();
    let mut cmd = [0u8; 4];
    dev.read_exact(&mut cmd).unwrap();
    assert_eq!(&cmd, b"S20\r");
    dev.write_all(b"X=+01.00 Y=+02.00 T=+20.0\r\nX=+01.01 Y=+02.01 T=+20.0\r\n")
        .unwrap();
    let a = inc
        .next_reading(Duration::from_millis(100))
        .unwrap()
        .unwrap();
    let b = inc
        .next_reading(Duration::from_millis(100))
        .unwrap()
        .unwrap();
    assert!(close(a.angle_x_rad, 1.0) && close(b.angle_x_rad, 1.01));
    assert!(
        inc.next_reading(Duration::from_millis(30))
            .unwrap()
            .is_none()
    );
    // Zero: a streamed line may come before the OK.
    dev.write_all(b"X=+01.02 Y=+02.02 T=+20.0\r\nOK\r\n")
        .unwrap();
    inc.zero().unwrap();
}

#[test]
fn damaged_stream_lines_are_rejected_counted_and_kept_escaped() {
    let (mut inc, mut dev) = device(Box::new(DefaultParser));
    // The bug report's lines (a dropped byte each), a garbled one, then a good one.
    dev.write_all(
        b"X=+00.50 Y=-0001 T=+24.6\r\nX=+00.1 Y=-00.12 T=+24.6\r\nX=+00.50 Y=\x00-00.12 T=+24.6\r\nOK\r\nX=+00.50 Y=-00.12 T=+24.6\r\n",
    )
    .unwrap();
    let r = inc
        .next_reading(Duration::from_millis(100))
        .unwrap()
        .unwrap();
    assert!(close(r.angle_x_rad, 0.5) && close(r.angle_y_rad, -0.12));
    assert_eq!(inc.rejected_lines(), 3, "OK is not a rejected line");
    assert_eq!(inc.last_rejected(), Some("X=+00.50 Y=\\x00-00.12 T=+24.6"));
}

#[test]
fn zero_is_resent_after_a_damaged_ok() {
    let (mut inc, mut dev) = device(Box::new(DefaultParser));
    let h = std::thread::spawn(move || {
        let mut cmd = [0u8; 2];
        dev.read_exact(&mut cmd).unwrap();
        dev.write_all(b"O\x00\r\n").unwrap();
        dev.read_exact(&mut cmd).unwrap();
        dev.write_all(b"OK\r\n").unwrap();
        cmd
    });
    inc.zero().unwrap();
    assert_eq!(&h.join().unwrap(), b"Z\r");
}
