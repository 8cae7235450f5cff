//! Same seed, same bytes; different seed, different bytes; chunking the clock advance does
//! not change the output.
// Tests: exact float values are set, not computed; scenario tests read top to bottom.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::float_cmp,
    clippy::too_many_lines,
    clippy::field_reassign_with_default
)]

use imurig_capture::sim::{SimRig, SimRigConfig};

fn run(seed: u64, chunk_ns: u64) -> (Vec<Vec<u8>>, String) {
    let mut cfg = SimRigConfig::default();
    for imu in &mut cfg.imus {
        imu.streaming_at_start = true;
    }
    let mut rig = SimRig::new(cfg, seed).unwrap();
    // a move while streaming, so the motors' positioning error and the chain matter
    for cmd in ["2EN", "2AC30", "2LA40000", "2M"] {
        rig.host_write(0, format!("{cmd}\r").as_bytes());
    }
    rig.host_write(2, b"S50\r");
    let mut t = 0;
    while t < 3_000_000_000 {
        t = (t + chunk_ns).min(3_000_000_000);
        rig.advance_to(t);
    }
    let names = rig.line_names();
    let out = (0..names.len()).map(|i| rig.drain_host_bytes(i)).collect();
    (out, rig.truth().to_json().unwrap())
}

#[test]
fn same_seed_same_bytes_different_seed_different_bytes() {
    let (a, ta) = run(42, 10_000_000);
    let (b, tb) = run(42, 10_000_000);
    assert!(a == b, "same seed, same bytes");
    assert!(ta == tb, "same seed, same truth");
    assert!(
        a[4].len() > 46 * 400,
        "IMU stream present: {} bytes",
        a[4].len()
    );
    assert!(!a[2].is_empty(), "inclinometer stream present");
    let (c, tc) = run(43, 10_000_000);
    assert_ne!(ta, tc);
    for i in 4..a.len() {
        assert!(a[i] != c[i], "IMU line {i} differs between seeds");
    }
}

#[test]
fn chunking_the_advance_does_not_change_the_output() {
    let (a, _) = run(7, 10_000_000);
    let (b, _) = run(7, 1_234_567);
    for i in 4..a.len() {
        assert!(
            a[i] == b[i],
            "IMU line {i}: identical bytes ({} vs {})",
            a[i].len(),
            b[i].len()
        );
    }
}
