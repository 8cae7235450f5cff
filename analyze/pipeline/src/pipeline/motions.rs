//! Second read of each session for the `gravity-norm` gyroscope fit: the raw gyro samples
//! between consecutive usable static windows of every sensor ([`MotionCollector`]), so
//! memory is bounded by the motions' length, not the session's.

use std::collections::BTreeMap;

use imurig_schemas::topics::TopicKind;
use rayon::prelude::*;

use crate::pipeline::methods::relabel;
use crate::replay::sensors::DeviceClock;
use crate::replay::{SessionReplay, open_session};
use imurig_core::fit::WindowMean;
use imurig_core::fit::gravity_norm::{GyroMotion, MotionCollector};
use imurig_core::sample::Sample;
use imurig_core::segment::WindowKind;

fn session_motions(s: &SessionReplay) -> Result<BTreeMap<String, Vec<GyroMotion>>, String> {
    let mut per_sensor: BTreeMap<&str, Vec<WindowMean>> = BTreeMap::new();
    for w in s.windows.iter().filter(|w| w.kind() == WindowKind::Static) {
        per_sensor.entry(&w.sensor_id).or_default().push(relabel(w));
    }
    let mut collectors: BTreeMap<String, MotionCollector> = per_sensor
        .into_iter()
        .map(|(id, ws)| (id.to_owned(), MotionCollector::new(&ws)))
        .collect();
    let mut reader = open_session(&s.path).map_err(|e| e.to_string())?;
    // Device stamps on the session clock: regular where receive times come in bursts.
    let mut clocks: BTreeMap<String, DeviceClock> = BTreeMap::new();
    loop {
        let msg = match reader.next_message() {
            Ok(Some(m)) => m,
            Ok(None) => break,
            Err(e) => return Err(format!("{}: {e}", s.path.display())),
        };
        if let Some(TopicKind::Imu(id)) = msg.kind()
            && let Some(c) = collectors.get_mut(id)
        {
            let x = msg
                .imu_sample()
                .map_err(|e| format!("{}: {e}", s.path.display()))?;
            let clock = clocks.entry(id.to_owned()).or_default();
            let t = clock.time(x.stamp_ns(), msg.log_time_ns as i64);
            c.push(&Sample::new(t, x.accel_mps2, x.gyro_radps));
        }
    }
    Ok(collectors
        .into_iter()
        .map(|(id, c)| (id, c.finish()))
        .collect())
}

/// Motions of every sensor over all sessions (sessions in parallel, then in session order),
/// and a note per session that could not be re-read.
pub fn collect_motions(
    sessions: &[SessionReplay],
) -> (BTreeMap<String, Vec<GyroMotion>>, Vec<String>) {
    let per: Vec<_> = sessions.par_iter().map(session_motions).collect();
    let mut out: BTreeMap<String, Vec<GyroMotion>> = BTreeMap::new();
    let mut notes = Vec::new();
    for r in per {
        match r {
            Ok(m) => {
                for (id, v) in m {
                    out.entry(id).or_default().extend(v);
                }
            }
            Err(e) => notes.push(format!("motions not collected: {e}")),
        }
    }
    (out, notes)
}
