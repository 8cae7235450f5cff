//! The calibration registers of the simulated IRF1 IMU (imurig's own protocol: no real
//! device's command set is implied). One codec for the simulated device, which parses the
//! commands, and the driver, which formats them (see `docs/PROTOCOLS.md`, "On-board
//! calibration").
//!
//! Per instrument (`A` accelerometer, `G` gyroscope) and full-scale range the device holds a
//! bank of [`BANK_LEN`] registers, IEEE-754 `f32` each: `C` row-major in registers 0-8 and
//! `b` (SI: m/s^2 or rad/s) in 9-11, meaning `calibrated = C * (raw - b)`. Values travel as
//! the 8 hex digits of the `f32` bit pattern, so a write and its read-back compare exactly.
//!
//! | command | answer | effect |
//! |---|---|---|
//! | `CW<i><range>,<reg>,<hex8>` | `OK` / `ERR` | write a register of the staged bank |
//! | `CR<i><range>,<reg>` | `CR=<hex8>` / `ERR` | read a register of the staged bank |
//! | `CS` | `OK` | store every staged bank (non-volatile) |
//! | `CE1` / `CE0` | `OK` | apply the stored banks to the stream / stream raw values |
//!
//! `<i>` is `A` or `G`, `<range>` the range in g or deg/s, `<reg>` two decimal digits.
//! Commands are accepted only while the stream is stopped (`ST`).

use std::fmt;

/// Registers per bank: `C` (9, row-major) then `b` (3).
pub const BANK_LEN: u8 = 12;

/// Which instrument a bank calibrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Instrument {
    /// The accelerometer (`A`), ranges in g.
    Accel,
    /// The gyroscope (`G`), ranges in deg/s.
    Gyro,
}

impl Instrument {
    fn letter(self) -> char {
        match self {
            Self::Accel => 'A',
            Self::Gyro => 'G',
        }
    }
}

impl fmt::Display for Instrument {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Accel => "accelerometer",
            Self::Gyro => "gyroscope",
        })
    }
}

/// A parsed calibration command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalCommand {
    /// Write `value` into register `reg` of the staged bank.
    Write {
        /// Instrument.
        instrument: Instrument,
        /// Range, g or deg/s.
        range: u16,
        /// Register, `0..BANK_LEN`.
        reg: u8,
        /// The value's bit pattern.
        bits: u32,
    },
    /// Read register `reg` of the staged bank.
    Read {
        /// Instrument.
        instrument: Instrument,
        /// Range, g or deg/s.
        range: u16,
        /// Register, `0..BANK_LEN`.
        reg: u8,
    },
    /// Store the staged banks.
    Store,
    /// Apply (true) or bypass (false) the stored calibration.
    Enable(bool),
}

/// The command line (without the CR) that writes `value` into a register.
pub fn write_command(instrument: Instrument, range: u16, reg: u8, value: f32) -> String {
    format!(
        "CW{}{range},{reg:02},{:08X}",
        instrument.letter(),
        value.to_bits()
    )
}

/// The command line (without the CR) that reads a register back.
pub fn read_command(instrument: Instrument, range: u16, reg: u8) -> String {
    format!("CR{}{range},{reg:02}", instrument.letter())
}

/// The answer to a read: `CR=<hex8>`.
pub fn read_answer(bits: u32) -> String {
    format!("CR={bits:08X}")
}

/// The bit pattern in a read answer, `None` when the line is not one.
pub fn parse_read_answer(line: &str) -> Option<u32> {
    let hex = line.strip_prefix("CR=")?;
    (hex.len() == 8 && hex.bytes().all(|b| b.is_ascii_hexdigit()))
        .then(|| u32::from_str_radix(hex, 16).ok())
        .flatten()
}

fn parse_bank(rest: &str) -> Option<(Instrument, u16, &str)> {
    let instrument = match rest.as_bytes().first()? {
        b'A' => Instrument::Accel,
        b'G' => Instrument::Gyro,
        _ => return None,
    };
    let (range, tail) = rest[1..].split_once(',')?;
    if range.is_empty() || !range.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((instrument, range.parse().ok()?, tail))
}

fn parse_reg(text: &str) -> Option<u8> {
    let reg: u8 = (text.len() == 2 && text.bytes().all(|b| b.is_ascii_digit()))
        .then(|| text.parse().ok())
        .flatten()?;
    (reg < BANK_LEN).then_some(reg)
}

/// Parses a command line (CR removed, case as sent); `None` when it is not a calibration
/// command or is malformed (the device answers `ERR`).
pub fn parse_command(line: &str) -> Option<CalCommand> {
    match line {
        "CS" => return Some(CalCommand::Store),
        "CE1" => return Some(CalCommand::Enable(true)),
        "CE0" => return Some(CalCommand::Enable(false)),
        _ => {}
    }
    if let Some(rest) = line.strip_prefix("CW") {
        let (instrument, range, tail) = parse_bank(rest)?;
        let (reg, hex) = tail.split_once(',')?;
        if hex.len() != 8 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
            return None;
        }
        return Some(CalCommand::Write {
            instrument,
            range,
            reg: parse_reg(reg)?,
            bits: u32::from_str_radix(hex, 16).ok()?,
        });
    }
    let rest = line.strip_prefix("CR")?;
    let (instrument, range, reg) = parse_bank(rest)?;
    Some(CalCommand::Read {
        instrument,
        range,
        reg: parse_reg(reg)?,
    })
}

/// The 12 register values of a calibration (`C` row-major, then `b`), rounded to `f32` as
/// the device stores them.
pub fn bank_values(c: &[[f64; 3]; 3], b: &[f64; 3]) -> [f32; BANK_LEN as usize] {
    // The device's number format is f32: the rounding is the point.
    std::array::from_fn(|k| if k < 9 { c[k / 3][k % 3] } else { b[k - 9] } as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_round_trip_through_their_text() {
        for (instrument, range, reg, value) in [
            (Instrument::Accel, 8, 0, 1.000_123_4_f32),
            (Instrument::Gyro, 2000, 11, -0.001_5),
            (Instrument::Accel, 2, 9, f32::MIN_POSITIVE),
        ] {
            let line = write_command(instrument, range, reg, value);
            assert_eq!(
                parse_command(&line),
                Some(CalCommand::Write {
                    instrument,
                    range,
                    reg,
                    bits: value.to_bits()
                }),
                "{line}"
            );
            let line = read_command(instrument, range, reg);
            assert_eq!(
                parse_command(&line),
                Some(CalCommand::Read {
                    instrument,
                    range,
                    reg
                })
            );
        }
        assert_eq!(
            parse_read_answer(&read_answer(0x3F80_0000)),
            Some(0x3F80_0000)
        );
    }

    #[test]
    fn malformed_commands_are_refused() {
        for bad in [
            "CWX8,00,3F800000",
            "CWA,00,3F800000",
            "CWA8,12,3F800000",
            "CWA8,0,3F800000",
            "CWA8,00,3F80000",
            "CWA8,00,3F80000G",
            "CWA-8,00,3F800000",
            "CRA8",
            "CRA8,1",
            "CE2",
            "CS ",
        ] {
            assert_eq!(parse_command(bad), None, "{bad}");
        }
        for bad in ["CR=3F80000", "CR=3F80000Z", "OK", "CR=+F800000"] {
            assert_eq!(parse_read_answer(bad), None, "{bad}");
        }
    }

    #[test]
    fn bank_values_are_c_row_major_then_b() {
        let c = [[1.0, 0.1, 0.2], [0.3, 1.1, 0.4], [0.5, 0.6, 0.9]];
        let v = bank_values(&c, &[7.0, 8.0, 9.0]);
        // Exact: each register is the f64 rounded to the nearest f32.
        let bits = |x: f32| x.to_bits();
        assert_eq!(bits(v[1]), bits(0.1));
        assert_eq!(bits(v[3]), bits(0.3));
        assert_eq!(bits(v[8]), bits(0.9));
        assert_eq!(
            v[9..].iter().map(|x| bits(*x)).collect::<Vec<_>>(),
            [7.0f32, 8.0, 9.0].map(bits)
        );
    }
}
