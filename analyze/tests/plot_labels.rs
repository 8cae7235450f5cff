//! No two text labels of a plot overlap (issue 14: tick labels on the percent and residual
//! plots used to run into each other). Every SVG the report writes (percent errors,
//! repeatability, residuals, timelines) and every Allan figure of `noise` is checked: each
//! unrotated `<text>` gets a box from its anchor, font size and length (0.55 em per
//! character, the average advance of a sans-serif font over digits and letters), and no two
//! boxes may intersect by more than a pixel (the same text drawn twice at the very same place
//! counts as one label). The checker itself is tested on labels that do
//! overlap.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{SessionSpec, write_session};

/// One label's box, px.
#[derive(Debug)]
struct Label {
    text: String,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    Some(tag[i..j].to_owned())
}

/// The unrotated, non-empty text labels of an SVG document.
fn labels(svg: &str) -> Vec<Label> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let Some(close) = rest.find('>') else { break };
        let tag = &rest[..close];
        let Some(end) = rest.find("</text>") else {
            break;
        };
        let text = rest[close + 1..end].trim().to_owned();
        rest = &rest[end..];
        if text.is_empty() || attr(tag, "transform").is_some() {
            continue;
        }
        let num = |k| attr(tag, k).and_then(|v| v.parse::<f64>().ok()).unwrap();
        let (x, y, size) = (num("x"), num("y"), num("font-size"));
        let w = text.chars().count() as f64 * size * 0.55;
        let x0 = match attr(tag, "text-anchor").as_deref() {
            Some("middle") => x - w / 2.0,
            Some("end") => x - w,
            _ => x,
        };
        out.push(Label {
            text,
            x0,
            x1: x0 + w,
            y0: y - size / 2.0,
            y1: y + size / 2.0,
        });
    }
    out
}

/// Pairs of labels whose boxes intersect by more than 1 px in both directions.
fn overlaps(svg: &str) -> Vec<(String, String)> {
    let at = |l: &Label| {
        format!(
            "{:?} at x {:.0}..{:.0}, y {:.0}..{:.0}",
            l.text, l.x0, l.x1, l.y0, l.y1
        )
    };
    let l = labels(svg);
    let mut out = Vec::new();
    for (i, a) in l.iter().enumerate() {
        for b in &l[i + 1..] {
            // The same text drawn twice at the same place (plotters repeats a log-axis tick
            // that is a key point twice) reads as one label.
            if a.text == b.text && (a.x0 - b.x0).abs() < 0.5 && (a.y0 - b.y0).abs() < 0.5 {
                continue;
            }
            let dx = a.x1.min(b.x1) - a.x0.max(b.x0);
            let dy = a.y1.min(b.y1) - a.y0.max(b.y0);
            if dx > 1.0 && dy > 1.0 {
                out.push((at(a), at(b)));
            }
        }
    }
    out
}

fn svgs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    v.sort();
    v
}

#[test]
fn the_checker_sees_overlapping_labels() {
    let t = |x: u32, y: u32, s: &str| {
        format!(
            "<text x=\"{x}\" y=\"{y}\" text-anchor=\"middle\" font-size=\"12\">\n{s}\n</text>\n"
        )
    };
    let crowded = format!(
        "<svg>{}{}</svg>",
        t(100, 50, "0.0001"),
        t(120, 50, "0.0002")
    );
    assert_eq!(overlaps(&crowded).len(), 1, "{:?}", labels(&crowded));
    let spaced = format!(
        "<svg>{}{}</svg>",
        t(100, 50, "0.0001"),
        t(160, 50, "0.0002")
    );
    assert!(overlaps(&spaced).is_empty());
    let twice = format!("<svg>{}{}</svg>", t(100, 50, "1e-2"), t(100, 50, "1e-2"));
    assert!(overlaps(&twice).is_empty(), "one label drawn twice");
    let stacked = format!(
        "<svg>{}{}</svg>",
        t(100, 50, "0.0001"),
        t(100, 70, "0.0002")
    );
    assert!(overlaps(&stacked).is_empty());
}

#[test]
fn no_plot_of_the_report_or_of_noise_has_overlapping_labels() {
    let dir = tempfile::tempdir().unwrap();
    let sessions: Vec<PathBuf> = (0..3)
        .map(|k| {
            let mut spec = SessionSpec::new(&format!("run{k}"), 40 + k);
            spec.run_index = k as u32;
            write_session(&spec, &dir.path().join(format!("run{k}.mcap")))
        })
        .collect();
    let bin = env!("CARGO_BIN_EXE_imurig-analyze");
    let rep = dir.path().join("rep");
    let o = Command::new(bin)
        .args(["-q", "report", "-o"])
        .arg(&rep)
        .args(&sessions)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let noise = dir.path().join("noise");
    let o = Command::new(bin)
        .args([
            "-q",
            "noise",
            "--settle-s",
            "1",
            "--min-samples",
            "200",
            "-o",
        ])
        .arg(&noise)
        .arg(&sessions[0])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut files = svgs(&rep.join("plots"));
    files.extend(svgs(&noise));
    for kind in ["percent_", "repeat_", "residuals_", "timeline_", "allan_"] {
        assert!(
            files
                .iter()
                .any(|f| f.file_name().unwrap().to_str().unwrap().starts_with(kind)),
            "no {kind} plot among {files:?}"
        );
    }
    let mut found = Vec::new();
    for f in &files {
        let svg = std::fs::read_to_string(f).unwrap();
        assert!(labels(&svg).len() > 5, "{}: labels not found", f.display());
        for (a, b) in overlaps(&svg) {
            found.push(format!("{}: {a} / {b}", f.display()));
        }
    }
    assert!(
        found.is_empty(),
        "overlapping labels:\n{}",
        found.join("\n")
    );
}
