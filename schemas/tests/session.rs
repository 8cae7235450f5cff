//! Session writer and reader: every type through a file, chunking, truncation at every byte
//! offset, version and profile checks, malformed messages, a writer process that dies.
// Tests: a panic is a failure, and round trips must be bit-exact, so exact float
// comparison is the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod support;

use std::collections::BTreeMap;
use std::path::Path;

use imurig_schemas::metadata::{keys, names};
use imurig_schemas::{
    Error, Header, Imu, ImuRecord, InclinometerReading, JointState, MagneticField, Message,
    PlanStep, SerialTraffic, SessionEvent, SessionReader, SessionWriter, SiteRecord, Temperature,
    WriterOptions, attachments, topics,
};

fn imu_at(i: u32) -> Imu {
    let t = i64::from(i) * 1_000_000;
    Imu::new(
        Header::new(t, "imu0"),
        [0.0, 0.0, 9.8 + f64::from(i) * 1e-3],
        [f64::from(i), 0.0, 0.0],
    )
}

fn imu_record() -> ImuRecord {
    ImuRecord {
        model: "MPU-9150".into(),
        serial: "7".into(),
        accel_range_g: 2,
        gyro_range_dps: 250,
        accel_ranges_g: vec![2, 4, 8, 16],
        gyro_ranges_dps: vec![250, 500],
        adc_bits: 16,
        sample_rate_hz: 143.0,
        accel_lsb_per_g: 16384.0,
        gyro_lsb_per_dps: 131.072,
        mounting: [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
    }
}

/// Writes every type once, plus metadata and attachments.
fn write_all_types(path: &Path) {
    let mut w = SessionWriter::create(path, &support::session_record()).unwrap();
    let site = SiteRecord {
        gravity_mps2: 9.80665,
        latitude_deg: 44.5,
    };
    w.write_metadata(names::SITE, &site.to_map()).unwrap();
    w.write_metadata(&names::imu("imu0"), &imu_record().to_map())
        .unwrap();
    w.attach(
        attachments::RIG_TOML,
        attachments::MEDIA_TYPE_TOML,
        0,
        b"name = \"lab\"\n",
    )
    .unwrap();
    w.write_plan_step(10, &support::plan_step()).unwrap();
    w.write_event(20, &support::session_event()).unwrap();
    w.write_imu("imu0", 30, 1000, &support::imu()).unwrap();
    w.write_mag("imu0", 31, 1001, &support::magnetic_field())
        .unwrap();
    w.write_temperature("imu0", 32, 1002, &support::temperature())
        .unwrap();
    w.write_joints(40, &support::joint_state()).unwrap();
    w.write_inclinometer("fork", 50, &support::inclinometer_reading())
        .unwrap();
    w.write_serial(60, &support::serial_traffic()).unwrap();
    w.write_event(70, &support::session_event()).unwrap();
    w.finish().unwrap();
}

// Long on purpose: one file with every message type is read back once, and each type is
// checked in the one match over its topics; splitting would write and reopen it per type.
#[test]
fn every_type_survives_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("all.mcap");
    write_all_types(&path);
    let mut r = SessionReader::open(&path).unwrap();
    assert!(r.truncated().is_none());
    assert_eq!(r.format_version().to_string(), "2.0");
    assert_eq!(r.profile(), "ros2");
    assert!(r.library().starts_with("imurig-schemas "));
    assert_eq!(r.session().unwrap(), support::session_record());
    assert_eq!(
        SiteRecord::from_map(r.metadata(names::SITE).unwrap())
            .unwrap()
            .latitude_deg,
        44.5
    );
    let a = r.attachment(attachments::RIG_TOML).unwrap();
    assert_eq!(a.data, b"name = \"lab\"\n");
    assert_eq!(a.media_type, "application/toml");
    // Channel map known at open, from the summary section.
    assert_eq!(
        r.require_topic(&topics::imu("imu0")).unwrap().schema_name,
        "sensor_msgs/msg/Imu"
    );
    assert_eq!(r.channels().len(), 8);
    let e = r.require_topic("/imu/nope").unwrap_err().to_string();
    assert!(
        e.contains("missing topic /imu/nope") && e.contains("all.mcap"),
        "{e}"
    );

    let mut seen = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        let topic = m.topic().to_owned();
        match topic.as_str() {
            topics::SESSION_PLAN => {
                assert_eq!(m.decode::<PlanStep>().unwrap(), support::plan_step());
            }
            topics::SESSION_EVENTS => assert_eq!(
                m.decode::<SessionEvent>().unwrap(),
                support::session_event()
            ),
            "/imu/imu0" => {
                assert_eq!(m.decode::<Imu>().unwrap(), support::imu());
                assert_eq!(m.imu_sample().unwrap().accel_mps2, [0.125, -0.5, 9.75]);
                let e = m.decode::<SessionEvent>().unwrap_err();
                assert!(matches!(e, Error::WrongType { .. }), "{e}");
                // Reader errors name the file, once.
                let file = path.display().to_string();
                assert_eq!(e.to_string().matches(&file).count(), 1, "{e}");
                assert!(
                    e.to_string()
                        .starts_with(&format!("{file}: topic /imu/imu0"))
                );
            }
            "/imu/imu0/mag" => assert_eq!(
                m.decode::<MagneticField>().unwrap(),
                support::magnetic_field()
            ),
            "/imu/imu0/temperature" => {
                assert_eq!(m.decode::<Temperature>().unwrap(), support::temperature());
            }
            topics::RIG_JOINTS => {
                assert_eq!(m.decode::<JointState>().unwrap(), support::joint_state());
            }
            "/rig/inclinometer/fork" => {
                assert_eq!(
                    m.decode::<InclinometerReading>().unwrap(),
                    support::inclinometer_reading()
                );
            }
            "/serial/drive_z" => assert_eq!(
                m.decode::<SerialTraffic>().unwrap(),
                support::serial_traffic()
            ),
            other => panic!("unexpected topic {other}"),
        }
        seen.push((topic, m.log_time_ns, m.sequence));
    }
    let expected: Vec<(String, u64, u32)> = vec![
        ("/session/plan".into(), 10, 0),
        ("/session/events".into(), 20, 0),
        ("/imu/imu0".into(), 30, 1000),
        ("/imu/imu0/mag".into(), 31, 1001),
        ("/imu/imu0/temperature".into(), 32, 1002),
        ("/rig/joints".into(), 40, 0),
        ("/rig/inclinometer/fork".into(), 50, 0),
        ("/serial/drive_z".into(), 60, 0),
        ("/session/events".into(), 70, 1),
    ];
    assert_eq!(seen, expected);
    // Rewind reads the same again.
    r.rewind();
    let mut n = 0;
    r.for_each_message(|_| {
        n += 1;
        Ok(())
    })
    .unwrap();
    assert_eq!(n, expected.len());
}

#[test]
fn writer_and_reader_can_move_to_other_threads() {
    fn assert_send<T: Send>() {}
    assert_send::<SessionWriter>();
    assert_send::<SessionReader>();
}

#[test]
fn a_topic_keeps_its_type() {
    let mut w = SessionWriter::new(
        std::io::Cursor::new(Vec::new()),
        &support::session_record(),
        WriterOptions::default(),
    )
    .unwrap();
    w.write("/x", 0, 0, &support::plan_step()).unwrap();
    let e = w.write("/x", 1, 1, &support::imu()).unwrap_err();
    assert!(matches!(e, Error::WrongType { .. }), "{e}");
}

#[test]
fn chunks_close_after_one_second_of_log_time_or_at_the_size_cap() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chunks.mcap");
    let mut w = SessionWriter::create(&path, &support::session_record()).unwrap();
    // 5 s at 1 kHz.
    for i in 0..5000u32 {
        w.write_imu("imu0", u64::from(i) * 1_000_000, i, &imu_at(i))
            .unwrap();
    }
    w.finish().unwrap();
    let mut r = SessionReader::open(&path).unwrap();
    assert!(
        (5..=6).contains(&r.chunk_count()),
        "{} chunks",
        r.chunk_count()
    );
    let mut spans: BTreeMap<u64, (u64, u64)> = BTreeMap::new();
    let mut n = 0u32;
    while let Some(m) = r.next_message().unwrap() {
        assert_eq!(m.sequence, n);
        let s = m.imu_sample().unwrap();
        assert_eq!(s.gyro_radps[0], f64::from(n));
        let e = spans
            .entry(m.chunk_offset)
            .or_insert((m.log_time_ns, m.log_time_ns));
        e.1 = m.log_time_ns;
        n += 1;
    }
    assert_eq!(n, 5000);
    for (off, (a, b)) in &spans {
        assert!(b - a <= 1_000_000_000, "chunk at {off} spans {} ns", b - a);
    }

    // Size cap.
    let opts = WriterOptions {
        chunk_bytes: 16 * 1024,
        ..WriterOptions::default()
    };
    let path2 = dir.path().join("small_chunks.mcap");
    let mut w =
        SessionWriter::create_with_options(&path2, &support::session_record(), opts).unwrap();
    for i in 0..1000u32 {
        w.write_imu("imu0", u64::from(i), i, &imu_at(i)).unwrap();
    }
    w.finish().unwrap();
    let r = SessionReader::open(&path2).unwrap();
    // 1000 messages of about 390 bytes = about 390 KB: 16 KiB chunks give about 24.
    assert!(
        (20..=30).contains(&r.chunk_count()),
        "{} chunks",
        r.chunk_count()
    );
}

#[test]
fn dropping_an_unfinished_writer_finishes_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dropped.mcap");
    {
        let mut w = SessionWriter::create(&path, &support::session_record()).unwrap();
        w.write_imu("imu0", 1, 1, &imu_at(1)).unwrap();
    }
    let mut r = SessionReader::open(&path).unwrap();
    assert!(r.truncated().is_none());
    assert_eq!(r.next_message().unwrap().unwrap().sequence, 1);
}

/// Chunk record length at `offset` of a file.
fn record_end(bytes: &[u8], offset: u64) -> u64 {
    let o = offset as usize;
    offset + 9 + u64::from_le_bytes(bytes[o + 1..o + 9].try_into().unwrap())
}

/// [`write_all_types`] to `path`; returns the file's bytes and the offset of the chunk holding
/// its first message.
fn write_all_types_first_chunk(path: &Path) -> (Vec<u8>, u64) {
    write_all_types(path);
    let bytes = std::fs::read(path).unwrap();
    let first = SessionReader::open(path)
        .unwrap()
        .next_message()
        .unwrap()
        .unwrap()
        .chunk_offset;
    (bytes, first)
}

#[test]
fn a_file_cut_at_any_byte_reads_every_complete_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    // Chunks of 20 ms at 1 kHz with an event now and then: 6 chunks in a small file.
    let opts = WriterOptions {
        chunk_span_ns: 20_000_000,
        ..WriterOptions::default()
    };
    let mut w =
        SessionWriter::create_with_options(&full, &support::session_record(), opts).unwrap();
    w.write_metadata(
        names::SITE,
        &SiteRecord {
            gravity_mps2: 9.8,
            latitude_deg: 1.0,
        }
        .to_map(),
    )
    .unwrap();
    for i in 0..120u32 {
        w.write_imu("imu0", u64::from(i) * 1_000_000, i, &imu_at(i))
            .unwrap();
        if i % 25 == 0 {
            w.write_event(u64::from(i) * 1_000_000, &support::session_event())
                .unwrap();
        }
    }
    w.finish().unwrap();
    let bytes = std::fs::read(&full).unwrap();

    // Reference: every message with the end of its chunk.
    let mut r = SessionReader::open(&full).unwrap();
    assert!(r.chunk_count() >= 5, "{} chunks", r.chunk_count());
    let mut reference = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        reference.push((
            record_end(&bytes, m.chunk_offset),
            m.topic().to_owned(),
            m.sequence,
        ));
    }
    // End of the header and of the imurig.session record written right after it.
    let header_end = record_end(&bytes, 8);
    let session_end = record_end(&bytes, header_end);
    assert_eq!(
        bytes[header_end as usize], 0x0c,
        "metadata record right after the header"
    );

    let cut_path = dir.path().join("cut.mcap");
    let mut truncated_seen = 0;
    for cut in 0..=bytes.len() as u64 {
        std::fs::write(&cut_path, &bytes[..cut as usize]).unwrap();
        let r = SessionReader::open(&cut_path);
        let mut r = match r {
            Ok(r) => r,
            Err(e) => {
                assert!(cut < session_end, "cut at {cut}: {e}");
                let msg = e.to_string();
                assert!(
                    msg.contains("cut.mcap") && msg.contains("missing"),
                    "cut at {cut}: {msg}"
                );
                continue;
            }
        };
        match r.truncated() {
            None => assert_eq!(cut, bytes.len() as u64),
            Some(t) => {
                truncated_seen += 1;
                assert!(t.offset <= cut && t.file_len == cut, "cut at {cut}: {t:?}");
            }
        }
        let mut got = Vec::new();
        while let Some(m) = r
            .next_message()
            .unwrap_or_else(|e| panic!("cut at {cut}: {e}"))
        {
            got.push((m.topic().to_owned(), m.sequence));
        }
        let want: Vec<(String, u32)> = reference
            .iter()
            .filter(|(end, _, _)| *end <= cut)
            .map(|(_, t, s)| (t.clone(), *s))
            .collect();
        assert_eq!(got, want, "cut at {cut}");
    }
    assert_eq!(truncated_seen as u64, bytes.len() as u64 - session_end);
}

#[test]
fn zero_filled_tail_counts_as_truncation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("z.mcap");
    let (mut bytes, first) = write_all_types_first_chunk(&path);
    // Keep the data section up to the first chunk's end, then zeros (what a power cut can leave).
    let end = record_end(&bytes, first) as usize;
    for b in &mut bytes[end..] {
        *b = 0;
    }
    std::fs::write(&path, &bytes).unwrap();
    let mut r = SessionReader::open(&path).unwrap();
    assert_eq!(r.truncated().unwrap().offset, end as u64);
    let mut n = 0;
    r.for_each_message(|_| {
        n += 1;
        Ok(())
    })
    .unwrap();
    assert!(n >= 1);
}

/// A hand-made MCAP file with the given profile and session metadata.
fn forged(path: &Path, profile: &str, session: Option<BTreeMap<String, String>>, payload: &[u8]) {
    let f = std::fs::File::create(path).unwrap();
    let mut w = mcap::WriteOptions::new()
        .profile(profile)
        .create(std::io::BufWriter::new(f))
        .unwrap();
    if let Some(m) = session {
        w.write_metadata(&mcap::records::Metadata {
            name: names::SESSION.into(),
            metadata: m,
        })
        .unwrap();
    }
    let schema = w
        .add_schema(Imu::TYPE_NAME, "ros2msg", Imu::SCHEMA_TEXT.as_bytes())
        .unwrap();
    let ch = w
        .add_channel(schema, "/imu/imu0", "cdr", &BTreeMap::new())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 7,
            log_time: 1,
            publish_time: 1,
        },
        payload,
    )
    .unwrap();
    w.finish().unwrap();
}

fn session_with_version(v: &str) -> BTreeMap<String, String> {
    let mut m = support::session_record().to_map();
    m.insert(keys::session::FORMAT_VERSION.into(), v.into());
    m
}

#[test]
fn versions_profiles_and_missing_records_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("v3.mcap");
    let good = imu_at(1).to_cdr();
    forged(&p, "ros2", Some(session_with_version("3.0")), &good);
    let e = SessionReader::open(&p).unwrap_err();
    assert!(matches!(e, Error::UnsupportedVersion { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("v3.mcap") && msg.contains("3.0") && msg.contains("major versions 1 to 2"),
        "{msg}"
    );

    // A 1.x file still reads: its log times are session times (no start_time_ns applied,
    // even if the key were there) and its topic holds the sensor id as it is.
    forged(&p, "ros2", Some(session_with_version("1.9")), &good);
    let mut r = SessionReader::open(&p).unwrap();
    assert_eq!(r.format_version().minor, 9);
    assert_eq!(r.start_time_ns(), 0);
    let m = r.next_message().unwrap().unwrap();
    assert_eq!((m.log_time_ns, m.file_log_time_ns), (1, 1));
    assert_eq!(m.kind(), Some(topics::TopicKind::Imu("imu0")));

    // A 2.x file's log times are epoch times; the reader gives session times.
    forged(&p, "ros2", Some(session_with_version("2.0")), &good);
    let mut r = SessionReader::open(&p).unwrap();
    let start = support::session_record().start_time_ns;
    assert_eq!(r.start_time_ns(), start);
    let m = r.next_message().unwrap().unwrap();
    assert_eq!(m.file_log_time_ns, 1);
    assert_eq!(m.log_time_ns, 0, "saturates before the start");

    forged(&p, "ros2", Some(session_with_version("one")), &good);
    assert!(matches!(
        SessionReader::open(&p).unwrap_err(),
        Error::UnsupportedVersion { .. }
    ));

    forged(&p, "ros2", None, &good);
    let e = SessionReader::open(&p).unwrap_err();
    assert!(
        matches!(e, Error::MissingRecord { .. }) && e.to_string().contains("imurig.session"),
        "{e}"
    );

    forged(&p, "ros1", Some(session_with_version("1.0")), &good);
    let e = SessionReader::open(&p).unwrap_err().to_string();
    assert!(e.contains("profile"), "{e}");

    std::fs::write(&p, b"not an mcap file at all").unwrap();
    let e = SessionReader::open(&p).unwrap_err().to_string();
    assert!(e.contains("bad magic"), "{e}");
}

#[test]
fn a_malformed_message_names_file_topic_and_offset() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.mcap");
    let mut payload = imu_at(1).to_cdr();
    payload.truncate(100);
    forged(&p, "ros2", Some(session_with_version("1.0")), &payload);
    let mut r = SessionReader::open(&p).unwrap();
    let m = r.next_message().unwrap().unwrap();
    assert_eq!(m.sequence, 7);
    let chunk_offset = m.chunk_offset;
    for e in [m.imu_sample().unwrap_err(), m.decode::<Imu>().unwrap_err()] {
        assert!(matches!(e, Error::MalformedMessage { .. }), "{e}");
        let msg = e.to_string();
        assert!(msg.contains("bad.mcap"), "{msg}");
        assert!(msg.contains("topic /imu/imu0"), "{msg}");
        assert!(
            msg.contains(&format!("byte offset {chunk_offset}")),
            "{msg}"
        );
        assert!(msg.contains("sensor_msgs/msg/Imu"), "{msg}");
    }
}

#[test]
fn a_corrupt_chunk_is_an_error_with_its_offset() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("crc.mcap");
    let (mut bytes, off) = write_all_types_first_chunk(&p);
    // Flip a byte in the middle of the compressed data of the first chunk.
    let mid = (off + (record_end(&bytes, off) - off) / 2) as usize;
    bytes[mid] ^= 0xff;
    std::fs::write(&p, &bytes).unwrap();
    let mut r = SessionReader::open(&p).unwrap();
    let mut result = Ok(());
    loop {
        match r.next_message() {
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    let e = result.unwrap_err().to_string();
    assert!(
        e.contains("crc.mcap") && e.contains(&format!("byte offset {off}")),
        "{e}"
    );
}

const CHILD_ENV: &str = "IMURIG_SCHEMAS_CRASH_CHILD_OUT";

/// Helper run in a child process by `a_writer_that_dies_loses_at_most_a_second`: writes 3 s
/// of IMU data at 100 Hz and aborts without finishing. Does nothing in a normal test run.
#[test]
fn crash_child_helper() {
    let Ok(out) = std::env::var(CHILD_ENV) else {
        return;
    };
    let mut w = SessionWriter::create(&out, &support::session_record()).unwrap();
    for i in 0..300u32 {
        w.write_imu("imu0", u64::from(i) * 10_000_000, i, &imu_at(i))
            .unwrap();
    }
    std::process::abort();
}

#[test]
fn a_writer_that_dies_loses_at_most_a_second() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("crashed.mcap");
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "crash_child_helper",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &out)
        .status()
        .unwrap();
    assert!(!status.success(), "the child should have aborted");
    let mut r = SessionReader::open(&out).unwrap();
    let t = r
        .truncated()
        .cloned()
        .expect("an aborted writer leaves a truncated file");
    assert!(t.complete_chunks >= 2, "{t:?}");
    let mut last = None;
    let mut n = 0u32;
    while let Some(m) = r.next_message().unwrap() {
        assert_eq!(m.sequence, n);
        last = Some(m.log_time_ns);
        n += 1;
    }
    // 3 s written; the open chunk (at most about 1 s) is lost.
    assert!(n >= 200, "only {n} of 300 messages survived");
    assert!(last.unwrap() >= 1_990_000_000);
}

/// A hand-made uncompressed MCAP file: the session record `session`, one IMU channel and
/// three messages (sequence and log time 0, 1, 2), in chunks or as top-level records.
fn write_three_imu_messages(path: &Path, chunks: bool, session: BTreeMap<String, String>) {
    let f = std::fs::File::create(path).unwrap();
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .use_chunks(chunks)
        .compression(None)
        .create(std::io::BufWriter::new(f))
        .unwrap();
    w.write_metadata(&mcap::records::Metadata {
        name: names::SESSION.into(),
        metadata: session,
    })
    .unwrap();
    let schema = w
        .add_schema(Imu::TYPE_NAME, "ros2msg", Imu::SCHEMA_TEXT.as_bytes())
        .unwrap();
    let ch = w
        .add_channel(schema, "/imu/imu0", "cdr", &BTreeMap::new())
        .unwrap();
    for i in 0..3u32 {
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: i,
            log_time: u64::from(i),
            publish_time: u64::from(i),
        };
        w.write_to_known_channel(&header, &imu_at(i).to_cdr())
            .unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn unchunked_files_are_read_too() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("flat.mcap");
    write_three_imu_messages(&p, false, session_with_version("1.0"));
    let bytes = std::fs::read(&p).unwrap();
    let mut r = SessionReader::open(&p).unwrap();
    assert_eq!(r.chunk_count(), 0);
    let mut n = 0;
    while let Some(m) = r.next_message().unwrap() {
        assert_eq!(m.sequence, n);
        assert_eq!(m.imu_sample().unwrap().gyro_radps[0], f64::from(n));
        // Not in a chunk: the offset is the message record's own.
        assert_eq!(bytes[m.chunk_offset as usize], 0x05);
        n += 1;
    }
    assert_eq!(n, 3);
}

#[test]
fn metadata_errors_of_the_reader_name_the_file_once() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_site.mcap");
    let mut w = SessionWriter::create(&path, &support::session_record()).unwrap();
    let mut site = imurig_schemas::MetadataMap::new();
    site.insert("gravity_mps2".into(), "heavy".into());
    w.write_metadata(names::SITE, &site).unwrap();
    w.finish().unwrap();
    let r = SessionReader::open(&path).unwrap();
    let e = r.site().unwrap_err();
    let file = path.display().to_string();
    let text = e.to_string();
    assert_eq!(text.matches(&file).count(), 1, "{text}");
    assert!(
        text.starts_with(&format!("{file}: metadata record imurig.site")),
        "{text}"
    );
    // The same error from the record parser alone (no file) names none.
    let bare = SiteRecord::from_map(r.metadata(names::SITE).unwrap()).unwrap_err();
    assert!(
        bare.to_string().starts_with("metadata record imurig.site"),
        "{bare}"
    );
}

/// Found by the `session_reader` fuzz target: an attachment record too short to hold a CRC
/// after its header made `mcap::parse_record` panic (slice index out of range) inside
/// `SessionReader::open`.
#[test]
fn an_attachment_record_without_room_for_its_crc_is_malformed_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("short_attachment.mcap");
    let record = |opcode: u8, body: &[u8]| {
        let mut r = vec![opcode];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    };
    let string = |s: &str| [&(s.len() as u32).to_le_bytes()[..], s.as_bytes()].concat();
    let header = [string("ros2"), string("test")].concat();
    // log and create time, empty name and media type, data length 0; then 0 or 2 of the
    // CRC's 4 bytes
    for crc_bytes in [0, 2] {
        let attachment = [
            &[0u8; 16][..],
            &string(""),
            &string(""),
            &0u64.to_le_bytes(),
            &vec![0u8; crc_bytes],
        ]
        .concat();
        let file = [
            &b"\x89MCAP0\r\n"[..],
            &record(0x01, &header),
            &record(0x09, &attachment),
        ]
        .concat();
        std::fs::write(&path, file).unwrap();
        let err = SessionReader::open(&path).unwrap_err();
        assert!(matches!(err, Error::Malformed { .. }), "{err}");
        assert!(err.to_string().contains("attachment record"), "{err}");
    }
}

/// Found by the `session_reader` fuzz target: in an uncompressed chunk, a record whose
/// length runs past the chunk's records made mcap's `LinearReader` subtract past zero
/// (a panic with overflow checks, a wrapped length without them).
#[test]
fn a_record_running_past_its_uncompressed_chunk_is_malformed_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("overrun.mcap");
    write_three_imu_messages(&path, true, support::session_record().to_map());
    let clean = std::fs::read(&path).unwrap();
    // The first chunk record: walk the top-level records after the 8-byte magic.
    let u64_at = |b: &[u8], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap());
    let mut pos = 8;
    while clean[pos] != 0x06 {
        pos += 9 + usize::try_from(u64_at(&clean, pos + 1)).unwrap();
    }
    let body = pos + 9;
    let compression_len = u32::from_le_bytes(clean[body + 28..body + 32].try_into().unwrap());
    assert_eq!(compression_len, 0, "the test needs an uncompressed chunk");
    let records_len = u64_at(&clean, body + 32);
    let first_record = body + 40;
    // Each of the chunk's records in turn claims to run 1 and 1000 bytes past the chunk end.
    let mut at = first_record;
    let mut tried = 0;
    while at < first_record + usize::try_from(records_len).unwrap() {
        let len = u64_at(&clean, at + 1);
        for over in [1u64, 1000] {
            let mut bytes = clean.clone();
            let left = records_len - (at - first_record) as u64 - 9;
            bytes[at + 1..at + 9].copy_from_slice(&(left + over).to_le_bytes());
            bytes[body + 24..body + 28].copy_from_slice(&0u32.to_le_bytes()); // no CRC check
            std::fs::write(&path, &bytes).unwrap();
            let outcome = SessionReader::open(&path).and_then(|mut r| {
                while r.next_message()?.is_some() {}
                Ok(())
            });
            let err = outcome.expect_err("an overrunning record must be an error");
            assert!(matches!(err, Error::Malformed { .. }), "{err}");
            tried += 1;
        }
        at += 9 + usize::try_from(len).unwrap();
    }
    assert!(tried >= 6, "only {tried} records tried");
    // The chunk declares fewer record bytes than it holds: its last record overruns the
    // declared records although the bytes are there.
    for short in [1u64, 9, 20] {
        let mut bytes = clean.clone();
        bytes[body + 32..body + 40].copy_from_slice(&(records_len - short).to_le_bytes());
        bytes[body + 24..body + 28].copy_from_slice(&0u32.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let outcome = SessionReader::open(&path).and_then(|mut r| {
            while r.next_message()?.is_some() {}
            Ok(())
        });
        let err = outcome.expect_err("records past the declared length must be an error");
        assert!(matches!(err, Error::Malformed { .. }), "{err}");
    }
}
