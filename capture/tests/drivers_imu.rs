//! IMU sources: IRF1 framing (resync, CRC, sequence gaps), IRF1 commands, CSV column maps.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;
use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::time::Duration;

use imurig_capture::Error;
use imurig_capture::drivers::imu::text::{LineRejected, parse_line};
use imurig_capture::drivers::imu::{
    AccelUnit, GyroUnit, ImuSource, Irf1Decoder, Irf1Event, Irf1Frame, Irf1Imu, MagUnit,
    STANDARD_GRAVITY_MPS2, TextFormat, TextImu, TimeUnit, ToReading,
};
use imurig_capture::protocol::irf1::{FRAME_LEN, crc16_ccitt_false};

fn frame(seq: u32) -> Irf1Frame {
    Irf1Frame {
        device_time_us: 1_000_000 + u64::from(seq) * 7000,
        seq,
        accel: [0, 0, 16384],
        gyro: [131, -262, 0],
        mag: [100, 0, -100],
        accel_range_g: 2,
        gyro_range_dps: 250,
        temperature_centi_c: 2456,
        adc_bits: 16,
        flags: 0b001,
    }
}

#[test]
fn crc_matches_the_ccitt_false_check_value() {
    assert_eq!(crc16_ccitt_false(b"123456789"), 0x29B1);
}

#[test]
fn frame_layout_is_the_documented_one() {
    let b = frame(7).encode();
    assert_eq!(b.len(), 46);
    assert_eq!(&b[..4], &[0xA5, 0x5A, 1, 40]);
    assert_eq!(u32::from_le_bytes([b[12], b[13], b[14], b[15]]), 7);
    assert_eq!(i16::from_le_bytes([b[20], b[21]]), 16384);
    assert_eq!(u16::from_le_bytes([b[34], b[35]]), 2);
    assert_eq!(b[40], 16);
    let crc = crc16_ccitt_false(&b[2..44]);
    assert_eq!(u16::from_le_bytes([b[44], b[45]]), crc);
}

#[test]
fn nominal_conversion_to_si() {
    let r = frame(0).to_reading();
    // 16384 counts at 2 g, 16 bits: 16384 / (32768 / 2) = 1 g.
    assert!((r.accel_mps2[2] - STANDARD_GRAVITY_MPS2).abs() < 1e-12);
    // 131 counts at 250 dps: 131 / 131.072 deg/s.
    assert!((r.gyro_radps[0] - 131.0 / (32768.0 / 250.0) * PI / 180.0).abs() < 1e-15);
    assert_eq!(r.device_time_ns, Some(1_000_000_000));
    assert_eq!(r.temperature_c, Some(24.56));
    assert!(r.mag_t.is_some());
    assert!(!r.accel_saturated && !r.gyro_saturated);
    let mut f = frame(0);
    f.flags = 0b110;
    let r = f.to_reading();
    assert!(r.mag_t.is_none() && r.accel_saturated && r.gyro_saturated);
}

#[test]
fn decoder_resyncs_after_garbage_and_bad_crc() {
    let mut d = Irf1Decoder::new();
    let mut bytes = vec![0x00, 0xA5, 0x13, 0xFF, 0xA5];
    bytes.extend_from_slice(&frame(1).encode());
    let mut bad = frame(2).encode();
    bad[20] ^= 0x40; // corrupt the payload: CRC fails
    bytes.extend_from_slice(&bad);
    bytes.extend_from_slice(&frame(3).encode());
    // Feed in awkward chunks.
    let mut got = Vec::new();
    for chunk in bytes.chunks(7) {
        d.push(chunk);
        while let Some(f) = d.next_frame() {
            got.push(f.seq);
        }
    }
    assert_eq!(got, [1, 3]);
    let s = d.stats();
    assert_eq!(s.bad_frames, 1);
    assert_eq!(s.samples, 2);
    assert!(s.skipped_bytes >= 5 + FRAME_LEN as u64 - 1, "{s:?}");
    assert_eq!(s.sequence_gaps, 1);
    assert_eq!(s.missing_samples, 1);
}

#[test]
fn decoder_counts_sequence_gaps_and_wraps() {
    let mut d = Irf1Decoder::new();
    for seq in [u32::MAX - 1, u32::MAX, 0, 1, 5, 6] {
        d.push(&frame(seq).encode());
    }
    let mut n = 0;
    while d.next_frame().is_some() {
        n += 1;
    }
    assert_eq!(n, 6);
    let s = d.stats();
    assert_eq!((s.sequence_gaps, s.missing_samples), (1, 3));
}

#[test]
fn decoder_passes_text_answers_between_frames() {
    let mut d = Irf1Decoder::new();
    d.push(&frame(1).encode());
    d.push(b"OK\r\n");
    d.push(&frame(2).encode());
    assert!(matches!(d.next_event(), Some(Irf1Event::Frame(f)) if f.seq == 1));
    assert_eq!(d.next_event(), Some(Irf1Event::Text("OK".into())));
    assert!(matches!(d.next_event(), Some(Irf1Event::Frame(f)) if f.seq == 2));
    assert_eq!(d.next_event(), None);
}

fn irf1() -> (Irf1Imu, UnixStream) {
    let (host, dev) = UnixStream::pair().unwrap();
    (
        Irf1Imu::new(Box::new(host), "imu0", Duration::from_millis(100), 1),
        dev,
    )
}

fn sent(dev: &mut UnixStream) -> String {
    dev.set_nonblocking(true).unwrap();
    let mut buf = [0u8; 256];
    let n = dev.read(&mut buf).unwrap_or(0);
    dev.set_nonblocking(false).unwrap();
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

#[test]
fn irf1_device_commands_and_stream() {
    let (mut imu, mut dev) = irf1();
    dev.write_all(b"ID=exls3,SN42\r\n").unwrap();
    assert_eq!(imu.id().unwrap(), ("exls3".into(), "SN42".into()));
    assert_eq!(sent(&mut dev), "ID\r");
    dev.write_all(b"OK\r\n").unwrap();
    imu.start().unwrap();
    for seq in 10..13 {
        dev.write_all(&frame(seq).encode()).unwrap();
    }
    dev.write_all(b"garbage").unwrap();
    dev.write_all(&frame(14).encode()).unwrap();
    let mut seqs = Vec::new();
    while let Some(r) = imu.next_reading(Duration::from_millis(50)).unwrap() {
        seqs.push(r.sequence);
    }
    assert_eq!(seqs, [10, 11, 12, 14]);
    assert_eq!(imu.stats().missing_samples, 1);
    // Range change while streaming: ST (frames still in flight, then OK), RA, RG, GO.
    dev.write_all(&frame(15).encode()).unwrap();
    dev.write_all(b"OK\r\nOK\r\nOK\r\nOK\r\n").unwrap();
    imu.set_ranges(Some(8), Some(500)).unwrap();
    assert_eq!(sent(&mut dev), "GO\rST\rRA8\rRG500\rGO\r");
    // The frame that arrived before the OK of ST is kept.
    assert_eq!(
        imu.next_reading(Duration::from_millis(50))
            .unwrap()
            .unwrap()
            .sequence,
        15
    );
}

#[test]
fn irf1_err_and_timeout() {
    let (mut imu, mut dev) = irf1();
    dev.write_all(b"ERR\r\n").unwrap();
    let err = imu.set_ranges(Some(3), None).unwrap_err();
    assert!(
        matches!(err, Error::Protocol { ref device, .. } if device == "imu0"),
        "{err:?}"
    );
    let err = imu.start().unwrap_err();
    assert!(matches!(err, Error::Timeout { .. }), "{err:?}");
    assert_eq!(
        sent(&mut dev),
        "RA3\rGO\rGO\r",
        "GO retried once (retries = 1)"
    );
}

fn phone_format() -> TextFormat {
    TextFormat {
        delimiter: Some(','),
        columns: TextFormat::parse_columns("t,ax,ay,az,gx,gy,gz,_,temp").unwrap(),
        time: TimeUnit::Ms,
        accel: AccelUnit::G,
        gyro: GyroUnit::Dps,
        mag: MagUnit::Microtesla,
        accel_range_g: 2,
        gyro_range_dps: 250,
    }
}

#[test]
fn csv_column_map_and_units() {
    let f = phone_format();
    let r = parse_line(&f, "1500.5,0,0,1,90,0,-180,xx,23.5", 7).unwrap();
    assert_eq!(r.device_time_ns, Some(1_500_500_000));
    assert_eq!(r.sequence, 7);
    assert!((r.accel_mps2[2] - STANDARD_GRAVITY_MPS2).abs() < 1e-12);
    assert!((r.gyro_radps[0] - PI / 2.0).abs() < 1e-12);
    assert!((r.gyro_radps[2] + PI).abs() < 1e-12);
    assert_eq!(r.temperature_c, Some(23.5));
    assert!(r.mag_t.is_none());
    // Saturation at the range.
    let r = parse_line(&f, "0,2,0,0,0,0,250,x,20", 0).unwrap();
    assert!(r.accel_saturated && r.gyro_saturated);
    // Counts and other units.
    let f = TextFormat {
        delimiter: None,
        columns: TextFormat::parse_columns("seq t ax ay az gx gy gz mx my mz").unwrap(),
        time: TimeUnit::Us,
        accel: "counts:16384".parse::<AccelUnit>().unwrap(),
        gyro: "counts:131".parse::<GyroUnit>().unwrap(),
        mag: "gauss".parse::<MagUnit>().unwrap(),
        accel_range_g: 0,
        gyro_range_dps: 0,
    };
    let r = parse_line(&f, "42 10 -16384 0 0 131 0 0 0.5 0 0", 0).unwrap();
    assert_eq!(r.sequence, 42);
    assert_eq!(r.device_time_ns, Some(10_000));
    assert!((r.accel_mps2[0] + STANDARD_GRAVITY_MPS2).abs() < 1e-12);
    assert!((r.gyro_radps[0] - PI / 180.0).abs() < 1e-15);
    assert!((r.mag_t.unwrap()[0] - 0.5e-4).abs() < 1e-15);
}

#[test]
fn csv_bad_maps_and_lines_are_rejected() {
    assert!(
        TextFormat::parse_columns("t,ax,ay,gx,gy,gz")
            .unwrap_err()
            .contains("az")
    );
    assert!(
        TextFormat::parse_columns("ax,ay,az,gx,gy,gz,ax")
            .unwrap_err()
            .contains("twice")
    );
    assert!(
        TextFormat::parse_columns("ax,ay,az,gx,gy,gz,mx")
            .unwrap_err()
            .contains("mx")
    );
    assert!(
        TextFormat::parse_columns("ax,ay,az,gx,gy,gz,q")
            .unwrap_err()
            .contains("unknown")
    );
    assert!("counts:0".parse::<AccelUnit>().is_err() && "rpm".parse::<GyroUnit>().is_err());
    let f = phone_format();
    assert_eq!(
        parse_line(&f, "time,ax,ay,az,gx,gy,gz,m,temp", 0).unwrap_err(),
        LineRejected::NotANumber {
            field: "time".into()
        }
    );
    assert_eq!(
        parse_line(&f, "1,2,3", 0).unwrap_err(),
        LineRejected::TooFewFields {
            expected: 9,
            got: 3
        }
    );
}

#[test]
fn text_stream_skips_headers_and_counts_them() {
    let (host, mut dev) = UnixStream::pair().unwrap();
    let mut imu = TextImu::new(Box::new(host), "phone", phone_format());
    dev.write_all(b"t,ax,ay,az,gx,gy,gz,m,temp\r\n10,0,0,1,0,0,0,x,20\n20,0,0,1,0,0,0,x,20\r\n")
        .unwrap();
    let a = imu
        .next_reading(Duration::from_millis(50))
        .unwrap()
        .unwrap();
    let b = imu
        .next_reading(Duration::from_millis(50))
        .unwrap()
        .unwrap();
    assert_eq!((a.sequence, b.sequence), (0, 1));
    assert_eq!(a.device_time_ns, Some(10_000_000));
    assert!(
        imu.next_reading(Duration::from_millis(20))
            .unwrap()
            .is_none()
    );
    let s = imu.stats();
    assert_eq!((s.samples, s.bad_frames), (2, 1));
    assert!(matches!(
        imu.set_ranges(Some(4), None),
        Err(Error::FixedRanges {
            accel_g: Some(4),
            gyro_dps: None,
            ..
        })
    ));
    imu.set_ranges(None, None).unwrap();
}

/// The text driver reads unit spellings with `imurig_schemas::units::parse_unit`, so it
/// accepts the importer's spellings too (the full list is tested in `imurig-schemas`).
#[test]
fn text_units_accept_the_shared_spellings() {
    use imurig_schemas::units::{TextUnit, UnitGroup, parse_unit};
    for s in ["mps2", "m/s^2", "M/S2", " si "] {
        assert_eq!(s.parse::<AccelUnit>().ok(), Some(AccelUnit::Mps2), "{s}");
        assert_eq!(parse_unit(UnitGroup::Accel, s), Ok(TextUnit::Si));
    }
    assert_eq!("deg/s".parse::<GyroUnit>().ok(), Some(GyroUnit::Dps));
    assert_eq!("rad/s".parse::<GyroUnit>().ok(), Some(GyroUnit::Radps));
    assert_eq!("mgauss".parse::<MagUnit>().ok(), Some(MagUnit::Milligauss));
    assert_eq!("Tesla".parse::<MagUnit>().ok(), Some(MagUnit::Tesla));
    assert_eq!("counts:0".parse::<AccelUnit>().ok(), None);
    assert_eq!("g".parse::<GyroUnit>().ok(), None);
}
