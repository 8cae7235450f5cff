//! The noise inputs of the `rig` fit: the reader of `imurig.noise/1` files (`--noise FILE`,
//! the `noise` command's output; the format is in `docs/NOISE.md`), the choice between that
//! file and the datasheet values the sessions carry (`imurig.imu.<id>` keys `accel_noise`,
//! `gyro_noise`, written by the recorder from the rig file or the preset), and each window's
//! context (recording, time since the sensor's first sample, pose, LSB).
//!
//! **Which source.** For each fit (sensor, instrument, range): the noise file's entry when a
//! file is given and has one, else the sessions' datasheet values, else none (white noise,
//! quantization and geometry only). A parameter the file leaves `null` (not resolved by the
//! recorded taus) falls back to the datasheet value when there is one, else 0. Pooled
//! sessions that state different datasheet values use the largest of each (conservative).
//! Every calibration names the source it used (`noise_source`).

use crate::pipeline::{FitKey, InstrumentKey};
use crate::replay::{ReplayedWindow, SessionReplay};
use imurig_core::fit::window_noise::{BiasDrift, WindowContext};
use imurig_schemas::NoiseTerms;
use imurig_schemas::units::{DEG_TO_RAD, STANDARD_GRAVITY_MPS2};

pub use crate::noise_file::NoiseFile;

/// The slow-bias terms of one entry per axis; `None` where the file says `null`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct EntryTerms {
    n: [Option<f64>; 3],
    b: [Option<f64>; 3],
    k: [Option<f64>; 3],
    tau_s: Option<f64>,
}

/// The file's terms for the fit `key` (its sensor, instrument and range), if it has them.
fn entry_terms(file: &NoiseFile, key: &FitKey) -> Option<EntryTerms> {
    let instrument = match key.instrument {
        InstrumentKey::Accelerometer => "accel",
        InstrumentKey::Gyroscope => "gyro",
    };
    let range = crate::export::range_value(&key.range)?;
    let e = file.entry_at(&key.sensor_id, instrument, range)?;
    let axis = |a: &str| e.axes.get(a).copied().unwrap_or_default();
    let axes = [axis("x"), axis("y"), axis("z")];
    Some(EntryTerms {
        n: axes.map(|a| a.n.map(|p| p.value)),
        b: axes.map(|a| a.b.map(|p| p.value)),
        k: axes.map(|a| a.k.map(|p| p.value)),
        tau_s: axes
            .iter()
            .filter_map(|a| a.tau_c_s)
            .filter(|t| t.is_finite() && *t > 0.0)
            .reduce(f64::max),
    })
}

/// The largest datasheet terms the pooled sessions state for `sensor` and `instrument`.
fn datasheet(
    sessions: &[&SessionReplay],
    sensor: &str,
    instrument: InstrumentKey,
) -> Option<NoiseTerms> {
    sessions
        .iter()
        .filter_map(|s| s.imu_noise.get(sensor))
        .filter_map(|n| match instrument {
            InstrumentKey::Accelerometer => n.accel,
            InstrumentKey::Gyroscope => n.gyro,
        })
        .reduce(|a, b| NoiseTerms {
            n: a.n.max(b.n),
            b: a.b.max(b.b),
            k: a.k.max(b.k),
            tau_s: match (a.tau_s, b.tau_s) {
                (Some(x), Some(y)) => Some(x.max(y)),
                _ => None,
            },
        })
}

/// The bias drift of one fit and a sentence naming where it came from.
pub fn bias_drift(
    key: &FitKey,
    sessions: &[&SessionReplay],
    file: Option<&NoiseFile>,
) -> (BiasDrift, String) {
    let sheet = datasheet(sessions, &key.sensor_id, key.instrument);
    let entry = file.and_then(|f| entry_terms(f, key).map(|e| (f, e)));
    if let Some((f, e)) = entry {
        let fill = |v: [Option<f64>; 3], d: Option<f64>| v.map(|x| x.or(d).unwrap_or(0.0));
        let drift = BiasDrift {
            random_walk: fill(e.k, sheet.map(|s| s.k)),
            instability: fill(e.b, sheet.map(|s| s.b)),
            tau_s: e.tau_s.or(sheet.and_then(|s| s.tau_s)),
        };
        let what = f.source().unwrap_or("unstated source");
        return (drift, format!("noise file {} ({what})", f.path.display()));
    }
    match sheet {
        Some(t) => (
            BiasDrift {
                random_walk: [t.k; 3],
                instability: [t.b; 3],
                tau_s: t.tau_s,
            },
            format!("datasheet (session record imurig.imu.{})", key.sensor_id),
        ),
        None => (
            BiasDrift::default(),
            "none (no noise file entry, no datasheet values: white noise, quantization and \
             geometry only)"
                .to_owned(),
        ),
    }
}

/// The white noise `N` (two-sided, SI/sqrt(Hz)) per axis of one fit from the same source as
/// [`bias_drift`]: the noise file's entry, an axis it leaves `null` from the datasheet; 0
/// where neither states it. The quantization floor takes `N^2` times the sample rate as the
/// dither of a window whose samples cannot tell it (`window_noise::dither_variance`).
pub fn white_density(
    key: &FitKey,
    sessions: &[&SessionReplay],
    file: Option<&NoiseFile>,
) -> [f64; 3] {
    let sheet = datasheet(sessions, &key.sensor_id, key.instrument).map(|s| s.n);
    match file.and_then(|f| entry_terms(f, key)) {
        Some(e) => e.n.map(|x| x.or(sheet).unwrap_or(0.0)),
        None => [sheet.unwrap_or(0.0); 3],
    }
}

/// One LSB in SI of `instrument` at the window's range, from the session's ADC bits
/// (`range / 2^(bits - 1)`); 0 when unknown.
fn lsb_si(w: &ReplayedWindow, session: &SessionReplay, instrument: InstrumentKey) -> f64 {
    let Some(rec) = session.imus.get(&w.sensor_id) else {
        return 0.0;
    };
    if !(2..=32).contains(&rec.adc_bits) {
        return 0.0;
    }
    let half = f64::from(1u32 << (rec.adc_bits - 1));
    match instrument {
        InstrumentKey::Accelerometer => f64::from(w.accel_range_g) * STANDARD_GRAVITY_MPS2 / half,
        InstrumentKey::Gyroscope => f64::from(w.gyro_range_dps) * DEG_TO_RAD / half,
    }
}

/// A pose's identity across windows and runs: its commanded joint angles rounded to
/// 0.001 deg, hashed (FNV-1a). Windows at the same commanded pose share its pointing error,
/// in one run and across runs (the geometry errors that make it repeat).
pub fn pose_id(target_angles_rad: &[f64]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for a in target_angles_rad {
        let mdeg = (a.to_degrees() * 1e3).round() as i64;
        for byte in mdeg.to_le_bytes() {
            h ^= u32::from(byte);
            h = h.wrapping_mul(0x0100_0193);
        }
    }
    h
}

/// The context of window `w` of the fit: recording index among the pooled `sessions`, time
/// since the sensor's first sample in its session, pose ([`pose_id`] of its commanded
/// angles), LSB and sample variance (already set by the observation).
pub fn window_context(
    w: &ReplayedWindow,
    instrument: InstrumentKey,
    sessions: &[&SessionReplay],
    mut ctx: WindowContext,
) -> WindowContext {
    let Some((index, session)) = sessions
        .iter()
        .enumerate()
        .find(|(_, s)| s.session_id == w.session)
    else {
        return ctx;
    };
    let first = session
        .sensors
        .get(&w.sensor_id)
        .and_then(|t| t.span_ns)
        .map(|(a, _)| a)
        .or(session.log_span_ns.map(|(a, _)| a));
    let (a, b) = w.mean.span_ns;
    let mid = a / 2 + b / 2;
    ctx.recording = index as u32;
    ctx.time_s = first.map_or(0.0, |f| (mid - f) as f64 * 1e-9).max(0.0);
    ctx.pose = w.pose.as_ref().map(|p| pose_id(&p.target_angles_rad));
    ctx.lsb = lsb_si(w, session, instrument);
    ctx
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;

    #[test]
    fn reads_the_documented_layout_and_ignores_unknown_keys() {
        let text = r#"{
          "format": "imurig.noise/1", "density_convention": "two-sided",
          "units": {"accel": "m/s^2", "gyro": "rad/s"}, "source": "allan",
          "future_key": [1, 2],
          "entries": [
            {"sensor": "exls3-a", "instrument": "gyro", "range": 250.0,
             "sample_rate_hz": 1000.0, "duration_s": 7200.0,
             "axes": {
               "x": {"N": {"value": 1.2e-4, "std": 2e-6}, "B": {"value": 3e-5, "std": 4e-6},
                     "K": {"value": 1e-6, "std": 3e-7}, "R": null, "Q": null,
                     "tau_c_s": 80.0},
               "y": {"N": null, "B": null, "K": {"value": 2e-6, "std": 1e-7}},
               "z": {"B": {"value": 1e-5, "std": 1e-6}, "K": null, "extra": 1}
             }}
          ]}"#;
        let f = NoiseFile::parse(text, Path::new("n.json")).unwrap();
        assert_eq!(f.source(), Some("allan"));
        let key = FitKey {
            sensor_id: "exls3-a".into(),
            instrument: InstrumentKey::Gyroscope,
            range: "250dps".into(),
        };
        let (d, src) = bias_drift(&key, &[], Some(&f));
        let near = |a: [f64; 3], b: [f64; 3]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-18);
        assert!(near(d.instability, [3e-5, 0.0, 1e-5]), "{d:?}");
        assert!(near(d.random_walk, [1e-6, 2e-6, 0.0]), "{d:?}");
        assert!(d.tau_s.is_some_and(|t| (t - 80.0).abs() < 1e-12));
        assert!(src.contains("n.json") && src.contains("allan"), "{src}");
        let other = FitKey {
            range: "500dps".into(),
            ..key
        };
        let (d, src) = bias_drift(&other, &[], Some(&f));
        assert!(d.is_zero() && src.starts_with("none"), "{src}");
    }
}
