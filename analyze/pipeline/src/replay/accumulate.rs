//! Bounded-memory accumulation of one marker window for one sensor.
//!
//! The recorder writes `*_BEGIN` before a window's samples and `*_END` after them, so a window
//! is accumulated while it is open:
//! - the **start margin** (settle or ramp) is applied at once: samples earlier than
//!   `begin + head` are ignored;
//! - the **end margin** (tail) is applied with a short ring buffer: a sample enters the
//!   Welford accumulators only once a later sample is more than `tail` newer, so the ring
//!   holds at most `tail` seconds of samples. At `END` the ring's samples up to `end - tail`
//!   are flushed in and the rest discarded. The trimming is therefore exact, and memory per
//!   open window is `tail x sample rate` samples (0.2 s: 20 samples at 100 Hz, 200 at 1 kHz).
//!
//! Dropped samples (sequence gaps) and clipped samples are counted only inside the trimmed
//! window.

use std::collections::VecDeque;

use imurig_core::sample::Sample;
use imurig_core::stats::WindowStats;

/// One sensor's accumulator for one open window.
#[derive(Debug, Clone)]
pub struct WindowAccumulator {
    begin_ns: i64,
    head_ns: i64,
    tail_ns: i64,
    ring: VecDeque<(Sample, bool, u64)>,
    stats: WindowStats,
}

impl WindowAccumulator {
    /// Opens at `begin_ns` with the given margins (ns).
    pub fn new(begin_ns: i64, head_ns: i64, tail_ns: i64) -> Self {
        Self {
            begin_ns,
            head_ns,
            tail_ns,
            ring: VecDeque::new(),
            stats: WindowStats::default(),
        }
    }

    /// Start of the trimmed window.
    pub fn trimmed_start_ns(&self) -> i64 {
        self.begin_ns.saturating_add(self.head_ns)
    }

    /// Adds a sample; `dropped_before` are samples missing just before it (sequence gap).
    pub fn push(&mut self, s: &Sample, clipped: bool, dropped_before: u64) {
        if s.t_ns < self.trimmed_start_ns() {
            return;
        }
        self.ring.push_back((*s, clipped, dropped_before));
        let newest = s.t_ns;
        while let Some(&(old, c, d)) = self.ring.front() {
            if newest - old.t_ns > self.tail_ns {
                self.take(&old, c, d);
                self.ring.pop_front();
            } else {
                break;
            }
        }
    }

    fn take(&mut self, s: &Sample, clipped: bool, dropped_before: u64) {
        // A gap before the first sample of the window is outside it.
        if self.stats.count() > 0 {
            self.stats.add_dropped(dropped_before);
        }
        self.stats.push(s, clipped);
    }

    /// Closes at `end_ns`: flushes the ring up to `end - tail`; returns the statistics and the
    /// trimmed span (start, end) in ns.
    pub fn close(mut self, end_ns: i64) -> (WindowStats, (i64, i64)) {
        let cut = end_ns.saturating_sub(self.tail_ns);
        while let Some((s, c, d)) = self.ring.pop_front() {
            if s.t_ns <= cut {
                self.take(&s, c, d);
            }
        }
        (self.stats, (self.trimmed_start_ns(), cut))
    }

    /// Samples buffered in the ring (for tests of the memory bound).
    pub fn buffered(&self) -> usize {
        self.ring.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trims_both_margins_exactly_with_a_short_ring() {
        let ms = 1_000_000;
        let mut acc = WindowAccumulator::new(0, 100 * ms, 50 * ms);
        let mut max_ring = 0;
        for t in 0..=1000 {
            // 1 kHz samples whose value is the time in ms.
            let s = Sample::new(t * ms, [t as f64, 0.0, 0.0], [0.0; 3]);
            acc.push(&s, false, 0);
            max_ring = max_ring.max(acc.buffered());
        }
        let (st, span) = acc.close(1000 * ms);
        assert_eq!(span, (100 * ms, 950 * ms));
        // Samples 100..=950 ms.
        assert_eq!(st.count(), 851);
        assert!((st.accel.mean()[0] - 525.0).abs() < 1e-9);
        assert!(max_ring <= 51, "{max_ring}");
    }

    #[test]
    fn gaps_inside_count_and_gaps_before_do_not() {
        let mut acc = WindowAccumulator::new(0, 10, 10);
        acc.push(&Sample::new(12, [0.0; 3], [0.0; 3]), false, 5);
        acc.push(&Sample::new(30, [0.0; 3], [0.0; 3]), true, 3);
        acc.push(&Sample::new(60, [0.0; 3], [0.0; 3]), false, 0);
        let (st, _) = acc.close(100);
        assert_eq!(st.count(), 3);
        assert_eq!(st.dropped, 3);
        assert_eq!(st.clipped, 1);
    }
}
