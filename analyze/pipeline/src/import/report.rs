//! [`ImportReport`]: what an import read, skipped and wrote, printable for the operator.

use std::fmt;

use super::delimiter::Delimiter;

/// How many skipped rows the report lists individually.
pub const MAX_LISTED_SKIPS: usize = 10;

/// One row left out under `--skip-bad-rows`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkippedRow {
    /// 1-based line number in the file.
    pub line: u64,
    /// Why (expected versus got).
    pub reason: String,
}

/// One labelled window written as session events.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportedWindow {
    /// The label (the events' `pose_name`).
    pub label: String,
    /// True for a spin window (`SPIN_BEGIN/END`), false for static (`STATIC_BEGIN/END`).
    pub spin: bool,
    /// Line of its first row.
    pub first_line: u64,
    /// Samples inside it.
    pub samples: u64,
    /// Log time of its first sample, ns.
    pub start_ns: u64,
    /// Log time of its last sample, ns.
    pub end_ns: u64,
}

/// What [`super::import_file`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportReport {
    /// The input file.
    pub input: String,
    /// The session written.
    pub output: String,
    /// Data rows read (header, comments and skipped lines not counted).
    pub rows_read: u64,
    /// Data rows left out (`--skip-bad-rows`).
    pub rows_skipped: u64,
    /// The first [`MAX_LISTED_SKIPS`] of them with their reasons.
    pub skipped: Vec<SkippedRow>,
    /// IMU samples written on `/imu/<sensor_id>`.
    pub samples_written: u64,
    /// Labelled windows written as event pairs.
    pub segments_written: u64,
    /// The windows, in file order.
    pub windows: Vec<ImportedWindow>,
    /// The delimiter used.
    pub delimiter: Delimiter,
    /// True when it was sniffed rather than given.
    pub delimiter_detected: bool,
    /// The header mapping used (`acc_x->ax,...`), when columns came from a header.
    pub header_mapping: Option<String>,
    /// Canonical names of the file's columns, in order.
    pub columns: String,
    /// Where time stamps came from, e.g. `column t (s)` or `row number at 102.4 Hz`.
    pub time_source: String,
    /// Log time of the last sample minus the first, seconds.
    pub duration_s: f64,
    /// Sample rate as in the IMU record: with a time column, 1 / the median step between the
    /// first [`super::RATE_PROBE_ROWS`] time stamps (robust to gaps); else the given `--rate`.
    pub rate_hz: f64,
    /// Samples missing according to the sample-index column (gaps), 0 without one.
    pub index_gaps: u64,
    /// Rows whose time stamp equals the previous row's.
    pub repeated_stamps: u64,
    /// Other things the operator should know (defaults used, columns ignored).
    pub notes: Vec<String>,
}

impl ImportReport {
    /// True when rows were skipped or samples are missing: the CLI exits with code 3.
    pub fn lost_data(&self) -> bool {
        self.rows_skipped > 0 || self.index_gaps > 0
    }
}

impl fmt::Display for ImportReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "imported {} -> {}", self.input, self.output)?;
        writeln!(
            f,
            "  delimiter: {}{}",
            self.delimiter,
            if self.delimiter_detected {
                " (detected)"
            } else {
                ""
            }
        )?;
        if let Some(h) = &self.header_mapping {
            writeln!(f, "  header mapping: {h}")?;
        }
        writeln!(f, "  columns: {}", self.columns)?;
        writeln!(f, "  time: {}", self.time_source)?;
        writeln!(
            f,
            "  rows read: {}, skipped: {}, samples written: {}",
            self.rows_read, self.rows_skipped, self.samples_written
        )?;
        for s in &self.skipped {
            writeln!(f, "    skipped line {}: {}", s.line, s.reason)?;
        }
        if self.rows_skipped > self.skipped.len() as u64 {
            writeln!(
                f,
                "    ... and {} more",
                self.rows_skipped - self.skipped.len() as u64
            )?;
        }
        writeln!(
            f,
            "  duration: {:.3} s, rate: {:.4} Hz",
            self.duration_s, self.rate_hz
        )?;
        if self.index_gaps > 0 {
            writeln!(
                f,
                "  sample-index gaps: {} samples missing",
                self.index_gaps
            )?;
        }
        if self.repeated_stamps > 0 {
            writeln!(f, "  repeated time stamps: {}", self.repeated_stamps)?;
        }
        writeln!(f, "  labelled windows: {}", self.segments_written)?;
        for w in &self.windows {
            writeln!(
                f,
                "    {:<12} {:<6} {:>8} samples from line {}",
                w.label,
                if w.spin { "spin" } else { "static" },
                w.samples,
                w.first_line
            )?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}
