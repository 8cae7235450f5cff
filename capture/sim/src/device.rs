//! How devices meet byte streams: the [`Device`] trait (bytes in, bytes out, on the virtual
//! clock) and the timed output queue devices use for delayed replies. A leaf module: every
//! simulated device and the rig use it, it uses none of them.

use std::collections::VecDeque;

/// A simulated device on one serial line.
pub trait Device: Send {
    /// Host-to-device bytes arriving at `now_ns`.
    fn on_bytes(&mut self, now_ns: u64, bytes: &[u8]);
    /// Append the device-to-host bytes that are ready by `now_ns` to `out`.
    fn poll_output(&mut self, now_ns: u64, out: &mut Vec<u8>);
}

/// Bytes with the virtual time from which they are available, in order.
#[derive(Debug, Default, Clone)]
pub struct TimedBytes {
    bytes: VecDeque<u8>,
    marks: VecDeque<(u64, usize)>,
}

impl TimedBytes {
    /// Queue `data`, available from `t_ns`.
    pub fn push(&mut self, t_ns: u64, data: &[u8]) {
        if data.is_empty() {
            return;
        }
        self.bytes.extend(data.iter().copied());
        match self.marks.back_mut() {
            Some((t, n)) if *t == t_ns => *n += data.len(),
            _ => self.marks.push_back((t_ns, data.len())),
        }
    }

    /// Time of the first queued byte.
    pub fn first_time(&self) -> Option<u64> {
        self.marks.front().map(|m| m.0)
    }

    /// Number of bytes available by `now_ns`.
    pub fn ready_len(&self, now_ns: u64) -> usize {
        self.marks
            .iter()
            .take_while(|m| m.0 <= now_ns)
            .map(|m| m.1)
            .sum()
    }

    /// Move up to `max` bytes available by `now_ns` into `out`; returns the time of the
    /// first byte moved.
    pub fn take_ready(&mut self, now_ns: u64, max: usize, out: &mut Vec<u8>) -> Option<u64> {
        let mut first = None;
        let mut left = max;
        while left > 0 {
            let Some(&(t, n)) = self.marks.front() else {
                break;
            };
            if t > now_ns {
                break;
            }
            first.get_or_insert(t);
            let k = n.min(left);
            let (a, b) = self.bytes.as_slices();
            let from_a = k.min(a.len());
            out.extend_from_slice(&a[..from_a]);
            out.extend_from_slice(&b[..k - from_a]);
            self.bytes.drain(..k);
            left -= k;
            if k == n {
                self.marks.pop_front();
            } else if let Some(m) = self.marks.front_mut() {
                m.1 -= k;
            }
        }
        first
    }

    /// Whether nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}
