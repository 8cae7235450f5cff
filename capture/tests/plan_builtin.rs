//! Plans: built-ins, kinematics of the poses, custom files, expansion and the estimate.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use imurig_capture::Error;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::kinematics::{angles_for_up, up_in_fixture};
use imurig_capture::plan::{
    BUILTIN_NAMES, Plan, Step, builtin, estimate_duration, expand, render_plan, trapezoid_time_s,
};

fn rig(name: &str) -> RigConfig {
    RigConfig::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/rigs")
            .join(name),
    )
    .unwrap()
}

fn moves(steps: &[Step]) -> Vec<(String, f64, f64)> {
    steps
        .iter()
        .filter_map(|s| match s {
            Step::Move { pose, x_deg, y_deg } => Some((pose.clone(), *x_deg, *y_deg)),
            _ => None,
        })
        .collect()
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9)
}

#[test]
fn builtins_expand_to_the_right_pose_counts() {
    let r = rig("sim.toml");
    for (name, n) in [("six-position", 6), ("eleven-position", 11)] {
        let steps = expand(&builtin(name).unwrap(), &r).unwrap();
        assert_eq!(moves(&steps).len(), n, "{name}");
        assert_eq!(
            steps
                .iter()
                .filter(|s| matches!(s, Step::Static { .. }))
                .count(),
            n
        );
        // Spins at the six faces, both directions.
        assert_eq!(
            steps
                .iter()
                .filter(|s| matches!(s, Step::Spin { .. }))
                .count(),
            12
        );
        assert!(
            matches!(steps.first(), Some(Step::Home)) && matches!(steps.last(), Some(Step::Home))
        );
    }
    assert_eq!(BUILTIN_NAMES.len(), 4);
    assert!(builtin("seven-position").is_none());
    let order: Vec<String> = moves(&expand(&builtin("six-position").unwrap(), &r).unwrap())
        .into_iter()
        .map(|m| m.0)
        .collect();
    assert_eq!(order, ["Z+", "X+", "Z-", "X-", "Y-", "Y+"], "thesis order");
}

#[test]
fn six_faces_put_the_named_axis_up() {
    let chain = rig("sim.toml").chain.order;
    let want = |name: &str| -> [f64; 3] {
        let s = if name.ends_with('+') { 1.0 } else { -1.0 };
        let mut v = [0.0; 3];
        v[match &name[..1] {
            "X" => 0,
            "Y" => 1,
            _ => 2,
        }] = s;
        v
    };
    for (name, x, y) in moves(&expand(&builtin("six-position").unwrap(), &rig("sim.toml")).unwrap())
    {
        let up = up_in_fixture(&chain, x, y);
        assert!(near(up, want(&name)), "{name}: ({x}, {y}) puts {up:?} up");
    }
}

#[test]
fn tilted_poses_match_the_documented_table() {
    let chain = rig("sim.toml").chain.order;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let table = [
        ("tilt-xz", [h, 0.0, h]),
        ("tilt-yz", [0.0, h, h]),
        ("tilt-x-z", [-h, 0.0, -h]),
        ("tilt-y-z", [0.0, h, -h]),
        ("tilt-xyz", [0.5, h, 0.5]),
    ];
    let m = moves(&expand(&builtin("eleven-position").unwrap(), &rig("sim.toml")).unwrap());
    for (name, up) in table {
        let (_, x, y) = m.iter().find(|p| p.0 == name).unwrap();
        let got = up_in_fixture(&chain, *x, *y);
        assert!(near(got, up), "{name}: {got:?}");
        // 45 degrees from the nearest face.
        let max = got.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(max < 0.75, "{name} is not tilted: {got:?}");
    }
}

#[test]
fn up_axes_resolve_through_the_chain_within_limits() {
    let lim = ((-90.0, 90.0), (-90.0, 180.0));
    for chain in [["z", "x", "y"], ["z", "y", "x"]] {
        let chain: Vec<String> = chain.iter().map(ToString::to_string).collect();
        for up in [
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [1.0, 1.0, 1.0],
            [0.3, -0.2, 0.9],
            [-0.5, 0.4, -0.6],
        ] {
            let (x, y) = angles_for_up(&chain, up, lim.0, lim.1)
                .unwrap_or_else(|| panic!("{chain:?} {up:?}"));
            assert!((-90.0..=90.0).contains(&x) && (-90.0..=180.0).contains(&y));
            let n: f64 = (up[0] * up[0] + up[1] * up[1] + up[2] * up[2]).sqrt();
            let got = up_in_fixture(&chain, x, y);
            assert!(
                near(got, up.map(|c| c / n)),
                "{chain:?} {up:?}: ({x}, {y}) -> {got:?}"
            );
        }
    }
    let chain: Vec<String> = ["z", "x", "y"].iter().map(ToString::to_string).collect();
    assert_eq!(
        angles_for_up(&chain, [1.0, 0.0, 0.0], lim.0, lim.1),
        Some((0.0, -90.0))
    );
    assert_eq!(
        angles_for_up(&chain, [0.0, 0.0, -1.0], lim.0, lim.1),
        Some((0.0, 180.0))
    );
    // Not every direction is reachable with X in [-90, 90] and Y in [-90, 180].
    assert_eq!(angles_for_up(&chain, [0.3, -0.2, -0.9], lim.0, lim.1), None);
    // -z up needs Y beyond 90 when Y may only reach 90: no solution, X cannot help either.
    assert_eq!(
        angles_for_up(&chain, [0.0, 0.0, -1.0], (-90.0, 90.0), (-90.0, 90.0)),
        None
    );
}

#[test]
fn estimate_matches_a_hand_computation_for_one_move() {
    let r = rig("sim.toml");
    let plan = Plan::from_toml_str(
        "name = \"one\"\nhome_at_end = false\n[[poses]]\nname = \"X+\"\nx_deg = 0.0\ny_deg = -90.0\ndwell_s = 10.0\nspins = []\n",
        "one.toml",
    )
    .unwrap();
    // Y moves 90 deg = 90 * 1357.2 / 3000 = 40.716 motor rev at SP 1000 rpm (16.667 rev/s),
    // AC = DEC = 300 rev/s^2: ramps 16.667/300 s each covering 0.46296 rev apiece,
    // cruise (40.716 - 0.92593) / 16.667 s.
    let v: f64 = 1000.0 / 60.0;
    let d = 90.0 * 1357.2 / 3000.0;
    let ramp = v / 300.0;
    let cruise = (d - v * ramp) / v;
    let move_s = 2.0 * ramp + cruise;
    assert!((move_s - 2.49852).abs() < 1e-4, "{move_s}");
    // first home: correction allowance only (2 s); move + settle 1 s + correction 2 s; dwell.
    let hand = 2.0 + (move_s + 1.0 + 2.0) + 10.0;
    let est = estimate_duration(&plan, &r).unwrap().as_secs_f64();
    assert!((est - hand).abs() < 1e-6, "estimate {est} vs hand {hand}");
    // A short move never reaches SP: triangular profile.
    let t = trapezoid_time_s(0.1, v, 300.0, 300.0);
    assert!((t - 2.0 * (0.1f64 / 300.0).sqrt()).abs() < 1e-12, "{t}");
}

#[test]
fn spin_time_includes_ramps_and_settle() {
    let r = rig("sim.toml");
    let plan = Plan::from_toml_str(
        "name = \"spin\"\nhome_at_end = false\ndwell_s = 0.0\n[[poses]]\nname = \"Z+\"\nup = \"+z\"\nspins = [{ rate_dps = 257.142857142857, both_directions = false, dwell_s = 5.0 }]\n",
        "spin.toml",
    )
    .unwrap();
    // 257.14 deg/s = 10 motor rev/s (14:1); AC = DEC = 100 rev/s^2: 0.1 s each way.
    // Home: correction 2 s; pose Z+ is home: no move, no settle, correction 2 s.
    let hand = 2.0 + 2.0 + 0.1 + 1.0 + 5.0 + 0.1;
    let est = estimate_duration(&plan, &r).unwrap().as_secs_f64();
    let steps = expand(&plan, &r).unwrap();
    let times = imurig_capture::plan::step_times_s(&steps, &r);
    assert!(
        (est - hand).abs() < 1e-6,
        "{est} vs {hand}: {steps:?} {times:?}"
    );
}

#[test]
fn custom_example_expands_with_ranges() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/plans/custom.toml");
    let plan = Plan::load(&path).unwrap();
    let r = rig("sim.toml");
    let steps = expand(&plan, &r).unwrap();
    assert_eq!(moves(&steps).len(), 5);
    // Two static windows per pose (2 g and 8 g).
    assert_eq!(
        steps
            .iter()
            .filter(|s| matches!(s, Step::Static { .. }))
            .count(),
        10
    );
    // Spins: Z+, X+, Z-: 2 ranges x 2 directions; Y+: its own spin at 2 ranges x 2; tilt: none.
    let spins: Vec<f64> = steps
        .iter()
        .filter_map(|s| match s {
            Step::Spin { rate_dps, .. } => Some(*rate_dps),
            _ => None,
        })
        .collect();
    assert_eq!(spins.len(), 16);
    assert!(spins.contains(&200.0) && spins.contains(&-400.0) && spins.contains(&100.0));
    assert!(steps.iter().any(|s| matches!(
        s,
        Step::Range {
            accel_range_g: Some(8),
            ..
        }
    )));
    let text = render_plan(&plan, &r).unwrap();
    assert!(
        text.contains("custom-example")
            && text.contains("tilt-xz")
            && text.contains("estimated duration"),
        "{text}"
    );
    assert_eq!(text.lines().count(), steps.len() + 4);
}

#[test]
fn out_of_limit_poses_and_rates_are_refused_at_expansion() {
    let r = rig("sim.toml");
    let plan = Plan::from_toml_str(
        "name = \"bad\"\n[[poses]]\nname = \"p\"\nx_deg = 95.0\ny_deg = 0.0\n",
        "bad.toml",
    )
    .unwrap();
    assert!(matches!(expand(&plan, &r), Err(Error::Limit { .. })));
    let plan = Plan::from_toml_str(
        "name = \"fast\"\n[[poses]]\nname = \"p\"\nup = \"+z\"\nspins = [{ rate_dps = 1500.0, dwell_s = 1.0 }]\n",
        "fast.toml",
    )
    .unwrap();
    assert!(matches!(expand(&plan, &r), Err(Error::Limit { .. })));
}

#[test]
fn bad_plan_files_name_the_field() {
    for (text, want) in [
        ("name = \"a\"\nposes = []\n", "poses"),
        ("name = \"a\"\n[[poses]]\nname = \"p\"\n", "exactly one way"),
        (
            "name = \"a\"\n[[poses]]\nname = \"p\"\nx_deg = 1.0\n",
            "give both",
        ),
        ("name = \"a\"\n[[poses]]\nname = \"p\"\nup = \"+w\"\n", "up"),
        (
            "name = \"a\"\n[[poses]]\nname = \"p\"\nup = \"+x\"\nspins = [{ dwell_s = 1.0 }]\n",
            "rate_dps/rate_fraction",
        ),
        (
            "name = \"a\"\nfoo = 1\n[[poses]]\nname = \"p\"\nup = \"+x\"\n",
            "foo",
        ),
    ] {
        match Plan::from_toml_str(text, "p.toml") {
            Err(Error::Config { message, .. }) => {
                assert!(message.contains(want), "`{want}` in {message}");
            }
            other => panic!("{text}: {other:?}"),
        }
    }
    assert!(Plan::resolve("six-position").is_ok());
    assert!(matches!(
        Plan::resolve("/no/such/plan.toml"),
        Err(Error::Io { .. })
    ));
}

#[test]
fn expected_inclinometer_readings_follow_the_chain_and_mounting() {
    use imurig_capture::plan::kinematics::expected_inclinometer_deg;
    let r = rig("sim.toml");
    // Fork on the inner gimbal (y): X tilt reads on the device x axis, Y tilt on y.
    let [ax, ay] = expected_inclinometer_deg(&r, "fork", 10.0, 0.0).unwrap();
    assert!((ax.unwrap() - 10.0).abs() < 1e-9 && ay.unwrap().abs() < 1e-9);
    let [ax, ay] = expected_inclinometer_deg(&r, "fork", 0.0, -20.0).unwrap();
    assert!(ax.unwrap().abs() < 1e-9 && (ay.unwrap() + 20.0).abs() < 1e-9);
    // Beyond the 70 deg range, or upside down: unreadable.
    assert_eq!(
        expected_inclinometer_deg(&r, "fork", 0.0, -90.0).unwrap()[1],
        None
    );
    assert_eq!(
        expected_inclinometer_deg(&r, "fork", 0.0, 180.0).unwrap(),
        [None, None]
    );
    // The base does not tilt with the gimbals.
    let base = expected_inclinometer_deg(&r, "base", 45.0, 45.0).unwrap();
    assert!(base.iter().all(|a| a.unwrap().abs() < 1e-9));
    assert!(expected_inclinometer_deg(&r, "nope", 0.0, 0.0).is_none());
}

#[test]
fn plans_round_trip_through_toml() {
    for name in BUILTIN_NAMES {
        let p = builtin(name).unwrap();
        let text = p.to_toml().unwrap();
        assert_eq!(Plan::from_toml_str(&text, "rt.toml").unwrap(), p, "{text}");
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/plans/custom.toml");
    let p = Plan::load(path).unwrap();
    assert_eq!(
        Plan::from_toml_str(&p.to_toml().unwrap(), "rt.toml").unwrap(),
        p
    );
}

#[test]
fn dwell_times_that_overflow_or_make_no_sense_are_refused() {
    let plan = |top: &str, pose: &str, spin: &str| {
        format!(
            "name = \"d\"\n{top}\n[[poses]]\nname = \"p\"\nup = \"+z\"\n{pose}\n\
             spins = [{{ rate_dps = 100.0{spin} }}]\n"
        )
    };
    for v in ["1e300", "-1.0", "nan", "inf", "86401.0"] {
        for (text, field) in [
            (plan(&format!("dwell_s = {v}"), "", ""), "dwell_s"),
            (
                plan("", &format!("dwell_s = {v}"), ""),
                "poses[0] (`p`).dwell_s",
            ),
            (
                plan("", "", &format!(", dwell_s = {v}")),
                "poses[0] (`p`).spins[0].dwell_s",
            ),
        ] {
            match Plan::from_toml_str(&text, "d.toml") {
                Err(Error::Config { path, message }) => {
                    assert_eq!(path, Path::new("d.toml"));
                    assert!(
                        message.starts_with(field) && message.contains("expected seconds in"),
                        "{v}: {message}"
                    );
                }
                other => panic!("{v}: expected a Config error, got {other:?}"),
            }
        }
    }
    // A spin needs a positive dwell; a static window may be 0 (none) up to one day.
    assert!(Plan::from_toml_str(&plan("", "", ", dwell_s = 0.0"), "d.toml").is_err());
    let p = Plan::from_toml_str(&plan("dwell_s = 86400.0", "", ""), "d.toml").unwrap();
    let d = estimate_duration(&p, &rig("sim.toml")).unwrap();
    assert!(d.as_secs() >= 86_400);
}

#[test]
fn a_range_no_imu_offers_is_refused_at_expansion() {
    let r = rig("sim.toml");
    for (line, want) in [
        ("accel_ranges_g = [2, 3]", "accel_ranges_g: no IMU of rig"),
        (
            "gyro_ranges_dps = [250, 123]",
            "gyro_ranges_dps: no IMU of rig",
        ),
    ] {
        let text = format!(
            "name = \"r\"\n{line}\n[[poses]]\nname = \"p\"\nup = \"+z\"\nspins = [{{ rate_dps = 100.0, dwell_s = 1.0 }}]\n"
        );
        let plan = Plan::from_toml_str(&text, "r.toml").unwrap();
        let e = expand(&plan, &r).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
        let unit = if line.starts_with("accel") {
            "3 g"
        } else {
            "123 deg/s"
        };
        assert!(e.contains(&format!("offers {unit}")), "{e}");
        assert!(e.contains("exls3-a"), "lists what the IMUs offer: {e}");
    }
    // Ranges some IMU offers expand (the custom example uses 2/8 g and 250/500 deg/s).
    let text = "name = \"r\"\naccel_ranges_g = [2, 8]\n[[poses]]\nname = \"p\"\nup = \"+z\"\n";
    expand(&Plan::from_toml_str(text, "r.toml").unwrap(), &r).unwrap();
}

#[test]
fn long_static_is_one_static_window_at_z_plus() {
    let r = rig("sim.toml");
    for (name, dwell) in [("long-static", 7200.0), ("long-static:1800", 1800.0)] {
        let steps = expand(&Plan::resolve(name).unwrap(), &r).unwrap();
        let statics: Vec<&Step> = steps
            .iter()
            .filter(|s| matches!(s, Step::Static { .. }))
            .collect();
        assert!(
            matches!(statics[..], [Step::Static { pose, dwell_s, .. }] if pose == "Z+" && (*dwell_s - dwell).abs() < 1e-9),
            "{name}: {steps:?}"
        );
        assert!(!steps.iter().any(|s| matches!(s, Step::Spin { .. })));
        assert!(estimate_duration(&Plan::resolve(name).unwrap(), &r).is_ok());
    }
    for bad in [
        "long-static:",
        "long-static:abc",
        "long-static:-5",
        "long-static:1e9",
        "long-staticx",
    ] {
        // Refused as a plan error that names the plan as given: a name that does not
        // parse, or a built-in whose check fails.
        let got = Plan::resolve(bad);
        assert!(
            matches!(&got, Err(Error::PlanName { given }) if given == bad)
                || matches!(&got, Err(Error::Plan { plan, .. }) if plan == bad),
            "{bad}: {got:?}"
        );
    }
}

#[test]
fn verify_visits_poses_and_rates_the_calibration_plans_do_not() {
    let r = rig("sim.toml");
    let steps = expand(&builtin("verify").unwrap(), &r).unwrap();
    let verify: Vec<(String, f64, f64)> = moves(&steps);
    assert_eq!(verify.len(), 7);
    let eleven = moves(&expand(&builtin("eleven-position").unwrap(), &r).unwrap());
    for (name, x, y) in &verify {
        assert!(
            !eleven
                .iter()
                .any(|(_, ex, ey)| (ex - x).abs() < 1e-9 && (ey - y).abs() < 1e-9),
            "{name} ({x}, {y}) is an eleven-position pose"
        );
    }
    let spins: Vec<f64> = steps
        .iter()
        .filter_map(|s| match s {
            Step::Spin { rate_dps, .. } => Some(*rate_dps),
            _ => None,
        })
        .collect();
    // Four poses spin both ways at half the 250 deg/s range (the calibration plans use 80 %).
    assert_eq!(spins.len(), 8);
    assert!(
        spins.iter().all(|r| (r.abs() - 125.0).abs() < 1e-9),
        "{spins:?}"
    );
}

#[test]
fn chamber_example_repeats_the_poses_after_each_set_point() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/plans/chamber.toml");
    let plan = Plan::load(&path).unwrap();
    let r = rig("sim.toml");
    let steps = expand(&plan, &r).unwrap();
    let kinds: Vec<&str> = steps.iter().map(Step::kind).collect();
    let chambers: Vec<usize> = (0..kinds.len())
        .filter(|&i| kinds[i] == "chamber")
        .collect();
    assert_eq!(chambers.len(), 4);
    // home first, then each set point's chamber step followed by six moves
    assert_eq!(chambers[0], 1);
    for w in chambers.windows(2) {
        let moves = kinds[w[0]..w[1]].iter().filter(|k| **k == "pose").count();
        assert_eq!(moves, 6, "{kinds:?}");
    }
    // the estimate counts each set point's stable_s at least
    let est = imurig_capture::plan::estimate_steps(&steps, &r).as_secs_f64();
    assert!(est > 4.0 * 120.0, "{est}");
    let text = imurig_capture::plan::render_plan(&plan, &r).unwrap();
    assert!(text.contains("chamber  5 C"), "{text}");
    assert!(text.contains("settling window only"), "{text}");
    // a set point out of any IMU's rating, and a timeout shorter than the settling window
    let bad = std::fs::read_to_string(&path)
        .unwrap()
        .replace("50.0]", "500.0]");
    let e = Plan::from_toml_str(&bad, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("temperature.set_points_c"), "{e}");
    let bad = std::fs::read_to_string(&path)
        .unwrap()
        .replace("timeout_s = 7200.0", "timeout_s = 60.0");
    let e = Plan::from_toml_str(&bad, "bad.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("stable_s"), "{e}");
}

#[test]
fn the_z_rate_step_comes_right_after_the_first_home_and_before_any_spin() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/plans/z-rate.toml");
    let plan = Plan::load(&path).unwrap();
    assert_eq!(
        plan.z_rate,
        Some(imurig_capture::plan::ZRatePlan::default()),
        "the example spells out the defaults"
    );
    assert_eq!(
        Plan::from_toml_str(&plan.to_toml().unwrap(), "rt.toml").unwrap(),
        plan
    );
    let r = rig("sim.toml");
    let steps = expand(&plan, &r).unwrap();
    let kinds: Vec<&str> = steps.iter().map(Step::kind).collect();
    assert_eq!(&kinds[..3], ["home", "z_rate", "pose"], "{kinds:?}");
    assert_eq!(kinds.iter().filter(|k| **k == "z_rate").count(), 1);
    // The estimate counts its 48 X moves and 13 Z moves with their rests: minutes.
    let t = imurig_capture::plan::step_times_s(&steps, &r)[1];
    assert!(t > 48.0 * 6.0 + 13.0 * (6.0 + 7.2), "{t}");
    let text = render_plan(&plan, &r).unwrap();
    assert!(text.contains("z_rate"), "{text}");
    // Fields default one by one; bad values and moves beyond the rig are refused.
    let text = std::fs::read_to_string(&path).unwrap();
    let short = "name = \"z\"\n[z_rate]\nx_moves = 12\n[[poses]]\nname = \"Z+\"\nup = \"+z\"\n";
    let p = Plan::from_toml_str(short, "z.toml").unwrap();
    let z = p.z_rate.unwrap();
    assert_eq!((z.x_moves, z.z_moves, z.z_turns), (12, 12, 4));
    for (from, to, want) in [
        ("x_moves = 48", "x_moves = 1", "z_rate.x_moves"),
        ("z_turns = 4", "z_turns = 0", "z_rate.z_turns"),
        ("rest_s = 3.0", "rest_s = -1.0", "z_rate.rest_s"),
        (
            "z_rate_dps = 200.0",
            "z_rate_dps = 0.0",
            "z_rate.z_rate_dps",
        ),
        ("align = true", "align = true\nturns = 3", "turns"),
    ] {
        let e = Plan::from_toml_str(&text.replace(from, to), "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{want} in {e}");
    }
    for (from, to) in [
        ("x_span_deg = 60.0", "x_span_deg = 80.0"),
        ("z_rate_dps = 200.0", "z_rate_dps = 5000.0"),
    ] {
        let p = Plan::from_toml_str(&text.replace(from, to), "far.toml").unwrap();
        assert!(expand(&p, &r).is_err(), "{to}");
    }
}
