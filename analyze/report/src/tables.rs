//! Builds the report's detail tables from the analysis (the verdicts and the first-screen
//! calibration table are in [`crate::verdict`] and [`crate::summary`]): the
//! repeatability tables in the thesis's form (3x3 "mean ± std" plus the offset column), the
//! scalar summaries, the percent-error tables and the residuals; plus long machine-readable
//! CSVs (`repeatability`, `percent_errors`) with full-precision numbers.

use crate::analysis::{
    GroupAnalysis, MeanStd, Repeatability, display_unit, instrument_name, to_display,
};
use crate::table::Table;
use imurig_core::fit::Instrument;

/// Full-precision number (shortest round-trip text); empty for NaN.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

fn opt(v: Option<f64>) -> String {
    v.map(num).unwrap_or_default()
}

/// `mean ± std` with `digits` decimals (`mean ± n/a` for one session).
pub fn pm(m: &MeanStd, digits: usize) -> String {
    match m.std {
        Some(s) => format!("{:.digits$} ± {:.digits$}", m.mean, s),
        None => format!("{:.digits$} ± n/a", m.mean),
    }
}

const AX: [&str; 3] = ["X", "Y", "Z"];
const AXL: [&str; 3] = ["x", "y", "z"];

/// The long repeatability CSV of all groups.
pub fn repeatability_long(groups: &[GroupAnalysis]) -> Table {
    let mut t = Table::new(
        "repeatability",
        "Repeatability, all entries (machine-readable)",
        &[
            "sensor_id",
            "instrument",
            "range",
            "quantity",
            "row",
            "col",
            "n",
            "mean",
            "std",
            "unit",
        ],
    )
    .with_note(
        "S, C (dimensionless) and b (SI) per entry; scale_error = (S_ii - 1) in ppm, \
         misalignment = S_ij (i != j) in mrad, bias = b in mg or deg/s. Mean and sample \
         standard deviation (n - 1) over the per-session fits; std empty with one session.",
    );
    for g in groups {
        let Some(r) = g.repeatability.as_ref().map(Repeatability::stats) else {
            continue;
        };
        let i = g.key.instrument();
        let mut push = |q: &str, row: usize, col: Option<usize>, m: MeanStd, unit: &str| {
            t.push(vec![
                g.key.sensor_id.clone(),
                instrument_name(i).to_owned(),
                g.key.range.clone(),
                q.to_owned(),
                row.to_string(),
                col.map(|c| c.to_string()).unwrap_or_default(),
                m.n.to_string(),
                num(m.mean),
                opt(m.std),
                unit.to_owned(),
            ]);
        };
        for row in 0..3 {
            for col in 0..3 {
                push("S", row, Some(col), r.s[row][col], "1");
            }
        }
        for row in 0..3 {
            for col in 0..3 {
                push("C", row, Some(col), r.c[row][col], "1");
            }
        }
        for row in 0..3 {
            push("b", row, None, r.b[row], i.si_unit());
        }
        for k in 0..3 {
            push(
                "scale_error",
                k,
                Some(k),
                r.s[k][k].affine(1e6, -1e6),
                "ppm",
            );
        }
        for row in 0..3 {
            for col in (0..3).filter(|c| *c != row) {
                push(
                    "misalignment",
                    row,
                    Some(col),
                    r.s[row][col].affine(1e3, 0.0),
                    "mrad",
                );
            }
        }
        let a = to_display(i, 1.0);
        for k in 0..3 {
            push("bias", k, None, r.b[k].affine(a, 0.0), display_unit(i));
        }
    }
    t
}

// The loops index the axis-name arrays and the 3x3 statistics together.
#[allow(clippy::needless_range_loop)]
/// The thesis-form tables of one group: `S` with the offset column, `C`, and the summary.
pub fn repeatability_tables(g: &GroupAnalysis) -> Vec<Table> {
    let Some(rep) = &g.repeatability else {
        return Vec::new();
    };
    let r = rep.stats();
    let i = g.key.instrument();
    let unit = display_unit(i);
    let a = to_display(i, 1.0);
    let n = r.s[0][0].n;
    let digits_b = match i {
        Instrument::Accelerometer => 2,
        Instrument::Gyroscope => 4,
    };
    let who = format!("{} session(s): {}", n, rep.sessions.describe());
    let mut s = Table::new(
        format!("repeat_s_{}", g.key.slug()),
        format!("Repeatability of S and b: {}", g.key.title()),
        &["axis", "S[.,x]", "S[.,y]", "S[.,z]", &format!("b [{unit}]")],
    )
    .with_note(format!("mean ± sample std over {who}; raw = S * ref + b."));
    let mut c = Table::new(
        format!("repeat_c_{}", g.key.slug()),
        format!("Repeatability of C = S^-1: {}", g.key.title()),
        &["axis", "C[.,x]", "C[.,y]", "C[.,z]"],
    )
    .with_note(format!(
        "mean ± sample std over {who}; calibrated = C * (raw - b)."
    ));
    for row in 0..3 {
        s.push(vec![
            AX[row].to_owned(),
            pm(&r.s[row][0], 6),
            pm(&r.s[row][1], 6),
            pm(&r.s[row][2], 6),
            pm(&r.b[row].affine(a, 0.0), digits_b),
        ]);
        c.push(vec![
            AX[row].to_owned(),
            pm(&r.c[row][0], 6),
            pm(&r.c[row][1], 6),
            pm(&r.c[row][2], 6),
        ]);
    }
    let mut sum = Table::new(
        format!("repeat_summary_{}", g.key.slug()),
        format!("Scale, misalignment and bias: {}", g.key.title()),
        &["quantity", "mean", "std", "unit"],
    )
    .with_note(format!("over {who}"));
    let mut add = |q: String, m: MeanStd, d: usize, u: &str| {
        sum.push(vec![
            q,
            format!("{:.d$}", m.mean),
            m.std
                .map_or_else(|| "n/a".to_owned(), |s| format!("{s:.d$}")),
            u.to_owned(),
        ]);
    };
    for k in 0..3 {
        add(
            format!("scale error {}", AX[k]),
            r.s[k][k].affine(1e6, -1e6),
            1,
            "ppm",
        );
    }
    for row in 0..3 {
        for col in (0..3).filter(|c| *c != row) {
            add(
                format!("misalignment S_{}{}", AXL[row], AXL[col]),
                r.s[row][col].affine(1e3, 0.0),
                3,
                "mrad",
            );
        }
    }
    for k in 0..3 {
        add(
            format!("bias {}", AX[k]),
            r.b[k].affine(a, 0.0),
            digits_b,
            unit,
        );
    }
    vec![s, c, sum]
}

/// Header text of the calibrated columns.
pub fn cal_header(g: &GroupAnalysis) -> &'static str {
    if g.in_sample {
        "cal (in-sample)"
    } else {
        "cal (leave-one-session-out)"
    }
}

/// The percent-error table of one group.
pub fn percent_table(g: &GroupAnalysis) -> Table {
    let ch = cal_header(g);
    let headers: Vec<String> = ["session", "window"]
        .iter()
        .map(|s| (*s).to_owned())
        .chain(AX.iter().map(|a| format!("raw {a} [%]")))
        .chain(AX.iter().map(|a| format!("{ch} {a} [%]")))
        .chain(["calibration".to_owned()])
        .collect();
    let hdr: Vec<&str> = headers.iter().map(String::as_str).collect();
    let what = match g.key.instrument() {
        Instrument::Accelerometer => "static poses; reference magnitude = local g",
        Instrument::Gyroscope => "spins; reference magnitude = the commanded rate",
    };
    let honesty = if g.in_sample {
        "IN-SAMPLE: a single session, so the calibration was fitted on these same windows and \
         the calibrated column is optimistic."
    } else {
        "Leave-one-session-out: each session's windows are corrected with the calibration \
         fitted on the other sessions."
    };
    let mut t = Table::new(
        format!("percent_{}", g.key.slug()),
        format!("Percent errors: {}", g.key.title()),
        &hdr,
    )
    .with_note(format!(
        "100 * |mean measured - ideal| / reference magnitude, per axis ({what}). {honesty}"
    ));
    for r in &g.percent {
        let mut row = vec![r.session.clone(), r.label.clone()];
        row.extend(r.raw.iter().map(|v| format!("{v:.3}")));
        match r.cal {
            Some(c) => row.extend(c.iter().map(|v| format!("{v:.3}"))),
            None => row.extend(std::iter::repeat_n(String::new(), 3)),
        }
        row.push(r.source.describe());
        t.push(row);
    }
    t
}

/// The long percent-error CSV of all groups.
pub fn percent_long(groups: &[GroupAnalysis]) -> Table {
    let mut t = Table::new(
        "percent_errors",
        "Percent errors, all windows (machine-readable)",
        &[
            "sensor_id",
            "instrument",
            "range",
            "session",
            "window",
            "kind",
            "magnitude",
            "raw_x",
            "raw_y",
            "raw_z",
            "cal_x",
            "cal_y",
            "cal_z",
            "calibration",
        ],
    )
    .with_note(
        "magnitude in SI; percent errors 100 * |mean - ideal| / magnitude; calibration says \
         which sessions the correcting calibration was fitted on (or in-sample).",
    );
    for g in groups {
        for r in &g.percent {
            let mut row = vec![
                g.key.sensor_id.clone(),
                instrument_name(g.key.instrument()).to_owned(),
                g.key.range.clone(),
                r.session.clone(),
                r.label.clone(),
                match r.kind {
                    imurig_core::segment::WindowKind::Static => "static".to_owned(),
                    imurig_core::segment::WindowKind::Spin => "spin".to_owned(),
                },
                num(r.magnitude),
            ];
            row.extend(r.raw.iter().map(|v| num(*v)));
            match r.cal {
                Some(c) => row.extend(c.iter().map(|v| num(*v))),
                None => row.extend(std::iter::repeat_n(String::new(), 3)),
            }
            row.push(r.source.describe());
            t.push(row);
        }
    }
    t
}

/// The residual table of one group's pooled fit.
pub fn residual_table(g: &GroupAnalysis) -> Option<Table> {
    let f = g.pooled.as_ref()?;
    let i = g.key.instrument();
    let u = display_unit(i);
    let mut t = Table::new(
        format!("residuals_{}", g.key.slug()),
        format!("Residuals of the pooled fit: {}", g.key.title()),
        &[
            "window",
            &format!("X [{u}]"),
            &format!("Y [{u}]"),
            &format!("Z [{u}]"),
            "chi2",
        ],
    )
    .with_note(format!(
        "mean minus model; residual rms {:.4} {u}; reduced chi-square {}",
        to_display(i, f.calibration.residual_rms),
        f.reduced_chi2
            .map_or_else(|| "n/a (no dof)".to_owned(), |c| format!("{c:.3}"))
    ));
    for r in &g.residuals {
        t.push(vec![
            r.label.clone(),
            format!("{:.4}", to_display(i, r.residual[0])),
            format!("{:.4}", to_display(i, r.residual[1])),
            format!("{:.4}", to_display(i, r.residual[2])),
            format!("{:.3}", r.chi2),
        ]);
    }
    Some(t)
}
