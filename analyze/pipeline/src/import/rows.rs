//! The streaming row reader: one line at a time, skipping `--skip-lines` lines, blank lines and
//! comment lines (first non-blank character = `--comment`), with the exact 1-based line number
//! of every row, and a byte count for the progress bar. Only one row is held at a time, and
//! a line is read only up to [`MAX_LINE_BYTES`]: a longer one (a binary file, a log without
//! newlines) is an error naming its line, whatever its length, after at most that much memory.
//!
//! Fields are split on the delimiter and trimmed; with a character delimiter a field may be
//! double-quoted (`"a,b"`, `""` for a quote), as in RFC 4180, but a quoted field cannot span
//! lines. (The `csv` crate's reader was tried first: its record positions count from the end
//! of the previous record, so rows after comment or blank lines got the wrong line number.)

use std::cell::Cell;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::rc::Rc;

use csv::StringRecord;

use super::delimiter::Delimiter;
use super::error::{ImportError, Location};

/// A reader that counts the bytes passing through it.
struct Counting<R> {
    inner: R,
    bytes: Rc<Cell<u64>>,
}

impl<R: Read> Read for Counting<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes.set(self.bytes.get() + n as u64);
        Ok(n)
    }
}

type Source = BufReader<Counting<File>>;

/// Rows of one file, one at a time.
pub struct RowReader {
    reader: Source,
    delimiter: Delimiter,
    line: u64,
    buf: Vec<u8>,
    field: String,
    path: String,
    comment: Option<u8>,
    bytes: Rc<Cell<u64>>,
}

fn open(path: &Path, what: &str) -> Result<(Source, Rc<Cell<u64>>), ImportError> {
    let file = File::open(path).map_err(|e| ImportError::Open {
        path: what.to_owned(),
        message: format!("cannot open: {e}"),
    })?;
    let bytes = Rc::new(Cell::new(0));
    let r = BufReader::with_capacity(
        1 << 16,
        Counting {
            inner: file,
            bytes: Rc::clone(&bytes),
        },
    );
    Ok((r, bytes))
}

/// Longest line read, bytes (1 MiB): rows of a text log are far shorter.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Reads one line (with its `\n`) into `buf`, at most [`MAX_LINE_BYTES`] of it; returns the
/// bytes read (0 at the end of the file). Line `line` of `path` longer than that is an error.
fn read_line(
    r: &mut Source,
    buf: &mut Vec<u8>,
    path: &str,
    line: u64,
) -> Result<usize, ImportError> {
    buf.clear();
    let limit = MAX_LINE_BYTES as u64 + 1;
    let got = r
        .by_ref()
        .take(limit)
        .read_until(b'\n', buf)
        .map_err(|e| read_err(path, line, &e))?;
    if buf.len() > MAX_LINE_BYTES && buf.last() != Some(&b'\n') {
        return Err(ImportError::Input {
            at: Location {
                path: path.to_owned(),
                line,
                column: None,
            },
            message: format!(
                "line longer than {MAX_LINE_BYTES} bytes (the limit of one row); not a text \
                 log with one sample per line?"
            ),
        });
    }
    Ok(got)
}

fn read_err(path: &str, line: u64, e: &dyn std::fmt::Display) -> ImportError {
    ImportError::Input {
        at: Location {
            path: path.to_owned(),
            line,
            column: None,
        },
        message: format!("cannot read the line: {e}"),
    }
}

/// Skips `n` lines; returns how many were there.
fn skip_lines(r: &mut Source, n: u64, path: &str) -> Result<u64, ImportError> {
    let mut buf = Vec::new();
    for i in 0..n {
        if read_line(r, &mut buf, path, i + 1)? == 0 {
            return Ok(i);
        }
    }
    Ok(n)
}

/// Up to `max` non-blank, non-comment lines after the skipped ones (lossy UTF-8), for sniffing.
pub fn preview(
    path: &Path,
    what: &str,
    skip: u64,
    comment: Option<u8>,
    max: usize,
) -> Result<Vec<String>, ImportError> {
    let (mut r, _) = open(path, what)?;
    skip_lines(&mut r, skip, what)?;
    let mut out = Vec::new();
    let mut buf = Vec::new();
    let mut line = skip;
    while out.len() < max {
        line += 1;
        if read_line(&mut r, &mut buf, what, line)? == 0 {
            break;
        }
        let s = String::from_utf8_lossy(&buf);
        let s = s.trim_end_matches(['\n', '\r']);
        if s.trim().is_empty() || is_comment(s, comment) {
            continue;
        }
        out.push(s.to_owned());
    }
    Ok(out)
}

fn is_comment(line: &str, comment: Option<u8>) -> bool {
    comment.is_some_and(|c| line.trim_start().as_bytes().first() == Some(&c))
}

impl RowReader {
    /// Opens `path` (named `what` in errors) after skipping `skip` lines.
    pub fn open(
        path: &Path,
        what: &str,
        delimiter: Delimiter,
        skip: u64,
        comment: Option<u8>,
    ) -> Result<Self, ImportError> {
        let (mut reader, bytes) = open(path, what)?;
        let line = skip_lines(&mut reader, skip, what)?;
        Ok(Self {
            reader,
            delimiter,
            line,
            buf: Vec::new(),
            field: String::new(),
            path: what.to_owned(),
            comment,
            bytes,
        })
    }

    /// Bytes read from the file so far.
    pub fn bytes_read(&self) -> u64 {
        self.bytes.get()
    }

    /// Reads the next row into `rec`; returns its 1-based line number, or `None` at the end.
    pub fn next_row(&mut self, rec: &mut StringRecord) -> Result<Option<u64>, ImportError> {
        loop {
            self.line += 1;
            if read_line(&mut self.reader, &mut self.buf, &self.path, self.line)? == 0 {
                return Ok(None);
            }
            let s =
                std::str::from_utf8(&self.buf).map_err(|e| read_err(&self.path, self.line, &e))?;
            let s = s.trim_end_matches(['\n', '\r']);
            if s.trim().is_empty() || is_comment(s, self.comment) {
                continue;
            }
            rec.clear();
            match self.delimiter {
                Delimiter::Whitespace => {
                    for f in s.split_whitespace() {
                        rec.push_field(f);
                    }
                }
                Delimiter::Char(d) => {
                    split_quoted(s, char::from(d), rec, &mut self.field).map_err(|message| {
                        ImportError::Input {
                            at: Location {
                                path: self.path.clone(),
                                line: self.line,
                                column: None,
                            },
                            message,
                        }
                    })?;
                }
            }
            return Ok(Some(self.line));
        }
    }
}

/// Splits `line` on `d` into trimmed fields; a field may be double-quoted (`""` = a quote).
fn split_quoted(
    line: &str,
    d: char,
    rec: &mut StringRecord,
    field: &mut String,
) -> Result<(), String> {
    let mut rest = line;
    loop {
        let trimmed = rest.trim_start_matches(|c: char| c != d && c.is_whitespace());
        if let Some(q) = trimmed.strip_prefix('"') {
            field.clear();
            let mut chars = q.char_indices();
            let after = loop {
                match chars.next() {
                    Some((i, '"')) => {
                        if q[i + 1..].starts_with('"') {
                            field.push('"');
                            chars.next();
                        } else {
                            break &q[i + 1..];
                        }
                    }
                    Some((_, c)) => field.push(c),
                    None => {
                        return Err(format!(
                            "field {}: a quoted field is not closed on this line",
                            rec.len() + 1
                        ));
                    }
                }
            };
            rec.push_field(field.trim());
            let after = after.trim_start_matches(|c: char| c != d && c.is_whitespace());
            match after.strip_prefix(d) {
                Some(r) => rest = r,
                None if after.is_empty() => return Ok(()),
                None => {
                    return Err(format!(
                        "field {}: expected a delimiter after the closing quote, got {:?}",
                        rec.len(),
                        after.chars().next().unwrap_or(' ')
                    ));
                }
            }
        } else if let Some((f, r)) = trimmed.split_once(d) {
            rec.push_field(f.trim());
            rest = r;
        } else {
            rec.push_field(trimmed.trim());
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(line: &str, d: char) -> Result<Vec<String>, String> {
        let mut rec = StringRecord::new();
        let mut f = String::new();
        split_quoted(line, d, &mut rec, &mut f)?;
        Ok(rec.iter().map(str::to_owned).collect())
    }

    #[test]
    fn splits_quoted_fields() {
        assert_eq!(split("1, 2 ,3", ',').unwrap(), ["1", "2", "3"]);
        assert_eq!(split("a,,b,", ',').unwrap(), ["a", "", "b", ""]);
        assert_eq!(
            split(r#" "x,y" ,"say ""hi""",3"#, ',').unwrap(),
            ["x,y", r#"say "hi""#, "3"]
        );
        assert_eq!(split("1\t\t2", '\t').unwrap(), ["1", "", "2"]);
        assert!(split(r#"1,"open"#, ',').unwrap_err().contains("not closed"));
        assert!(
            split(r#""a"b,1"#, ',')
                .unwrap_err()
                .contains("after the closing quote")
        );
    }
}
