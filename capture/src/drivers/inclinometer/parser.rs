//! Pluggable parsers for inclinometer output lines.

use super::InclinometerReading;

/// Turns one output line into a reading; `None` when the line is not a reading
/// (e.g. `OK`, `ERR`, a banner).
pub trait LineParser: Send {
    /// Parse `line` (without its line end).
    fn parse(&self, line: &str) -> Option<InclinometerReading>;
}

/// An angle field: a number of degrees, or `OVR`.
enum Field {
    Deg(f64),
    Over,
}

fn field(text: &str) -> Option<Field> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("OVR") {
        return Some(Field::Over);
    }
    t.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .map(Field::Deg)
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

/// The PROTOCOLS.md format: `X=+01.23 Y=-00.12 T=+24.6` (`X=OVR` when out of range).
/// Both `X` and `Y` must be present.
#[derive(Debug, Default, Clone, Copy)]
pub struct DefaultParser;

impl LineParser for DefaultParser {
    fn parse(&self, line: &str) -> Option<InclinometerReading> {
        let mut x = None;
        let mut y = None;
        let mut t = None;
        for token in line.split_whitespace() {
            let (k, v) = token.split_once('=')?;
            match k {
                "X" => x = Some(field(v)?),
                "Y" => y = Some(field(v)?),
                "T" => t = Some(v.trim().parse::<f64>().ok()?),
                _ => return None,
            }
        }
        if x.is_none() || y.is_none() {
            return None;
        }
        Some(reading(x, y, t, line))
    }
}

/// Lenient formats: CSV `x,y[,t]` (also `;` or tab), or `key=value` / `key:value` pairs
/// separated by spaces, commas or semicolons, keys `x`/`roll`, `y`/`pitch`, `t`/`temp`
/// (case-insensitive). Degrees.
#[derive(Debug, Default, Clone, Copy)]
pub struct FallbackParser;

impl LineParser for FallbackParser {
    fn parse(&self, line: &str) -> Option<InclinometerReading> {
        let trimmed = line.trim();
        if trimmed.contains('=') || trimmed.contains(':') {
            let mut x = None;
            let mut y = None;
            let mut t = None;
            for pair in trimmed
                .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
                .filter(|s| !s.is_empty())
            {
                let (k, v) = pair.split_once(['=', ':'])?;
                match k.trim().to_ascii_lowercase().as_str() {
                    "x" | "roll" | "angle_x" => x = Some(field(v)?),
                    "y" | "pitch" | "angle_y" => y = Some(field(v)?),
                    "t" | "temp" | "temperature" => t = v.trim().parse::<f64>().ok(),
                    _ => {}
                }
            }
            if x.is_none() && y.is_none() {
                return None;
            }
            return Some(reading(x, y, t, line));
        }
        let parts: Vec<&str> = trimmed.split([',', ';', '\t']).map(str::trim).collect();
        if parts.len() < 2 || parts.len() > 3 {
            return None;
        }
        let x = field(parts[0])?;
        let y = field(parts[1])?;
        let t = match parts.get(2) {
            Some(s) => Some(s.parse::<f64>().ok()?),
            None => None,
        };
        Some(reading(Some(x), Some(y), t, line))
    }
}

/// [`DefaultParser`], then [`FallbackParser`].
#[derive(Debug, Default, Clone, Copy)]
pub struct AutoParser;

impl LineParser for AutoParser {
    fn parse(&self, line: &str) -> Option<InclinometerReading> {
        DefaultParser
            .parse(line)
            .or_else(|| FallbackParser.parse(line))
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
