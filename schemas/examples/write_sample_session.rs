//! Writes a session with every message type and known values, and a JSON file of what a
//! reader must find in it. Used by `tests/interop/run.sh` to check the file with the Python
//! `mcap` + `mcap-ros2-support` readers.
//!
//! Usage: `cargo run -p imurig-schemas --example write_sample_session -- OUT.mcap EXPECTED.json`

use std::collections::BTreeMap;
use std::error::Error;

use imurig_schemas::metadata::{MetadataMap, names};
use imurig_schemas::writer::{OFFERED_QOS_PROFILES, QOS_KEY};
use imurig_schemas::{
    Direction, EventKind, Header, Imu, ImuRecord, InclinometerReading, JointState, MagneticField,
    PlanStep, RigRecord, SerialTraffic, SessionEvent, SessionRecord, SessionWriter, SiteRecord,
    Source, Temperature, Time, Vector3, attachments, topics,
};
use serde_json::{Value, json};

fn time(t: Time) -> Value {
    json!({"sec": t.sec, "nanosec": t.nanosec})
}

fn header(h: &Header) -> Value {
    json!({"stamp": time(h.stamp), "frame_id": h.frame_id})
}

fn vec3(v: Vector3) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

/// The sample's IMU: a dashed id, as in the rig files, so that the topic shows the ROS 2
/// token (`/imu/exls3_a`) and the channel metadata the original.
const SENSOR: &str = "exls3-a";

/// The session start, Unix epoch ns (2026-12-13T14:00:00Z): file log times are this plus
/// the session times the writer is given.
const START_NS: u64 = 1_797_170_400_000_000_000;

/// The rig configuration attached to the session and recorded in its rig record.
const RIG_TOML: &str = "name = \"bologna\"\njoints = [\"z\", \"x\", \"y\"]\n";
/// The plan attached to the session.
const PLAN_TOML: &str = "name = \"six-position\"\n[[step]]\nkind = \"pose\"\n";

type Res<T> = Result<T, Box<dyn Error>>;

fn joints() -> Vec<String> {
    vec!["z".to_owned(), "x".to_owned(), "y".to_owned()]
}

struct Expected {
    messages: Vec<Value>,
    channels: BTreeMap<String, MetadataMap>,
}

impl Expected {
    fn push(&mut self, topic: &str, ty: &str, log_time: u64, sequence: u32, fields: Value) {
        let mut m = serde_json::Map::new();
        m.insert("topic".into(), topic.into());
        m.insert("type".into(), ty.into());
        m.insert("log_time".into(), (START_NS + log_time).into());
        m.insert("sequence".into(), sequence.into());
        m.insert("fields".into(), fields);
        self.messages.push(Value::Object(m));
        let mut meta = MetadataMap::new();
        meta.insert(QOS_KEY.to_owned(), OFFERED_QOS_PROFILES.to_owned());
        if let Some(name) = topics::parse(topic).and_then(topics::name_of_builder) {
            let name = if name == topics::ros_token(SENSOR) {
                SENSOR
            } else {
                name
            };
            meta.insert(topics::CHANNEL_NAME_KEY.to_owned(), name.to_owned());
        }
        self.channels.insert(topic.to_owned(), meta);
    }
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, out, json_out] = args.as_slice() else {
        return Err("usage: write_sample_session OUT.mcap EXPECTED.json".into());
    };
    let (mut w, metadata) = create(out)?;
    let mut exp = Expected {
        messages: Vec::new(),
        channels: BTreeMap::new(),
    };
    write_plan_and_event(&mut w, &mut exp)?;
    write_samples(&mut w, &mut exp)?;
    let mut end = SessionEvent::new(3_100_000_000, EventKind::SessionEnd, 5);
    end.spin_rate_radps = -4.363_323_129_985_824;
    end.accel_range_g = 16;
    end.gyro_range_dps = 2000;
    w.write_event(3_100_000_000, &end)?;
    exp.push(
        topics::SESSION_EVENTS,
        "imurig_msgs/msg/SessionEvent",
        3_100_000_000,
        1,
        event_json(&end),
    );
    w.finish()?;

    let attachments_json = json!([
        {"name": attachments::RIG_TOML, "media_type": attachments::MEDIA_TYPE_TOML, "text": RIG_TOML},
        {"name": attachments::PLAN_TOML, "media_type": attachments::MEDIA_TYPE_TOML, "text": PLAN_TOML},
    ]);
    let doc = json!({
        "profile": "ros2",
        "messages": exp.messages,
        "channels": exp.channels,
        "start_time_ns": START_NS,
        "metadata": metadata,
        "attachments": attachments_json,
    });
    std::fs::write(json_out, serde_json::to_string_pretty(&doc)?)?;
    Ok(())
}

/// Creates the session with its metadata records and attachments; returns the writer and the
/// metadata a reader must find.
fn create(out: &str) -> Res<(SessionWriter, BTreeMap<String, MetadataMap>)> {
    let session = SessionRecord {
        session_id: "interop-0001".into(),
        start_time: "2026-12-13T14:00:00Z".into(),
        start_time_ns: START_NS,
        software: "imurig-schemas/write_sample_session".into(),
        software_version: env!("CARGO_PKG_VERSION").into(),
        plan: "six-position".into(),
        run_index: 3,
        source: Source::Sim,
    };
    let site = SiteRecord {
        gravity_mps2: 9.80537,
        latitude_deg: 44.4949,
    };
    let rig = RigRecord {
        name: "bologna".into(),
        joints: vec!["z".into(), "x".into(), "y".into()],
        config_toml: RIG_TOML.into(),
    };
    let imu_rec = ImuRecord {
        model: "MPU-9150".into(),
        serial: "EXL-0042".into(),
        accel_range_g: 2,
        gyro_range_dps: 250,
        accel_ranges_g: vec![2, 4, 8, 16],
        gyro_ranges_dps: vec![250, 500, 1000, 2000],
        adc_bits: 16,
        sample_rate_hz: 100.0,
        accel_lsb_per_g: 16384.0,
        gyro_lsb_per_dps: 131.0,
        mounting: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    };

    let mut w = SessionWriter::create(out, &session)?;
    let mut metadata = BTreeMap::new();
    metadata.insert(names::SESSION.to_owned(), session.to_map());
    for (name, map) in [
        (names::SITE.to_owned(), site.to_map()),
        (names::RIG.to_owned(), rig.to_map()),
        (names::imu(SENSOR), imu_rec.to_map()),
    ] {
        w.write_metadata(&name, &map)?;
        metadata.insert(name, map);
    }
    w.attach(
        attachments::RIG_TOML,
        attachments::MEDIA_TYPE_TOML,
        0,
        RIG_TOML.as_bytes(),
    )?;
    w.attach(
        attachments::PLAN_TOML,
        attachments::MEDIA_TYPE_TOML,
        0,
        PLAN_TOML.as_bytes(),
    )?;

    Ok((w, metadata))
}

/// The first plan step and a pose-reached event.
fn write_plan_and_event(w: &mut SessionWriter, exp: &mut Expected) -> Res<()> {
    let joints = joints();
    let plan = PlanStep {
        index: 0,
        count: 6,
        kind: "static".into(),
        name: "Z+ (home)".into(),
        joint_names: joints.clone(),
        target_angles_rad: vec![0.0, 0.0, 0.0],
        spin_rate_radps: 0.0,
        dwell_s: 3.0,
        accel_range_g: 2,
        gyro_range_dps: 250,
    };
    w.write_plan_step(1_000, &plan)?;
    exp.push(
        topics::SESSION_PLAN,
        "imurig_msgs/msg/PlanStep",
        1_000,
        0,
        json!({
            "index": plan.index, "count": plan.count, "kind": plan.kind, "name": plan.name,
            "joint_names": plan.joint_names, "target_angles_rad": plan.target_angles_rad,
            "spin_rate_radps": plan.spin_rate_radps, "dwell_s": plan.dwell_s,
            "accel_range_g": plan.accel_range_g, "gyro_range_dps": plan.gyro_range_dps,
        }),
    );

    let mut event = SessionEvent::new(2_000, EventKind::PoseReached, 0);
    event.pose_name = "Z+".into();
    event.joint_names.clone_from(&joints);
    event.target_angles_rad = vec![0.0, 0.0, 0.0];
    event.encoder_angles_rad = vec![1e-4, -2e-4, 3e-4];
    event.inclinometer_angles_rad = vec![0.0005, -0.00025];
    event.sensor_id = SENSOR.into();
    event.message = "pose reached, écart 0.01°".into();
    w.write_event(2_000, &event)?;
    exp.push(
        topics::SESSION_EVENTS,
        "imurig_msgs/msg/SessionEvent",
        2_000,
        0,
        event_json(&event),
    );

    Ok(())
}

fn event_json(e: &SessionEvent) -> Value {
    json!({
        "stamp": time(e.stamp), "kind": e.kind.to_u8(), "step_index": e.step_index,
        "pose_name": e.pose_name, "joint_names": e.joint_names,
        "target_angles_rad": e.target_angles_rad, "encoder_angles_rad": e.encoder_angles_rad,
        "inclinometer_angles_rad": e.inclinometer_angles_rad,
        "spin_rate_radps": e.spin_rate_radps, "sensor_id": e.sensor_id,
        "accel_range_g": e.accel_range_g, "gyro_range_dps": e.gyro_range_dps,
        "message": e.message,
    })
}

/// 3 s of 100 Hz IMU data, and every 50th sample the slower streams.
fn write_samples(w: &mut SessionWriter, exp: &mut Expected) -> Res<()> {
    // 3 s of 100 Hz data: several chunks.
    for i in 0..300u32 {
        let log = 10_000_000 + u64::from(i) * 10_000_000;
        let stamp_ns = 5_000_000_000 + i64::from(i) * 10_000_000 + 123;
        let fi = f64::from(i);
        let imu = Imu::new(
            Header::new(stamp_ns, SENSOR),
            [0.01 * fi, -0.02 * fi, 9.80537 + 1e-3 * fi],
            [1e-3 * fi, -1e-3, 0.25],
        );
        let seq = 40_000 + i;
        w.write_imu(SENSOR, log, seq, &imu)?;
        exp.push(
            &topics::imu(SENSOR),
            "sensor_msgs/msg/Imu",
            log,
            seq,
            json!({
                "header": header(&imu.header),
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
                "orientation_covariance": imu.orientation_covariance,
                "angular_velocity": vec3(imu.angular_velocity),
                "angular_velocity_covariance": imu.angular_velocity_covariance,
                "linear_acceleration": vec3(imu.linear_acceleration),
                "linear_acceleration_covariance": imu.linear_acceleration_covariance,
            }),
        );
        if i % 50 == 0 {
            write_slow_streams(w, exp, i, log, stamp_ns, seq)?;
        }
    }
    Ok(())
}

/// Magnetometer and temperature at sample `i`, then the rig streams.
fn write_slow_streams(
    w: &mut SessionWriter,
    exp: &mut Expected,
    i: u32,
    log: u64,
    stamp_ns: i64,
    seq: u32,
) -> Res<()> {
    let fi = f64::from(i);
    let mag = MagneticField {
        header: Header::new(stamp_ns, SENSOR),
        magnetic_field: Vector3 {
            x: 2.1e-5,
            y: -3.0e-6 * fi,
            z: 4.4e-5,
        },
        magnetic_field_covariance: [0.0; 9],
    };
    w.write_mag(SENSOR, log, seq, &mag)?;
    exp.push(
        &topics::imu_mag(SENSOR),
        "sensor_msgs/msg/MagneticField",
        log,
        seq,
        json!({
            "header": header(&mag.header), "magnetic_field": vec3(mag.magnetic_field),
            "magnetic_field_covariance": mag.magnetic_field_covariance,
        }),
    );
    let temp = Temperature {
        header: Header::new(stamp_ns, SENSOR),
        temperature: 25.0 + 0.5 * fi,
        variance: 0.0,
    };
    w.write_temperature(SENSOR, log, seq, &temp)?;
    exp.push(&topics::imu_temperature(SENSOR), "sensor_msgs/msg/Temperature", log, seq, json!({
        "header": header(&temp.header), "temperature": temp.temperature, "variance": temp.variance,
    }));
    write_rig_streams(w, exp, i, log)
}

/// Joint states, an inclinometer reading and serial traffic at sample `i`.
fn write_rig_streams(w: &mut SessionWriter, exp: &mut Expected, i: u32, log: u64) -> Res<()> {
    let fi = f64::from(i);
    let js = JointState {
        header: Header::new(log as i64, "rig"),
        name: joints(),
        position: vec![0.1 * fi, -0.05, 1.5],
        velocity: vec![0.0, 0.0, 4.363_323_129_985_824],
        effort: vec![],
    };
    let seq_js = i / 50;
    w.write_joints(log, &js)?;
    exp.push(
        topics::RIG_JOINTS,
        "sensor_msgs/msg/JointState",
        log,
        seq_js,
        json!({
            "header": header(&js.header), "name": js.name, "position": js.position,
            "velocity": js.velocity, "effort": js.effort,
        }),
    );
    let inc = InclinometerReading {
        header: Header::new(log as i64, "fork"),
        angle_x_rad: 0.001 * fi,
        angle_y_rad: -0.002,
        x_valid: true,
        y_valid: i.is_multiple_of(100),
        temperature_c: 21.5,
        raw_line: format!("X={:+07.3} Y=-000.115", 0.057 * fi),
    };
    w.write_inclinometer("fork", log, &inc)?;
    exp.push(
        &topics::inclinometer("fork"),
        "imurig_msgs/msg/InclinometerReading",
        log,
        seq_js,
        json!({
            "header": header(&inc.header), "angle_x_rad": inc.angle_x_rad,
            "angle_y_rad": inc.angle_y_rad, "x_valid": inc.x_valid, "y_valid": inc.y_valid,
            "temperature_c": inc.temperature_c, "raw_line": inc.raw_line,
        }),
    );
    let serial = SerialTraffic {
        stamp: Time::from_ns(log as i64),
        device: "drives_xy".into(),
        direction: if i.is_multiple_of(100) {
            Direction::Tx
        } else {
            Direction::Rx
        },
        data: format!("2LR-{}\r", 1000 + i).into_bytes(),
    };
    w.write_serial(log, &serial)?;
    exp.push(
        &topics::serial("drives_xy"),
        "imurig_msgs/msg/SerialTraffic",
        log,
        seq_js,
        json!({
            "stamp": time(serial.stamp), "device": serial.device,
            "direction": serial.direction.to_u8(), "data": serial.data,
        }),
    );
    Ok(())
}
