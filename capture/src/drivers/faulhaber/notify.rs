//! Arrival and velocity notifications (`p`, `v`) of a [`FaulhaberLine`]: waiting for
//! them, resolving which node a notification belongs to, and the polling fallback.
//!
//! On a noisy line a `p` or `v` can be lost or damaged (a damaged one is just an
//! unexpected line): the polling fallback then finds the arrival. A confirmed arrival (or
//! a spin confirmed stopped) marks the node at rest again for the position check of
//! `FaulhaberLine::position`.

use std::time::Duration;

use super::line::FaulhaberLine;
use super::reply::Reply;
use crate::error::{Error, Result};

impl FaulhaberLine {
    /// Resolve pending `p` notifications against the armed nodes.
    pub(super) fn resolve_p(&mut self) -> Result<()> {
        while self.pending_p > 0 {
            self.pending_p -= 1;
            match self.armed_p.len() {
                0 => self.stray_notifications += 1,
                1 => {
                    let node = *self.armed_p.keys().next().unwrap_or(&0);
                    self.armed_p.remove(&node);
                    self.arrived.insert(node);
                }
                _ => {
                    let armed: Vec<(u8, i64)> =
                        self.armed_p.iter().map(|(&n, &t)| (n, t)).collect();
                    let mut found = false;
                    for (node, target) in armed {
                        if self.is_at_target(node, target)? {
                            self.armed_p.remove(&node);
                            self.arrived.insert(node);
                            found = true;
                        }
                    }
                    if !found {
                        self.stray_notifications += 1;
                    }
                }
            }
        }
        Ok(())
    }

    fn is_at_target(&mut self, node: u8, target: i64) -> Result<bool> {
        let pos = self.position(node)?;
        if pos.abs_diff(target) <= self.opts.arrival_tolerance_counts.unsigned_abs() {
            return Ok(true);
        }
        let st = self.status(node)?;
        Ok(st.target_reached() && !st.moving())
    }

    /// Wait until `node` reports arrival (`p`), falling back to polling `POS`/`GST`.
    /// Returns the actual position, counts.
    pub fn wait_arrival(&mut self, node: u8, timeout: Duration) -> Result<i64> {
        let Some(&target) = self.targets.get(&node) else {
            return Err(Error::NoMoveStarted {
                device: self.device().to_string(),
                node,
            });
        };
        let deadline = self.io.deadline_in(timeout);
        loop {
            self.resolve_p()?;
            if self.arrived.remove(&node) {
                let pos = self.position(node)?;
                self.moving.remove(&node);
                return Ok(pos);
            }
            if !self.armed_p.contains_key(&node) {
                // Notification already consumed elsewhere or never armed: poll.
                break;
            }
            match self.io.read_line(deadline)? {
                None => break,
                Some(line) => {
                    let r = Reply::classify(&line);
                    match r {
                        Reply::PositionReached | Reply::VelocityReached => self.note(&r),
                        Reply::Empty => {}
                        other => tracing::warn!(
                            device = self.device(),
                            ?other,
                            "unexpected line while waiting for `p`"
                        ),
                    }
                }
            }
        }
        self.poll_arrival(node, target, timeout)
    }

    fn poll_arrival(&mut self, node: u8, target: i64, timeout: Duration) -> Result<i64> {
        let end = self.io.deadline_in(self.opts.poll_grace);
        loop {
            let pos = self.position(node)?;
            let st = self.status(node)?;
            if pos.abs_diff(target) <= self.opts.arrival_tolerance_counts.unsigned_abs()
                || (st.target_reached() && !st.moving())
            {
                self.armed_p.remove(&node);
                self.moving.remove(&node);
                tracing::warn!(
                    device = self.device(),
                    node,
                    "arrival found by polling (no `p` notification)"
                );
                return Ok(pos);
            }
            if !st.moving() || st.stalled() || st.limit_hit() {
                self.armed_p.remove(&node);
                return Err(self.protocol(format!(
                    "node {node}: expected arrival at {target} counts, drive stopped at {pos} counts with status {st}"
                )));
            }
            if self.io.now() >= end {
                return Err(Error::Timeout {
                    device: self.device().to_string(),
                    what: format!(
                        "arrival of node {node} at {target} counts (still at {pos}, status {st})"
                    ),
                    timeout_ms: (timeout + self.opts.poll_grace).as_millis() as u64,
                });
            }
            std::thread::sleep(self.opts.poll_interval);
        }
    }

    /// Arm `NV<rpm>`: a `v` notification when the velocity reaches `rpm`.
    pub fn notify_velocity(&mut self, node: u8, rpm: i64) -> Result<()> {
        self.command(node, &format!("NV{rpm}"))?;
        self.reached_v.remove(&node);
        self.armed_v.insert(node, rpm);
        Ok(())
    }

    fn resolve_v(&mut self) -> Result<()> {
        while self.pending_v > 0 {
            self.pending_v -= 1;
            if self.armed_v.len() == 1 {
                let node = *self.armed_v.keys().next().unwrap_or(&0);
                self.armed_v.remove(&node);
                self.reached_v.insert(node);
            } else if self.armed_v.is_empty() {
                self.stray_notifications += 1;
            } else {
                let armed: Vec<(u8, i64)> = self.armed_v.iter().map(|(&n, &t)| (n, t)).collect();
                for (node, rpm) in armed {
                    let gv = self.velocity_rpm(node)?;
                    if gv.abs_diff(rpm) <= self.opts.velocity_tolerance_rpm.unsigned_abs() {
                        self.armed_v.remove(&node);
                        self.reached_v.insert(node);
                    }
                }
            }
        }
        Ok(())
    }

    /// Wait for the `v` armed by [`notify_velocity`](Self::notify_velocity), falling back to
    /// polling `GV`. Returns the actual velocity, rpm.
    pub fn wait_velocity(&mut self, node: u8, timeout: Duration) -> Result<i64> {
        let Some(&rpm) = self.armed_v.get(&node) else {
            return self.velocity_rpm(node);
        };
        let deadline = self.io.deadline_in(timeout);
        loop {
            self.resolve_v()?;
            if self.reached_v.remove(&node) {
                let gv = self.velocity_rpm(node)?;
                if rpm == 0 {
                    self.moving.remove(&node);
                }
                return Ok(gv);
            }
            match self.io.read_line(deadline)? {
                None => break,
                Some(line) => {
                    let r = Reply::classify(&line);
                    self.note(&r);
                }
            }
        }
        let end = self.io.deadline_in(self.opts.poll_grace);
        loop {
            let gv = self.velocity_rpm(node)?;
            if gv.abs_diff(rpm) <= self.opts.velocity_tolerance_rpm.unsigned_abs() {
                self.armed_v.remove(&node);
                if rpm == 0 {
                    self.moving.remove(&node);
                }
                return Ok(gv);
            }
            if self.io.now() >= end {
                self.armed_v.remove(&node);
                return Err(Error::Timeout {
                    device: self.device().to_string(),
                    what: format!("node {node} reaching {rpm} rpm (at {gv} rpm)"),
                    timeout_ms: (timeout + self.opts.poll_grace).as_millis() as u64,
                });
            }
            std::thread::sleep(self.opts.poll_interval);
        }
    }
}
