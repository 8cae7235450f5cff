//! One serial line with one or more Faulhaber drives: the single reader of that line.
//!
//! Every request goes through one transaction that survives a noisy line (the rules are in
//! `docs/PROTOCOLS.md`, "Faulhaber: resynchronisation"): input left over from earlier
//! requests is taken first (notifications kept, stale answers and unfinished lines
//! dropped); answers are classified strictly; a damaged or missing answer is followed by a
//! drain until the line is quiet and a re-send, within a bounded budget (separate for
//! timeouts and damaged answers), then a protocol error with the received bytes escaped.
//! `LR` is never re-sent blindly (checked with `TPOS`). Positions are re-read when they jump
//! at rest or move implausibly (a digit or sign lost on the wire) — see
//! [`FaulhaberLine::position`].

use std::collections::{BTreeMap, BTreeSet};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::reply::{DriveStatus, Reply, parse_int};
use crate::drivers::line_io::{LineIo, escape};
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
    /// Requests re-sent after a timeout or a damaged answer.
    pub(super) resyncs: u64,
    /// Last accepted `POS` per node (for the at-rest consistency check).
    pub(super) last_pos: BTreeMap<u8, i64>,
    /// Nodes with a move or spin in progress (their `POS` changes between reads).
    pub(super) moving: BTreeSet<u8>,
}

/// `LR<n>`: a relative target, whose repetition would move twice.
fn is_relative(cmd: &str) -> bool {
    cmd.get(..2).is_some_and(|p| p.eq_ignore_ascii_case("LR"))
}

/// Two re-reads of a moving drive agree within this many arrival tolerances (2000 counts
/// with the default 10: X/Y at full speed move about 1000 counts in a 20 ms round trip).
const MOVING_SLACK_TOL: i64 = 200;

/// Whether a moving drive's read `b` is plausible after `a`: within `slack`, or the same
/// sign with a magnitude ratio in [0.6, 1/0.6]. Dropping one digit from a number of two or
/// more digits leaves at most half its magnitude; dropping its sign flips it.
fn moved_plausibly(a: i64, b: i64, slack: i64) -> bool {
    if (a - b).abs() <= slack {
        return true;
    }
    let (fa, fb) = (a as f64, b as f64);
    a.signum() == b.signum() && (0.6..=1.0 / 0.6).contains(&(fb / fa))
}

/// Whether `v` continues the last two `reads` in a steady motion (same direction, steps
/// within a quarter of each other): a moving drive read back to back, which damaged
/// answers do not imitate.
fn progresses(reads: &[i64], v: i64) -> bool {
    let [.., a, b] = reads else {
        return false;
    };
    let (s1, s2) = (b - a, v - b);
    s1 != 0 && s1.signum() == s2.signum() && (s2 - s1).abs() <= s1.abs().max(s2.abs()) / 4
}

/// What a request waits for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Want {
    /// `OK`.
    Ok,
    /// Any printable value.
    Value,
    /// A decimal integer ([`parse_int`]).
    Int,
}

/// Why one attempt got no valid answer.
#[derive(Debug, Clone, PartialEq)]
enum Miss {
    /// Nothing within the reply timeout.
    Timeout,
    /// A line that is not a valid answer to the request (escaped for messages).
    Mismatch(String),
}

impl Want {
    fn describe(self) -> &'static str {
        match self {
            Self::Ok => "`OK`",
            Self::Value => "a value",
            Self::Int => "a decimal integer",
        }
    }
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
            resyncs: 0,
            last_pos: BTreeMap::new(),
            moving: BTreeSet::new(),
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

    /// Requests re-sent after a timeout or a damaged answer (diagnostics).
    pub fn resyncs(&self) -> u64 {
        self.resyncs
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

    /// Read lines until the line has been quiet for `quiet` (at most three reply
    /// timeouts), keeping notifications and dropping anything else: a late or damaged
    /// answer to a request must not be taken for the answer to its retry.
    fn drain_stale(&mut self, quiet: Duration) -> Result<()> {
        let end = self.io.deadline_in(self.opts.reply_timeout * 3);
        loop {
            let now = self.io.now();
            if now >= end {
                break;
            }
            match self.io.read_line((now + quiet).min(end))? {
                None => break,
                Some(line) => {
                    let r = Reply::classify(&line);
                    self.note(&r);
                }
            }
        }
        self.io.discard_partial();
        Ok(())
    }

    /// Before a request: take the lines already received (notifications are kept, stale
    /// answers dropped) and drop an unfinished line, so the answer read next is this
    /// request's.
    fn flush_input(&mut self) {
        for line in self.io.buffered_lines() {
            let r = Reply::classify(&line);
            if matches!(r, Reply::PositionReached | Reply::VelocityReached) {
                self.note(&r);
            } else if r != Reply::Empty {
                tracing::debug!(device = self.device(), line = %escape(&line), "stale line dropped");
            }
        }
        if self.io.discard_partial() > 0 {
            tracing::debug!(device = self.device(), "unfinished line dropped");
        }
    }

    /// One attempt: send `text` and read until a valid answer, a damaged or unexpected
    /// line ([`Miss::Mismatch`]) or the reply timeout. An error line is an error.
    fn attempt(&mut self, text: &str, want: Want) -> Result<std::result::Result<String, Miss>> {
        self.flush_input();
        self.io.send(format!("{text}\r").as_bytes())?;
        let deadline = self.io.deadline_in(self.opts.reply_timeout);
        while let Some(line) = self.io.read_line(deadline)? {
            let reply = Reply::classify(&line);
            match (reply, want) {
                (r @ (Reply::PositionReached | Reply::VelocityReached), _) => self.note(&r),
                (Reply::Empty, _) => {}
                (Reply::Ok, Want::Ok) => return Ok(Ok(String::new())),
                (Reply::Value(v), Want::Value) => return Ok(Ok(v)),
                (Reply::Value(v), Want::Int) if parse_int(&v).is_some() => return Ok(Ok(v)),
                (Reply::Error(e), _) => {
                    return Err(self.protocol(format!(
                        "command `{text}`: expected {}, drive answered `{e}`",
                        want.describe()
                    )));
                }
                _ => return Ok(Err(Miss::Mismatch(escape(&line)))),
            }
        }
        // Bytes without their line end: an answer whose `\n` was lost, not silence.
        Ok(Err(self
            .io
            .partial()
            .map_or(Miss::Timeout, |p| Miss::Mismatch(escape(&p)))))
    }

    /// Whether another attempt is allowed after `timeouts` timeouts and `damaged` damaged
    /// answers: `retries` for timeouts (a silent drive is soon a fault), `2 retries + 2`
    /// for damaged answers (the drive is there and answering; only the line is noisy).
    fn may_retry(&self, timeouts: u32, damaged: u32) -> bool {
        timeouts <= self.opts.retries && damaged <= 2 * self.opts.retries + 2
    }

    /// The error after every attempt of `text` failed.
    fn no_answer(&self, text: &str, want: Want, attempts: u32, last: &Miss) -> Error {
        match last {
            Miss::Timeout => Error::Timeout {
                device: self.device().to_string(),
                what: format!("`{text}` ({attempts} attempt(s))"),
                timeout_ms: self.opts.reply_timeout.as_millis() as u64,
            },
            Miss::Mismatch(got) => {
                let hint = if want == Want::Ok {
                    "; is the drive in answer mode 2?"
                } else {
                    ""
                };
                self.protocol(format!(
                    "command `{text}`: expected {}, got `{got}` ({attempts} attempt(s), no valid answer; noisy line?{hint})",
                    want.describe()
                ))
            }
        }
    }

    /// Send `node` + `cmd` and wait for its answer, resynchronising after a timeout or a
    /// damaged answer: drain the line until quiet, then re-send (every request but `LR` is
    /// safe to repeat: queries, settings, `LA`, `M` to the same loaded target), within the
    /// budget of [`Self::may_retry`]. Notifications met on the way are recorded.
    fn transact(&mut self, node: u8, cmd: &str, want: Want) -> Result<String> {
        if cmd.is_empty() || cmd.chars().any(|c| c.is_whitespace() || c.is_control()) {
            return Err(Error::BadCommand {
                command: escape(cmd),
            });
        }
        let text = format!("{node}{cmd}");
        if is_relative(cmd) {
            return self.transact_relative(node, cmd, &text);
        }
        let (mut timeouts, mut damaged) = (0, 0);
        loop {
            match self.attempt(&text, want)? {
                Ok(v) => return Ok(v),
                Err(miss) => {
                    match miss {
                        Miss::Timeout => timeouts += 1,
                        Miss::Mismatch(_) => damaged += 1,
                    }
                    if !self.may_retry(timeouts, damaged) {
                        return Err(self.no_answer(&text, want, timeouts + damaged, &miss));
                    }
                    self.resync(&text, &miss)?;
                }
            }
        }
    }

    /// Wait out what is still in flight after `miss`: one reply timeout of quiet after a
    /// timeout (a late answer), a fifth of it after a damaged answer (its tail).
    fn resync(&mut self, text: &str, miss: &Miss) -> Result<()> {
        self.resyncs += 1;
        let quiet = match miss {
            Miss::Timeout => self.opts.reply_timeout,
            Miss::Mismatch(_) => self.opts.reply_timeout / 5,
        };
        tracing::warn!(device = self.device(), command = %text, ?miss, "resynchronising and re-sending");
        self.drain_stale(quiet)
    }

    /// `LR<n>` is never sent twice blindly: the target (`TPOS`) is read before; when the
    /// confirmation is lost, `TPOS` tells whether the drive took it (done), did not
    /// (sent again), or holds something else (an error).
    fn transact_relative(&mut self, node: u8, cmd: &str, text: &str) -> Result<String> {
        let delta = cmd
            .get(2..)
            .and_then(parse_int)
            .ok_or_else(|| Error::NotAnInteger { text: escape(text) })?;
        let before = self.target_position(node)?;
        let (mut timeouts, mut damaged) = (0, 0);
        loop {
            let miss = match self.attempt(text, Want::Ok)? {
                Ok(v) => return Ok(v),
                Err(miss) => miss,
            };
            match miss {
                Miss::Timeout => timeouts += 1,
                Miss::Mismatch(_) => damaged += 1,
            }
            if !self.may_retry(timeouts, damaged) {
                return Err(self.no_answer(text, Want::Ok, timeouts + damaged, &miss));
            }
            self.resync(text, &miss)?;
            let now = self.target_position(node)?;
            if now == before + delta {
                return Ok(String::new());
            }
            if now != before {
                return Err(self.protocol(format!(
                    "command `{text}`: confirmation lost and the target is {now} counts, neither {before} (not taken) nor {} (taken)",
                    before + delta
                )));
            }
        }
    }

    /// Send a command that answers `OK` (e.g. `EN`, `LA1000`).
    pub fn command(&mut self, node: u8, cmd: &str) -> Result<()> {
        self.transact(node, cmd, Want::Ok).map(|_| ())
    }

    /// Send a query and return its value text (e.g. `POS` -> `"122144"`).
    pub fn query(&mut self, node: u8, cmd: &str) -> Result<String> {
        self.transact(node, cmd, Want::Value)
    }

    /// Send a query whose value is a decimal integer (strictly: a damaged answer is
    /// re-queried like a lost one).
    pub fn query_int(&mut self, node: u8, cmd: &str) -> Result<i64> {
        let v = self.transact(node, cmd, Want::Int)?;
        parse_int(&v).ok_or_else(|| {
            self.protocol(format!(
                "query `{node}{cmd}`: expected a decimal integer, got `{}`",
                escape(&v)
            ))
        })
    }

    /// Set answer mode 2. Accepts `OK` or silence (a drive coming from mode 0 may not
    /// confirm the switch), then checks the drive answers `GST`.
    pub fn set_answer_mode(&mut self, node: u8) -> Result<()> {
        self.io.send(format!("{node}ANSW2\r").as_bytes())?;
        let deadline = self.io.deadline_in(self.opts.reply_timeout);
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
                    return Err(Error::DriveLimits { lo, hi });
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
        // It may coast: no longer at rest as far as position reads go.
        self.moving.insert(node);
        self.command(node, "DI")
    }

    /// Actual position, counts, guarded against answers damaged into another number
    /// (the protocol has no checksum; a lost digit still reads as a number):
    /// - at rest (no move or spin in progress) the position does not jump, so a read more
    ///   than `arrival_tolerance_counts` from the last one is re-read;
    /// - while moving, a read that moved implausibly since the last one
    ///   (sign flipped, or magnitude ratio outside [0.6, 1/0.6], beyond a slack: a lost
    ///   digit or sign) is re-read.
    ///
    /// A re-read that is plausible against the last position, that agrees closely with an
    /// earlier re-read (a real jump, e.g. after a long gap between reads) or that continues
    /// a steady progression of the re-reads (a drive that really moves) is taken; after
    /// `2 retries + 2` re-reads (the budget of damaged answers) that all disagree, a
    /// protocol error.
    pub fn position(&mut self, node: u8) -> Result<i64> {
        let v = self.query_int(node, "POS")?;
        let tol = self.opts.arrival_tolerance_counts;
        let v = match self.last_pos.get(&node).copied() {
            Some(last) if self.moving.contains(&node) => {
                let slack = tol * MOVING_SLACK_TOL;
                if moved_plausibly(last, v, slack) {
                    v
                } else {
                    self.confirm_position(
                        node,
                        v,
                        |r| moved_plausibly(last, r, slack),
                        |a, b| {
                            let d = (a - b).abs();
                            d <= slack && d <= (10 * tol).max(a.abs().max(b.abs()) / 20)
                        },
                    )?
                }
            }
            Some(last) if (v - last).abs() > tol => self.confirm_position(
                node,
                v,
                |r| (r - last).abs() <= tol,
                |a, b| (a - b).abs() <= tol,
            )?,
            _ => v,
        };
        self.last_pos.insert(node, v);
        Ok(v)
    }

    /// Re-read `POS` after the suspicious read `first`: a read `ok` by itself,
    /// `agree`ing with an earlier read, or continuing a steady progression, is taken.
    fn confirm_position(
        &mut self,
        node: u8,
        first: i64,
        ok: impl Fn(i64) -> bool,
        agree: impl Fn(i64, i64) -> bool,
    ) -> Result<i64> {
        let mut reads = vec![first];
        for _ in 0..=2 * self.opts.retries + 1 {
            self.resyncs += 1;
            let v = self.query_int(node, "POS")?;
            if ok(v) || reads.iter().any(|&r| agree(v, r)) || progresses(&reads, v) {
                return Ok(v);
            }
            reads.push(v);
        }
        let last = self.last_pos.get(&node).copied().unwrap_or_default();
        Err(self.protocol(format!(
            "node {node}: position reads disagree (last {last} counts, then {reads:?}); noisy line?"
        )))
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
        self.last_pos.insert(node, counts.unwrap_or(0));
        Ok(())
    }

    /// Start an absolute positioning move: `LA`, `NP`, `M`. Does not wait.
    pub fn start_absolute(&mut self, node: u8, counts: i64) -> Result<()> {
        if i32::try_from(counts).is_err() {
            return Err(Error::TargetRange { counts });
        }
        self.command(node, &format!("LA{counts}"))?;
        self.command(node, "NP")?;
        self.arrived.remove(&node);
        self.armed_p.insert(node, counts);
        self.moving.insert(node);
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
        let last = self.last_target(node)?;
        let target = last.checked_add(delta).ok_or_else(|| {
            self.protocol(format!(
                "node {node}: relative move of {delta} counts from {last} overflows"
            ))
        })?;
        self.start_absolute(node, target)
    }

    /// Velocity mode: `V<rpm>` (`V0` decelerates to a stop). Does not wait.
    pub fn set_velocity(&mut self, node: u8, rpm: i64) -> Result<()> {
        if i32::try_from(rpm).is_err() {
            return Err(Error::VelocityRange { rpm });
        }
        self.moving.insert(node);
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
            return Err(Error::TargetRange { counts });
        }
        self.command(node, &format!("LA{counts}"))?;
        self.command(node, "M")?;
        // A bounded spin moves fast: its position reads follow the moving-drive rules.
        self.moving.insert(node);
        Ok(())
    }
}
