//! Simulated Faulhaber MCBL/MCDC drives speaking the ASCII protocol of `docs/PROTOCOLS.md`.
//! A [`FaulhaberLine`] is one serial line with one or more drives told apart by node number
//! (thesis: node 1 = Y, node 2 = X on one line; Z alone on another).
//!
//! `M` during a running positioning move re-targets it from the current speed, and a move
//! that reaches its target decelerates to rest ([`super::motor`]), as on a real drive: the
//! recorder's bounded spins of Z rely on both.

use rand_chacha::ChaCha8Rng;

use super::device::{Device, TimedBytes};
use super::motor::{Motor, MotorMode};
use super::rig_config::AxisConfig;

#[derive(Debug, Clone, Copy, PartialEq)]
enum PosNotify {
    Arrival,
    Pass(f64),
}

/// One drive (controller + motor).
#[derive(Debug, Clone)]
pub struct SimDrive {
    /// Axis name (`x`, `y`, `z`).
    pub axis: String,
    /// Node number.
    pub node: u8,
    /// The motor.
    pub motor: Motor,
    answ: u8,
    sor: i64,
    contmod: bool,
    notify_pos: Option<PosNotify>,
    notify_vel: Option<f64>,
    firmware: String,
}

impl SimDrive {
    /// A drive for `axis` from its configuration.
    pub fn new(axis: &str, cfg: &AxisConfig) -> Self {
        let cpd = cfg.counts_per_deg();
        Self {
            axis: axis.into(),
            node: cfg.node,
            motor: Motor::new(
                cfg.counts_per_motor_rev,
                cfg.backlash_deg * cpd,
                cfg.positioning_error_counts,
                cfg.settle_ms * 1e-3,
                cfg.coast_decel_rev_s2,
            ),
            answ: 1,
            sor: 1,
            contmod: false,
            notify_pos: None,
            notify_vel: None,
            firmware: cfg.firmware.clone(),
        }
    }

    /// Answer mode (0, 1, 2).
    pub fn answer_mode(&self) -> u8 {
        self.answ
    }

    /// Velocity source (`SOR`).
    pub fn velocity_source(&self) -> i64 {
        self.sor
    }

    /// Continuous mode set.
    pub fn continuous_mode(&self) -> bool {
        self.contmod
    }

    /// GST status bits.
    pub fn status(&self) -> u32 {
        let m = &self.motor;
        u32::from(m.enabled)
            | u32::from(m.moving()) << 1
            | u32::from(m.target_reached) << 2
            | u32::from(m.limit_hit) << 3
            | u32::from(m.stalled) << 4
    }

    fn out_of_limits(&self, target: f64) -> bool {
        let (lo, hi, on) = self.motor.limits;
        on && (target < lo || target > hi)
    }

    fn execute(&mut self, name: &str, arg: Option<i64>) -> Reply {
        match self.try_execute(name, arg) {
            Ok(r) => r,
            Err(e) => Reply::Err(e),
        }
    }

    // Long: one arm per protocol command; splitting the table would hide it.
    #[allow(clippy::too_many_lines)]
    fn try_execute(&mut self, name: &str, arg: Option<i64>) -> Result<Reply, &'static str> {
        fn need(a: Option<i64>) -> Result<i64, &'static str> {
            a.ok_or(INVALID)
        }
        fn no_arg(a: Option<i64>) -> Result<(), &'static str> {
            if a.is_some() { Err(INVALID) } else { Ok(()) }
        }
        fn in_range(a: i64, lo: i64, hi: i64) -> Result<i64, &'static str> {
            if (lo..=hi).contains(&a) {
                Ok(a)
            } else {
                Err(INVALID)
            }
        }
        let value = |v: i64| Ok(Reply::Value(v.to_string()));
        let m = &mut self.motor;
        match name {
            "SOR" => self.sor = in_range(need(arg)?, 0, 3)?,
            "CONTMOD" => {
                no_arg(arg)?;
                self.contmod = true;
            }
            "EN" | "DI" => {
                no_arg(arg)?;
                m.enabled = name == "EN";
                m.mode = MotorMode::Idle;
            }
            "AC" => m.set_acc_rev_s2(in_range(need(arg)?, 1, 30_000)? as f64),
            "DEC" => m.set_dec_rev_s2(in_range(need(arg)?, 1, 30_000)? as f64),
            "SP" => m.set_speed_rpm(in_range(need(arg)?, 1, 30_000)? as f64),
            "LA" | "LR" => {
                let a = need(arg)? as f64;
                let t = if name == "LA" { a } else { m.target + a };
                if t.abs() > f64::from(i32::MAX) {
                    return Err(OVERFLOW);
                }
                if self.out_of_limits(t) {
                    return Err(LIMIT);
                }
                self.motor.target = t;
            }
            "M" => {
                no_arg(arg)?;
                if !m.enabled {
                    return Err(DISABLED);
                }
                let t = m.target;
                if self.out_of_limits(t) {
                    return Err(LIMIT);
                }
                self.motor.start_move();
            }
            "V" => {
                let v = in_range(need(arg)?, -30_000, 30_000)?;
                if !m.enabled {
                    return Err(DISABLED);
                }
                m.start_velocity(v as f64);
            }
            "NP" => {
                self.notify_pos =
                    Some(arg.map_or(PosNotify::Arrival, |n| PosNotify::Pass(n as f64)));
            }
            "NV" => self.notify_vel = Some(need(arg)? as f64),
            "POS" => {
                no_arg(arg)?;
                return value(m.pos.round() as i64);
            }
            "TPOS" => {
                no_arg(arg)?;
                return value(m.target.round() as i64);
            }
            "GV" => {
                no_arg(arg)?;
                return value(m.rpm().round() as i64);
            }
            "GN" => {
                no_arg(arg)?;
                let n = match m.mode {
                    MotorMode::Velocity { target_cps } => target_cps * 60.0 / m.counts_per_rev(),
                    _ => 0.0,
                };
                return value(n.round() as i64);
            }
            "HO" => m.set_home(arg.unwrap_or(0) as f64),
            "ANSW" => self.answ = in_range(need(arg)?, 0, 2)? as u8,
            "LL" => {
                let n = need(arg)?;
                if n == 0 {
                    return Err(INVALID);
                }
                if n > 0 {
                    m.limits.1 = n as f64;
                } else {
                    m.limits.0 = n as f64;
                }
            }
            "APL" => m.limits.2 = in_range(need(arg)?, 0, 1)? == 1,
            "GST" => {
                no_arg(arg)?;
                return value(i64::from(self.status()));
            }
            "VER" => {
                no_arg(arg)?;
                return Ok(Reply::Value(self.firmware.clone()));
            }
            _ => return Err(UNKNOWN),
        }
        Ok(Reply::Done)
    }
}

const UNKNOWN: &str = "Unknown command";
const INVALID: &str = "Invalid parameter";
const OVERFLOW: &str = "Overflow";
const LIMIT: &str = "Limit";
const DISABLED: &str = "Disabled";

#[derive(Debug, Clone, PartialEq)]
enum Reply {
    Done,
    Value(String),
    Err(&'static str),
}

/// A parsed command line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParsedCommand {
    /// Node prefix (None = broadcast).
    pub node: Option<u32>,
    /// Command name, upper case.
    pub name: String,
    /// Parsed argument.
    pub arg: Result<Option<i64>, &'static str>,
}

/// Parse `[node]COMMAND[argument]` (without the CR).
pub fn parse_command(line: &str) -> ParsedCommand {
    let digits = line.bytes().take_while(u8::is_ascii_digit).count();
    let node = line[..digits].parse::<u32>().ok();
    let rest = &line[digits..];
    let letters = rest.bytes().take_while(u8::is_ascii_alphabetic).count();
    let name = rest[..letters].to_ascii_uppercase();
    let a = &rest[letters..];
    let arg = if a.is_empty() {
        Ok(None)
    } else {
        let body = a.strip_prefix(['+', '-']).unwrap_or(a);
        if body.is_empty() || !body.bytes().all(|b| b.is_ascii_digit()) {
            Err(INVALID)
        } else {
            match a.parse::<i64>() {
                Ok(v) if i32::try_from(v).is_ok() => Ok(Some(v)),
                _ => Err(OVERFLOW),
            }
        }
    };
    ParsedCommand { node, name, arg }
}

/// One serial line of Faulhaber drives.
#[derive(Debug)]
pub struct FaulhaberLine {
    drives: Vec<SimDrive>,
    inbuf: Vec<u8>,
    out: TimedBytes,
    latency_ns: u64,
    rng: ChaCha8Rng,
}

impl FaulhaberLine {
    /// A line with these drives; answers are delayed by `latency_ns`.
    pub fn new(drives: Vec<SimDrive>, latency_ns: u64, rng: ChaCha8Rng) -> Self {
        Self {
            drives,
            inbuf: Vec::new(),
            out: TimedBytes::default(),
            latency_ns,
            rng,
        }
    }

    /// The drives on this line.
    pub fn drives(&self) -> &[SimDrive] {
        &self.drives
    }

    /// Mutable access to the drives.
    pub fn drives_mut(&mut self) -> &mut [SimDrive] {
        &mut self.drives
    }

    /// Drive of `axis`.
    pub fn drive(&self, axis: &str) -> Option<&SimDrive> {
        self.drives.iter().find(|d| d.axis == axis)
    }

    /// Time of the earliest queued output.
    pub fn next_output_time(&self) -> Option<u64> {
        self.out.first_time()
    }

    fn answer(&mut self, now_ns: u64, text: &str) {
        let t = now_ns + self.latency_ns;
        self.out.push(t, text.as_bytes());
        self.out.push(t, b"\r\n");
    }

    fn handle_line(&mut self, now_ns: u64, line: &str) {
        let line = line.trim_matches('\n');
        if line.is_empty() {
            return;
        }
        let cmd = parse_command(line);
        let Some(node) = cmd.node else {
            // broadcast: every drive executes, none answers
            if let Ok(arg) = cmd.arg {
                for d in &mut self.drives {
                    d.execute(&cmd.name, arg);
                }
            }
            return;
        };
        let Some(i) = self.drives.iter().position(|d| u32::from(d.node) == node) else {
            return;
        };
        let reply = if line.bytes().any(|b| b.is_ascii_whitespace()) {
            Reply::Err(UNKNOWN)
        } else {
            match cmd.arg {
                Ok(arg) => self.drives[i].execute(&cmd.name, arg),
                Err(e) if is_known(&cmd.name) => Reply::Err(e),
                Err(_) => Reply::Err(UNKNOWN),
            }
        };
        match reply {
            Reply::Done if self.drives[i].answ == 2 => self.answer(now_ns, "OK"),
            Reply::Done => {}
            Reply::Value(v) => self.answer(now_ns, &v),
            Reply::Err(e) => self.answer(now_ns, e),
        }
    }

    /// Advance the motors by `dt` seconds ending at `now_ns`; queues notifications.
    pub fn step(&mut self, now_ns: u64, dt: f64) {
        let mut notes = 0usize;
        for d in &mut self.drives {
            let prev_pos = d.motor.pos;
            let prev_rpm = d.motor.rpm();
            let ev = d.motor.step(dt, &mut self.rng);
            if let Some(n) = d.notify_pos {
                let fire = match n {
                    PosNotify::Arrival => ev.arrived,
                    PosNotify::Pass(p) => {
                        let (before, after) = (prev_pos - p, d.motor.pos - p);
                        after.abs() < 0.5 || (before < 0.0) != (after < 0.0)
                    }
                };
                if fire {
                    d.notify_pos = None;
                    if d.answ >= 1 {
                        notes += 1;
                    }
                }
            }
            if let Some(v) = d.notify_vel {
                let rpm = d.motor.rpm();
                if (rpm - v).abs() < 0.5 || (prev_rpm - v).signum() != (rpm - v).signum() {
                    d.notify_vel = None;
                    if d.answ >= 1 {
                        self.out.push(now_ns, b"v\r\n");
                    }
                }
            }
        }
        for _ in 0..notes {
            self.out.push(now_ns, b"p\r\n");
        }
    }
}

fn is_known(name: &str) -> bool {
    matches!(
        name,
        "SOR"
            | "CONTMOD"
            | "EN"
            | "DI"
            | "AC"
            | "DEC"
            | "SP"
            | "LA"
            | "LR"
            | "M"
            | "V"
            | "NP"
            | "NV"
            | "POS"
            | "TPOS"
            | "GV"
            | "GN"
            | "HO"
            | "ANSW"
            | "LL"
            | "APL"
            | "GST"
            | "VER"
    )
}

impl Device for FaulhaberLine {
    fn on_bytes(&mut self, now_ns: u64, bytes: &[u8]) {
        for &b in bytes {
            if b == b'\r' {
                let line = String::from_utf8_lossy(&self.inbuf).into_owned();
                self.inbuf.clear();
                self.handle_line(now_ns, &line);
            } else if self.inbuf.len() < 256 {
                self.inbuf.push(b);
            }
        }
    }

    fn poll_output(&mut self, now_ns: u64, out: &mut Vec<u8>) {
        self.out.take_ready(now_ns, usize::MAX, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn line() -> FaulhaberLine {
        let drives = vec![
            SimDrive::new("y", &AxisConfig::default_y()),
            SimDrive::new("x", &AxisConfig::default_x()),
        ];
        FaulhaberLine::new(drives, 0, ChaCha8Rng::seed_from_u64(3))
    }

    fn talk(l: &mut FaulhaberLine, cmd: &str) -> String {
        l.on_bytes(0, cmd.as_bytes());
        let mut out = Vec::new();
        l.poll_output(0, &mut out);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn parse_node_name_and_argument() {
        let c = parse_command("2lr-122144");
        assert_eq!(
            (c.node, c.name.as_str(), c.arg),
            (Some(2), "LR", Ok(Some(-122_144)))
        );
        assert_eq!(parse_command("1LA99999999999").arg, Err(OVERFLOW));
        assert_eq!(parse_command("1LA12x").arg, Err(INVALID));
        assert_eq!(parse_command("POS").node, None);
    }

    #[test]
    fn answers_follow_the_answer_mode() {
        let mut l = line();
        assert_eq!(talk(&mut l, "1EN\r"), "");
        assert_eq!(talk(&mut l, "1ANSW2\r"), "OK\r\n");
        assert_eq!(talk(&mut l, "1AC30\r"), "OK\r\n");
        assert_eq!(talk(&mut l, "1POS\r"), "0\r\n");
        assert_eq!(talk(&mut l, "1FOO\r"), "Unknown command\r\n");
        assert_eq!(talk(&mut l, "1AC0\r"), "Invalid parameter\r\n");
        assert_eq!(talk(&mut l, "1AC\r"), "Invalid parameter\r\n");
        assert_eq!(talk(&mut l, "1LA3000000000\r"), "Overflow\r\n");
        assert_eq!(talk(&mut l, "2M\r"), "Disabled\r\n");
        assert_eq!(talk(&mut l, "3POS\r"), "", "no drive with node 3");
        assert_eq!(talk(&mut l, "POS\r"), "", "broadcast is never answered");
    }
}
