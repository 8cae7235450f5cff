//! Test helpers: parse autopilot parameter files back by the consumers' naming rules
//! (`ArduPilot`: `NAME,VALUE`, names of at most 16 characters of upper case letters, digits
//! and underscores; PX4 / `QGroundControl`: five tab-separated fields `1 1 NAME VALUE 9`,
//! names of at most 16 characters).

use std::collections::BTreeMap;

/// `ArduPilot`'s rule for a parameter name.
pub fn ardupilot_name(n: &str) -> bool {
    n.len() <= 16
        && n.starts_with(|c: char| c.is_ascii_uppercase())
        && n.chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

/// The parameters of an `ArduPilot` file; panics on a line that breaks the rules.
pub fn parse_ardupilot(text: &str) -> BTreeMap<String, f64> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (n, v) = l.split_once(',').unwrap_or_else(|| panic!("{l}"));
            assert!(ardupilot_name(n), "{n}");
            (
                n.to_owned(),
                v.parse().unwrap_or_else(|e| panic!("{l}: {e}")),
            )
        })
        .collect()
}

/// The parameters of a PX4 file whose names start with `prefix`; panics on a line that
/// breaks the rules.
pub fn parse_px4(text: &str, prefix: &str) -> BTreeMap<String, f64> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!((f.len(), f[0], f[1], f[4]), (5, "1", "1", "9"), "{l}");
            assert!(
                f[2].len() <= 16 && f[2].starts_with(prefix) && ardupilot_name(f[2]),
                "{}",
                f[2]
            );
            (
                f[2].to_owned(),
                f[3].parse().unwrap_or_else(|e| panic!("{l}: {e}")),
            )
        })
        .collect()
}
