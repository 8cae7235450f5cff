//! Faulhaber driver against scripted fake drives over a Unix socket pair.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use imurig_capture::Error;
use imurig_capture::drivers::faulhaber::{
    Axis, AxisParams, DriveSetup, FaulhaberLine, LineOptions, shared,
};

type Log = Arc<Mutex<Vec<String>>>;

/// A fake device: reads CR-terminated commands, logs them, answers with `handler`'s lines
/// (each sent with CR LF; an entry "" sends nothing, an entry starting with "!sleep:<ms>"
/// waits, one starting with "!raw:" is sent as it is, without a line end).
fn peer<F>(mut handler: F) -> (UnixStream, Log, JoinHandle<()>)
where
    F: FnMut(&str) -> Vec<String> + Send + 'static,
{
    let (host, mut dev) = UnixStream::pair().unwrap();
    let log: Log = Arc::new(Mutex::new(Vec::new()));
    let log2 = log.clone();
    let h = std::thread::spawn(move || {
        let mut buf = Vec::new();
        let mut byte = [0u8; 1];
        loop {
            match dev.read(&mut byte) {
                Ok(0) | Err(_) => return,
                Ok(_) => {}
            }
            if byte[0] != b'\r' {
                buf.push(byte[0]);
                continue;
            }
            let cmd = String::from_utf8(std::mem::take(&mut buf)).unwrap();
            log2.lock().unwrap().push(cmd.clone());
            for line in handler(&cmd) {
                if let Some(ms) = line.strip_prefix("!sleep:") {
                    std::thread::sleep(Duration::from_millis(ms.parse().unwrap()));
                } else if let Some(raw) = line.strip_prefix("!raw:") {
                    if dev.write_all(raw.as_bytes()).is_err() {
                        return;
                    }
                } else if !line.is_empty()
                    && dev.write_all(format!("{line}\r\n").as_bytes()).is_err()
                {
                    return;
                }
            }
        }
    });
    (host, log, h)
}

fn opts() -> LineOptions {
    LineOptions {
        reply_timeout: Duration::from_millis(150),
        retries: 2,
        poll_grace: Duration::from_millis(500),
        poll_interval: Duration::from_millis(10),
        arrival_tolerance_counts: 5,
        velocity_tolerance_rpm: 2,
    }
}

fn line(host: UnixStream) -> FaulhaberLine {
    FaulhaberLine::new(Box::new(host), "drives_xy", opts())
}

/// A minimal drive model: answers OK to settings, values to queries, `p` after `M`.
fn simple_drive(arrive_after_m: bool) -> impl FnMut(&str) -> Vec<String> + Send + 'static {
    let mut target: i64 = 0;
    let mut pos: i64 = 0;
    move |cmd: &str| {
        let body = cmd.trim_start_matches(|c: char| c.is_ascii_digit());
        if let Some(v) = body.strip_prefix("LA") {
            target = v.parse().unwrap();
            return vec!["OK".into()];
        }
        match body {
            "M" => {
                if arrive_after_m {
                    pos = target;
                    vec!["OK".into(), "!sleep:20".into(), "p".into()]
                } else {
                    vec!["OK".into()]
                }
            }
            "POS" => vec![pos.to_string()],
            "TPOS" => vec![target.to_string()],
            "GST" => vec!["5".into()],
            _ => vec!["OK".into()],
        }
    }
}

#[test]
fn command_and_query_and_async_p_are_separated() {
    // The drive sends an unsolicited `p` right before answering the POS query.
    let (host, log, _h) = peer(|cmd| match cmd {
        "2POS" => vec!["p".into(), "122144".into()],
        "2EN" => vec!["OK".into()],
        _ => vec!["Unknown command".into()],
    });
    let mut l = line(host);
    l.command(2, "EN").unwrap();
    assert_eq!(l.position(2).unwrap(), 122_144);
    // The `p` was recorded, not taken for an answer; nothing was armed, so it is stray.
    assert_eq!(log.lock().unwrap().as_slice(), ["2EN", "2POS"]);
}

#[test]
fn error_lines_become_protocol_errors_with_device_and_command() {
    let (host, _log, _h) = peer(|_| vec!["Limit".into()]);
    let mut l = line(host);
    let err = l.command(1, "LA999999").unwrap_err();
    match &err {
        Error::Protocol { device, message } => {
            assert_eq!(device, "drives_xy");
            assert!(
                message.contains("1LA999999") && message.contains("Limit"),
                "{message}"
            );
        }
        other => panic!("expected Protocol, got {other:?}"),
    }
    let (host, _log, _h) = peer(|_| vec!["what?".into()]);
    let mut l = line(host);
    let err = l.command(1, "EN").unwrap_err();
    assert!(matches!(err, Error::Protocol { .. }), "{err:?}");
    assert!(
        err.to_string().contains("expected `OK`, got `what?`"),
        "{err}"
    );
}

#[test]
fn timeouts_are_retried_a_bounded_number_of_times() {
    let (host, log, _h) = peer(|_| Vec::new());
    let mut l = line(host);
    let t0 = Instant::now();
    let err = l.query_int(2, "POS").unwrap_err();
    let elapsed = t0.elapsed();
    match err {
        Error::Timeout {
            device, timeout_ms, ..
        } => {
            assert_eq!(device, "drives_xy");
            assert_eq!(timeout_ms, 150);
        }
        other => panic!("expected Timeout, got {other:?}"),
    }
    assert_eq!(log.lock().unwrap().len(), 3, "1 attempt + 2 retries");
    assert!(elapsed >= Duration::from_millis(450), "{elapsed:?}");
    // Upper bound only proves it does not hang; generous for a busy machine.
    assert!(elapsed < Duration::from_secs(30), "{elapsed:?}");
}

#[test]
fn a_late_answer_after_a_timeout_is_not_taken_for_the_retry() {
    // First POS answered too late (after the timeout), second answered at once.
    let mut n = 0;
    let (host, log, _h) = peer(move |_| {
        n += 1;
        if n == 1 {
            vec!["!sleep:200".into(), "111".into()]
        } else {
            vec![format!("{}", 200 + n)]
        }
    });
    let mut l = line(host);
    let v = l.query_int(2, "POS").unwrap();
    assert_eq!(v, 202, "the stale 111 must be drained");
    assert_eq!(log.lock().unwrap().len(), 2);
}

#[test]
fn a_lost_m_confirmation_resends_m_but_never_the_target() {
    // LA and NP are confirmed, M never: M (same loaded target, harmless) is re-sent a
    // bounded number of times, LA is not.
    let (host, log, _h) = peer(|cmd| {
        if cmd.ends_with('M') {
            Vec::new()
        } else {
            vec!["OK".into()]
        }
    });
    let mut l = line(host);
    let err = l.start_absolute(2, 1000).unwrap_err();
    assert!(matches!(err, Error::Timeout { .. }), "{err:?}");
    let cmds = log.lock().unwrap().clone();
    assert_eq!(cmds, ["2LA1000", "2NP", "2M", "2M", "2M"]);
    assert_eq!(l.resyncs(), 2);
}

#[test]
fn a_damaged_answer_is_requeried() {
    // The first POS answer lost a byte into a NUL, the first EN confirmation lost its K.
    let mut n = 0;
    let (host, log, _h) = peer(move |cmd| {
        n += 1;
        match (cmd, n) {
            ("2POS", 1) => vec!["1221\u{0}44".into()],
            ("2POS", _) => vec!["122144".into()],
            ("2EN", 3) => vec!["O".into()],
            _ => vec!["OK".into()],
        }
    });
    let mut l = line(host);
    assert_eq!(l.query_int(2, "POS").unwrap(), 122_144);
    l.command(2, "EN").unwrap();
    assert_eq!(
        log.lock().unwrap().as_slice(),
        ["2POS", "2POS", "2EN", "2EN"]
    );
    assert_eq!(l.resyncs(), 2);
}

#[test]
fn a_line_that_only_sends_garbage_is_a_protocol_error_with_escaped_bytes() {
    let (host, log, _h) = peer(|_| vec!["0\r0".into()]);
    let mut l = line(host);
    let err = l.query_int(2, "POS").unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Protocol { .. }), "{err:?}");
    assert!(
        msg.contains("`0\\r0`") && !msg.contains('\r') && msg.contains("2POS"),
        "{msg}"
    );
    // A damaged answer proves the drive answers: 2 retries + 2 more than for silence.
    assert_eq!(log.lock().unwrap().len(), 7, "1 attempt + 6 retries");
}

#[test]
fn a_reply_that_lost_its_line_end_is_not_silence() {
    // `122144\r` without `\n`, then the good answer: re-queried after a short quiet
    // time, not after the full reply timeout.
    let mut n = 0;
    let (host, _log, _h) = peer(move |_| {
        n += 1;
        vec![if n == 1 {
            "!raw:122144\r".into()
        } else {
            "122144".into()
        }]
    });
    let mut l = line(host);
    assert_eq!(l.query_int(2, "POS").unwrap(), 122_144);
    assert_eq!(l.resyncs(), 1);
}

#[test]
fn a_lost_lr_confirmation_is_checked_with_tpos_not_resent() {
    // LR is taken but its OK is lost: TPOS shows it, LR is not sent again.
    let mut target = 500;
    let (host, log, _h) = peer(move |cmd| {
        if let Some(d) = cmd.strip_prefix("2LR") {
            target += d.parse::<i64>().unwrap();
            return Vec::new();
        }
        match cmd {
            "2TPOS" => vec![target.to_string()],
            _ => vec!["OK".into()],
        }
    });
    let mut l = line(host);
    l.command(2, "LR100").unwrap();
    assert_eq!(log.lock().unwrap().as_slice(), ["2TPOS", "2LR100", "2TPOS"]);
    // LR never arrives the first time (nothing changes): TPOS says so, LR is re-sent.
    let mut first = true;
    let mut target = 0;
    let (host, log, _h) = peer(move |cmd| {
        if let Some(d) = cmd.strip_prefix("2LR") {
            if std::mem::take(&mut first) {
                return Vec::new();
            }
            target += d.parse::<i64>().unwrap();
            return vec!["OK".into()];
        }
        vec![target.to_string()]
    });
    let mut l = line(host);
    l.command(2, "LR-7").unwrap();
    assert_eq!(
        log.lock().unwrap().as_slice(),
        ["2TPOS", "2LR-7", "2TPOS", "2LR-7"]
    );
}

#[test]
fn a_position_that_jumps_at_rest_is_reread() {
    // At rest the drive reads 1000; one answer lost a digit (`100`).
    let mut n = 0;
    let (host, log, _h) = peer(move |_| {
        n += 1;
        vec![if n == 2 { "100".into() } else { "1000".into() }]
    });
    let mut l = line(host);
    assert_eq!(l.position(2).unwrap(), 1000);
    assert_eq!(l.position(2).unwrap(), 1000);
    assert_eq!(log.lock().unwrap().len(), 3);
    // Reads that keep disagreeing at rest are an error, not a guess (a steady progression
    // would be a drive that really moves; these are not one).
    let mut reads = [1000, 7000, 2000, 9000, 3000, 8000, 2500, 9500, 1500, 7500]
        .into_iter()
        .map(|v: i64| v.to_string());
    let (host, _log, _h) = peer(move |_| vec![reads.next().unwrap_or_else(|| "5".into())]);
    let mut l = line(host);
    l.position(2).unwrap();
    let err = l.position(2).unwrap_err();
    assert!(err.to_string().contains("disagree"), "{err}");
}

#[test]
fn init_sends_the_documented_sequence() {
    let (host, log, _h) = peer(|cmd| {
        if cmd.ends_with("GST") {
            vec!["1".into()]
        } else {
            vec!["OK".into()]
        }
    });
    let mut l = line(host);
    l.init_drive(
        1,
        &DriveSetup {
            continuous: true,
            ac: 300,
            dec: 300,
            sp: 200,
            limits_counts: Some((-123_501, 245_645)),
        },
    )
    .unwrap();
    assert_eq!(
        log.lock().unwrap().as_slice(),
        [
            "1ANSW2",
            "1GST",
            "1SOR0",
            "1CONTMOD",
            "1AC300",
            "1DEC300",
            "1SP200",
            "1LL245645",
            "1LL-123501",
            "1APL1",
            "1EN"
        ]
    );
}

#[test]
fn move_waits_for_p_notification() {
    let (host, log, _h) = peer(simple_drive(true));
    let mut l = line(host);
    l.start_absolute(2, 5000).unwrap();
    let pos = l.wait_arrival(2, Duration::from_secs(2)).unwrap();
    assert_eq!(pos, 5000);
    let cmds = log.lock().unwrap().clone();
    assert_eq!(
        cmds,
        ["2LA5000", "2NP", "2M", "2POS"],
        "single armed: p trusted, no polling"
    );
}

#[test]
fn missing_p_falls_back_to_polling() {
    // The drive arrives (POS = target) but never sends `p`.
    let mut target = 0i64;
    let (host, log, _h) = peer(move |cmd| {
        let body = cmd.trim_start_matches(|c: char| c.is_ascii_digit());
        if let Some(v) = body.strip_prefix("LA") {
            target = v.parse().unwrap();
        }
        match body {
            "POS" => vec![target.to_string()],
            "GST" => vec!["5".into()],
            _ => vec!["OK".into()],
        }
    });
    let mut l = line(host);
    l.start_absolute(1, -7000).unwrap();
    let t0 = Instant::now();
    assert_eq!(
        l.wait_arrival(1, Duration::from_millis(100)).unwrap(),
        -7000
    );
    assert!(t0.elapsed() >= Duration::from_millis(100));
    assert!(log.lock().unwrap().iter().any(|c| c == "1POS"));
}

#[test]
fn a_drive_stopped_short_is_reported_with_its_status() {
    let (host, _log, _h) = peer(|cmd| match cmd {
        "1POS" => vec!["100".into()],
        // enabled, not moving, limit hit
        "1GST" => vec!["9".into()],
        _ => vec!["OK".into()],
    });
    let mut l = line(host);
    l.start_absolute(1, 5000).unwrap();
    let err = l.wait_arrival(1, Duration::from_millis(50)).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, Error::Protocol { .. }), "{err:?}");
    assert!(
        msg.contains("5000") && msg.contains("100") && msg.contains("limit-hit"),
        "{msg}"
    );
}

#[test]
fn two_armed_nodes_resolve_p_by_querying_positions() {
    // Node 1 arrives first (p), node 2 later (second p). POS of node 2 is short until then.
    let state = Arc::new(Mutex::new((0i64, 0i64, 0i64, 0i64, 0u32))); // t1, t2, p1, p2, m count
    let s = state.clone();
    let (host, _log, _h) = peer(move |cmd| {
        let mut st = s.lock().unwrap();
        let node = &cmd[..1];
        let body = &cmd[1..];
        if let Some(v) = body.strip_prefix("LA") {
            let v: i64 = v.parse().unwrap();
            if node == "1" {
                st.0 = v;
            } else {
                st.1 = v;
            }
            return vec!["OK".into()];
        }
        match body {
            "M" => {
                st.4 += 1;
                if st.4 == 2 {
                    // both started: node 1 arrives now
                    st.2 = st.0;
                    vec!["OK".into(), "p".into()]
                } else {
                    vec!["OK".into()]
                }
            }
            "POS" => {
                let v = if node == "1" { st.2 } else { st.3 };
                let mut out = vec![v.to_string()];
                if node == "2" && st.3 != st.1 {
                    // node 2 arrives right after being asked once
                    st.3 = st.1;
                    out.push("!sleep:30".into());
                    out.push("p".into());
                }
                out
            }
            "GST" => vec!["3".into()],
            _ => vec!["OK".into()],
        }
    });
    let l = shared(line(host));
    let params = |name: &str, node: u8, limits| AxisParams {
        name: name.into(),
        node,
        counts_per_degree: 1357.2,
        counts_per_rev: 3000.0,
        direction: 1.0,
        zero_offset_deg: 0.0,
        limits_deg: Some(limits),
        max_rate_dps: 40.0,
        setup: DriveSetup {
            continuous: false,
            ac: 300,
            dec: 300,
            sp: 200,
            limits_counts: None,
        },
        drive_limit_margin_deg: 1.0,
    };
    let y = Axis::new(l.clone(), params("y", 1, (-90.0, 180.0)));
    let x = Axis::new(l.clone(), params("x", 2, (-90.0, 90.0)));
    y.start_move_to(10.0).unwrap();
    x.start_move_to(-20.0).unwrap();
    let ay = y.wait_arrival(Duration::from_secs(2)).unwrap();
    let ax = x.wait_arrival(Duration::from_secs(2)).unwrap();
    assert!((ay - 10.0).abs() < 1e-3, "{ay}");
    assert!((ax + 20.0).abs() < 1e-3, "{ax}");
    let st = state.lock().unwrap();
    assert_eq!((st.0, st.1), (13_572, -27_144));
}

fn x_axis(host: UnixStream) -> Axis {
    Axis::new(
        shared(line(host)),
        AxisParams {
            name: "x".into(),
            node: 2,
            counts_per_degree: 1357.2,
            counts_per_rev: 3000.0,
            direction: -1.0,
            zero_offset_deg: 0.5,
            limits_deg: Some((-90.0, 90.0)),
            max_rate_dps: 20.0,
            setup: DriveSetup {
                continuous: false,
                ac: 300,
                dec: 300,
                sp: 200,
                limits_counts: None,
            },
            drive_limit_margin_deg: 1.0,
        },
    )
}

#[test]
fn limits_are_refused_before_anything_is_sent() {
    let (host, mut dev) = UnixStream::pair().unwrap();
    let x = x_axis(host);
    for target in [90.5, -91.0, f64::NAN] {
        let err = x.start_move_to(target).unwrap_err();
        assert!(
            matches!(err, Error::Limit { ref axis, .. } if axis == "x"),
            "{err:?}"
        );
    }
    let err = x.start_spin(25.0).unwrap_err();
    assert!(matches!(err, Error::Limit { .. }), "{err:?}");
    dev.set_nonblocking(true).unwrap();
    let mut buf = [0u8; 64];
    let got = dev.read(&mut buf);
    assert!(
        matches!(&got, Err(e) if e.kind() == std::io::ErrorKind::WouldBlock),
        "nothing may be written, got {got:?}"
    );
}

#[test]
fn axis_converts_degrees_with_direction_and_offset() {
    let (host, log, _h) = peer(simple_drive(true));
    let x = x_axis(host);
    // counts = (angle - 0.5) * 1357.2 * -1
    let got = x.move_to(90.0, Duration::from_secs(2)).unwrap();
    assert!((got - 90.0).abs() < 1e-3, "{got}");
    assert!(
        log.lock().unwrap().contains(&"2LA-121469".to_string()),
        "{:?}",
        log.lock().unwrap()
    );
    // relative move from the last target, sent as LA
    x.start_move_by(-10.0).unwrap();
    assert!(
        log.lock().unwrap().contains(&"2LA-107897".to_string()),
        "{:?}",
        log.lock().unwrap()
    );
    assert_eq!(
        x.rpm_for(10.0),
        -(10.0f64 * 60.0 * 1357.2 / 3000.0).round() as i64
    );
}

#[test]
fn spin_sets_velocity_and_waits_for_v() {
    let (host, log, _h) = peer(|cmd| match cmd {
        "3V583" => vec!["OK".into(), "!sleep:30".into(), "v".into()],
        "3GV" => vec!["583".into()],
        _ => vec!["OK".into()],
    });
    let z = Axis::new(
        shared(FaulhaberLine::new(Box::new(host), "drive_z", opts())),
        AxisParams {
            name: "z".into(),
            node: 3,
            counts_per_degree: 4096.0 * 14.0 / 360.0,
            counts_per_rev: 4096.0,
            direction: 1.0,
            zero_offset_deg: 0.0,
            limits_deg: None,
            max_rate_dps: 1000.0,
            setup: DriveSetup {
                continuous: true,
                ac: 100,
                dec: 100,
                sp: 5000,
                limits_counts: None,
            },
            drive_limit_margin_deg: 0.0,
        },
    );
    let commanded = z.start_spin(250.0).unwrap();
    assert!(
        (commanded - 583.0 * 360.0 / 14.0 / 60.0).abs() < 1e-9,
        "{commanded}"
    );
    let rate = z.wait_rate(Duration::from_secs(1)).unwrap();
    assert!((rate - 249.857).abs() < 1e-3, "{rate}");
    assert_eq!(log.lock().unwrap().as_slice(), ["3NV583", "3V583", "3GV"]);
}

#[test]
fn a_moving_position_that_loses_a_digit_is_reread() {
    // The drive moves (+50 counts per read); the third answer lost a digit.
    let mut n = 0;
    let (host, log, _h) = peer(move |cmd| {
        if !cmd.ends_with("POS") {
            return vec!["OK".into()];
        }
        n += 1;
        let pos = 120_000 + 50 * n;
        vec![if n == 3 {
            (pos / 10).to_string()
        } else {
            pos.to_string()
        }]
    });
    let mut l = line(host);
    l.start_absolute(2, 200_000).unwrap();
    assert_eq!(l.position(2).unwrap(), 120_050);
    assert_eq!(l.position(2).unwrap(), 120_100);
    assert_eq!(
        l.position(2).unwrap(),
        120_200,
        "the damaged 12015 is re-read"
    );
    assert_eq!(l.position(2).unwrap(), 120_250);
    let polls = log
        .lock()
        .unwrap()
        .iter()
        .filter(|c| c.ends_with("POS"))
        .count();
    assert_eq!(polls, 5);
}
