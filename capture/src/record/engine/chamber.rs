//! The chamber step: set the temperature chamber, then wait until every IMU's temperature
//! has settled (the plan's `[temperature]`, the rig's `[chamber]`).
//!
//! Settled, per IMU that reports a temperature: its readings (one a second) since the set
//! point was commanded cover the last `stable_s`, span at most `band_c` there, and their
//! mean lies within `near_c` of the set point (an IMU runs warmer than the air by its
//! self-heating; the nearness test keeps a chamber that was never set from passing as
//! settled at the old temperature). IMUs without a temperature stream are not waited for;
//! when none has reported one a few seconds after the command, the step fails: nothing
//! could tell when the set point is reached. A step that does not settle within
//! `timeout_s` fails with a timeout. Either failure goes through the recorder's safe stop.

use std::process::{Command, Stdio};

use imurig_schemas::EventKind;

use super::{Engine, ns};
use crate::config::{ChamberConfig, RigConfig};
use crate::error::{Error, Result};
use crate::plan::Step;
use crate::record::RigSource;
use crate::sim::SimHandle;

/// Who sets the chamber.
pub enum ChamberControl {
    /// The simulator's chamber (`record --sim`).
    Sim(SimHandle),
    /// A person, asked on the log.
    Operator,
    /// A program from the rig file.
    Command(ChamberConfig),
}

/// How long after the command an IMU must have reported a temperature, s.
const FIRST_READING_S: f64 = 10.0;

impl ChamberControl {
    /// The chamber control for `steps` on `rig` from `source`: `None` when no step sets the
    /// chamber; an error when one does and the rig file says nothing of a chamber (hardware).
    pub fn for_steps(rig: &RigConfig, source: &RigSource, steps: &[Step]) -> Result<Option<Self>> {
        if !steps.iter().any(|s| matches!(s, Step::Chamber { .. })) {
            return Ok(None);
        }
        Ok(Some(match (source, &rig.chamber) {
            (RigSource::Sim { handle, .. }, _) => Self::Sim(handle.clone()),
            (RigSource::Hardware, Some(ChamberConfig::Operator)) => Self::Operator,
            (RigSource::Hardware, Some(c @ ChamberConfig::Command { .. })) => {
                Self::Command(c.clone())
            }
            (RigSource::Hardware, None) => {
                return Err(Error::Chamber {
                    set_c: None,
                    message: format!(
                        "the plan steps a temperature chamber but rig {} has no [chamber] section (control = \"operator\" or \"command\")",
                        rig.name
                    ),
                });
            }
        }))
    }

    /// Set the chamber to `set_c`; what was done, for the session's note.
    fn set(&self, e: &mut Engine<'_>, set_c: f64) -> Result<String> {
        match self {
            Self::Sim(h) => {
                h.lock()?.set_chamber(set_c);
                Ok("simulated chamber commanded".into())
            }
            Self::Operator => {
                tracing::warn!(
                    "set the temperature chamber to {set_c} deg C now; the recorder waits for the IMUs to settle"
                );
                Ok("operator asked on the log".into())
            }
            Self::Command(c) => run_command(e, c, set_c),
        }
    }
}

/// Run the rig file's chamber program for `set_c` while the engine keeps logging the
/// streams and obeying stop requests; a stop or a timeout kills the program.
fn run_command(e: &mut Engine<'_>, c: &ChamberConfig, set_c: f64) -> Result<String> {
    let (Some(argv), ChamberConfig::Command { timeout_s, .. }) = (c.argv(set_c), c) else {
        return Ok(String::new());
    };
    let shown = argv.join(" ");
    let mut child = Command::new(&argv[0])
        .args(&argv[1..])
        .stdin(Stdio::null())
        .spawn()
        .map_err(|err| Error::Io {
            context: format!("chamber: starting `{shown}`"),
            source: err,
        })?;
    let mut status = None;
    let waited = e.wait_until(&format!("chamber program `{shown}`"), *timeout_s, |_| {
        if status.is_none()
            && let Ok(Some(st)) = child.try_wait()
        {
            status = Some(st);
        }
        status.is_some()
    });
    if status.is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    match (waited, status) {
        (Ok(()), Some(st)) if st.success() => Ok(format!("`{shown}` succeeded")),
        (Ok(()), Some(st)) => Err(Error::Chamber {
            set_c: Some(set_c),
            message: format!("`{shown}` failed ({st})"),
        }),
        (Err(Error::Timeout { .. }), _) | (Ok(()), None) => Err(Error::Chamber {
            set_c: Some(set_c),
            message: format!("`{shown}` did not finish within {timeout_s} s (killed)"),
        }),
        (Err(other), _) => Err(other),
    }
}

/// Per IMU: `Some(mean)` when its readings since `since_ns` satisfy the settling test at
/// `now_ns`, `None` when not (yet); IMUs without readings are left out.
fn settled(
    e: &Engine<'_>,
    since_ns: u64,
    now_ns: u64,
    step: (f64, f64, f64, f64),
) -> Vec<(String, Option<f64>)> {
    let (set_c, band_c, stable_s, near_c) = step;
    let from = now_ns.saturating_sub(ns(stable_s));
    e.streams
        .imus
        .iter()
        .filter_map(|s| {
            // the readings are in time order: find the first since the command and the
            // window by bisection instead of scanning the hour of history on every tick
            let temps = &s.temperatures;
            let first = temps.partition_point(|&(t, _)| t < since_ns);
            let &(t_first, _) = temps.get(first)?;
            let covered = since_ns <= from && t_first <= from + ns(2.0);
            let start = first.max(temps.partition_point(|&(t, _)| t < from));
            let window: Vec<f64> = temps.range(start..).map(|&(_, c)| c).collect();
            let (lo, hi) = window
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &c| {
                    (l.min(c), h.max(c))
                });
            let mean = window.iter().sum::<f64>() / window.len().max(1) as f64;
            let ok = covered
                && !window.is_empty()
                && hi - lo <= band_c
                && (mean - set_c).abs() <= near_c;
            Some((s.id.clone(), ok.then_some(mean)))
        })
        .collect()
}

/// Run one chamber step.
pub(super) fn run(e: &mut Engine<'_>, step: (f64, f64, f64, f64), timeout_s: f64) -> Result<()> {
    let set_c = step.0;
    let Some(control) = e.chamber.take() else {
        return Err(Error::Chamber {
            set_c: Some(set_c),
            message: "no chamber control was opened for this run".into(),
        });
    };
    let done = control.set(e, set_c);
    e.chamber = Some(control);
    let how = done?;
    let since = e.now();
    e.event(EventKind::Note, |ev| {
        ev.message = format!("chamber: set point {set_c} deg C ({how})");
    })?;
    let no_reading = || Error::Chamber {
        set_c: Some(set_c),
        message: format!(
            "no IMU reported a temperature within {FIRST_READING_S} s: nothing tells when the set point is reached"
        ),
    };
    let what = format!("chamber: IMUs settling at {set_c} deg C");
    e.wait_until(&what, FIRST_READING_S, |s| {
        s.streams
            .imus
            .iter()
            .any(|i| i.temperatures.back().is_some_and(|&(t, _)| t >= since))
    })
    .map_err(|err| match err {
        Error::Timeout { .. } => no_reading(),
        other => other,
    })?;
    e.wait_until(&what, timeout_s, |s| {
        settled(s, since, s.now(), step).iter().all(|(_, m)| m.is_some())
    })
    .map_err(|err| match err {
        Error::Timeout { .. } => Error::Chamber {
            set_c: Some(set_c),
            message: format!(
                "the IMUs did not settle within {timeout_s} s ({} deg C over {} s, within {} deg C of the set point)",
                step.1, step.2, step.3
            ),
        },
        other => other,
    })?;
    let now = e.now();
    let means: Vec<String> = settled(e, since, now, step)
        .into_iter()
        .filter_map(|(id, m)| m.map(|m| format!("{id} {m:.2} C")))
        .collect();
    let note = format!(
        "chamber: settled at set point {set_c} deg C after {:.0} s ({})",
        (now - since) as f64 * 1e-9,
        means.join(", ")
    );
    let msg = note.clone();
    e.event(EventKind::Note, |ev| ev.message = msg)?;
    e.notes.push(note);
    Ok(())
}
