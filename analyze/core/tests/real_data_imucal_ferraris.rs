//! Real data: imucal's annotated Ferraris session (MaD-Lab Erlangen, MIT license), raw counts at
//! 204.8 Hz, segmented by its `part` column. Our `ferraris` fit must reproduce imucal's
//! published result (`reference/annotated_session_expected_cal.json`) after converting
//! conventions.
//!
//! imucal: `acc_cal = R_a^-1 K_a^-1 (acc - b_a)`, so our `S_acc = K_a R_a` (counts per m/s^2)
//! and `b_acc = b_a`; it uses g = 9.81. Gyro: `gyr_cal = R_g^-1 K_g^-1 (gyr - K_ga acc_cal - b_g)`
//! and a turn of `expected_angle` (default -360 deg), so with the same signed turn our
//! `S_gyr = K_g R_g * 180/pi` (from-units per rad/s), up to the g-sensitivity `K_ga` we do not
//! model. Session A (`example_ferraris_session.csv`, m/s^2 and deg/s, 102.4 Hz, sections from
//! the list) is compared with the imucal 2.6.0 result made by the dataset curator.

// Test helpers outside #[test] functions panic on bad fixtures, which is what a test wants.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use imurig_core::fit::ferraris::{FerrarisOptions, RotationIntegral, fit_ferraris};
use imurig_core::fit::{CalibrationMeta, Instrument, WindowMean};
use imurig_core::{Sample, Window, WindowKind, WindowStats};
use nalgebra::{Matrix3, Vector3};

fn dataset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join("datasets")
        .join(rel)
}

fn m3(v: &serde_json::Value) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[i][j].as_f64().unwrap())
}

fn v3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].as_f64().unwrap())
}

struct Session {
    windows: Vec<WindowMean>,
    turns: Vec<RotationIntegral>,
    /// Raw accelerometer samples of each turn (for the `K_ga` term of the comparison).
    turn_accel: BTreeMap<String, Vec<Vector3<f64>>>,
    hz: f64,
}

/// Accumulates labelled samples into face windows and turn integrals.
fn build(labelled: impl Iterator<Item = (String, Sample)>, hz: f64) -> Session {
    let mut stats: BTreeMap<String, (WindowStats, i64, i64)> = BTreeMap::new();
    let mut turns: BTreeMap<String, RotationIntegral> = BTreeMap::new();
    let mut turn_accel: BTreeMap<String, Vec<Vector3<f64>>> = BTreeMap::new();
    for (part, s) in labelled {
        if part.ends_with("_rot") {
            turns
                .entry(part.clone())
                .or_insert_with(|| RotationIntegral::new(&part))
                .push(s.t_ns, s.gyro);
            turn_accel
                .entry(part)
                .or_default()
                .push(Vector3::from(s.accel));
        } else {
            let e = stats
                .entry(part)
                .or_insert((WindowStats::default(), s.t_ns, s.t_ns));
            e.0.push(&s, false);
            e.1 = e.1.min(s.t_ns);
            e.2 = e.2.max(s.t_ns);
        }
    }
    let windows = stats
        .iter()
        .map(|(label, (st, a, b))| {
            WindowMean::new(&Window::new(WindowKind::Static, *a, *b, label), st)
        })
        .collect();
    Session {
        windows,
        turns: turns.into_values().collect(),
        turn_accel,
        hz,
    }
}

/// Session B: raw counts at 204.8 Hz, labelled by the `part` column.
fn load_annotated() -> Session {
    let hz = 204.8;
    let mut rdr = csv::Reader::from_path(dataset("imucal_ferraris/annotated_session.csv")).unwrap();
    let rows: Vec<(String, Sample)> = rdr
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| -> f64 { rec[i].parse().unwrap() };
            let t_ns = (f(1) * 1e9 / hz).round() as i64;
            (
                rec[0].to_owned(),
                Sample::new(t_ns, [f(2), f(3), f(4)], [f(5), f(6), f(7)]),
            )
        })
        .collect();
    build(rows.into_iter(), hz)
}

/// Session A: m/s^2 and deg/s at 102.4 Hz, sections from the list (Python slices: end exclusive).
fn load_example() -> Session {
    let hz = 102.4;
    let list: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dataset(
            "imucal_ferraris/example_ferraris_session_list.json",
        ))
        .unwrap(),
    )
    .unwrap();
    let mut rdr =
        csv::Reader::from_path(dataset("imucal_ferraris/example_ferraris_session.csv")).unwrap();
    let rows: Vec<Sample> = rdr
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            let f = |i: usize| -> f64 { rec[i].parse().unwrap() };
            Sample::new(
                (f(0) * 1e9 / hz).round() as i64,
                [f(4), f(5), f(6)],
                [f(1), f(2), f(3)],
            )
        })
        .collect();
    let mut labelled = Vec::new();
    for (label, range) in list.as_object().unwrap() {
        let (a, b) = (
            range["start"].as_u64().unwrap() as usize,
            range["end"].as_u64().unwrap() as usize,
        );
        labelled.extend(rows[a..b].iter().map(|s| (label.clone(), *s)));
    }
    labelled.sort_by_key(|(_, s)| s.t_ns);
    build(labelled.into_iter(), hz)
}

/// Fits `session` and compares with imucal's result `reference_rel`; `turn` is the signed
/// number of turns (imucal's `expected_angle` / 360).
fn compare_with_imucal(s: &Session, reference_rel: &str, turn: f64) {
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dataset(reference_rel)).unwrap()).unwrap();
    let opts = FerrarisOptions {
        gravity_mps2: 9.81,
        turns: [turn; 3],
    };
    let am = CalibrationMeta::new("imucal", Instrument::Accelerometer, "16g");
    let gm = CalibrationMeta::new("imucal", Instrument::Gyroscope, "2000dps");
    let fit = fit_ferraris(&am, &gm, &s.windows, &s.turns, &opts).unwrap();

    // Accelerometer: the same formulas, so agreement is to rounding.
    let (k_a, r_a, b_a) = (
        m3(&reference["K_a"]),
        m3(&reference["R_a"]),
        v3(&reference["b_a"]),
    );
    let s_acc_ref = k_a * r_a;
    let s_acc = fit.accel.s_matrix();
    let rel = (s_acc - s_acc_ref).abs().max() / s_acc_ref.abs().max();
    let db = (fit.accel.b_vector() - b_a).abs().max() / b_a.abs().max();
    println!("accel: S rel diff {rel:.2e}, b rel diff {db:.2e}");
    assert!(
        rel < 1e-9,
        "accel S differs from imucal by {rel:e} relative"
    );
    assert!(db < 1e-9, "accel b differs from imucal by {db:e} relative");

    // Gyroscope bias: pooled mean of the six faces in both.
    let b_g = v3(&reference["b_g"]);
    let dbg = (fit.gyro.b_vector() - b_g).abs().max() / b_g.abs().max();
    println!("gyro: b rel diff {dbg:.2e}");
    assert!(dbg < 1e-9);

    // Gyroscope S. imucal: K_g R_g = W' / (360 turn) with W' = integral(gyr - K_ga acc_cal - b_g)
    // in from-units x s; ours: S = W / (2 pi turn) per rad/s. So the imucal value in our units
    // is K_g R_g * 180 / pi, and ours - imucal = K_ga integral(acc_cal) / (2 pi turn): the
    // g-sensitivity we do not model, computed here from the published K_ga and accelerometer
    // calibration. That term is the tolerance for the direct comparison.
    let (k_g, r_g, k_ga) = (
        m3(&reference["K_g"]),
        m3(&reference["R_g"]),
        m3(&reference["K_ga"]),
    );
    let s_gyr_ref = k_g * r_g * (180.0 / std::f64::consts::PI);
    let acc_cal = (k_a * r_a).try_inverse().unwrap();
    let mut kga_term = Matrix3::zeros();
    for (j, label) in ["x_rot", "y_rot", "z_rot"].iter().enumerate() {
        let integral: Vector3<f64> = s.turn_accel[*label]
            .iter()
            .map(|a| acc_cal * (a - b_a))
            .sum::<Vector3<f64>>()
            / s.hz;
        kga_term.set_column(j, &(k_ga * integral / (2.0 * std::f64::consts::PI * turn)));
    }
    let s_gyr = fit.gyro.s_matrix();
    let diff = s_gyr - s_gyr_ref;
    let scale = s_gyr_ref.abs().max();
    println!("gyro S = {s_gyr:.4}");
    println!("gyro S - imucal = {diff:.4}");
    println!("K_ga term        = {kga_term:.4}");
    for i in 0..3 {
        for j in 0..3 {
            let bound = kga_term[(i, j)].abs() + 1e-4 * scale;
            assert!(
                diff[(i, j)].abs() <= bound,
                "gyro S[{i}][{j}]: diff {} > bound {bound}",
                diff[(i, j)]
            );
        }
    }
    // With the K_ga term removed, the rest is our trapezoid versus imucal's rectangle sum
    // (endpoint terms (w_0 + w_N - 2 b) / (2 fs)); the turns start and end near rest, so it is
    // below 1e-4 relative.
    let rest = (diff - kga_term).abs().max() / scale;
    println!(
        "gyro S rel diff: raw {:.2e}, after the K_ga term {rest:.2e}",
        diff.abs().max() / scale
    );
    assert!(rest < 1e-4, "{rest}");
}

#[test]
fn ferraris_reproduces_imucal_published_calibration() {
    // The turns in this session are positive (SOURCE.md), but imucal's test used its default
    // expected angle of -360 deg, hence its R_g close to -I. Fitting with turn = -1 reproduces
    // imucal's numbers; the physical calibration (turn = +1) is the same S with the sign flipped.
    let s = load_annotated();
    compare_with_imucal(
        &s,
        "imucal_ferraris/reference/annotated_session_expected_cal.json",
        -1.0,
    );
    let physical = fit_ferraris(
        &CalibrationMeta::new("imucal", Instrument::Accelerometer, "16g"),
        &CalibrationMeta::new("imucal", Instrument::Gyroscope, "2000dps"),
        &s.windows,
        &s.turns,
        &FerrarisOptions {
            gravity_mps2: 9.81,
            turns: [1.0; 3],
        },
    )
    .unwrap();
    let d = physical.gyro.s_matrix().diagonal();
    // 16.4 LSB per deg/s nominal = 940 LSB per rad/s; positive diagonal with +1 turn.
    assert!(d.iter().all(|&x| (900.0..1000.0).contains(&x)), "{d}");
}

#[test]
fn ferraris_reproduces_imucal_2_6_0_on_the_example_session() {
    // Session A turns are negative (imucal's expected direction): turn = -1 in both.
    let s = load_example();
    compare_with_imucal(
        &s,
        "imucal_ferraris/reference/example_ferraris_session_cal_imucal2.6.0.json",
        -1.0,
    );
}

#[test]
fn ferraris_infers_the_turn_directions_of_both_sessions() {
    // Positive turns in the annotated session, negative in example session A: inferred from
    // the data, both give a positive gyro diagonal.
    use imurig_core::fit::ferraris::infer_turn_directions;
    for (s, want) in [(load_annotated(), 1.0), (load_example(), -1.0)] {
        let turns = infer_turn_directions(&s.windows, &s.turns, 1.0).unwrap();
        assert!(turns.iter().all(|t| (t - want).abs() < 1e-12), "{turns:?}");
        let fit = fit_ferraris(
            &CalibrationMeta::new("imucal", Instrument::Accelerometer, "16g"),
            &CalibrationMeta::new("imucal", Instrument::Gyroscope, "2000dps"),
            &s.windows,
            &s.turns,
            &FerrarisOptions {
                gravity_mps2: 9.81,
                turns,
            },
        )
        .unwrap();
        // a positive diagonal of one scale (LSB per rad/s in the annotated session, deg/s per
        // rad/s = 57.3 in example session A)
        let d = fit.gyro.s_matrix().diagonal();
        assert!(d.min() > 0.0 && d.max() / d.min() < 1.1, "{d}");
    }
}
