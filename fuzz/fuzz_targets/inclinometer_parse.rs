//! Every inclinometer line parser from `parser_by_name` on arbitrary lines.
//!
//! Input: arbitrary bytes, split into lines the way the driver splits them (on `\n`, a
//! trailing `\r` removed, invalid UTF-8 replaced). Checks, besides "no panic", the contract of
//! `InclinometerReading`: a valid axis has a finite angle, an invalid one is NaN.
#![no_main]

use imurig_capture::drivers::inclinometer::parser_by_name;
use libfuzzer_sys::fuzz_target;

/// The names a rig file may give (`parser_by_name`).
const NAMES: [&str; 3] = ["default", "fallback", "auto"];

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let parsers: Vec<_> = NAMES
        .iter()
        .map(|n| parser_by_name(n).unwrap_or_else(|| panic!("no parser named {n}")))
        .collect();
    for line in text.split('\n') {
        let line = line.strip_suffix('\r').unwrap_or(line);
        for p in &parsers {
            if let Some(r) = p.parse(line) {
                assert_eq!(r.x_valid, r.angle_x_rad.is_finite(), "{line:?} -> {r:?}");
                assert_eq!(r.y_valid, r.angle_y_rad.is_finite(), "{line:?} -> {r:?}");
                assert_eq!(!r.x_valid, r.angle_x_rad.is_nan(), "{line:?} -> {r:?}");
                assert_eq!(!r.y_valid, r.angle_y_rad.is_nan(), "{line:?} -> {r:?}");
            }
        }
    }
    // The whole input as one line too (a device that never sends a line end).
    for p in &parsers {
        let _ = p.parse(&text);
    }
});
