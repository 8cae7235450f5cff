//! `imurig-analyze import`: delimited text logs from other tools to an imurig session, so
//! archived data can be re-fitted.
//!
//! The file is streamed row by row (the `csv` crate for a single-character delimiter, a line
//! reader for `whitespace`); only the first [`RATE_PROBE_ROWS`] converted rows are held, to
//! measure the sample rate before the IMU record is written (the session format wants every
//! metadata record before the first message).
//!
//! # What is written
//! - `imurig.session` with `source = import`, `plan = import`, `software = imurig-analyze`,
//!   the session id from the file name (or `--session-id`), and a start time from a Unix-epoch
//!   time column, `--start-time`, or `1970-01-01T00:00:00Z` meaning "unknown";
//! - `imurig.site` (`--gravity`, default standard gravity; `--latitude`, default NaN = unknown);
//! - `imurig.imu.<id>` with model `imported`, the measured rate, the nominal sensitivities of
//!   `counts:` units (0 = not given), ranges 0 = unknown, identity mounting;
//! - [`IMPORT_RECORD`] (`imurig.import`, keys in [`import_keys`]): how the file was read;
//! - IMU samples on `/imu/<id>` in SI (see [`units`]), magnetometer on `/imu/<id>/mag`,
//!   temperature on `/imu/<id>/temperature`; a missing instrument is NaN with
//!   `covariance[0] = -1` (the ROS "not provided" mark);
//! - MCAP `sequence` = the sample-index column when there is one (so its gaps show as drops),
//!   else the data-row index (so skipped rows show as drops);
//! - with a `label` column, one window per run of equal labels: `STATIC_BEGIN/END`, or
//!   `SPIN_BEGIN/END` for rotation labels (ending in `rot` by default, or `--spin-labels`),
//!   `pose_name` = the label, `step_index` = the window's ordinal; empty labels are outside
//!   every window;
//! - at the end, [`IMPORT_SUMMARY_RECORD`] with the counts of the [`ImportReport`].
//!
//! The session is written to `OUT.partial` and renamed when complete, so a failed import
//! leaves no half-written session behind.
//!
//! # Example
//! ```
//! use imurig_pipeline::import::{ImportOptions, import_file};
//! use imurig_pipeline::import::units::GyroUnit;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = std::env::temp_dir().join(format!("imurig-import-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let csv = dir.join("log.csv");
//! std::fs::write(&csv, "time,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n\
//!                       0.00,0,0,9.81,0.5,0,0\n0.01,0,0,9.80,0.4,0,0\n")?;
//! let mut opts = ImportOptions::default();
//! opts.gyro_unit = GyroUnit::Dps;
//! let report = import_file(&csv, &opts, dir.join("log.mcap"))?;
//! assert_eq!(report.samples_written, 2);
//! assert_eq!(report.rate_hz, 100.0);
//! println!("{report}");
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(())
//! # }
//! ```

pub mod columns;
pub mod convert;
pub mod delimiter;
pub mod error;
mod merge;
mod plan;
pub mod plausible;
pub mod report;
pub mod rows;
pub mod session;
pub mod units;

use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use csv::StringRecord;
use imurig_schemas::metadata::names;
use imurig_schemas::{
    ImuRecord, MetadataMap, SessionRecord, SessionWriter, SiteRecord, Source, WriterOptions,
};

pub use columns::Column;
pub use delimiter::Delimiter;
pub use error::{ImportError, Location};
pub use report::{ImportReport, ImportedWindow, SkippedRow};
use units::{AccelUnit, GyroUnit, MagUnit, TimeUnit};

use convert::{Parsed, RowError, Timing};
use plan::{Plan, plan};

/// Metadata record describing how the session was imported.
pub const IMPORT_RECORD: &str = "imurig.import";
/// Metadata record written at the end with the import's counts.
pub const IMPORT_SUMMARY_RECORD: &str = "imurig.import.summary";
/// Rows converted before the IMU record (with its measured rate) is written.
pub const RATE_PROBE_ROWS: usize = 1000;
/// Files larger than this show a progress bar (when stderr is a terminal).
pub const PROGRESS_MIN_BYTES: u64 = 8 << 20;

/// Keys of [`IMPORT_RECORD`] and [`IMPORT_SUMMARY_RECORD`] (all values strings).
pub mod import_keys {
    /// The input file as given.
    pub const SOURCE_FILE: &str = "source_file";
    /// The gyroscope file merged by time (`--gyro-file`), when there is one.
    pub const GYRO_SOURCE_FILE: &str = "gyro_source_file";
    /// Canonical names of the file's columns in order (`t,ax,ay,az,_,...`).
    pub const COLUMNS: &str = "columns";
    /// The header mapping used (`acc_x->ax,...`), empty when `--columns` named them.
    pub const HEADER_MAPPING: &str = "header_mapping";
    /// `time=s,accel=counts:2048,gyro=dps,mag=ut,temp=c`.
    pub const UNITS: &str = "units";
    /// `,`, `;`, `tab`, `|`, `whitespace`, ...
    pub const DELIMITER: &str = "delimiter";
    /// Where time stamps came from.
    pub const TIME_SOURCE: &str = "time_source";
    /// The command line (reconstructed from the options).
    pub const COMMAND_LINE: &str = "command_line";
    /// Summary: data rows read.
    pub const ROWS_READ: &str = "rows_read";
    /// Summary: data rows skipped.
    pub const ROWS_SKIPPED: &str = "rows_skipped";
    /// Summary: IMU samples written.
    pub const SAMPLES_WRITTEN: &str = "samples_written";
    /// Summary: labelled windows written.
    pub const SEGMENTS_WRITTEN: &str = "segments_written";
    /// Summary: seconds from the first to the last sample.
    pub const DURATION_S: &str = "duration_s";
    /// Summary: measured (or given) sample rate, Hz.
    pub const RATE_HZ: &str = "rate_hz";
}

/// Whether the first row is a header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeaderMode {
    /// Decide from the first two rows ([`columns::looks_like_header`]).
    #[default]
    Auto,
    /// The first row is a header.
    Yes,
    /// There is no header.
    No,
}

/// Options of [`import_file`]; the CLI's `import --help` says what each one means.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// `None` = sniff.
    pub delimiter: Option<Delimiter>,
    /// Lines skipped before anything else.
    pub skip_lines: u64,
    /// Lines starting with this byte are comments.
    pub comment: Option<u8>,
    /// Header row handling.
    pub header: HeaderMode,
    /// Names for the file's columns in order; `None` = from the header.
    pub columns: Option<Vec<Column>>,
    /// A second file with the gyroscope, merged by time ([`merge`]); `None` = one file.
    pub gyro_file: Option<PathBuf>,
    /// Names for the gyroscope file's columns; `None` = from its header.
    pub gyro_columns: Option<Vec<Column>>,
    /// Unit of the time column; `None` = from the header name's suffix, else seconds.
    pub time_unit: Option<TimeUnit>,
    /// Sample rate when there is no time column.
    pub rate_hz: Option<f64>,
    /// Accelerometer unit.
    pub accel_unit: AccelUnit,
    /// Gyroscope unit.
    pub gyro_unit: GyroUnit,
    /// Magnetometer unit.
    pub mag_unit: MagUnit,
    /// Sensor id (topic `/imu/<id>`).
    pub sensor_id: String,
    /// Local gravity for the site record; `None` = standard gravity (with a note).
    pub gravity_mps2: Option<f64>,
    /// Latitude for the site record; `None` = NaN (unknown).
    pub latitude_deg: Option<f64>,
    /// Labels that name a rotation; `None` = labels ending in `rot`.
    pub spin_labels: Option<Vec<String>>,
    /// Skip (and count) bad rows instead of stopping.
    pub skip_bad_rows: bool,
    /// Session id; `None` = from the file name.
    pub session_id: Option<String>,
    /// RFC 3339 start time; `None` = from an epoch time column, else unknown.
    pub start_time: Option<String>,
    /// Accelerometer range for the IMU record, g (0 = unknown).
    pub accel_range_g: u16,
    /// Gyroscope range for the IMU record, deg/s (0 = unknown).
    pub gyro_range_dps: u16,
    /// Show a progress bar on stderr for large files when it is a terminal.
    pub progress: bool,
    /// Recorded in [`IMPORT_RECORD`]; empty = none.
    pub command_line: String,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            delimiter: None,
            skip_lines: 0,
            comment: None,
            header: HeaderMode::Auto,
            columns: None,
            gyro_file: None,
            gyro_columns: None,
            time_unit: None,
            rate_hz: None,
            accel_unit: AccelUnit::Mps2,
            gyro_unit: GyroUnit::Radps,
            mag_unit: MagUnit::Microtesla,
            sensor_id: "imu0".to_owned(),
            gravity_mps2: None,
            latitude_deg: None,
            spin_labels: None,
            skip_bad_rows: false,
            session_id: None,
            start_time: None,
            accel_range_g: 0,
            gyro_range_dps: 0,
            progress: false,
            command_line: String::new(),
        }
    }
}

/// The session id for `path`: its file stem, characters other than letters, digits, `-`, `_`
/// and `.` replaced by `_`.
pub fn session_id_from_path(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let id: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if id.is_empty() {
        "import".to_owned()
    } else {
        id
    }
}

/// RFC 3339 (UTC, whole seconds) for Unix-epoch nanoseconds.
pub fn rfc3339_from_unix_ns(ns: i64) -> String {
    let secs = ns.div_euclid(1_000_000_000);
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// `YYYY-MM-DDTHH:MM:SS[.frac](Z|+HH:MM|-HH:MM)`.
fn is_rfc3339(t: &str) -> bool {
    let b = t.as_bytes();
    let digits =
        |r: std::ops::Range<usize>| b.get(r).is_some_and(|s| s.iter().all(u8::is_ascii_digit));
    if b.len() < 20
        || !(digits(0..4) && digits(5..7) && digits(8..10) && digits(11..13))
        || !(digits(14..16) && digits(17..19))
        || b[4] != b'-'
        || b[7] != b'-'
        || !matches!(b[10], b'T' | b't')
        || b[13] != b':'
        || b[16] != b':'
    {
        return false;
    }
    let mut rest = &t[19..];
    if let Some(frac) = rest.strip_prefix('.') {
        let n = frac.bytes().take_while(u8::is_ascii_digit).count();
        if n == 0 {
            return false;
        }
        rest = &frac[n..];
    }
    match rest.as_bytes() {
        [b'Z' | b'z'] => true,
        [b'+' | b'-', h1, h2, b':', m1, m2] => [h1, h2, m1, m2].iter().all(|c| c.is_ascii_digit()),
        _ => false,
    }
}

/// Unix seconds of 2000-01-01 and 2100-01-01: a time column in this range is taken as epoch time.
const EPOCH_RANGE_S: (i64, i64) = (946_684_800, 4_102_444_800);
/// Start time written when the file does not say.
pub const UNKNOWN_START_TIME: &str = "1970-01-01T00:00:00Z";

/// Imports `path` into a session at `out`. See the module docs for what is written.
pub fn import_file(
    path: impl AsRef<Path>,
    opts: &ImportOptions,
    out: impl AsRef<Path>,
) -> crate::Result<ImportReport> {
    Ok(import_inner(path.as_ref(), opts, out.as_ref())?)
}

fn partial_path(out: &Path) -> PathBuf {
    let mut p = out.as_os_str().to_owned();
    p.push(".partial");
    PathBuf::from(p)
}

fn import_inner(
    path: &Path,
    opts: &ImportOptions,
    out: &Path,
) -> Result<ImportReport, ImportError> {
    let what = path.display().to_string();
    let out_what = out.display().to_string();
    let partial = partial_path(out);
    let result = import_to(path, &what, opts, &partial, &out_what);
    match result {
        Ok(report) => {
            std::fs::rename(&partial, out).map_err(|e| ImportError::Output {
                path: out_what,
                message: format!("renaming {} into place: {e}", partial.display()),
            })?;
            Ok(report)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(e)
        }
    }
}

/// Reads, converts and writes every row, then finishes the session ([`finish`]).
fn import_to(
    path: &Path,
    what: &str,
    opts: &ImportOptions,
    partial: &Path,
    out_what: &str,
) -> Result<ImportReport, ImportError> {
    let mut p = plan(path, what, opts)?;
    let mut gyro = merge::track_for(&p, opts)?;
    let mut notes = std::mem::take(&mut p.notes);
    let bar = progress_bar(path, opts);
    let mut rec = StringRecord::new();
    let mut probe: Vec<(u64, Parsed)> = Vec::new();
    let mut output: Option<session::Output> = None;
    let (mut rows_read, mut rows_skipped) = (0u64, 0u64);
    let mut skipped = Vec::new();
    let mut first_stamp: Option<i64> = None;
    // The unit check of the probe rows; reported after every row is read, so that a row
    // error (line, column) comes first.
    let mut units: Result<Option<String>, ImportError> = Ok(None);
    loop {
        let held;
        let (line, r): (u64, &StringRecord) = if let Some((l, x)) = p.pending.pop_front() {
            held = x;
            (l, &held)
        } else {
            match p.rows.next_row(&mut rec)? {
                Some(l) => (l, &rec),
                None => break,
            }
        };
        let row = rows_read;
        rows_read += 1;
        if let Some(b) = &bar
            && rows_read % 8192 == 0
        {
            b.set_position(p.rows.bytes_read());
        }
        let mut parsed = match p.converter.convert(r, row) {
            Ok(x) => x,
            Err(e) => {
                bad_row(e, line, what, &p, opts, &mut rows_skipped, &mut skipped)?;
                continue;
            }
        };
        if !merge::pair(gyro.as_mut(), &mut parsed)? {
            continue;
        }
        first_stamp.get_or_insert(parsed.stamp_ns);
        if let Some(o) = &mut output {
            o.sample(&parsed, line)?;
        } else {
            probe.push((line, parsed));
            if probe.len() >= RATE_PROBE_ROWS {
                units = plausible::check_units(&probe, opts.accel_unit, opts.gyro_unit, what);
                let mut o = start(opts, what, partial, &p, &probe, &mut notes)?;
                for (l, s) in probe.drain(..) {
                    o.sample(&s, l)?;
                }
                output = Some(o);
            }
        }
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    notes.extend(gyro.as_ref().and_then(merge::GyroTrack::note));
    let o = if let Some(o) = output {
        o
    } else {
        if probe.is_empty() {
            return Err(ImportError::File {
                path: what.to_owned(),
                message: format!(
                    "expected at least one valid data row, got none ({rows_skipped} skipped)"
                ),
            });
        }
        units = plausible::check_units(&probe, opts.accel_unit, opts.gyro_unit, what);
        let mut o = start(opts, what, partial, &p, &probe, &mut notes)?;
        for (l, s) in probe.drain(..) {
            o.sample(&s, l)?;
        }
        o
    };
    notes.extend(units?);
    finish(
        o,
        p,
        Rows {
            read: rows_read,
            skipped: rows_skipped,
            listed: skipped,
        },
        what,
        out_what,
        notes,
    )
}

/// A row that does not convert: the error, or under `--skip-bad-rows` one more skipped row
/// (listed up to [`report::MAX_LISTED_SKIPS`]).
fn bad_row(
    e: RowError,
    line: u64,
    what: &str,
    p: &Plan,
    opts: &ImportOptions,
    rows_skipped: &mut u64,
    skipped: &mut Vec<SkippedRow>,
) -> Result<(), ImportError> {
    let column = e.field.map(|i| (i + 1, p.converter.map.columns[i].name()));
    let at = Location {
        path: what.to_owned(),
        line,
        column,
    };
    if !opts.skip_bad_rows {
        return Err(ImportError::Input {
            at,
            message: e.message,
        });
    }
    *rows_skipped += 1;
    if skipped.len() < report::MAX_LISTED_SKIPS {
        let reason = match &at.column {
            Some((i, n)) => format!("column {i} ({n:?}): {}", e.message),
            None => e.message,
        };
        skipped.push(SkippedRow { line, reason });
    }
    Ok(())
}

/// Rows read, skipped (`--skip-bad-rows`), and the skipped rows listed in the report.
struct Rows {
    read: u64,
    skipped: u64,
    listed: Vec<SkippedRow>,
}

/// Writes the summary record, closes the session and builds the report.
fn finish(
    o: session::Output,
    p: Plan,
    rows: Rows,
    what: &str,
    out_what: &str,
    mut notes: Vec<String>,
) -> Result<ImportReport, ImportError> {
    let samples = o.samples;
    let duration_s = o.last_log_ns as f64 * 1e-9;
    let rate_hz = o.rate_hz;
    let mut summary = MetadataMap::new();
    for (key, v) in [
        (import_keys::ROWS_READ, rows.read.to_string()),
        (import_keys::ROWS_SKIPPED, rows.skipped.to_string()),
        (import_keys::SAMPLES_WRITTEN, samples.to_string()),
        (import_keys::SEGMENTS_WRITTEN, o.window_count().to_string()),
        (import_keys::DURATION_S, duration_s.to_string()),
        (import_keys::RATE_HZ, rate_hz.to_string()),
    ] {
        summary.insert(key.to_owned(), v);
    }
    let windows = o.finish(IMPORT_SUMMARY_RECORD, &summary)?;
    if rows.skipped > 0 {
        notes.push(format!(
            "{} bad rows skipped (--skip-bad-rows); they show as sequence gaps",
            rows.skipped
        ));
    }
    Ok(ImportReport {
        input: what.to_owned(),
        output: out_what.to_owned(),
        rows_read: rows.read,
        rows_skipped: rows.skipped,
        skipped: rows.listed,
        samples_written: samples,
        segments_written: windows.len() as u64,
        windows,
        delimiter: p.delimiter,
        delimiter_detected: p.delimiter_detected,
        header_mapping: p.header_mapping,
        columns: p.converter.map.names(),
        time_source: p.time_source,
        duration_s,
        rate_hz,
        index_gaps: p.converter.index_gaps,
        repeated_stamps: p.converter.repeated,
        notes,
    })
}

fn progress_bar(path: &Path, opts: &ImportOptions) -> Option<indicatif::ProgressBar> {
    if !opts.progress || !std::io::stderr().is_terminal() {
        return None;
    }
    let len = std::fs::metadata(path).ok()?.len();
    if len < PROGRESS_MIN_BYTES {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(len),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("importing {bar:40} {bytes}/{total_bytes} ({eta})")
    {
        bar.set_style(style);
    }
    Some(bar)
}

/// Median of the positive steps between the probe rows' stamps, as a rate in Hz (0 if none).
fn probe_rate(probe: &[(u64, Parsed)]) -> f64 {
    let mut dts: Vec<i64> = probe
        .windows(2)
        .map(|w| w[1].1.stamp_ns - w[0].1.stamp_ns)
        .filter(|&d| d > 0)
        .collect();
    if dts.is_empty() {
        return 0.0;
    }
    dts.sort_unstable();
    1e9 / dts[dts.len() / 2] as f64
}

/// Creates the writer and writes every metadata record, once the probe rows are in.
fn start(
    opts: &ImportOptions,
    what: &str,
    partial: &Path,
    p: &Plan,
    probe: &[(u64, Parsed)],
    notes: &mut Vec<String>,
) -> Result<session::Output, ImportError> {
    let session = session_record(opts, what, p, probe, notes);
    let wopts = WriterOptions {
        // An import can be re-run; no fsync per chunk.
        sync_chunks: false,
        ..WriterOptions::default()
    };
    let writer = SessionWriter::create_with_options(partial, &session, wopts)?;
    let spin: Box<dyn Fn(&str) -> bool> = match &opts.spin_labels {
        Some(list) => {
            let list = list.clone();
            Box::new(move |l: &str| list.iter().any(|s| s == l))
        }
        None => Box::new(|l: &str| l.ends_with("rot")),
    };
    let mut o = session::Output::new(writer, opts.sensor_id.clone(), spin);
    let gravity = opts.gravity_mps2.unwrap_or_else(|| {
        notes.push(format!(
            "--gravity not given: the site record says standard gravity {} m/s^2",
            units::STANDARD_GRAVITY_MPS2
        ));
        units::STANDARD_GRAVITY_MPS2
    });
    let site = SiteRecord {
        gravity_mps2: gravity,
        latitude_deg: opts.latitude_deg.unwrap_or(f64::NAN),
    };
    o.metadata(names::SITE, &site.to_map())?;
    let rate = match p.converter.timing {
        Timing::Column(_) => probe_rate(probe),
        Timing::Index(r) | Timing::Rows(r) => r,
    };
    let imu = imu_record(opts, rate);
    o.metadata(&names::imu(&opts.sensor_id), &imu.to_map())?;
    o.rate_hz = rate;
    let rec = import_record(opts, what, p);
    o.metadata(IMPORT_RECORD, &rec)?;
    Ok(o)
}

/// The session record: the id from `--session-id` or the file name, the start time from
/// `--start-time`, an epoch time column, or unknown (noted).
fn session_record(
    opts: &ImportOptions,
    what: &str,
    p: &Plan,
    probe: &[(u64, Parsed)],
    notes: &mut Vec<String>,
) -> SessionRecord {
    let first_ns = probe.first().map_or(0, |(_, s)| s.stamp_ns);
    let start_time = if let Some(t) = &opts.start_time {
        t.clone()
    } else if matches!(p.converter.timing, Timing::Column(_))
        && (EPOCH_RANGE_S.0..EPOCH_RANGE_S.1).contains(&first_ns.div_euclid(1_000_000_000))
    {
        rfc3339_from_unix_ns(first_ns)
    } else {
        notes.push(format!(
            "start time unknown: wrote {UNKNOWN_START_TIME} (pass --start-time)"
        ));
        UNKNOWN_START_TIME.to_owned()
    };
    SessionRecord {
        session_id: opts
            .session_id
            .clone()
            .unwrap_or_else(|| session_id_from_path(Path::new(what))),
        start_time,
        // Imported log times keep the source's clock (epoch when its time column is).
        start_time_ns: 0,
        software: "imurig-analyze".to_owned(),
        software_version: env!("CARGO_PKG_VERSION").to_owned(),
        plan: "import".to_owned(),
        run_index: 0,
        source: Source::Import,
    }
}

/// The IMU record of the imported sensor: model `imported`, the measured `rate`, the nominal
/// sensitivities of `counts:` units, identity mounting.
fn imu_record(opts: &ImportOptions, rate: f64) -> ImuRecord {
    ImuRecord {
        model: "imported".to_owned(),
        serial: String::new(),
        accel_range_g: opts.accel_range_g,
        gyro_range_dps: opts.gyro_range_dps,
        accel_ranges_g: if opts.accel_range_g > 0 {
            vec![opts.accel_range_g]
        } else {
            Vec::new()
        },
        gyro_ranges_dps: if opts.gyro_range_dps > 0 {
            vec![opts.gyro_range_dps]
        } else {
            Vec::new()
        },
        adc_bits: 0,
        sample_rate_hz: rate,
        accel_lsb_per_g: opts.accel_unit.lsb_per_g(),
        gyro_lsb_per_dps: opts.gyro_unit.lsb_per_dps(),
        mounting: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    }
}

/// The [`IMPORT_RECORD`]: how the file was read (source, columns, header mapping, units,
/// delimiter, time source, command line).
fn import_record(opts: &ImportOptions, what: &str, p: &Plan) -> MetadataMap {
    let map = &p.converter.map;
    let time_unit = match p.converter.timing {
        Timing::Column(u) => u.to_string(),
        _ => "none".to_owned(),
    };
    let mut units = format!("time={time_unit}");
    if map.accel.is_some() {
        let _ = write!(units, ",accel={}", opts.accel_unit);
    }
    if map.gyro.is_some() || opts.gyro_file.is_some() {
        let _ = write!(units, ",gyro={}", opts.gyro_unit);
    }
    if map.mag.is_some() {
        let _ = write!(units, ",mag={}", opts.mag_unit);
    }
    if map.temp.is_some() {
        units.push_str(",temp=c");
    }
    let mut rec = MetadataMap::new();
    for (key, v) in [
        (import_keys::SOURCE_FILE, what.to_owned()),
        (import_keys::COLUMNS, map.names()),
        (
            import_keys::HEADER_MAPPING,
            p.header_mapping.clone().unwrap_or_default(),
        ),
        (import_keys::UNITS, units),
        (import_keys::DELIMITER, p.delimiter.to_string()),
        (import_keys::TIME_SOURCE, p.time_source.clone()),
        (import_keys::COMMAND_LINE, opts.command_line.clone()),
    ] {
        rec.insert(key.to_owned(), v);
    }
    if let Some(g) = &opts.gyro_file {
        rec.insert(
            import_keys::GYRO_SOURCE_FILE.to_owned(),
            g.display().to_string(),
        );
    }
    rec
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_check() {
        assert!(is_rfc3339("2026-01-31T12:00:00Z"));
        assert!(is_rfc3339("2026-01-31T12:00:00.123+01:00"));
        assert!(!is_rfc3339("2026-01-31 12:00"));
        assert!(!is_rfc3339("yesterday"));
        assert!(!is_rfc3339("2026-01-31T12:00:00"));
    }
}
