//! Field delimiters: parsing `--delimiter` and sniffing one from the first lines of a file.
//!
//! Sniffing tries `,` `;` tab `|` and runs of whitespace, in that order. A candidate qualifies
//! when it splits at least [`SNIFF_MIN_CONSISTENCY`] of the sampled lines into the same number
//! (at least 2) of fields; among those the one with the highest share of agreeing lines times
//! the share of their fields (after the first line, which may be a header) that are numbers
//! wins, and ties go to the earlier candidate. So `1.0, 2.0` is comma-separated (not
//! whitespace) and `1.0<TAB>2.0` is tab-separated.

use std::fmt;

use super::error::ImportError;

/// How fields are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// One ASCII byte (`,`, `;`, tab, `|`, ...); fields may be quoted (`"a,b"`).
    Char(u8),
    /// One or more spaces or tabs; no quoting.
    Whitespace,
}

impl Delimiter {
    /// The candidates sniffing tries, in order of preference.
    pub const CANDIDATES: [Delimiter; 5] = [
        Delimiter::Char(b','),
        Delimiter::Char(b';'),
        Delimiter::Char(b'\t'),
        Delimiter::Char(b'|'),
        Delimiter::Whitespace,
    ];

    /// Parses `--delimiter`: `auto` (returns `None`), `whitespace`, `tab`, `comma`,
    /// `semicolon`, `pipe`, `space` (exactly one space) or any single ASCII character.
    pub fn parse_option(s: &str) -> Result<Option<Self>, ImportError> {
        let d = match s {
            "auto" => return Ok(None),
            "whitespace" | "ws" => Self::Whitespace,
            "tab" | "\\t" | "\t" => Self::Char(b'\t'),
            "comma" => Self::Char(b','),
            "semicolon" => Self::Char(b';'),
            "pipe" => Self::Char(b'|'),
            "space" => Self::Char(b' '),
            _ if s.len() == 1 && s.is_ascii() && !s.starts_with('"') => Self::Char(s.as_bytes()[0]),
            _ => {
                return Err(ImportError::usage(format!(
                    "--delimiter: expected one ASCII character, tab, whitespace or auto, got {s:?}"
                )));
            }
        };
        Ok(Some(d))
    }

    /// Splits one line (no quoting; for sniffing and the whitespace reader).
    pub fn split<'a>(self, line: &'a str) -> Box<dyn Iterator<Item = &'a str> + 'a> {
        match self {
            Self::Whitespace => Box::new(line.split_whitespace()),
            Self::Char(c) => Box::new(line.split(char::from(c)).map(str::trim)),
        }
    }

    /// Picks the delimiter for `lines` (data lines, comments already removed), or `None` when
    /// no candidate splits most of them into the same number (two or more) of fields.
    pub fn sniff(lines: &[&str]) -> Option<Self> {
        let lines: Vec<&str> = lines
            .iter()
            .copied()
            .filter(|l| !l.trim().is_empty())
            .collect();
        if lines.is_empty() {
            return None;
        }
        let mut best: Option<(Self, f64)> = None;
        for d in Self::CANDIDATES {
            let counts: Vec<usize> = lines.iter().map(|l| d.split(l).count()).collect();
            // The most common field count (the larger on a tie), and how many lines have it.
            let mut mode = (0usize, 0usize);
            for &c in &counts {
                let n = counts.iter().filter(|&&x| x == c).count();
                if n > mode.1 || (n == mode.1 && c > mode.0) {
                    mode = (c, n);
                }
            }
            let consistency = mode.1 as f64 / lines.len() as f64;
            if mode.0 < 2 || consistency < SNIFF_MIN_CONSISTENCY {
                continue;
            }
            let (mut numeric, mut total) = (0usize, 0usize);
            let body = lines.iter().zip(&counts).skip(usize::from(lines.len() > 1));
            for (l, _) in body.filter(|&(_, &c)| c == mode.0) {
                for f in d.split(l) {
                    total += 1;
                    if f.parse::<f64>().is_ok() {
                        numeric += 1;
                    }
                }
            }
            let score = consistency * numeric as f64 / total.max(1) as f64;
            if best.is_none_or(|(_, s)| score > s) {
                best = Some((d, score));
            }
        }
        best.map(|(d, _)| d)
    }
}

/// Share of the sampled lines that must agree on the field count, so that a stray comment or
/// one short row among the first lines does not defeat sniffing.
pub const SNIFF_MIN_CONSISTENCY: f64 = 0.75;

impl fmt::Display for Delimiter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Whitespace => f.write_str("whitespace"),
            Self::Char(b'\t') => f.write_str("tab"),
            Self::Char(b' ') => f.write_str("space"),
            Self::Char(c) => write!(f, "{}", char::from(*c)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_common_formats() {
        let ws = [
            "   2.98e-02   3.3108e+04   3.33e+04",
            "   3.98e-02   3.3096e+04   3.34e+04",
        ];
        assert_eq!(Delimiter::sniff(&ws), Some(Delimiter::Whitespace));
        let csv = ["t,ax,ay", "1.0, 2.0, 3.0", "2.0, 2.0, 3.0"];
        assert_eq!(Delimiter::sniff(&csv), Some(Delimiter::Char(b',')));
        let tab = ["t\tax\tay", "1.0\t2.0\t3.0"];
        assert_eq!(Delimiter::sniff(&tab), Some(Delimiter::Char(b'\t')));
        let semi = ["t;ax;ay", "1.5;2;3", "1.6;2;3"];
        assert_eq!(Delimiter::sniff(&semi), Some(Delimiter::Char(b';')));
        let pipe = ["1|2|3", "4|5|6"];
        assert_eq!(Delimiter::sniff(&pipe), Some(Delimiter::Char(b'|')));
        assert_eq!(Delimiter::sniff(&["justone", "field"]), None);
        // One short row or stray line among many does not defeat sniffing.
        let mut lines = vec!["t,ax,ay"; 1];
        lines.extend(["1,2,3"; 8]);
        lines.push("1,2");
        lines.push("# note");
        assert_eq!(Delimiter::sniff(&lines), Some(Delimiter::Char(b',')));
        assert_eq!(Delimiter::sniff(&[]), None);
    }

    #[test]
    fn parses_the_option() {
        assert_eq!(Delimiter::parse_option("auto").unwrap(), None);
        assert_eq!(
            Delimiter::parse_option("tab").unwrap(),
            Some(Delimiter::Char(b'\t'))
        );
        assert_eq!(
            Delimiter::parse_option(";").unwrap(),
            Some(Delimiter::Char(b';'))
        );
        assert_eq!(
            Delimiter::parse_option("whitespace").unwrap(),
            Some(Delimiter::Whitespace)
        );
        assert!(Delimiter::parse_option(",,").is_err());
    }
}
