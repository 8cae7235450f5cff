//! Temperature points from the windows of a session: each window's temperature from its
//! sensor's `/imu/<id>/temperature` topic, and the windows of one sensor grouped into
//! points of nearly equal temperature.
//!
//! **Window temperature.** The mean of the sensor's temperature messages whose log time lies
//! in the window's span (the clock of the window markers). A window shorter than the
//! temperature period (the recorder writes temperature once a second) takes the message
//! nearest to its middle, when that is within [`NEAREST_LIMIT_NS`]; otherwise it has no
//! temperature and stays out of the thermal model.
//!
//! **Grouping.** A sensor's windows sorted by temperature are cut into groups no wider than
//! `step_c`: a group starts at the coldest window not yet taken and holds every window up to
//! `step_c` warmer. A session at one steady temperature is one group; a session that steps a
//! chamber through set points gives one group per set point; windows recorded while the
//! temperature ramps form small groups of their own, which a fit usually refuses (too few
//! poses) and the caller reports. A slow drift is cut into bins of width `step_c`, each of
//! which must hold enough poses for a fit on its own.
//!
//! Memory is bounded by the number of windows: the temperature messages are streamed.

use std::collections::BTreeMap;
use std::path::Path;

use imurig_schemas::messages::Temperature;
use imurig_schemas::topics::TopicKind;

use crate::error::Result;
use crate::replay::{ReplayedWindow, open_session};

/// How far the nearest temperature message may be from a short window's middle, ns.
pub const NEAREST_LIMIT_NS: i64 = 5_000_000_000;

#[derive(Debug, Clone, Copy, Default)]
struct WindowAcc {
    sum: f64,
    n: u64,
    /// (distance to the middle, temperature) of the nearest message.
    nearest: Option<(i64, f64)>,
}

impl WindowAcc {
    fn temperature(&self) -> Option<f64> {
        if self.n > 0 {
            return Some(self.sum / self.n as f64);
        }
        self.nearest
            .filter(|(d, _)| *d <= NEAREST_LIMIT_NS)
            .map(|(_, t)| t)
    }
}

/// The temperature of each of `windows` (replayed from `path`), deg C, in their order; `None`
/// for a window whose sensor has no temperature topic or no message near it.
pub fn window_temperatures(path: &Path, windows: &[ReplayedWindow]) -> Result<Vec<Option<f64>>> {
    // per sensor: the indices of its windows sorted by start
    let mut by_sensor: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, w) in windows.iter().enumerate() {
        by_sensor.entry(w.sensor_id.as_str()).or_default().push(i);
    }
    for idx in by_sensor.values_mut() {
        idx.sort_by_key(|&i| windows[i].mean.span_ns);
    }
    let mut acc = vec![WindowAcc::default(); windows.len()];
    let mut reader = open_session(path)?;
    while let Some(msg) = reader.next_message()? {
        let Some(TopicKind::ImuTemperature(id)) = msg.kind() else {
            continue;
        };
        let Some(idx) = by_sensor.get(id) else {
            continue;
        };
        let t: Temperature = msg.decode()?;
        if !t.temperature.is_finite() {
            continue;
        }
        let at = i64::try_from(msg.log_time_ns).unwrap_or(i64::MAX);
        // the windows starting at or before `at`; the last of them may hold it, and the
        // neighbours on both sides may have it as their nearest message
        let k = idx.partition_point(|&i| windows[i].mean.span_ns.0 <= at);
        for &i in &idx[k.saturating_sub(2)..(k + 1).min(idx.len())] {
            let (start, end) = windows[i].mean.span_ns;
            let a = &mut acc[i];
            if (start..=end).contains(&at) {
                a.sum += t.temperature;
                a.n += 1;
            }
            let d = (at - start / 2 - end / 2).abs();
            if a.nearest.is_none_or(|(best, _)| d < best) {
                a.nearest = Some((d, t.temperature));
            }
        }
    }
    Ok(acc.iter().map(WindowAcc::temperature).collect())
}

/// One group of windows at nearly one temperature.
#[derive(Debug, Clone, PartialEq)]
pub struct TemperatureGroup {
    /// Indices into the windows given to [`group_by_temperature`].
    pub windows: Vec<usize>,
    /// Mean temperature of the windows, deg C.
    pub temperature_c: f64,
    /// Coldest and warmest window, deg C.
    pub span_c: (f64, f64),
}

/// Groups windows `(index, temperature)` into groups at most `step_c` wide (see the module
/// docs), coldest first, each with the mean of its windows' temperatures.
pub fn group_by_temperature(mut items: Vec<(usize, f64)>, step_c: f64) -> Vec<TemperatureGroup> {
    items.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let mut groups: Vec<(TemperatureGroup, f64)> = Vec::new();
    for (i, t) in items {
        match groups.last_mut() {
            Some((g, sum)) if t - g.span_c.0 <= step_c => {
                g.windows.push(i);
                g.span_c.1 = t;
                *sum += t;
            }
            _ => groups.push((
                TemperatureGroup {
                    windows: vec![i],
                    temperature_c: 0.0,
                    span_c: (t, t),
                },
                t,
            )),
        }
    }
    groups
        .into_iter()
        .map(|(mut g, sum)| {
            g.temperature_c = sum / g.windows.len() as f64;
            g.windows.sort_unstable();
            g
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chamber_steps_give_one_group_each_and_a_ramp_its_own() {
        let items = vec![
            (0, 5.01),
            (1, 4.98),
            (2, 20.0),
            (3, 12.5), // recorded during the ramp
            (4, 20.3),
            (5, 5.2),
        ];
        let g = group_by_temperature(items, 2.0);
        let windows: Vec<Vec<usize>> = g.iter().map(|g| g.windows.clone()).collect();
        assert_eq!(windows, vec![vec![0, 1, 5], vec![3], vec![2, 4]]);
        assert!((g[0].temperature_c - (4.98 + 5.01 + 5.2) / 3.0).abs() < 1e-12);
        assert_eq!(g[2].span_c, (20.0, 20.3));
    }

    #[test]
    fn a_drift_is_cut_into_bins_no_wider_than_the_step() {
        let items: Vec<(usize, f64)> = (0..50).map(|i| (i, 20.0 + 0.2 * i as f64)).collect();
        let g = group_by_temperature(items, 2.0);
        assert!(g.iter().all(|g| g.span_c.1 - g.span_c.0 <= 2.0 + 1e-9));
        assert_eq!(g.iter().map(|g| g.windows.len()).sum::<usize>(), 50);
        assert_eq!(g.len(), 5);
    }
}
