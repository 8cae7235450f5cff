//! Streaming collection of the raw gyro samples between consecutive static windows.

use nalgebra::Vector3;

use crate::fit::WindowMean;
use crate::sample::Sample;

/// The raw gyro samples of one motion between two static poses, with the poses' raw
/// accelerometer means.
#[derive(Debug, Clone, PartialEq)]
pub struct GyroMotion {
    /// Label of the pose before the motion.
    pub from: String,
    /// Label of the pose after the motion.
    pub to: String,
    /// Raw accelerometer mean of the pose before.
    pub accel_from: Vector3<f64>,
    /// Raw accelerometer mean of the pose after.
    pub accel_to: Vector3<f64>,
    /// `(t_ns, raw gyro)` from the end of the first window to the start of the next, inclusive.
    pub samples: Vec<(i64, [f64; 3])>,
}

/// Collects [`GyroMotion`]s from a time-ordered sample stream, given the usable static windows.
/// Only the samples between windows are kept, so memory is bounded by the motions' length.
#[derive(Debug, Clone)]
pub struct MotionCollector {
    poses: Vec<WindowMean>,
    k: usize,
    buffer: Vec<(i64, [f64; 3])>,
    done: Vec<GyroMotion>,
}

impl MotionCollector {
    /// Uses the usable static windows among `poses`, sorted by start time.
    pub fn new(poses: &[WindowMean]) -> Self {
        let mut p: Vec<WindowMean> = poses
            .iter()
            .filter(|w| w.is_usable() && w.kind == crate::segment::WindowKind::Static)
            .cloned()
            .collect();
        p.sort_by_key(|w| w.span_ns.0);
        Self {
            poses: p,
            k: 0,
            buffer: Vec::new(),
            done: Vec::new(),
        }
    }

    /// Adds one sample.
    pub fn push(&mut self, s: &Sample) {
        while self.k + 1 < self.poses.len() {
            let end = self.poses[self.k].span_ns.1;
            let next_start = self.poses[self.k + 1].span_ns.0;
            if s.t_ns < end {
                return;
            }
            if s.t_ns <= next_start {
                self.buffer.push((s.t_ns, s.gyro));
                if s.t_ns == next_start {
                    self.seal();
                }
                return;
            }
            self.seal();
        }
    }

    fn seal(&mut self) {
        let a = &self.poses[self.k];
        let b = &self.poses[self.k + 1];
        let samples = std::mem::take(&mut self.buffer);
        if samples.len() >= 2 {
            self.done.push(GyroMotion {
                from: a.label.clone(),
                to: b.label.clone(),
                accel_from: a.accel.mean(),
                accel_to: b.accel.mean(),
                samples,
            });
        }
        self.k += 1;
    }

    /// The collected motions.
    pub fn finish(self) -> Vec<GyroMotion> {
        self.done
    }
}
