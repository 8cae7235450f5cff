//! Format 2.0 sessions as ROS 2 sees them: valid topic names with the original names kept in
//! the channel metadata and mapped back on reading, `offered_qos_profiles` on every channel,
//! epoch log times, and a second name on the same ROS 2 topic refused.
// Tests: a panic is a failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod support;

use imurig_schemas::topics::{self, TopicKind};
use imurig_schemas::writer::{OFFERED_QOS_PROFILES, QOS_KEY};
use imurig_schemas::{
    Error, Header, Imu, SerialTraffic, SessionReader, SessionWriter, WriterOptions,
};

fn options() -> WriterOptions {
    WriterOptions {
        sync_chunks: false,
        ..WriterOptions::default()
    }
}

#[test]
fn dashed_ids_become_valid_topics_and_map_back() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.mcap");
    let session = support::session_record();
    let start = session.start_time_ns;
    assert!(start > 1_700_000_000_000_000_000, "an epoch start");
    let mut w = SessionWriter::create_with_options(&path, &session, options()).unwrap();
    let imu = Imu::new(Header::new(5, "exls3-a"), [0.0, 0.0, 9.8], [0.0; 3]);
    w.write_imu("exls3-a", 1_000, 3, &imu).unwrap();
    w.write_inclinometer("fork-1", 2_000, &support::inclinometer_reading())
        .unwrap();
    let serial = SerialTraffic {
        device: "drive-z".into(),
        ..support::serial_traffic()
    };
    w.write_serial(3_000, &serial).unwrap();
    w.write_event(4_000, &support::session_event()).unwrap();
    w.finish().unwrap();

    let mut r = SessionReader::open(&path).unwrap();
    assert_eq!(r.start_time_ns(), start);
    for c in r.channels().values() {
        assert!(topics::is_ros2_topic(&c.topic), "{}", c.topic);
        assert_eq!(c.metadata[QOS_KEY], OFFERED_QOS_PROFILES, "{}", c.topic);
    }
    let imu_channel = r.require_topic("/imu/exls3_a").unwrap();
    assert_eq!(imu_channel.original_name(), Some("exls3-a"));
    assert_eq!(imu_channel.kind(), Some(TopicKind::Imu("exls3-a")));
    assert_eq!(
        r.require_topic("/rig/inclinometer/fork_1").unwrap().kind(),
        Some(TopicKind::Inclinometer("fork-1"))
    );
    assert_eq!(
        r.require_topic("/serial/drive_z").unwrap().kind(),
        Some(TopicKind::Serial("drive-z"))
    );
    let mut times = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        assert_eq!(m.file_log_time_ns, start + m.log_time_ns, "{}", m.topic());
        times.push(m.log_time_ns);
    }
    assert_eq!(times, [1_000, 2_000, 3_000, 4_000]);
}

#[test]
fn two_names_on_one_topic_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.mcap");
    let mut w =
        SessionWriter::create_with_options(&path, &support::session_record(), options()).unwrap();
    let imu = Imu::new(Header::new(0, "a-b"), [0.0; 3], [0.0; 3]);
    w.write_imu("a-b", 1, 0, &imu).unwrap();
    let e = w.write_imu("a_b", 2, 1, &imu).unwrap_err();
    assert!(matches!(e, Error::NameClash { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("/imu/a_b") && msg.contains("\"a-b\"") && msg.contains("\"a_b\""),
        "{msg}"
    );
    // The first name keeps writing.
    w.write_imu("a-b", 3, 2, &imu).unwrap();
    w.finish().unwrap();
}

#[test]
fn the_interface_package_lists_every_message() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("msg");
    let cmake = std::fs::read_to_string(dir.join("CMakeLists.txt")).unwrap();
    let package = std::fs::read_to_string(dir.join("package.xml")).unwrap();
    assert!(cmake.contains("project(imurig_msgs)"), "{cmake}");
    assert!(cmake.contains("rosidl_generate_interfaces("), "{cmake}");
    assert!(package.contains("<name>imurig_msgs</name>"), "{package}");
    assert!(package.contains("<member_of_group>rosidl_interface_packages</member_of_group>"));
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if let Some(stem) = name.strip_suffix(".msg") {
            assert!(
                cmake.contains(&format!(":msg/{stem}.msg\"")),
                "{name} not generated"
            );
            n += 1;
        }
    }
    assert_eq!(n, 4);
    // The type names the sessions use are this package's.
    for ty in [
        <imurig_schemas::SessionEvent as imurig_schemas::Message>::TYPE_NAME,
        <imurig_schemas::PlanStep as imurig_schemas::Message>::TYPE_NAME,
    ] {
        assert!(ty.starts_with("imurig_msgs/msg/"), "{ty}");
    }
}

/// The panel ids at the leaves of a Foxglove layout tree.
fn leaves(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::String(s) => out.push(s.clone()),
        serde_json::Value::Object(m) => {
            for k in ["first", "second"] {
                if let Some(x) = m.get(k) {
                    leaves(x, out);
                }
            }
        }
        _ => {}
    }
}

#[test]
fn the_foxglove_layout_names_our_topics() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../docs/foxglove/session_layout.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).expect("the layout is JSON");
    // Every panel id of the layout tree is configured.
    let mut panels = Vec::new();
    leaves(&v["layout"], &mut panels);
    assert_eq!(panels.len(), 6);
    for p in &panels {
        assert!(v["configById"].get(p).is_some(), "{p} not configured");
    }
    // The topics are the writer's.
    for t in [
        topics::imu("exls3-a"),
        topics::imu("wavetrack1"),
        topics::RIG_JOINTS.to_owned(),
        topics::inclinometer("fork"),
        topics::inclinometer("base"),
        topics::SESSION_EVENTS.to_owned(),
    ] {
        assert!(text.contains(t.as_str()), "{t} not in the layout");
    }
}
