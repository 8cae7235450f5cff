//! The self-contained HTML report: one file, inline CSS, figures embedded as inline SVG, a
//! table of contents of in-page anchors, no scripts and no external resources (so it opens
//! offline and in headless browsers without console errors). [`write()`] writes the document
//! one part at a time and reads each figure's SVG file back as it is reached, so that the
//! document (whose figures grow with the number of sessions) is never whole in memory.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::table::{Table, html_escape};

/// The SVG document of a figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Svg {
    /// The text itself.
    Inline(String),
    /// An SVG file (a plot the report wrote), read when the document is written.
    File(PathBuf),
}

/// One section of the report.
#[derive(Debug, Clone, Default)]
pub struct Section {
    /// Anchor id.
    pub id: String,
    /// Heading.
    pub title: String,
    /// Introductory paragraph(s), plain text.
    pub intro: String,
    /// Sub-sections.
    pub parts: Vec<Part>,
}

/// A sub-section: tables and figures about one group or session.
#[derive(Debug, Clone, Default)]
pub struct Part {
    /// Anchor id.
    pub id: String,
    /// Heading.
    pub title: String,
    /// Tables.
    pub tables: Vec<Table>,
    /// SVG documents (embedded inline) with captions.
    pub figures: Vec<(String, Svg)>,
    /// Extra paragraphs (plain text).
    pub paragraphs: Vec<String>,
    /// Preformatted text (spec file).
    pub pre: Option<String>,
    /// Folded into `<details>` (`Some(open)`), or shown as is (`None`).
    pub fold: Option<bool>,
}

/// The first screen: the verdict line, the pooled calibration table and links to the files.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    /// True when every calibration passes.
    pub ok: bool,
    /// The verdict line.
    pub verdict: String,
    /// The pooled calibration table.
    pub table: Table,
    /// Links to the report's files: (relative path, what it is).
    pub links: Vec<(String, String)>,
}

/// Tables with more rows than this are folded into `<details>` (the full table is also in
/// `tables/<id>.csv`).
pub const FOLD_ROWS: usize = 12;

// Okabe-Ito colours: bluish green #009E73 for pass, vermillion #D55E00 for fail, orange
// #E69F00 for information, as light backgrounds; the words PASS/FAIL carry the meaning too.
const CSS: &str = "body{font-family:'DejaVu Sans',Arial,sans-serif;margin:1em auto;max-width:1280px;\
padding:0 0.5em;color:#222}h1{margin:0.2em 0;font-size:1.6em}\
table{border-collapse:collapse;margin:0.5em 0 1em;font-size:0.75em}\
.wide{overflow-x:auto}\
th,td{border:1px solid #bbb;padding:2px 6px;text-align:right}td{white-space:nowrap}td.fail{white-space:normal;min-width:14em}th{background:#eee}\
td:first-child,th:first-child{text-align:left}td.pass{background:#c6ebdf}td.fail{background:#f5d0b8}\
td.info{background:#fbeacb}#summary table{font-size:0.67em}#summary td,#summary th{padding:2px 3px}figure{margin:0.5em 0}\
figure svg{max-width:100%;height:auto;border:1px solid #ddd}\
.note{color:#555;font-size:0.85em}.verdict{font-size:1.15em;font-weight:bold;padding:0.3em 0.6em;\
border-left:6px solid #009E73;background:#eef8f4}.verdict.bad{border-color:#D55E00;background:#fbeee6}\
nav ul{line-height:1.4;margin:0.3em 0}nav>ul>li{display:inline;margin-right:1.2em}\
nav ul{margin:0.2em 0}details>summary{cursor:pointer;font-weight:bold;margin:0.3em 0}\
pre{background:#f6f6f6;padding:1em;overflow-x:auto}";

fn strip_xml_decl(svg: &str) -> &str {
    let s = svg.trim_start();
    if s.starts_with("<?xml")
        && let Some(end) = s.find("?>")
    {
        return s[end + 2..].trim_start();
    }
    s
}

/// `<li><a href="#id">title</a>`, the `</li>` left to the caller.
fn toc_link(out: &mut String, id: &str, title: &str) {
    let _ = write!(out, "<li><a href=\"#{id}\">{}</a>", html_escape(title));
}

/// `<section id="id">` and its `<h{level}>` heading.
fn open_section(out: &mut String, level: u8, id: &str, title: &str) {
    let _ = writeln!(
        out,
        "<section id=\"{id}\">\n<h{level}>{}</h{level}>",
        html_escape(title)
    );
}

/// The verdict line, the calibration table and the file links (the first screen).
fn render_summary(out: &mut String, s: &Summary) {
    open_section(out, 2, "summary", "Summary");
    let class = if s.ok { "verdict" } else { "verdict bad" };
    let _ = writeln!(out, "<p class=\"{class}\">{}</p>", html_escape(&s.verdict));
    let _ = writeln!(
        out,
        "<h4 id=\"table-{}\">{}</h4>",
        s.table.id,
        html_escape(&s.table.title)
    );
    out.push_str("<div class=\"wide\">\n");
    s.table.write_html(out);
    out.push_str("</div>\n");
    if !s.table.note.is_empty() {
        let _ = writeln!(out, "<p class=\"note\">{}</p>", html_escape(&s.table.note));
    }
    out.push_str("<p class=\"note\">Files: ");
    let links: Vec<String> = s
        .links
        .iter()
        .map(|(href, what)| {
            format!(
                "<a href=\"{}\">{}</a> ({})",
                html_escape(href),
                html_escape(href),
                html_escape(what)
            )
        })
        .collect();
    out.push_str(&links.join(" · "));
    out.push_str("</p>\n</section>\n");
}

/// The contents: one line of sections, and every part folded under it.
fn render_toc(out: &mut String, sections: &[Section]) {
    out.push_str("<nav id=\"toc\">\n<ul>\n");
    toc_link(out, "summary", "Summary");
    out.push_str("</li>\n");
    for s in sections {
        toc_link(out, &s.id, &s.title);
        out.push_str("</li>\n");
    }
    out.push_str("</ul>\n<details><summary>All parts</summary>\n<ul>\n");
    for s in sections.iter().filter(|s| !s.parts.is_empty()) {
        toc_link(out, &s.id, &s.title);
        out.push_str("\n<ul>\n");
        for p in &s.parts {
            toc_link(out, &p.id, &p.title);
            out.push_str("</li>\n");
        }
        out.push_str("</ul>\n</li>\n");
    }
    out.push_str("</ul>\n</details>\n</nav>\n");
}

/// One table with its title and note; folded when longer than [`FOLD_ROWS`].
fn render_table(out: &mut String, t: &Table) {
    let long = t.rows.len() > FOLD_ROWS;
    if long {
        let _ = writeln!(
            out,
            "<details id=\"table-{}\"><summary>{} ({} rows; also tables/{}.csv)</summary>",
            t.id,
            html_escape(&t.title),
            t.rows.len(),
            t.id
        );
    } else {
        let _ = writeln!(
            out,
            "<h4 id=\"table-{}\">{}</h4>",
            t.id,
            html_escape(&t.title)
        );
    }
    if !t.note.is_empty() {
        let _ = writeln!(out, "<p class=\"note\">{}</p>", html_escape(&t.note));
    }
    out.push_str("<div class=\"wide\">\n");
    t.write_html(out);
    out.push_str("</div>\n");
    if long {
        out.push_str("</details>\n");
    }
}

/// One part: a section with its paragraphs, tables, figures and preformatted text; inside
/// `<details>` when folded. Fails when a figure's SVG file cannot be read.
fn render_part(out: &mut String, p: &Part) -> Result<()> {
    let _ = writeln!(out, "<section id=\"{}\">", p.id);
    match p.fold {
        Some(open) => {
            let _ = writeln!(
                out,
                "<details{}><summary>{}</summary>",
                if open { " open" } else { "" },
                html_escape(&p.title)
            );
        }
        None => {
            let _ = writeln!(out, "<h3>{}</h3>", html_escape(&p.title));
        }
    }
    for para in &p.paragraphs {
        let _ = writeln!(out, "<p>{}</p>", html_escape(para));
    }
    for t in &p.tables {
        render_table(out, t);
    }
    for (caption, svg) in &p.figures {
        let file;
        let text = match svg {
            Svg::Inline(t) => t.as_str(),
            Svg::File(path) => {
                // A plot this report wrote: failing to read it back fails writing the report.
                file = std::fs::read_to_string(path).map_err(|e| Error::output(path, e))?;
                file.as_str()
            }
        };
        let _ = writeln!(
            out,
            "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>",
            strip_xml_decl(text),
            html_escape(caption)
        );
    }
    if let Some(pre) = &p.pre {
        let _ = writeln!(out, "<pre>{}</pre>", html_escape(pre));
    }
    if p.fold.is_some() {
        out.push_str("</details>\n");
    }
    out.push_str("</section>\n");
    Ok(())
}

/// Renders the whole document (title, summary on the first screen, contents, sections)
/// piece by piece: `emit` receives the text so far after each part and clears it.
fn render_with(
    title: &str,
    subtitle: &str,
    summary: &Summary,
    sections: &[Section],
    emit: &mut dyn FnMut(&mut String) -> Result<()>,
) -> Result<()> {
    let mut out = String::new();
    let _ = write!(
        out,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <link rel=\"icon\" href=\"data:,\">\n<title>{}</title>\n<style>{CSS}</style>\n</head>\n<body>\n\
         <h1>{}</h1>\n<p class=\"note\">{}</p>\n",
        html_escape(title),
        html_escape(title),
        html_escape(subtitle)
    );
    render_summary(&mut out, summary);
    render_toc(&mut out, sections);
    for s in sections {
        open_section(&mut out, 2, &s.id, &s.title);
        if !s.intro.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", html_escape(&s.intro));
        }
        for p in &s.parts {
            render_part(&mut out, p)?;
            emit(&mut out)?;
        }
        out.push_str("</section>\n");
    }
    out.push_str("</body>\n</html>\n");
    emit(&mut out)
}

/// The whole document as one string.
pub fn render(
    title: &str,
    subtitle: &str,
    summary: &Summary,
    sections: &[Section],
) -> Result<String> {
    let mut doc = String::new();
    render_with(title, subtitle, summary, sections, &mut |part| {
        doc.push_str(part);
        part.clear();
        Ok(())
    })?;
    Ok(doc)
}

/// Writes the whole document to `path`, one part at a time (see the module docs).
pub fn write(
    path: &Path,
    title: &str,
    subtitle: &str,
    summary: &Summary,
    sections: &[Section],
) -> Result<()> {
    let file = std::fs::File::create(path).map_err(|e| Error::output(path, e))?;
    let mut w = std::io::BufWriter::new(file);
    render_with(title, subtitle, summary, sections, &mut |part| {
        w.write_all(part.as_bytes())
            .map_err(|e| Error::output(path, e))?;
        part.clear();
        Ok(())
    })?;
    w.flush().map_err(|e| Error::output(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toc_links_every_section_and_part() {
        let sections = vec![Section {
            id: "fleet".into(),
            title: "Fleet <overview>".into(),
            intro: "x".into(),
            parts: vec![Part {
                id: "p1".into(),
                title: "part".into(),
                figures: vec![(
                    "cap".into(),
                    Svg::Inline("<?xml version=\"1.0\"?>\n<svg></svg>".into()),
                )],
                ..Part::default()
            }],
        }];
        let html = render("t", "s", &Summary::default(), &sections).unwrap();
        assert!(html.contains("<a href=\"#fleet\">Fleet &lt;overview&gt;</a>"));
        assert!(html.contains("<a href=\"#p1\">part</a>"));
        assert!(html.contains("<section id=\"p1\">"));
        assert!(html.contains("<section id=\"summary\">"));
        assert!(html.contains("<figure>\n<svg></svg>"));
        assert!(!html.contains("<script"));
    }
}
