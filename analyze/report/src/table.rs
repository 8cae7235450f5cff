//! A plain table (title, note, header, rows of strings) rendered three ways: CSV for machines,
//! Markdown for reading in a repository, and an HTML fragment for the report.

use std::fmt::Write as _;

/// One table of the report. Every cell is already formatted text; numbers in CSV tables are
/// written with full precision so tests and notebooks can recompute them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Table {
    /// File stem and HTML anchor (`[a-z0-9_-]`).
    pub id: String,
    /// Title shown above the table.
    pub title: String,
    /// A sentence shown under the title (units, convention, in-sample warning).
    pub note: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows; each has `header.len()` cells.
    pub rows: Vec<Vec<String>>,
    /// A column of relative file paths, rendered as links (text `JSON`) in HTML.
    pub link_column: Option<usize>,
}

impl Table {
    /// An empty table with the given header.
    pub fn new(id: impl Into<String>, title: impl Into<String>, header: &[&str]) -> Self {
        Self {
            id: slug(&id.into()),
            title: title.into(),
            note: String::new(),
            header: header.iter().map(|s| (*s).to_owned()).collect(),
            rows: Vec::new(),
            link_column: None,
        }
    }

    /// Renders column `col` (relative file paths) as links in HTML.
    #[must_use]
    pub fn with_links(mut self, col: usize) -> Self {
        self.link_column = Some(col);
        self
    }

    /// Sets the note.
    #[must_use]
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }

    /// Appends a row (shorter rows are padded with empty cells).
    pub fn push(&mut self, mut row: Vec<String>) {
        row.resize(self.header.len(), String::new());
        self.rows.push(row);
    }

    /// RFC 4180 CSV with a header line.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let line = |cells: &[String]| {
            cells
                .iter()
                .map(|c| csv_cell(c))
                .collect::<Vec<_>>()
                .join(",")
        };
        out.push_str(&line(&self.header));
        out.push('\n');
        for r in &self.rows {
            out.push_str(&line(r));
            out.push('\n');
        }
        out
    }

    /// GitHub-flavoured Markdown with the title as a heading and the note as a paragraph.
    pub fn to_markdown(&self) -> String {
        let mut out = format!("### {}\n\n", self.title);
        if !self.note.is_empty() {
            let _ = writeln!(out, "{}\n", self.note);
        }
        let esc = |s: &str| s.replace('|', "\\|");
        let _ = writeln!(
            out,
            "| {} |",
            self.header
                .iter()
                .map(|h| esc(h))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(out, "|{}|", vec!["---"; self.header.len()].join("|"));
        for r in &self.rows {
            let _ = writeln!(
                out,
                "| {} |",
                r.iter().map(|c| esc(c)).collect::<Vec<_>>().join(" | ")
            );
        }
        out
    }

    /// An HTML `<table>` (title and note are written by the caller's section).
    pub fn to_html(&self) -> String {
        let mut out = String::new();
        self.write_html(&mut out);
        out
    }

    /// [`Table::to_html`] appended to `out` (a long table is not built twice).
    pub fn write_html(&self, out: &mut String) {
        out.push_str("<table>\n<thead><tr>");
        for h in &self.header {
            let _ = write!(out, "<th>{}</th>", html_escape(h));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            out.push_str("<tr>");
            for (k, c) in r.iter().enumerate() {
                let class = match c.as_str() {
                    "PASS" => " class=\"pass\"",
                    s if s.starts_with("FAIL") => " class=\"fail\"",
                    s if s.starts_with("outside") => " class=\"info\"",
                    _ => "",
                };
                let c = html_escape(c);
                if self.link_column == Some(k) && !c.is_empty() {
                    let _ = write!(out, "<td{class}><a href=\"{c}\">JSON</a></td>");
                } else {
                    let _ = write!(out, "<td{class}>{c}</td>");
                }
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n");
    }
}

fn csv_cell(c: &str) -> String {
    if c.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", c.replace('"', "\"\""))
    } else {
        c.to_owned()
    }
}

/// Escapes `& < > "` for HTML text and attributes.
pub fn html_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

/// Lower-case ASCII letters, digits, `-` and `_`; everything else becomes `_`.
pub fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_csv_markdown_and_html_with_escaping() {
        let mut t = Table::new("A b", "Title", &["x", "y"]).with_note("note");
        t.push(vec!["1,5".into(), "a|b".into()]);
        t.push(vec!["<i>".into()]);
        assert_eq!(t.id, "a_b");
        assert_eq!(t.to_csv(), "x,y\n\"1,5\",a|b\n<i>,\n");
        let md = t.to_markdown();
        assert!(md.contains("| 1,5 | a\\|b |"), "{md}");
        assert!(md.contains("|---|---|"));
        let html = t.to_html();
        assert!(html.contains("<td>&lt;i&gt;</td>"));
    }
}
