//! Safety property: no command outside the software limits ever reaches a drive. Random
//! plans (poses and spin rates drawn inside and outside the limits) are recorded on the fast
//! simulator with the serial log on; every `LA` target and `V` rate the recorder sent is
//! decoded from the log and checked. Plans with a target outside the limits are refused
//! before any device is opened (the drives are never even enabled).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fmt::Write as _;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::SimHandle;
use imurig_schemas::{Direction, SerialTraffic, SessionReader};

/// A small deterministic generator (no dependency needed for a handful of draws).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn random_plan(rng: &mut Lcg, i: usize) -> String {
    let mut s = format!("name = \"random-{i}\"\ndwell_s = 0.5\n");
    for p in 0..3 {
        // Mostly inside the limits, sometimes outside.
        let x = (rng.range(-100.0, 100.0) * 10.0).round() / 10.0;
        let y = (rng.range(-100.0, 190.0) * 10.0).round() / 10.0;
        let rate = (rng.range(-1100.0, 1100.0)).round();
        let rate = if rate == 0.0 { 10.0 } else { rate };
        let _ = write!(
            s,
            "[[poses]]\nname = \"p{p}\"\nx_deg = {x:?}\ny_deg = {y:?}\nspins = [{{ rate_dps = {rate:?}, both_directions = false, dwell_s = 0.5 }}]\n"
        );
    }
    s
}

fn commands(traffic: &[SerialTraffic], device: &str) -> Vec<String> {
    let bytes: Vec<u8> = traffic
        .iter()
        .filter(|t| t.device == device && t.direction == Direction::Tx)
        .flat_map(|t| t.data.iter().copied())
        .collect();
    String::from_utf8_lossy(&bytes)
        .split('\r')
        .map(str::to_string)
        .filter(|c| !c.is_empty())
        .collect()
}

#[test]
fn no_command_outside_the_limits_reaches_a_drive() {
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let (xmin, xmax) = rig.limits_deg("x").unwrap();
    let (ymin, ymax) = rig.limits_deg("y").unwrap();
    let cpd_x = rig.axes.x.counts_per_degree();
    let cpd_y = rig.axes.y.counts_per_degree();
    let z = &rig.axes.z;
    let max_rpm = z.max_rate_dps.unwrap() * 60.0 * z.counts_per_degree() / z.counts_per_rev;
    let mut rng = Lcg(2026);
    let (mut refused, mut recorded, mut la_checked) = (0, 0, 0);
    for i in 0..12 {
        let text = random_plan(&mut rng, i);
        let plan = Plan::from_toml_str(&text, "random.toml").unwrap();
        let sim = SimHandle::from_rig(&rig, i as u64).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("r.mcap");
        let mut opts = RecordOptions::new(&out, "random");
        opts.progress = false;
        opts.quick_fit = false;
        opts.log_serial = true;
        let result = record(
            &rig,
            &plan,
            RigSource::Sim {
                handle: sim.clone(),
                realtime: false,
            },
            &opts,
        );
        let outside = plan.poses.iter().any(|p| {
            let (x, y) = (p.x_deg.unwrap(), p.y_deg.unwrap());
            x < xmin || x > xmax || y < ymin || y > ymax
        }) || plan
            .poses
            .iter()
            .flat_map(|p| p.spins.iter().flatten())
            .any(|s| s.rate_dps.unwrap().abs() > z.max_rate_dps.unwrap());
        match result {
            Err(e) => {
                assert!(outside, "plan {i} refused although inside the limits: {e}");
                assert!(matches!(e, imurig_capture::Error::Limit { .. }), "{e}");
                assert!(!out.exists(), "nothing is written for a refused plan");
                let s = sim.lock().unwrap();
                for a in ["x", "y", "z"] {
                    assert!(!s.drive(a).unwrap().motor.enabled, "drive {a} was touched");
                }
                refused += 1;
            }
            Ok(o) => {
                assert!(
                    !outside,
                    "plan {i} ran although outside the limits:\n{text}"
                );
                assert!(o.fault.is_none(), "{:?}", o.fault);
                let mut r = SessionReader::open(&out).unwrap();
                let mut traffic = Vec::new();
                while let Some(m) = r.next_message().unwrap() {
                    if m.topic().starts_with("/serial/") {
                        traffic.push(m.decode::<SerialTraffic>().unwrap());
                    }
                }
                for c in commands(&traffic, "drives_xy") {
                    let Some((node, arg)) = c.split_once("LA") else {
                        continue;
                    };
                    let counts: f64 = arg.parse().unwrap();
                    let (deg, lo, hi) = match node {
                        "2" => (counts / cpd_x, xmin, xmax),
                        "1" => (counts / cpd_y, ymin, ymax),
                        other => panic!("unexpected node {other} in {c}"),
                    };
                    assert!(
                        deg >= lo - 1e-3 && deg <= hi + 1e-3,
                        "{c}: {deg} deg outside [{lo}, {hi}]"
                    );
                    la_checked += 1;
                }
                for c in commands(&traffic, "drive_z") {
                    if let Some(rpm) = c.strip_prefix("3V") {
                        let rpm: f64 = rpm.parse().unwrap();
                        assert!(rpm.abs() <= max_rpm + 1.0, "{c} beyond {max_rpm} rpm");
                    }
                }
                recorded += 1;
            }
        }
    }
    eprintln!("{recorded} plans recorded ({la_checked} LA commands checked), {refused} refused");
    assert!(
        recorded >= 2 && refused >= 2,
        "{recorded} recorded, {refused} refused"
    );
}
