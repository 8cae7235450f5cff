//! The operator's progress bar on stderr: current step and time left from the plan's
//! estimate. Hidden when stderr is not a terminal (or when asked), so logs and tests stay
//! clean.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Progress over the plan's estimated duration, in seconds of session time.
pub struct Progress {
    bar: ProgressBar,
    /// Cumulative estimated time at the start of each step, s.
    starts_s: Vec<f64>,
    total_s: f64,
}

impl Progress {
    /// A bar over steps of the given estimated times; hidden unless `show` and stderr is a
    /// terminal.
    pub fn new(step_times_s: &[f64], show: bool) -> Self {
        let mut starts_s = Vec::with_capacity(step_times_s.len());
        let mut total = 0.0;
        for t in step_times_s {
            starts_s.push(total);
            total += t;
        }
        let len = (total.max(1.0) * 10.0) as u64;
        let bar = ProgressBar::with_draw_target(
            Some(len),
            if show && std::io::stderr().is_terminal() {
                ProgressDrawTarget::stderr()
            } else {
                ProgressDrawTarget::hidden()
            },
        );
        if let Ok(style) = ProgressStyle::with_template(
            "{bar:30.cyan/blue} {percent:>3}% step {msg} | about {eta} left",
        ) {
            bar.set_style(style);
        }
        Self {
            bar,
            starts_s,
            total_s: total,
        }
    }

    /// Step `index` (of the plan) started: `what` describes it.
    pub fn step(&self, index: usize, count: usize, what: &str) {
        self.bar
            .set_message(format!("{}/{count}: {what}", index + 1));
        if let Some(s) = self.starts_s.get(index) {
            self.bar.set_position((s * 10.0) as u64);
        }
    }

    /// Seconds spent in the current step so far (moves the bar within the step).
    pub fn within(&self, index: usize, elapsed_s: f64) {
        let start = self.starts_s.get(index).copied().unwrap_or(self.total_s);
        let end = self
            .starts_s
            .get(index + 1)
            .copied()
            .unwrap_or(self.total_s);
        let at = (start + elapsed_s).min(end.max(start));
        self.bar.set_position((at * 10.0) as u64);
    }

    /// Remove the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
