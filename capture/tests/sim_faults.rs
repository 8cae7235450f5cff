//! Every fault knob of the simulator, one test each.
// Tests: exact float values are set, not computed; scenario tests read top to bottom.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::float_cmp,
    clippy::too_many_lines,
    clippy::field_reassign_with_default
)]

mod sim_common;

use std::io::{ErrorKind, Read, Write};
use std::time::Duration;

use imurig_capture::protocol::irf1::{FLAG_ACCEL_SAT, FLAG_GYRO_SAT};
use imurig_capture::sim::faults::{DisconnectFault, StallFault, TimedFault};
use imurig_capture::sim::{FrameDecoder, ImuFrame, SimFaults, SimHandle, SimRigConfig};
use sim_common::{ask, read_frames, read_lines, setup_xy};

fn rig_with(faults: SimFaults) -> SimHandle {
    let cfg = SimRigConfig {
        faults,
        ..SimRigConfig::default()
    };
    SimHandle::new(cfg, 99).unwrap()
}

#[test]
fn dropped_bytes_lose_reply_characters() {
    let sim = rig_with(SimFaults {
        drop_byte_rate: 0.2,
        byte_fault_lines: vec!["xy".into()],
        ..SimFaults::default()
    });
    let mut xy = sim.port("xy").unwrap();
    let mut got = Vec::new();
    for _ in 0..100 {
        xy.write_all(b"1VER\r").unwrap();
        sim.advance_to(sim.now_ns().unwrap() + 5_000_000).unwrap();
    }
    xy.set_timeout(Duration::from_millis(20));
    let mut buf = [0u8; 4096];
    while let Ok(n) = xy.read(&mut buf) {
        if n == 0 {
            break;
        }
        got.extend_from_slice(&buf[..n]);
    }
    let full = 100 * ("MCBL2805 3.0 sim\r\n".len());
    let ratio = got.len() as f64 / full as f64;
    assert!((0.75..0.85).contains(&ratio), "kept {ratio} of the bytes");
    // the z line is not affected
    let mut z = sim.port("z").unwrap();
    assert_eq!(ask(&mut z, "3POS"), "0");
}

#[test]
fn garbled_bytes_make_bad_frames_that_the_decoder_skips() {
    let sim = rig_with(SimFaults {
        garble_byte_rate: 0.002,
        byte_fault_lines: vec!["exls3".into()],
        ..SimFaults::default()
    });
    let mut p = sim.port("exls3").unwrap();
    assert_eq!(ask(&mut p, "GO"), "OK");
    let (frames, dec): (_, FrameDecoder) = read_frames(&mut p, 10.0);
    assert!(dec.bad_frames > 20, "bad frames {}", dec.bad_frames);
    assert!(
        frames.len() > 1500 && frames.len() < 2000,
        "{} good frames",
        frames.len()
    );
}

#[test]
fn reply_delay_is_added() {
    let sim = rig_with(SimFaults {
        reply_delay_ms: 50.0,
        ..SimFaults::default()
    });
    let mut xy = sim.port("xy").unwrap();
    let t0 = xy.now_ns().unwrap();
    xy.write_all(b"1POS\r").unwrap();
    let mut buf = [0u8; 16];
    let (_, t) = xy.read_timed(&mut buf).unwrap();
    assert!(t - t0 >= 52_000_000, "delay {} ns", t - t0);
    let mut incl = sim.port("incl_fork").unwrap();
    assert_eq!(ask(&mut incl, "S0"), "OK");
    read_lines(&mut incl, 10, Duration::from_millis(200));
    let t0 = incl.now_ns().unwrap();
    incl.write_all(b"R\r").unwrap();
    let (_, t) = incl.read_timed(&mut buf).unwrap();
    assert!(t - t0 >= 50_000_000, "inclinometer delay {} ns", t - t0);
}

#[test]
fn stalled_motor_never_arrives() {
    let sim = rig_with(SimFaults {
        stalls: vec![StallFault {
            axis: "x".into(),
            at_s: 0.5,
        }],
        ..SimFaults::default()
    });
    let mut xy = sim.port("xy").unwrap();
    setup_xy(&mut xy, 30, 3000);
    assert_eq!(ask(&mut xy, "2LA122148"), "OK");
    assert_eq!(ask(&mut xy, "2NP"), "OK");
    assert_eq!(ask(&mut xy, "2M"), "OK");
    assert!(
        read_lines(&mut xy, 1, Duration::from_secs(10)).is_empty(),
        "no p from a stalled motor"
    );
    let gst: u32 = ask(&mut xy, "2GST").parse().unwrap();
    assert_ne!(gst & 16, 0, "stall bit, GST {gst}");
    let pos: i64 = ask(&mut xy, "2POS").parse().unwrap();
    assert!(pos > 0 && pos < 122_148, "stopped at {pos}");
    // Y is unaffected
    assert_eq!(ask(&mut xy, "1LA1000"), "OK");
    assert_eq!(ask(&mut xy, "1NP"), "OK");
    assert_eq!(ask(&mut xy, "1M"), "OK");
    assert_eq!(read_lines(&mut xy, 1, Duration::from_secs(5)), vec!["p"]);
}

#[test]
fn disconnected_devices_stop_answering_or_close() {
    let sim = rig_with(SimFaults {
        disconnects: vec![
            DisconnectFault {
                line: "incl_base".into(),
                at_s: 1.0,
                eof: false,
            },
            DisconnectFault {
                line: "z".into(),
                at_s: 1.0,
                eof: true,
            },
        ],
        ..SimFaults::default()
    });
    let mut base = sim.port("incl_base").unwrap();
    let mut z = sim.port("z").unwrap();
    assert_eq!(ask(&mut z, "3POS"), "0");
    assert!(
        read_lines(&mut base, 1, Duration::from_millis(300)).len() == 1,
        "streams before"
    );
    sim.advance_to(1_100_000_000).unwrap();
    read_lines(&mut base, 100, Duration::from_millis(1));
    assert!(
        read_lines(&mut base, 1, Duration::from_secs(1)).is_empty(),
        "silent after"
    );
    base.set_timeout(Duration::from_millis(100));
    let err = base.read(&mut [0u8; 8]).unwrap_err();
    assert_eq!(err.kind(), ErrorKind::TimedOut);
    assert_eq!(z.read(&mut [0u8; 8]).unwrap(), 0, "EOF");
    assert_eq!(
        z.write(b"3POS\r").unwrap_err().kind(),
        ErrorKind::BrokenPipe
    );
}

#[test]
fn stopped_stream_sends_no_frames_but_answers() {
    let sim = rig_with(SimFaults {
        stream_stops: vec![TimedFault {
            imu: "s4mini".into(),
            at_s: 1.0,
        }],
        ..SimFaults::default()
    });
    let mut p = sim.port("s4mini").unwrap();
    assert_eq!(ask(&mut p, "GO"), "OK");
    let (before, _) = read_frames(&mut p, 2.0);
    assert!(
        (95..=105).contains(&before.len()),
        "{} frames in the first second",
        before.len()
    );
    let (after, _) = read_frames(&mut p, 2.0);
    assert!(after.is_empty());
    assert_eq!(ask(&mut p, "ST"), "OK");
}

#[test]
fn saturated_sensor_reads_full_scale_with_flags() {
    let sim = rig_with(SimFaults {
        saturations: vec![TimedFault {
            imu: "wavetrack".into(),
            at_s: 0.5,
        }],
        ..SimFaults::default()
    });
    let mut p = sim.port("wavetrack").unwrap();
    assert_eq!(ask(&mut p, "GO"), "OK");
    let (frames, _) = read_frames(&mut p, 1.0);
    let (ok, sat): (Vec<&ImuFrame>, Vec<&ImuFrame>) = frames
        .iter()
        .partition(|f| f.flags & (FLAG_ACCEL_SAT | FLAG_GYRO_SAT) == 0);
    assert!(
        ok.len() > 60 && sat.len() > 60,
        "{} ok, {} saturated",
        ok.len(),
        sat.len()
    );
    for f in &sat {
        assert_eq!(f.accel, [511; 3]);
        assert_eq!(f.gyro, [511; 3]);
    }
}
