//! How an import reads its file ([`Plan`]): the options checked, then the delimiter, the
//! header, the columns and the timing decided, in the order the user reads them.

use std::collections::VecDeque;
use std::path::Path;

use csv::StringRecord;

use super::convert::{Converter, Timing};
use super::units::TimeUnit;
use super::{Column, Delimiter, HeaderMode, ImportError, ImportOptions, columns, is_rfc3339, rows};

pub(super) struct Plan {
    pub(super) delimiter: Delimiter,
    pub(super) delimiter_detected: bool,
    pub(super) header_mapping: Option<String>,
    pub(super) converter: Converter,
    pub(super) time_source: String,
    pub(super) pending: VecDeque<(u64, StringRecord)>,
    pub(super) rows: rows::RowReader,
    pub(super) notes: Vec<String>,
}

fn validate(opts: &ImportOptions) -> Result<(), ImportError> {
    let pos = |name: &str, v: Option<f64>| match v {
        Some(x) if !(x.is_finite() && x > 0.0) => Err(ImportError::usage(format!(
            "{name}: expected a positive number, got {x}"
        ))),
        _ => Ok(()),
    };
    pos("--rate", opts.rate_hz)?;
    pos("--gravity", opts.gravity_mps2)?;
    if let Some(l) = opts.latitude_deg
        && !(-90.0..=90.0).contains(&l)
    {
        return Err(ImportError::usage(format!(
            "--latitude: expected degrees in [-90, 90], got {l}"
        )));
    }
    if let Some(t) = &opts.start_time
        && !is_rfc3339(t)
    {
        return Err(ImportError::usage(format!(
            "--start-time: expected RFC 3339 like 2026-01-31T12:00:00Z, got {t:?}"
        )));
    }
    imurig_schemas::topics::check_name(&opts.sensor_id)
        .map_err(|e| ImportError::usage(format!("--sensor-id: {e}")))?;
    Ok(())
}

/// Decides how to read the file, in the order the user reads the decisions: delimiter,
/// header, columns, timing.
pub(super) fn plan(path: &Path, what: &str, opts: &ImportOptions) -> Result<Plan, ImportError> {
    validate(opts)?;
    let mut notes = Vec::new();
    let (delimiter, delimiter_detected) = choose_delimiter(path, what, opts)?;
    let mut rows = rows::RowReader::open(path, what, delimiter, opts.skip_lines, opts.comment)?;
    let FirstRow {
        first_line,
        first,
        is_header,
        pending,
    } = read_header(&mut rows, what, opts)?;
    let (cols, header_mapping) =
        choose_columns(opts, what, first_line, &first, is_header, &mut notes)?;
    let map = columns::ColumnMap::new(cols)?;
    let timing = choose_timing(
        &map,
        opts,
        what,
        header_mapping.is_some(),
        &first,
        &mut notes,
    )?;
    let time_source = match timing {
        Timing::Column(u) => format!("column t ({u})"),
        Timing::Index(r) => format!("sample-index column n at {r} Hz"),
        Timing::Rows(r) => format!("row number at {r} Hz"),
    };
    let converter = Converter::new(map, timing, opts.accel_unit, opts.gyro_unit, opts.mag_unit);
    Ok(Plan {
        delimiter,
        delimiter_detected,
        header_mapping,
        converter,
        time_source,
        pending,
        rows,
        notes,
    })
}

/// The delimiter: given, or sniffed from the first lines (second value: it was detected).
fn choose_delimiter(
    path: &Path,
    what: &str,
    opts: &ImportOptions,
) -> Result<(Delimiter, bool), ImportError> {
    if let Some(d) = opts.delimiter {
        Ok((d, false))
    } else {
        let preview = rows::preview(path, what, opts.skip_lines, opts.comment, 20)?;
        let lines: Vec<&str> = preview.iter().map(String::as_str).collect();
        if lines.is_empty() {
            return Err(ImportError::File {
                path: what.to_owned(),
                message: "expected data lines, got none (empty file, or everything skipped or \
                          commented out)"
                    .to_owned(),
            });
        }
        let d = Delimiter::sniff(&lines).ok_or_else(|| ImportError::File {
            path: what.to_owned(),
            message: "cannot detect the delimiter: no candidate (, ; tab | whitespace) splits \
                      the first lines into the same number of fields; pass --delimiter"
                .to_owned(),
        })?;
        Ok((d, true))
    }
}

/// Reads the first row and decides whether it is a header.
fn read_header(
    rows: &mut rows::RowReader,
    what: &str,
    opts: &ImportOptions,
) -> Result<FirstRow, ImportError> {
    let mut rec = StringRecord::new();
    let Some(first_line) = rows.next_row(&mut rec)? else {
        return Err(ImportError::File {
            path: what.to_owned(),
            message: "expected data rows, got none".to_owned(),
        });
    };
    let first = rec.clone();
    let mut pending = VecDeque::new();
    let is_header = match opts.header {
        HeaderMode::Yes => true,
        HeaderMode::No => false,
        HeaderMode::Auto => {
            let second = rows.next_row(&mut rec)?;
            let fields: Vec<&str> = first.iter().collect();
            let h = match second {
                Some(_) => {
                    let s: Vec<&str> = rec.iter().collect();
                    columns::looks_like_header(&fields, Some(&s))
                }
                None => columns::looks_like_header(&fields, None),
            };
            if let Some(l) = second {
                pending.push_back((l, rec.clone()));
            }
            h
        }
    };
    if !is_header {
        pending.push_front((first_line, first.clone()));
    }
    Ok(FirstRow {
        first_line,
        first,
        is_header,
        pending,
    })
}

/// The first row of the file and what it is.
struct FirstRow {
    /// Its line number.
    first_line: u64,
    /// The row.
    first: StringRecord,
    /// Whether it is a header.
    is_header: bool,
    /// Rows read ahead that are data (the first row itself when it is not a header).
    pending: VecDeque<(u64, StringRecord)>,
}

/// The columns: `--columns`, or mapped from the header row (the mapping's description is the
/// second value); without either, an error that says how to name them.
fn choose_columns(
    opts: &ImportOptions,
    what: &str,
    first_line: u64,
    first: &StringRecord,
    is_header: bool,
    notes: &mut Vec<String>,
) -> Result<(Vec<Column>, Option<String>), ImportError> {
    let mut header_mapping = None;
    let cols = if let Some(cols) = &opts.columns {
        if is_header && first.len() != cols.len() {
            return Err(ImportError::usage(format!(
                "--columns names {} columns, but the header row (line {first_line}) has {} \
                 fields",
                cols.len(),
                first.len()
            )));
        }
        cols.clone()
    } else if is_header {
        let fields: Vec<&str> = first.iter().collect();
        let m = columns::map_header(&fields);
        if !m.unknown.is_empty() {
            notes.push(format!(
                "header columns not recognised, ignored: {}",
                m.unknown.join(", ")
            ));
        }
        let desc = m.description.clone();
        header_mapping = Some(desc.clone());
        columns::ColumnMap::new(m.columns.clone()).map_err(|e| {
            ImportError::usage(format!(
                "the header row (line {first_line}) does not map cleanly ({desc}): {e}; name \
                 the columns with --columns"
            ))
        })?;
        m.columns
    } else {
        let text: Vec<&str> = first.iter().collect();
        let text = text.join(" ");
        let hint = match text.chars().next() {
            Some(c @ ('#' | '%' | ';' | '/' | '!')) => {
                format!("; if {c:?} starts a comment, pass --comment {c:?}")
            }
            _ => String::new(),
        };
        return Err(ImportError::usage(format!(
            "{what}: no header row found (line {first_line}, {:?}, is data); name the file's {} \
             columns with --columns (e.g. --columns t,ax,ay,az,gx,gy,gz; `_` ignores a \
             column){hint}",
            text.chars().take(60).collect::<String>(),
            first.len()
        )));
    };
    Ok((cols, header_mapping))
}

/// Where time stamps come from: the time column, the sample-index column or the row number
/// (both at `--rate`).
fn choose_timing(
    map: &columns::ColumnMap,
    opts: &ImportOptions,
    what: &str,
    from_header: bool,
    first: &StringRecord,
    notes: &mut Vec<String>,
) -> Result<Timing, ImportError> {
    Ok(match (map.time, map.index, opts.rate_hz) {
        (Some(i), _, None) => {
            let suffix = from_header
                .then(|| first.get(i))
                .flatten()
                .and_then(|n| super::units::time_unit_from_suffix(&columns::normalize(n)));
            let unit = opts.time_unit.or(suffix).unwrap_or(TimeUnit::S);
            if opts.time_unit.is_none() && suffix.is_some() {
                notes.push(format!("time unit {unit} taken from the header name"));
            }
            Timing::Column(unit)
        }
        (Some(_), _, Some(_)) => {
            return Err(ImportError::usage(
                "--rate conflicts with the time column `t`: time stamps come from the column; \
                 to use --rate instead, name that column `_` in --columns",
            ));
        }
        (None, Some(_), Some(r)) => Timing::Index(r),
        (None, None, Some(r)) => Timing::Rows(r),
        (None, _, None) => {
            return Err(ImportError::usage(format!(
                "no time column in {what}: pass --rate HZ (time = {} / rate), or name the time \
                 column `t` in --columns",
                if map.index.is_some() {
                    "sample index"
                } else {
                    "row number"
                }
            )));
        }
    })
}
