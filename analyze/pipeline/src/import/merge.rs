//! One IMU logged to two files: the accelerometer in the main input and the gyroscope in
//! `--gyro-file` (the layout of `imu_tk` and of many loggers that write one file per sensor),
//! merged by time.
//!
//! The gyroscope file is read with the same options as the main file (delimiter, header,
//! time unit, gyroscope unit), its own `--gyro-columns`, and streams alongside the main file:
//! for each accelerometer row at time `t` the gyroscope is interpolated linearly between its
//! two samples around `t`. Both files need a time column on the same clock. A main row is
//! left out (counted, and said in the notes) when the gyroscope has no sample on both sides
//! of it within [`MAX_GAP_FACTOR`] times the gyroscope's typical step (before the first,
//! after the last, or in a gap), so a merged sample is never extrapolated.

use std::collections::VecDeque;
use std::path::Path;

use csv::StringRecord;

use super::convert::{Parsed, Timing};
use super::plan::{Plan, plan};
use super::{Column, ImportError, ImportOptions, Location};

/// Largest gap between the two gyroscope samples around an accelerometer row, in units of
/// the gyroscope's median step, across which the merge interpolates.
pub const MAX_GAP_FACTOR: f64 = 3.0;

/// The gyroscope samples seen so far (the last two, enough for interpolation) and the
/// reader of the rest.
pub(super) struct GyroTrack {
    what: String,
    plan: Plan,
    rec: StringRecord,
    row: u64,
    /// At most the two samples bracketing the last query, oldest first.
    near: VecDeque<(i64, [f64; 3])>,
    /// Median step of the first rows, ns.
    step_ns: i64,
    done: bool,
    /// Main rows left out: no gyroscope sample on both sides within the gap limit.
    left_out: u64,
}

fn usage(message: String) -> ImportError {
    ImportError::Usage { message }
}

/// The gyroscope track of `--gyro-file`, if one is given, after checking the main file.
pub(super) fn track_for(
    main: &Plan,
    opts: &ImportOptions,
) -> Result<Option<GyroTrack>, ImportError> {
    let Some(f) = &opts.gyro_file else {
        return Ok(None);
    };
    check_main(main, f)?;
    GyroTrack::open(f, opts.gyro_columns.clone(), opts).map(Some)
}

/// Gives `row` the gyroscope of `track` at its time; false when the row is left out. Without
/// a track the row is kept as it is.
pub(super) fn pair(track: Option<&mut GyroTrack>, row: &mut Parsed) -> Result<bool, ImportError> {
    let Some(t) = track else { return Ok(true) };
    Ok(match t.at(row.stamp_ns)? {
        Some(g) => {
            row.gyro_radps = g;
            true
        }
        None => false,
    })
}

/// Refuses a main file that has gyroscope columns of its own (which one would win?).
fn check_main(main: &Plan, gyro_file: &Path) -> Result<(), ImportError> {
    if main.converter.map.gyro.is_some() {
        return Err(usage(format!(
            "--gyro-file {}: the main file has gyroscope columns of its own; merge one of them",
            gyro_file.display()
        )));
    }
    if !matches!(main.converter.timing, Timing::Column(_)) {
        return Err(usage(
            "--gyro-file: the main file needs a time column to merge by time".to_owned(),
        ));
    }
    Ok(())
}

impl GyroTrack {
    /// Plans the gyroscope file with `opts` and its `columns` (`None`: from its header).
    pub(super) fn open(
        path: &Path,
        columns: Option<Vec<Column>>,
        opts: &ImportOptions,
    ) -> Result<Self, ImportError> {
        let what = path.display().to_string();
        let gopts = ImportOptions {
            columns,
            ..opts.clone()
        };
        let plan = plan(path, &what, &gopts)?;
        let map = &plan.converter.map;
        if map.gyro.is_none() || map.accel.is_some() {
            return Err(ImportError::File {
                path: what,
                message: format!(
                    "expected gyroscope columns and no accelerometer columns (--gyro-columns), got {}",
                    map.names()
                ),
            });
        }
        if !matches!(plan.converter.timing, Timing::Column(_)) {
            return Err(ImportError::File {
                path: what,
                message: "expected a time column (the merge is by time)".to_owned(),
            });
        }
        let mut t = Self {
            what,
            plan,
            rec: StringRecord::new(),
            row: 0,
            near: VecDeque::new(),
            step_ns: 0,
            done: false,
            left_out: 0,
        };
        t.step_ns = t.probe_step()?;
        Ok(t)
    }

    /// Reads the first rows to measure the median step; they stay queued for [`Self::at`].
    fn probe_step(&mut self) -> Result<i64, ImportError> {
        let mut stamps = Vec::new();
        let mut held = VecDeque::new();
        while stamps.len() < 64 {
            let Some(s) = self.read()? else { break };
            stamps.push(s.0);
            held.push_back(s);
        }
        self.near = held;
        let mut steps: Vec<i64> = stamps
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0)
            .collect();
        steps.sort_unstable();
        steps
            .get(steps.len() / 2)
            .copied()
            .ok_or_else(|| ImportError::File {
                path: self.what.clone(),
                message: "expected at least two gyroscope rows with increasing times".to_owned(),
            })
    }

    /// The next converted gyroscope row, `None` at the end.
    fn read(&mut self) -> Result<Option<(i64, [f64; 3])>, ImportError> {
        if self.done {
            return Ok(None);
        }
        let (line, parsed): (u64, Result<Parsed, _>) =
            if let Some((l, r)) = self.plan.pending.pop_front() {
                (l, self.plan.converter.convert(&r, self.row))
            } else if let Some(l) = self.plan.rows.next_row(&mut self.rec)? {
                (l, self.plan.converter.convert(&self.rec, self.row))
            } else {
                self.done = true;
                return Ok(None);
            };
        self.row += 1;
        let p = parsed.map_err(|e| ImportError::Input {
            at: Location {
                path: self.what.clone(),
                line,
                column: e
                    .field
                    .map(|i| (i + 1, self.plan.converter.map.columns[i].name())),
            },
            message: e.message,
        })?;
        Ok(Some((p.stamp_ns, p.gyro_radps)))
    }

    /// The gyroscope at `t_ns`, interpolated; `None` (and counted) when no sample lies on
    /// both sides of it within the gap limit. Queries must not go back in time.
    pub(super) fn at(&mut self, t_ns: i64) -> Result<Option<[f64; 3]>, ImportError> {
        // keep the newest sample at or before t, and read until one lies after it
        loop {
            while self.near.len() >= 2 && self.near[1].0 <= t_ns {
                self.near.pop_front();
            }
            if self.near.len() >= 2 || self.done {
                break;
            }
            match self.read()? {
                Some(s) => self.near.push_back(s),
                None => break,
            }
        }
        if let Some(&(t0, g0)) = self.near.front()
            && t0 == t_ns
        {
            return Ok(Some(g0));
        }
        let (Some(&(t0, g0)), Some(&(t1, g1))) = (self.near.front(), self.near.get(1)) else {
            self.left_out += 1;
            return Ok(None);
        };
        let limit = (MAX_GAP_FACTOR * self.step_ns as f64) as i64;
        if !(t0 <= t_ns && t_ns <= t1 && t1 - t0 <= limit && t1 > t0) {
            self.left_out += 1;
            return Ok(None);
        }
        let a = (t_ns - t0) as f64 / (t1 - t0) as f64;
        Ok(Some([0, 1, 2].map(|i| g0[i] + a * (g1[i] - g0[i]))))
    }

    /// The note on the rows left out, if any.
    pub(super) fn note(&self) -> Option<String> {
        (self.left_out > 0).then(|| {
            format!(
                "{} rows left out: no sample of {} on both sides within {MAX_GAP_FACTOR} gyroscope steps (no extrapolation)",
                self.left_out, self.what
            )
        })
    }
}
