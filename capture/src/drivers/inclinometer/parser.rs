//! Pluggable parsers for inclinometer output lines.
//!
//! [`DefaultParser`] is strict: a line is a reading only when it matches the device format
//! of `docs/PROTOCOLS.md` character for character (`X=<s><dd>.<dd> Y=<s><dd>.<dd>
//! T=<s><dd>.<d>`, single spaces, `OVR` for an axis out of range, nothing before or after).
//! A dropped, doubled or garbled byte almost always breaks that pattern (`Y=-0001`,
//! `X=+00.1`, `X=+01.2 3`), so a damaged line is rejected instead of being read as a wrong
//! angle. The format carries no checksum: a digit garbled into another digit keeps the
//! pattern, and is left to the recorder's plausibility checks
//! (`record::positioning`).
//!
//! [`FallbackParser`] reads generic CSV / `key=value` lines of other devices (plain decimal
//! numbers only, both axes required). [`AutoParser`] hands every line that has a key of
//! the default format (`X=`, `Y=`, `T=`) to the strict parser only, so a damaged default-format line is
//! never rescued by the lenient one (a device printing `X=1.5 Y=2.0` therefore needs the
//! `fallback` parser, not `auto`).

use super::InclinometerReading;

/// Turns one output line into a reading; `None` when the line is not a reading
/// (e.g. `OK`, `ERR`, a banner, a damaged line).
pub trait LineParser: Send {
    /// Parse `line` (without its line end).
    fn parse(&self, line: &str) -> Option<InclinometerReading>;
}

/// An angle field: a number of degrees, or `OVR`.
enum Field {
    Deg(f64),
    Over,
}

/// A plain decimal number: optional sign, digits, optional `.` and digits (no exponent,
/// no `inf`/`nan`, at least one digit).
fn plain_decimal(text: &str) -> Option<f64> {
    let t = text.trim();
    let body = t.strip_prefix(['+', '-']).unwrap_or(t);
    let (int, frac) = body.split_once('.').unwrap_or((body, ""));
    let digits = |s: &str| s.bytes().all(|b| b.is_ascii_digit());
    if int.len() + frac.len() == 0 || !digits(int) || !digits(frac) {
        return None;
    }
    t.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn lenient_field(text: &str) -> Option<Field> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("OVR") {
        return Some(Field::Over);
    }
    plain_decimal(t).map(Field::Deg)
}

/// `<sign><int digits>.<frac digits>` exactly: sign `+` or `-`, then exactly `int` digits,
/// a point and exactly `frac` digits.
fn fixed_point(text: &str, int: usize, frac: usize) -> Option<f64> {
    let b = text.as_bytes();
    if b.len() != 1 + int + 1 + frac || !matches!(b[0], b'+' | b'-') || b[1 + int] != b'.' {
        return None;
    }
    let digits_ok = b[1..=int]
        .iter()
        .chain(&b[int + 2..])
        .all(u8::is_ascii_digit);
    if !digits_ok {
        return None;
    }
    text.parse::<f64>().ok()
}

/// One strict angle field: `<s><dd>.<dd>` or `OVR`.
fn strict_angle(text: &str) -> Option<Field> {
    if text == "OVR" {
        return Some(Field::Over);
    }
    fixed_point(text, 2, 2).map(Field::Deg)
}

fn reading(x: Option<Field>, y: Option<Field>, t: Option<f64>, raw: &str) -> InclinometerReading {
    let conv = |f: Option<Field>| match f {
        Some(Field::Deg(d)) => (d.to_radians(), true),
        _ => (f64::NAN, false),
    };
    let (angle_x_rad, x_valid) = conv(x);
    let (angle_y_rad, y_valid) = conv(y);
    InclinometerReading {
        angle_x_rad,
        angle_y_rad,
        x_valid,
        y_valid,
        temperature_c: t,
        raw_line: raw.to_string(),
    }
}

/// The PROTOCOLS.md format, exactly: `X=+01.23 Y=-00.12 T=+24.6` (`X=OVR` when out of
/// range). Every field, in this order, separated by one space; anything else is not a
/// reading.
#[derive(Debug, Default, Clone, Copy)]
pub struct DefaultParser;

impl DefaultParser {
    /// Whether `line` is meant to be in this format (it has one of the upper-case keys
    /// `X=`, `Y=`, `T=`): such a line is either a reading or a damaged one, never another
    /// format.
    pub fn claims(line: &str) -> bool {
        ["X=", "Y=", "T="].iter().any(|k| line.contains(k))
    }
}

impl LineParser for DefaultParser {
    fn parse(&self, line: &str) -> Option<InclinometerReading> {
        let rest = line.strip_prefix("X=")?;
        let (x, rest) = rest.split_once(" Y=")?;
        let (y, t) = rest.split_once(" T=")?;
        let x = strict_angle(x)?;
        let y = strict_angle(y)?;
        let t = fixed_point(t, 2, 1)?;
        Some(reading(Some(x), Some(y), Some(t), line))
    }
}

/// Lenient formats: CSV `x,y[,t]` (also `;` or tab), or `key=value` / `key:value` pairs
/// separated by spaces, commas or semicolons, keys `x`/`roll`, `y`/`pitch`, `t`/`temp`
/// (case-insensitive). Degrees, plain decimal numbers; both axes must be present and every
/// pair must have a known key.
#[derive(Debug, Default, Clone, Copy)]
pub struct FallbackParser;

impl FallbackParser {
    fn key_value(trimmed: &str, line: &str) -> Option<InclinometerReading> {
        let mut x = None;
        let mut y = None;
        let mut t = None;
        for pair in trimmed
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|s| !s.is_empty())
        {
            let (k, v) = pair.split_once(['=', ':'])?;
            match k.trim().to_ascii_lowercase().as_str() {
                "x" | "roll" | "angle_x" if x.is_none() => x = Some(lenient_field(v)?),
                "y" | "pitch" | "angle_y" if y.is_none() => y = Some(lenient_field(v)?),
                "t" | "temp" | "temperature" if t.is_none() => t = Some(plain_decimal(v)?),
                _ => return None,
            }
        }
        if x.is_none() || y.is_none() {
            return None;
        }
        Some(reading(x, y, t, line))
    }
}

impl LineParser for FallbackParser {
    fn parse(&self, line: &str) -> Option<InclinometerReading> {
        let trimmed = line.trim();
        if trimmed.contains('=') || trimmed.contains(':') {
            return Self::key_value(trimmed, line);
        }
        let parts: Vec<&str> = trimmed.split([',', ';', '\t']).map(str::trim).collect();
        if parts.len() < 2 || parts.len() > 3 {
            return None;
        }
        let x = lenient_field(parts[0])?;
        let y = lenient_field(parts[1])?;
        let t = match parts.get(2) {
            Some(s) => Some(plain_decimal(s)?),
            None => None,
        };
        Some(reading(Some(x), Some(y), t, line))
    }
}

/// [`DefaultParser`] for lines in its format (starting `X=`), [`FallbackParser`] for the
/// others.
#[derive(Debug, Default, Clone, Copy)]
pub struct AutoParser;

impl LineParser for AutoParser {
    fn parse(&self, line: &str) -> Option<InclinometerReading> {
        if DefaultParser::claims(line) {
            DefaultParser.parse(line)
        } else {
            FallbackParser.parse(line)
        }
    }
}

/// The parser named in a rig file: `default`, `fallback` or `auto`.
pub fn parser_by_name(name: &str) -> Option<Box<dyn LineParser>> {
    match name {
        "default" => Some(Box::new(DefaultParser)),
        "fallback" => Some(Box::new(FallbackParser)),
        "auto" => Some(Box::new(AutoParser)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_reads_the_exact_format() {
        let r = DefaultParser.parse("X=-12.34 Y=+00.05 T=-03.5").unwrap();
        assert!((r.angle_x_rad.to_degrees() + 12.34).abs() < 1e-9);
        assert!((r.angle_y_rad.to_degrees() - 0.05).abs() < 1e-9);
        assert_eq!(r.temperature_c, Some(-3.5));
        let r = DefaultParser.parse("X=OVR Y=OVR T=+24.6").unwrap();
        assert!(!r.x_valid && !r.y_valid);
    }

    #[test]
    fn default_rejects_damaged_lines() {
        let good = "X=+01.23 Y=-00.12 T=+24.6";
        assert!(DefaultParser.parse(good).is_some());
        let bad = [
            // The examples of the bug report: a dropped byte leaves a number.
            "X=+01.23 Y=-0001 T=+24.6",
            "X=+00.1 Y=-00.12 T=+24.6",
            // Every single dropped byte of the good line.
            "X+01.23 Y=-00.12 T=+24.6",
            "X=01.23 Y=-00.12 T=+24.6",
            "X=+1.23 Y=-00.12 T=+24.6",
            "X=+0123 Y=-00.12 T=+24.6",
            "X=+01.23Y=-00.12 T=+24.6",
            "X=+01.23 Y=-00.12 T=+24.",
            "X=+01.23 Y=-00.12 T=+24",
            "X=+01.23 Y=-00.12 T=",
            // Truncated, doubled, missing or extra fields and characters.
            "X=+01.23 Y=-00.12",
            "X=+01.23 Y=-00.12 T=+24.6X=+01.23 Y=-00.12 T=+24.6",
            "X=+01.23 Y=-00.12 T=+24.6\rX=+01.23",
            "X=+01.23 Y=-00.122 T=+24.6",
            "X=++01.23 Y=-00.12 T=+24.6",
            "X=+01.23  Y=-00.12 T=+24.6",
            " X=+01.23 Y=-00.12 T=+24.6",
            "X=+01.23 Y=-00.12 T=+24.6 ",
            "X=+01.23 Y=-00.12 T=+24.6 Q=1",
            "Y=-00.12 X=+01.23 T=+24.6",
            "X=+01.23 T=+24.6",
            "X=OV Y=-00.12 T=+24.6",
            "X=ovr Y=-00.12 T=+24.6",
            // Garbled characters.
            "X=+01.2\u{fffd} Y=-00.12 T=+24.6",
            "X=+01:23 Y=-00.12 T=+24.6",
            "X=+0a.23 Y=-00.12 T=+24.6",
            "X=+01.23 Y=-00.12 T=+24.6\u{0}",
            "X=*01.23 Y=-00.12 T=+24.6",
            "X=+01.23 Z=-00.12 T=+24.6",
            "X=+1e01 Y=-00.12 T=+24.6",
            "X=+inf. Y=-00.12 T=+24.6",
        ];
        for line in bad {
            assert!(DefaultParser.parse(line).is_none(), "{line:?}");
            assert!(AutoParser.parse(line).is_none(), "auto: {line:?}");
        }
    }

    #[test]
    fn fallback_wants_plain_numbers_and_both_axes() {
        assert!(FallbackParser.parse("1.5,-2.25").is_some());
        for line in [
            "1e3,2",
            "inf,1",
            "1.5",
            "x=1",
            "x=1 y=2 q=3",
            "x=1 x=2 y=3",
            "1..2,3",
        ] {
            assert!(FallbackParser.parse(line).is_none(), "{line:?}");
        }
    }
}
