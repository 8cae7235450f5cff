//! The self-contained HTML report: one file, inline CSS, figures embedded as inline SVG, a
//! table of contents of in-page anchors, no scripts and no external resources (so it opens
//! offline and in headless browsers without console errors).

use std::fmt::Write as _;

use crate::table::{Table, html_escape};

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
    /// Inline SVG documents with captions.
    pub figures: Vec<(String, String)>,
    /// Extra paragraphs (plain text).
    pub paragraphs: Vec<String>,
    /// Preformatted text (spec file).
    pub pre: Option<String>,
}

const CSS: &str = "body{font-family:'DejaVu Sans',Arial,sans-serif;margin:2em auto;max-width:1200px;\
padding:0 1em;color:#222}table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.85em}\
th,td{border:1px solid #bbb;padding:3px 7px;text-align:right}th{background:#eee}\
td:first-child,th:first-child{text-align:left}td.pass{background:#d8f5d0}td.fail{background:#f8d0d0}\
figure{margin:1em 0}figure svg{max-width:100%;height:auto;border:1px solid #ddd}\
.note{color:#555;font-size:0.9em}nav ul{line-height:1.5}pre{background:#f6f6f6;padding:1em;\
overflow-x:auto}";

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

/// Renders the whole document.
pub fn render(title: &str, subtitle: &str, sections: &[Section]) -> String {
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
    out.push_str("<nav id=\"toc\">\n<h2>Contents</h2>\n<ul>\n");
    for s in sections {
        toc_link(&mut out, &s.id, &s.title);
        if !s.parts.is_empty() {
            out.push_str("\n<ul>\n");
            for p in &s.parts {
                toc_link(&mut out, &p.id, &p.title);
                out.push_str("</li>\n");
            }
            out.push_str("</ul>\n");
        }
        out.push_str("</li>\n");
    }
    out.push_str("</ul>\n</nav>\n");
    for s in sections {
        open_section(&mut out, 2, &s.id, &s.title);
        if !s.intro.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", html_escape(&s.intro));
        }
        for p in &s.parts {
            open_section(&mut out, 3, &p.id, &p.title);
            for para in &p.paragraphs {
                let _ = writeln!(out, "<p>{}</p>", html_escape(para));
            }
            for t in &p.tables {
                let _ = writeln!(
                    out,
                    "<h4 id=\"table-{}\">{}</h4>",
                    t.id,
                    html_escape(&t.title)
                );
                if !t.note.is_empty() {
                    let _ = writeln!(out, "<p class=\"note\">{}</p>", html_escape(&t.note));
                }
                out.push_str(&t.to_html());
            }
            for (caption, svg) in &p.figures {
                let _ = writeln!(
                    out,
                    "<figure>\n{}\n<figcaption>{}</figcaption>\n</figure>",
                    strip_xml_decl(svg),
                    html_escape(caption)
                );
            }
            if let Some(pre) = &p.pre {
                let _ = writeln!(out, "<pre>{}</pre>", html_escape(pre));
            }
            out.push_str("</section>\n");
        }
        out.push_str("</section>\n");
    }
    out.push_str("</body>\n</html>\n");
    out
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
                figures: vec![("cap".into(), "<?xml version=\"1.0\"?>\n<svg></svg>".into())],
                ..Part::default()
            }],
        }];
        let html = render("t", "s", &sections);
        assert!(html.contains("<a href=\"#fleet\">Fleet &lt;overview&gt;</a>"));
        assert!(html.contains("<a href=\"#p1\">part</a>"));
        assert!(html.contains("<section id=\"p1\">"));
        assert!(html.contains("<figure>\n<svg></svg>"));
        assert!(!html.contains("<script"));
    }
}
