//! Streaming row readers: the `csv` crate for single-character delimiters (quoting, trimming),
//! a line reader for `whitespace`. Both skip `--skip-lines` lines, blank lines and comment
//! lines, report the 1-based line number of every row, and count bytes for the progress bar.
//! Only one row is held at a time.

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

enum Inner {
    Csv(csv::Reader<Source>),
    Lines {
        reader: Source,
        line: u64,
        buf: Vec<u8>,
    },
}

/// Rows of one file, one at a time.
pub struct RowReader {
    inner: Inner,
    path: String,
    skipped_lines: u64,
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
        buf.clear();
        let got = r
            .read_until(b'\n', &mut buf)
            .map_err(|e| read_err(path, i + 1, &e))?;
        if got == 0 {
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
        buf.clear();
        line += 1;
        if r.read_until(b'\n', &mut buf)
            .map_err(|e| read_err(what, line, &e))?
            == 0
        {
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
        let (mut r, bytes) = open(path, what)?;
        let skipped_lines = skip_lines(&mut r, skip, what)?;
        let inner = match delimiter {
            Delimiter::Char(d) => Inner::Csv(
                csv::ReaderBuilder::new()
                    .delimiter(d)
                    .has_headers(false)
                    .flexible(true)
                    .trim(csv::Trim::All)
                    .comment(comment)
                    .from_reader(r),
            ),
            Delimiter::Whitespace => Inner::Lines {
                reader: r,
                line: skipped_lines,
                buf: Vec::new(),
            },
        };
        Ok(Self {
            inner,
            path: what.to_owned(),
            skipped_lines,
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
        match &mut self.inner {
            Inner::Csv(r) => {
                let ok = r.read_record(rec).map_err(|e| {
                    let line = e.position().map_or(0, csv::Position::line);
                    read_err(&self.path, self.skipped_lines + line, &e)
                })?;
                if !ok {
                    return Ok(None);
                }
                let line = rec.position().map_or(0, csv::Position::line);
                Ok(Some(self.skipped_lines + line))
            }
            Inner::Lines { reader, line, buf } => loop {
                buf.clear();
                *line += 1;
                let got = reader
                    .read_until(b'\n', buf)
                    .map_err(|e| read_err(&self.path, *line, &e))?;
                if got == 0 {
                    return Ok(None);
                }
                let s = std::str::from_utf8(buf).map_err(|e| read_err(&self.path, *line, &e))?;
                let s = s.trim_end_matches(['\n', '\r']);
                if s.trim().is_empty() || is_comment(s, self.comment) {
                    continue;
                }
                rec.clear();
                for f in s.split_whitespace() {
                    rec.push_field(f);
                }
                return Ok(Some(*line));
            },
        }
    }
}
