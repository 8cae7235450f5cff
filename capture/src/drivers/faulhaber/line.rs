//! One serial line with one or more Faulhaber drives: the single reader of that line.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::reply::{DriveStatus, Reply};
use crate::drivers::line_io::LineIo;
use crate::drivers::transport::Transport;
use crate::error::{Error, Result};

/// Timeouts and tolerances of a line.
#[derive(Debug, Clone)]
pub struct LineOptions {
    /// Wait for each answer.
    pub reply_timeout: Duration,
    /// Extra attempts for requests that are safe to repeat.
    pub retries: u32,
    /// After a missing `p`, keep polling `POS`/`GST` this long while the drive still moves.
    pub poll_grace: Duration,
    /// Interval between polls.
    pub poll_interval: Duration,
    /// A drive within this many counts of its target has arrived (when resolving `p`).
    pub arrival_tolerance_counts: i64,
    /// A drive within this many rpm of its target velocity has reached it.
    pub velocity_tolerance_rpm: i64,
}

impl Default for LineOptions {
    fn default() -> Self {
        Self {
            reply_timeout: Duration::from_millis(500),
            retries: 2,
            poll_grace: Duration::from_secs(5),
            poll_interval: Duration::from_millis(50),
            arrival_tolerance_counts: 10,
            velocity_tolerance_rpm: 2,
        }
    }
}

/// What [`FaulhaberLine::init_drive`] sends to one node.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveSetup {
    /// Send `CONTMOD` (continuous mode; the Z rate table).
    pub continuous: bool,
    /// Acceleration, motor rev/s^2.
    pub ac: u32,
    /// Deceleration, motor rev/s^2.
    pub dec: u32,
    /// Maximum speed, motor rpm.
    pub sp: u32,
    /// Drive-side position limits (lower, upper) in counts, enabled with `APL1`;
    /// `None` sends `APL0`.
    pub limits_counts: Option<(i64, i64)>,
}

/// A line shared by several axis handles.
pub type SharedLine = Arc<Mutex<FaulhaberLine>>;

/// Wrap a line for sharing between [`Axis`](super::Axis) handles.
pub fn shared(line: FaulhaberLine) -> SharedLine {
    Arc::new(Mutex::new(line))
}

/// A serial line carrying one or more drives.
pub struct FaulhaberLine {
    pub(super) io: LineIo,
    pub(super) opts: LineOptions,
    /// `p` notifications received and not yet resolved.
    pub(super) pending_p: u32,
    /// `v` notifications received and not yet resolved.
    pub(super) pending_v: u32,
    /// Nodes with `NP` armed, and their target (counts).
    pub(super) armed_p: BTreeMap<u8, i64>,
    /// Nodes with `NV` armed, and their target (rpm).
    pub(super) armed_v: BTreeMap<u8, i64>,
    pub(super) arrived: BTreeSet<u8>,
    pub(super) reached_v: BTreeSet<u8>,
    pub(super) targets: BTreeMap<u8, i64>,
    /// Notifications that arrived with nothing armed.
    pub(super) stray_notifications: u64,
}

/// Requests whose repetition does not change the outcome.
fn retryable(cmd: &str) -> bool {
    let upper = cmd.to_ascii_uppercase();
    !(upper.starts_with("LR") || upper == "M")
}

impl FaulhaberLine {
    /// A line over `transport`; `device` names it in errors (e.g. `drives_xy`).
    pub fn new(
        transport: Box<dyn Transport>,
        device: impl Into<String>,
        opts: LineOptions,
    ) -> Self {
        Self {
            io: LineIo::new(transport, device),
            opts,
            pending_p: 0,
            pending_v: 0,
            armed_p: BTreeMap::new(),
            armed_v: BTreeMap::new(),
            arrived: BTreeSet::new(),
            reached_v: BTreeSet::new(),
            targets: BTreeMap::new(),
            stray_notifications: 0,
        }
    }

    /// The line's device name.
    pub fn device(&self) -> &str {
        self.io.device()
    }

    /// The line's options.
    pub fn options(&self) -> &LineOptions {
        &self.opts
    }

    /// Notifications received while none was armed (diagnostics).
    pub fn stray_notifications(&self) -> u64 {
        self.stray_notifications
    }

    pub(super) fn protocol(&self, message: String) -> Error {
        Error::Protocol {
            device: self.io.device().to_string(),
            message,
        }
    }

    pub(super) fn note(&mut self, reply: &Reply) {
        match reply {
            Reply::PositionReached => self.pending_p += 1,
            Reply::VelocityReached => self.pending_v += 1,
            _ => {}
        }
    }

    /// Read lines until the line has been quiet for one reply timeout (at most three),
    /// keeping notifications and dropping anything else: a late answer to a timed-out
    /// request must not be taken for the answer to its retry.
    fn drain_stale(&mut self) -> Result<()> {
        let quiet = self.opts.reply_timeout;
        let end = Instant::now() + quiet * 3;
        loop {
            let now = Instant::now();
            if now >= end {
                return Ok(());
            }
            match self.io.read_line((now + quiet).min(end))? {
                None => return Ok(()),
                Some(line) => {
                    let r = Reply::classify(&line);
                    self.note(&r);
                }
            }
        }
    }

    /// Send `node` + `cmd` and wait for its answer: `OK` when `want_value` is false, a value
    /// otherwise. Notifications met on the way are recorded.
    fn transact(&mut self, node: u8, cmd: &str, want_value: bool) -> Result<String> {
        if cmd.is_empty() || cmd.chars().any(char::is_whitespace) {
            return Err(Error::Invalid(format!(
                "Faulhaber command must be non-empty without whitespace, got {cmd:?}"
            )));
        }
        let text = format!("{node}{cmd}");
        let attempts = if retryable(cmd) {
            self.opts.retries + 1
        } else {
            1
        };
        for attempt in 0..attempts {
            if attempt > 0 {
                tracing::warn!(device = self.device(), command = %text, attempt, "retrying after timeout");
                self.drain_stale()?;
            }
            self.io.send(format!("{text}\r").as_bytes())?;
            let deadline = Instant::now() + self.opts.reply_timeout;
            while let Some(line) = self.io.read_line(deadline)? {
                let reply = Reply::classify(&line);
                match reply {
                    Reply::PositionReached | Reply::VelocityReached => self.note(&reply),
                    Reply::Empty => {}
                    Reply::Ok if !want_value => return Ok(String::new()),
                    Reply::Value(v) if want_value => return Ok(v),
                    Reply::Error(e) => {
                        return Err(self.protocol(format!(
                            "command `{text}`: expected {}, drive answered `{e}`",
                            if want_value { "a value" } else { "OK" }
                        )));
                    }
                    Reply::Ok => {
                        return Err(
                            self.protocol(format!("query `{text}`: expected a value, got `OK`"))
                        );
                    }
                    Reply::Value(v) => {
                        return Err(self.protocol(format!(
                            "command `{text}`: expected `OK`, got `{v}` (is the drive in answer mode 2?)"
                        )));
                    }
                }
            }
        }
        Err(Error::Timeout {
            device: self.device().to_string(),
            what: format!("`{text}` ({attempts} attempt(s))"),
            timeout_ms: self.opts.reply_timeout.as_millis() as u64,
        })
    }

    /// Send a command that answers `OK` (e.g. `EN`, `LA1000`).
    pub fn command(&mut self, node: u8, cmd: &str) -> Result<()> {
        self.transact(node, cmd, false).map(|_| ())
    }

    /// Send a query and return its value text (e.g. `POS` -> `"122144"`).
    pub fn query(&mut self, node: u8, cmd: &str) -> Result<String> {
        self.transact(node, cmd, true)
    }

    /// Send a query whose value is a decimal integer.
    pub fn query_int(&mut self, node: u8, cmd: &str) -> Result<i64> {
        let v = self.query(node, cmd)?;
        v.trim().parse::<i64>().map_err(|_| {
            self.protocol(format!(
                "query `{node}{cmd}`: expected a decimal integer, got `{v}`"
            ))
        })
    }

    /// Set answer mode 2. Accepts `OK` or silence (a drive coming from mode 0 may not
    /// confirm the switch), then checks the drive answers `GST`.
    pub fn set_answer_mode(&mut self, node: u8) -> Result<()> {
        self.io.send(format!("{node}ANSW2\r").as_bytes())?;
        let deadline = Instant::now() + self.opts.reply_timeout;
        while let Some(line) = self.io.read_line(deadline)? {
            match Reply::classify(&line) {
                Reply::Ok => break,
                Reply::Error(e) => {
                    return Err(self.protocol(format!(
                        "command `{node}ANSW2`: expected OK, drive answered `{e}`"
                    )));
                }
                r => self.note(&r),
            }
        }
        self.status(node).map(|_| ())
    }

    /// Initialise one drive: `ANSW2`, `SOR0`, optional `CONTMOD`, `AC`, `DEC`, `SP`,
    /// `LL`/`APL`, then `EN`.
    pub fn init_drive(&mut self, node: u8, setup: &DriveSetup) -> Result<()> {
        self.set_answer_mode(node)?;
        self.command(node, "SOR0")?;
        if setup.continuous {
            self.command(node, "CONTMOD")?;
        }
        self.command(node, &format!("AC{}", setup.ac))?;
        self.command(node, &format!("DEC{}", setup.dec))?;
        self.command(node, &format!("SP{}", setup.sp))?;
        match setup.limits_counts {
            Some((lo, hi)) => {
                if lo >= 0 || hi <= 0 {
                    return Err(Error::Invalid(format!(
                        "drive limits must straddle 0 counts (LL takes the sign to tell lower from upper), got [{lo}, {hi}]"
                    )));
                }
                self.command(node, &format!("LL{hi}"))?;
                self.command(node, &format!("LL{lo}"))?;
                self.command(node, "APL1")?;
            }
            None => self.command(node, "APL0")?,
        }
        self.command(node, "EN")
    }

    /// Enable the power stage.
    pub fn enable(&mut self, node: u8) -> Result<()> {
        self.command(node, "EN")
    }

    /// Disable the power stage (stops at once). Also forgets armed notifications.
    pub fn disable(&mut self, node: u8) -> Result<()> {
        self.armed_p.remove(&node);
        self.armed_v.remove(&node);
        self.command(node, "DI")
    }

    /// Actual position, counts.
    pub fn position(&mut self, node: u8) -> Result<i64> {
        self.query_int(node, "POS")
    }

    /// Target position, counts.
    pub fn target_position(&mut self, node: u8) -> Result<i64> {
        self.query_int(node, "TPOS")
    }

    /// Actual velocity, motor rpm.
    pub fn velocity_rpm(&mut self, node: u8) -> Result<i64> {
        self.query_int(node, "GV")
    }

    /// Status bit field (`GST`).
    pub fn status(&mut self, node: u8) -> Result<DriveStatus> {
        let v = self.query_int(node, "GST")?;
        u32::try_from(v).map(DriveStatus).map_err(|_| {
            self.protocol(format!(
                "query `{node}GST`: expected a bit field >= 0, got {v}"
            ))
        })
    }

    /// Firmware version string.
    pub fn version(&mut self, node: u8) -> Result<String> {
        self.query(node, "VER")
    }

    /// Set the actual position to `counts` (`HO<n>`), or to 0 (`HO`).
    pub fn home(&mut self, node: u8, counts: Option<i64>) -> Result<()> {
        match counts {
            Some(c) => self.command(node, &format!("HO{c}")),
            None => self.command(node, "HO"),
        }?;
        self.targets.insert(node, counts.unwrap_or(0));
        Ok(())
    }

    /// Start an absolute positioning move: `LA`, `NP`, `M`. Does not wait.
    pub fn start_absolute(&mut self, node: u8, counts: i64) -> Result<()> {
        if i32::try_from(counts).is_err() {
            return Err(Error::Invalid(format!(
                "target {counts} counts outside the drive's i32 range"
            )));
        }
        self.command(node, &format!("LA{counts}"))?;
        self.command(node, "NP")?;
        self.arrived.remove(&node);
        self.armed_p.insert(node, counts);
        if let Err(e) = self.command(node, "M") {
            self.armed_p.remove(&node);
            return Err(e);
        }
        self.targets.insert(node, counts);
        Ok(())
    }

    /// The last target this line commanded on `node`, or the drive's `TPOS`.
    pub fn last_target(&mut self, node: u8) -> Result<i64> {
        match self.targets.get(&node) {
            Some(&t) => Ok(t),
            None => self.target_position(node),
        }
    }

    /// Start a move by `delta` counts from the last target (like `LR`, but sent as `LA`
    /// so that a retried request cannot move twice).
    pub fn start_relative(&mut self, node: u8, delta: i64) -> Result<()> {
        let target = self.last_target(node)? + delta;
        self.start_absolute(node, target)
    }

    /// Velocity mode: `V<rpm>` (`V0` decelerates to a stop). Does not wait.
    pub fn set_velocity(&mut self, node: u8, rpm: i64) -> Result<()> {
        if i32::try_from(rpm).is_err() {
            return Err(Error::Invalid(format!(
                "velocity {rpm} rpm outside the i32 range"
            )));
        }
        self.command(node, &format!("V{rpm}"))
    }

    /// Maximum speed `SP<rpm>` (magnitude): the cruise speed of positioning moves.
    pub fn set_max_speed(&mut self, node: u8, rpm: i64) -> Result<()> {
        self.command(node, &format!("SP{}", rpm.unsigned_abs()))
    }

    /// Start (or re-target, while it runs) a positioning move to `counts` without arming
    /// `p`: `LA<counts>`, `M`. A running move keeps its speed towards the new target.
    pub fn retarget(&mut self, node: u8, counts: i64) -> Result<()> {
        if i32::try_from(counts).is_err() {
            return Err(Error::Invalid(format!(
                "target {counts} counts outside the drive's i32 range"
            )));
        }
        self.command(node, &format!("LA{counts}"))?;
        self.command(node, "M")
    }
}
