//! Writes the seed corpora under `fuzz/corpus/<target>/` from the real formats, made with the
//! library itself (IRF1 encoder, session writer, CSV import) and the sample lines of
//! `docs/PROTOCOLS.md`. Run from the repository root (plain build, no instrumentation):
//!
//! ```text
//! cargo run --manifest-path fuzz/Cargo.toml --bin make_seeds
//! ```
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::fs;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use imurig_capture::protocol::irf1::{FLAG_MAG, Irf1Frame, encode_frame};
use imurig_pipeline::import::units::GyroUnit;
use imurig_pipeline::import::{ImportOptions, import_file};
use imurig_schemas::{
    EventKind, Header, Imu, Message, SessionEvent, SessionRecord, SessionWriter, Source,
    WriterOptions,
};

fn corpus(target: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus")
        .join(target);
    fs::create_dir_all(&d).unwrap();
    d
}

fn put(target: &str, name: &str, bytes: &[u8]) {
    fs::write(corpus(target).join(name), bytes).unwrap();
}

fn frame(seq: u32) -> Irf1Frame {
    Irf1Frame {
        device_time_us: 1_000_000 + u64::from(seq) * 10_000,
        seq,
        accel: [12, -40, 16384],
        gyro: [-3, 7, 1],
        mag: [100, -200, 300],
        accel_range_g: 2,
        gyro_range_dps: 250,
        temperature_centi_c: 2460,
        adc_bits: 16,
        flags: FLAG_MAG,
    }
}

fn irf1() {
    let mut three = vec![7u8];
    for s in 0..3 {
        three.extend_from_slice(&encode_frame(&frame(s)));
    }
    put("irf1_decode", "three_frames", &three);

    let mut text = vec![1u8];
    text.extend_from_slice(&encode_frame(&frame(10)));
    text.extend_from_slice(b"OK\r\n");
    text.extend_from_slice(&encode_frame(&frame(11)));
    text.extend_from_slice(b"ID=IRF1-SIM\r\nERR\r\n");
    put("irf1_decode", "frames_and_text", &text);

    let mut bad = vec![200u8];
    bad.extend_from_slice(b"\x00\xff junk \xA5\xA5\x5A");
    let mut corrupt = encode_frame(&frame(20));
    corrupt[20] ^= 0x10;
    bad.extend_from_slice(&corrupt);
    let good = encode_frame(&frame(21));
    bad.extend_from_slice(&good[..10]);
    bad.extend_from_slice(&encode_frame(&frame(22)));
    put("irf1_decode", "garbage_and_resync", &bad);
}

fn faulhaber() {
    let seed = |name: &str, ops: &[u8], replies: &str| {
        let mut b = vec![ops.len() as u8];
        b.extend_from_slice(ops);
        b.extend_from_slice(replies.as_bytes());
        put("faulhaber_reply", name, &b);
    };
    // position, status, version
    seed("queries", &[0, 1, 2], "122144\r\n7\r\nFH 3.1 MCBL\r\n");
    // start_absolute then wait_arrival with the `p` notification
    seed("move_and_p", &[4, 5], "OK\r\nOK\r\nOK\r\np\r\n1000\r\n");
    // the same without `p`: polling POS/GST
    seed("move_and_poll", &[4, 5], "OK\r\nOK\r\nOK\r\n998\r\n6\r\n");
    // two drives armed: `p` resolved by querying POS of each
    seed(
        "two_nodes_p",
        &[4, 20, 5],
        "OK\r\nOK\r\nOK\r\nOK\r\nOK\r\nOK\r\np\r\n1000\r\n0\r\n2\r\n1000\r\n",
    );
    // init_drive: ANSW2, GST, SOR0, AC, DEC, SP, LL, LL, APL1, EN
    seed(
        "init_drive",
        &[14],
        "OK\r\n5\r\nOK\r\nOK\r\nOK\r\nOK\r\nOK\r\nOK\r\nOK\r\nOK\r\nOK\r\n",
    );
    // velocity notification
    seed("velocity", &[7, 8], "OK\r\nv\r\n100\r\n101\r\n");
    // error lines, relative move from TPOS
    seed(
        "errors",
        &[3, 6, 12, 13],
        "Unknown command\r\nInvalid parameter\r\n1500\r\nOK\r\nOverflow\r\nDisabled\r\nLimit\r\n",
    );
    // stray notifications, home, velocity mode
    seed(
        "stray",
        &[10, 11, 15],
        "p\r\nv\r\nOK\r\n\r\nOK\r\nOK\r\n3\r\n",
    );
}

fn inclinometer() {
    let seed = |name: &str, text: &str| put("inclinometer_parse", name, text.as_bytes());
    seed("default", "X=+01.23 Y=-00.12 T=+24.6\r\n");
    seed(
        "overrange",
        "X=OVR Y=-00.12 T=+24.6\r\nX=+12.00 Y=OVR T=-03.5\r\n",
    );
    seed("csv", "1.5,-0.25,24.1\r\n-0.01;0.02\r\n3.0\t4.0\t22\r\n");
    seed(
        "key_value",
        "roll=1.0;pitch:2.0 temp=20\r\nangle_x=0.5, angle_y=-0.5\r\nx:1 y:2 t:3\r\n",
    );
    seed("answers", "OK\r\nERR\r\n\r\nINCLINO v1.2\r\n");
}

fn csv() {
    let seed = |name: &str, options: u8, text: &str| {
        let mut b = vec![options];
        b.extend_from_slice(text.as_bytes());
        put("csv_import", name, &b);
    };
    seed(
        "header_sniffed",
        0,
        "time,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n0.00,0,0,9.81,0.5,0,0\n0.01,0,0,9.80,0.4,0,0\n0.02,0.1,0,9.79,0.3,0,0\n",
    );
    seed(
        "labels_mag_temp",
        4,
        "t_ms;ax;ay;az;gx;gy;gz;mx;my;mz;temp;label\n\
         0;0;0;9.81;0;0;0;20;0;-40;24.5;z_up\n\
         10;0;0;9.81;0;0;0;20;0;-40;24.5;z_up\n\
         20;0;0;9.81;0.1;0;0;20;0;-40;24.6;x_rot\n\
         30;0;0;9.81;0.1;0;0;20;0;-40;24.6;x_rot\n\
         40;0;0;9.81;0;0;0;20;0;-40;24.6;\n\
         50;bad;0;9.81;0;0;0;20;0;-40;24.6;z_up\n",
    );
    seed(
        "whitespace_rate_comments",
        64 | 128 | (7 << 3) | 1,
        "# exported by a phone app\nidx ax ay az gx gy gz\n1 0 0 9.81 1 2 3\n2 0 0 9.81 1 2 3\n# gap\n4 0 0 9.81 1 2 3\n",
    );
    seed(
        "epoch_time_tab",
        5 << 3,
        "timestamp\tacc_x\tacc_y\tacc_z\tgyro_x\tgyro_y\tgyro_z\n\
         1767225600.000\t0\t0\t9.81\t0\t0\t0\n1767225600.010\t0\t0\t9.81\t0\t0\t0\n",
    );
}

fn session_record() -> SessionRecord {
    SessionRecord {
        session_id: "seed".into(),
        start_time: "2026-01-01T00:00:00Z".into(),
        start_time_ns: 1_767_225_600_000_000_000,
        software: "make_seeds".into(),
        software_version: "0".into(),
        plan: "none".into(),
        run_index: 0,
        source: Source::Sim,
    }
}

fn imu(i: u32) -> Imu {
    Imu::new(
        Header::new(i64::from(i) * 10_000_000, "imu0"),
        [0.01 * f64::from(i), 0.0, 9.81],
        [0.0, 0.1, 0.0],
    )
}

fn sessions() {
    // 1. SessionWriter: zstd chunks, metadata, an event, an attachment, summary and footer.
    let mut w = SessionWriter::new(
        Cursor::new(Vec::new()),
        &session_record(),
        WriterOptions {
            chunk_bytes: 512,
            sync_chunks: false,
            ..WriterOptions::default()
        },
    )
    .unwrap();
    let mut site = BTreeMap::new();
    site.insert("gravity_mps2".to_owned(), "9.80665".to_owned());
    w.write_metadata("imurig.site", &site).unwrap();
    w.write_event(0, &SessionEvent::new(0, EventKind::SessionBegin, 0))
        .unwrap();
    for i in 0..6 {
        w.write_imu("imu0", u64::from(i) * 10_000_000, i, &imu(i))
            .unwrap();
    }
    w.attach("notes.txt", "text/plain", 0, b"seed").unwrap();
    let bytes = w.finish().unwrap().into_inner();
    put("session_reader", "writer_chunked.mcap", &bytes);
    // The same, cut in the middle (a recording that was interrupted).
    put(
        "session_reader",
        "writer_truncated.mcap",
        &bytes[..bytes.len() / 2],
    );

    // 2. A session made by the CSV import (site, IMU and import records, label windows).
    let dir = std::env::temp_dir().join(format!("imurig-make-seeds-{}", std::process::id()));
    fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("seed.csv");
    fs::write(
        &csv,
        "time,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,label\n\
         0.00,0,0,9.81,0.5,0,0,z_up\n0.01,0,0,9.80,0.4,0,0,z_up\n0.02,0,0,9.80,0.4,0,0,x_rot\n",
    )
    .unwrap();
    let mut opts = ImportOptions::default();
    opts.gyro_unit = GyroUnit::Dps;
    let out = dir.join("seed.mcap");
    import_file(&csv, &opts, &out).unwrap();
    put("session_reader", "imported.mcap", &fs::read(&out).unwrap());
    fs::remove_dir_all(&dir).unwrap();

    // 3. Unchunked and uncompressed (messages as top-level records), so that mutations reach
    //    the message payloads and the CDR decoders directly.
    let mut m = mcap::WriteOptions::new()
        .profile("ros2")
        .use_chunks(false)
        .compression(None)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let schema = m
        .add_schema(
            <Imu as Message>::TYPE_NAME,
            "ros2msg",
            imurig_schemas::schema_text::IMU.as_bytes(),
        )
        .unwrap();
    let channel = m
        .add_channel(schema, "/imu/imu0", "cdr", &BTreeMap::new())
        .unwrap();
    for i in 0..3 {
        m.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i,
                log_time: u64::from(i) * 10_000_000,
                publish_time: u64::from(i) * 10_000_000,
            },
            &imu(i).to_cdr(),
        )
        .unwrap();
    }
    m.finish().unwrap();
    put(
        "session_reader",
        "unchunked.mcap",
        &m.into_inner().into_inner(),
    );
}

fn main() {
    irf1();
    faulhaber();
    inclinometer();
    csv();
    sessions();
    println!("seeds written under {}", corpus("").display());
}
