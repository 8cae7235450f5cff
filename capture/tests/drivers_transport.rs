//! Transports: TCP, boxed streams, the traffic tap, and opening a whole rig on the simulator.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{Read, Write};
use std::net::TcpListener;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use imurig_capture::config::RigConfig;
use imurig_capture::drivers::imu::{ImuSource, TextFormat, TextImu};
use imurig_capture::drivers::line_io::LineIo;
use imurig_capture::drivers::transport::{
    BoxedTransport, Direction, TapFn, TappedTransport, TcpTransport,
};
use imurig_capture::rig_io::{RigDrivers, sim_line_name};

#[test]
fn tcp_text_imu_stream() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let server = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.write_all(b"0.010,0,0,9.81,0,0,0\n0.020,0,0,9.81,0,0,0.1\n")
            .unwrap();
        std::thread::sleep(Duration::from_millis(300));
    });
    let t = TcpTransport::connect(&addr, Duration::from_secs(2)).unwrap();
    let format = TextFormat {
        delimiter: Some(','),
        columns: TextFormat::parse_columns("t,ax,ay,az,gx,gy,gz").unwrap(),
        time: imurig_capture::drivers::imu::TimeUnit::S,
        accel: imurig_capture::drivers::imu::AccelUnit::Mps2,
        gyro: imurig_capture::drivers::imu::GyroUnit::Radps,
        mag: imurig_capture::drivers::imu::MagUnit::Microtesla,
        accel_range_g: 0,
        gyro_range_dps: 0,
    };
    let mut imu = TextImu::new(Box::new(t), "phone", format);
    let a = imu.next_reading(Duration::from_secs(1)).unwrap().unwrap();
    let b = imu.next_reading(Duration::from_secs(1)).unwrap().unwrap();
    assert_eq!(a.device_time_ns, Some(10_000_000));
    assert!((b.gyro_radps[2] - 0.1).abs() < 1e-12);
    // Nothing more: a bounded wait on a real socket timeout.
    let t0 = Instant::now();
    assert!(
        imu.next_reading(Duration::from_millis(100))
            .unwrap()
            .is_none()
    );
    let waited = t0.elapsed();
    assert!(
        waited >= Duration::from_millis(90) && waited < Duration::from_secs(30),
        "{waited:?}"
    );
    server.join().unwrap();
    // The server closed: a clear I/O error, not a hang.
    let err = imu.next_reading(Duration::from_millis(500)).unwrap_err();
    assert!(err.to_string().contains("closed"), "{err}");
}

#[test]
fn tcp_connect_failure_names_the_address() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    drop(listener);
    let err = TcpTransport::connect(&addr, Duration::from_millis(500))
        .err()
        .unwrap();
    assert!(err.to_string().contains(&addr), "{err}");
}

/// One tapped chunk: device, direction, bytes.
type Chunk = (String, Direction, Vec<u8>);

#[test]
fn tap_sees_every_byte_both_ways() {
    let (host, mut dev) = UnixStream::pair().unwrap();
    let seen: Arc<Mutex<Vec<Chunk>>> = Arc::default();
    let s2 = seen.clone();
    let tap: TapFn = Arc::new(move |d: &str, dir: Direction, b: &[u8]| {
        s2.lock().unwrap().push((d.to_string(), dir, b.to_vec()));
    });
    let tapped = TappedTransport::new(Box::new(host), "incl_fork", tap);
    let mut io = LineIo::new(Box::new(tapped), "fork");
    io.send(b"R\r").unwrap();
    dev.write_all(b"X=+00.00 Y=+00.00\r\n").unwrap();
    let line = io
        .read_line(io.deadline_in(Duration::from_secs(1)))
        .unwrap()
        .unwrap();
    assert_eq!(line, "X=+00.00 Y=+00.00");
    let seen = seen.lock().unwrap();
    let tx: Vec<u8> = seen
        .iter()
        .filter(|s| s.1 == Direction::Tx)
        .flat_map(|s| s.2.clone())
        .collect();
    let rx: Vec<u8> = seen
        .iter()
        .filter(|s| s.1 == Direction::Rx)
        .flat_map(|s| s.2.clone())
        .collect();
    assert_eq!(tx, b"R\r");
    assert_eq!(rx, b"X=+00.00 Y=+00.00\r\n");
    assert!(seen.iter().all(|s| s.0 == "incl_fork"));
}

#[test]
fn boxed_transport_with_and_without_timeout_setter() {
    let (host, mut dev) = UnixStream::pair().unwrap();
    host.set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let mut io = LineIo::new(Box::new(BoxedTransport::new(Box::new(host))), "dev");
    dev.write_all(b"a\r\nb").unwrap();
    let deadline = io.deadline_in(Duration::from_millis(100));
    assert_eq!(io.read_line(deadline).unwrap().as_deref(), Some("a"));
    // An incomplete line is not a line; the wait lasts until the deadline even though the
    // inner stream times out every 20 ms (its timeouts are not exact).
    let t0 = Instant::now();
    assert_eq!(
        io.read_line(io.deadline_in(Duration::from_millis(100)))
            .unwrap(),
        None
    );
    assert!(
        t0.elapsed() >= Duration::from_millis(95),
        "{:?}",
        t0.elapsed()
    );
    dev.write_all(b"\n").unwrap();
    assert_eq!(
        io.read_line(io.deadline_in(Duration::from_millis(100)))
            .unwrap()
            .as_deref(),
        Some("b")
    );

    let (host, _dev) = UnixStream::pair().unwrap();
    let clone = host.try_clone().unwrap();
    let setter = Box::new(move |t: Duration| clone.set_read_timeout(Some(t)));
    let mut io = LineIo::new(
        Box::new(BoxedTransport::with_timeout_setter(Box::new(host), setter)),
        "dev",
    );
    let t0 = Instant::now();
    assert_eq!(
        io.read_line(io.deadline_in(Duration::from_millis(50)))
            .unwrap(),
        None
    );
    assert!(t0.elapsed() >= Duration::from_millis(45));
}

#[test]
fn garbage_without_line_ends_is_a_protocol_error() {
    let (host, mut dev) = UnixStream::pair().unwrap();
    let mut io = LineIo::new(Box::new(host), "drive_z");
    let junk = vec![b'x'; 5000];
    dev.write_all(&junk).unwrap();
    let err = io
        .read_line(io.deadline_in(Duration::from_secs(1)))
        .unwrap_err();
    assert!(err.to_string().contains("baud"), "{err}");
    let mut b = [0u8; 1];
    dev.set_nonblocking(true).unwrap();
    assert!(dev.read(&mut b).is_err(), "nothing sent");
}

#[test]
fn a_whole_rig_opens_on_the_simulator() {
    let cfg = RigConfig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml"))
        .unwrap();
    assert_eq!(sim_line_name(&cfg, "drives_xy"), "xy");
    assert_eq!(sim_line_name(&cfg, "drive_z"), "z");
    assert_eq!(sim_line_name(&cfg, "fork"), "incl_fork");
    assert_eq!(sim_line_name(&cfg, "phone"), "phone");
    // The default simulated rig has other IMU ids than sim.toml: keep only the drives and
    // the inclinometers here.
    let mut cfg2 = cfg.clone();
    cfg2.imu_specs.clear();
    let sim = imurig_capture::sim::SimHandle::new(imurig_capture::sim::SimRigConfig::default(), 9)
        .unwrap();
    let bytes = Arc::new(Mutex::new(0usize));
    let b2 = bytes.clone();
    let tap: TapFn =
        Arc::new(move |_: &str, _: Direction, b: &[u8]| *b2.lock().unwrap() += b.len());
    let mut rig = RigDrivers::open_sim(&cfg2, &sim, Some(&tap)).unwrap();
    rig.init_axes().unwrap();
    rig.x.move_to(10.0, Duration::from_secs(30)).unwrap();
    let r = rig
        .inclinometers
        .get_mut("fork")
        .unwrap()
        .read_once()
        .unwrap();
    assert!(r.x_valid);
    assert!(rig.safe_stop(Duration::from_secs(10)).is_empty());
    assert!(!rig.x.status().unwrap().enabled());
    assert!(*bytes.lock().unwrap() > 100);
    // Opening a rig whose IMU ids the simulator does not have fails clearly.
    let err = RigDrivers::open_sim(&cfg, &sim, None).err().unwrap();
    assert!(err.to_string().contains("exls3-a"), "{err}");
}
