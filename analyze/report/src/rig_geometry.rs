//! The report's rig-geometry section: the spin-axis tilt each `rig` gyroscope fit estimated
//! (`imurig_core::fit::spin_tilt`), their inverse-variance mean over the fits (one rig, one
//! tilt: the fits should agree), and warnings when they do not agree with each other or
//! exceed the rig file's spin-axis budget (`[geometry] spin_axis_std_deg`, when known).
//! Angles in millidegrees; `e1` / `e2` are the world directions of the fit (for the
//! Z-outer chain world x, the fork's x axis at Z = 0, and world y). A second table gives the
//! rig's geometry errors (inclinometer offsets, spin axis, non-orthogonalities) as the fits
//! with the geometry term saw them, fused over the fits
//! (`imurig_core::fit::rig_geometry`), and warns where one exceeds the rig file's
//! tolerance (its prior) by more than [`WARN_SIGMA`] of both. A third gives the Z counts per
//! degree the sessions measured ([`crate::z_rate`]), with its warnings.

use imurig_core::fit::Calibration;
use imurig_core::fit::rig::RigOptions;
use imurig_core::fit::spin_tilt::SpinAxisTilt;

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::bounded::WeightedRunning;
use crate::html::{Part, Section};
use crate::table::Table;
use imurig_core::fit::rig_geometry::{GEOMETRY_NAMES, GeometryEstimate};

/// What the given calibrations say of the rig: the spin-axis tilts of the gyroscope fits,
/// and the geometry fused over every calibration that carries it
/// ([`imurig_core::fit::geometry_fusion::GeometryFusion`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GivenGeometry {
    /// The tilts of the gyroscope fits that estimated one.
    pub tilts: TiltPool,
    /// The combined geometry, one per rig (by the estimates' `rig` name, sorted; the fits of
    /// one rig only are combined); empty when no calibration carries one.
    pub estimates: Vec<GeometryEstimate>,
    /// Calibrations left out of the fusion (a geometry covariance that cannot be inverted).
    pub left_out: usize,
    /// The Z ratios the gyroscope fits' sessions measured in their `[z_rate]` steps.
    pub z_rate: crate::z_rate::ZRatePool,
}

/// Significance beyond which the fits disagree, or the tilt exceeds the budget.
const WARN_SIGMA: f64 = 3.0;

/// The spin-axis tilt one fit estimated, with the fit's name (`imu0 250dps`): all the
/// section reads of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct FitTilt {
    /// The fit: sensor id and range.
    pub fit: String,
    /// Its estimate.
    pub tilt: SpinAxisTilt,
}

impl FitTilt {
    /// The tilt of a calibration that estimated one.
    pub fn of(c: &Calibration) -> Option<Self> {
        c.spin_axis_tilt.map(|tilt| Self {
            fit: format!("{} {}", c.sensor_id, c.range),
            tilt,
        })
    }
}

/// The tilts of one fit name over its sessions.
#[derive(Debug, Clone, Default, PartialEq)]
struct NamedTilts {
    n: usize,
    tilt: [WeightedRunning; 2],
    /// The correlation of the first one (shown when it is the only one).
    correlation: f64,
}

/// The spin-axis tilts of the fits, reduced as they are given, in memory bounded by the
/// number of fit names (sensor and range): per name the inverse-variance mean over its
/// sessions (a table row), and over every fit the inverse-variance mean per component with
/// the chi-square of the fits about it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TiltPool {
    by_fit: BTreeMap<String, NamedTilts>,
    all: [WeightedRunning; 2],
}

impl TiltPool {
    /// Adds one fit's tilt.
    pub fn add(&mut self, f: &FitTilt) {
        let t = f.tilt;
        let row = self.by_fit.entry(f.fit.clone()).or_default();
        if row.n == 0 {
            row.correlation = t.correlation;
        }
        row.n += 1;
        for k in 0..2 {
            let w = t.std_rad[k].powi(-2);
            row.tilt[k].push(t.tilt_rad[k], w);
            self.all[k].push(t.tilt_rad[k], w);
        }
    }

    /// Fits added.
    pub fn len(&self) -> usize {
        self.by_fit.values().map(|r| r.n).sum()
    }

    /// True before the first fit.
    pub fn is_empty(&self) -> bool {
        self.by_fit.is_empty()
    }

    /// The weighted mean tilt over the fits (rad), its standard errors, and the chi-square of
    /// the fits about it with its degrees of freedom.
    pub fn pooled(&self) -> Option<([f64; 2], [f64; 2], f64, usize)> {
        if self.is_empty() {
            return None;
        }
        let mean = self.all.map(|a| a.mean());
        let std = self.all.map(|a| a.std_error());
        let chi2 = self.all.iter().map(WeightedRunning::sum_sq).sum();
        Some((mean, std, chi2, 2 * (self.len() - 1)))
    }
}

impl<'a> FromIterator<&'a FitTilt> for TiltPool {
    fn from_iter<I: IntoIterator<Item = &'a FitTilt>>(iter: I) -> Self {
        let mut p = Self::default();
        iter.into_iter().for_each(|f| p.add(f));
        p
    }
}

/// The warnings of the section (empty when the geometry is as expected).
pub fn warnings(fits: &TiltPool, spin_axis_std_deg: Option<f64>) -> Vec<String> {
    let mut out = Vec::new();
    let Some((mean, std, chi2, dof)) = fits.pooled() else {
        return out;
    };
    if dof > 0 && chi2 > dof as f64 + WARN_SIGMA * (2.0 * dof as f64).sqrt() {
        out.push(format!(
            "the fits' spin-axis tilts disagree (chi-square {chi2:.1} for {dof} degrees of \
             freedom): one rig has one tilt; check the mountings and the poses"
        ));
    }
    if let Some(budget) = spin_axis_std_deg.filter(|b| *b > 0.0) {
        let mag = mean[0].hypot(mean[1]).to_degrees();
        let sig = std[0].max(std[1]).to_degrees();
        if mag - WARN_SIGMA * sig > WARN_SIGMA * budget {
            out.push(format!(
                "the fitted spin-axis tilt {:.1} mdeg exceeds {WARN_SIGMA} x the rig file's \
                 spin_axis_std_deg ({budget} deg): re-level the base or update [geometry]",
                mag * 1e3
            ));
        }
    }
    out
}

/// [`section`] checked against the spin-axis budget of the gyroscope fit options (the
/// sessions' `[geometry] spin_axis_std_deg`, or the saved inputs' options; none when no
/// session stated one).
pub fn section_checked(geometry: &GivenGeometry, rig_gyro: &RigOptions) -> Option<Section> {
    let budget_deg = Some(rig_gyro.spin_axis_std_rad.to_degrees()).filter(|b| *b > 0.0);
    let mut s = section(&geometry.tilts, budget_deg);
    let several = geometry.estimates.len() > 1;
    for e in &geometry.estimates {
        let mut warn = geometry_warnings(e);
        if several {
            let rig = e.rig.as_deref().unwrap_or("unnamed");
            warn = warn
                .into_iter()
                .map(|w| format!("rig {rig}: {w}"))
                .collect();
        }
        let s = s.get_or_insert_with(|| Section {
            id: "rig-geometry".into(),
            title: "Rig geometry".into(),
            intro: "The rig's geometry errors, as the fits found them.".to_owned(),
            parts: Vec::new(),
        });
        if !warn.is_empty() {
            let intro = s.intro.trim_start_matches("WARNING: ").to_owned();
            s.intro = format!("WARNING: {}; {intro}", warn.join("; "));
        }
        let mut part = geometry_part(e, geometry.left_out, rig_gyro.spin_rate_rel_std);
        if several {
            let rig = e.rig.as_deref().unwrap_or("unnamed");
            let slug: String = rig
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .collect();
            part.id = format!("{}-{slug}", part.id);
            part.title = format!("{} (rig {rig})", part.title);
            for t in &mut part.tables {
                t.id = format!("{}_{slug}", t.id);
            }
        }
        s.parts.push(part);
    }
    if let Some(part) = geometry.z_rate.part() {
        let s = s.get_or_insert_with(|| Section {
            id: "rig-geometry".into(),
            title: "Rig geometry".into(),
            intro: "The rig's Z counts per degree, as the sessions measured it.".to_owned(),
            parts: Vec::new(),
        });
        let warn = geometry.z_rate.warnings();
        if !warn.is_empty() {
            let intro = s.intro.trim_start_matches("WARNING: ").to_owned();
            s.intro = format!("WARNING: {}; {intro}", warn.join("; "));
        }
        s.parts.push(part);
    }
    s
}

/// Each rig's combined geometry, its `rig` named (in the order of `fusions`).
pub fn per_rig(
    fusions: &BTreeMap<Option<String>, imurig_core::fit::geometry_fusion::GeometryFusion>,
) -> Vec<GeometryEstimate> {
    fusions
        .iter()
        .filter_map(|(rig, f)| {
            let mut e = f.result()?;
            e.rig.clone_from(rig);
            Some(e)
        })
        .collect()
}

/// The geometry parameters that exceed the rig file's tolerance: `|value| - WARN_SIGMA std >
/// WARN_SIGMA prior`.
pub fn geometry_warnings(e: &GeometryEstimate) -> Vec<String> {
    (0..GEOMETRY_NAMES.len())
        .filter(|&i| e.prior_std_rad[i] > 0.0)
        .filter(|&i| {
            e.value_rad[i].abs() - WARN_SIGMA * e.std_rad[i] > WARN_SIGMA * e.prior_std_rad[i]
        })
        .map(|i| {
            format!(
                "the rig's {} of {:+.1} mdeg exceeds {WARN_SIGMA} x the rig file's tolerance ({:.1} mdeg): check the rig or update [geometry]",
                GEOMETRY_NAMES[i].replace('_', " "),
                e.value_rad[i].to_degrees() * 1e3,
                e.prior_std_rad[i].to_degrees() * 1e3
            )
        })
        .collect()
}

fn geometry_part(e: &GeometryEstimate, left_out: usize, z_rate_rel_std: f64) -> Part {
    let how = if e.joint {
        format!(
            "Estimated jointly from {} fit(s) with the rig geometry term, with the errors \
             the fits share (every pose's pointing, the home pose's, the Earth rate, the Z \
             rate, the wobble)",
            e.fits
        )
    } else {
        format!(
            "Fused over {} fit(s) with the rig geometry term by covariance intersection \
             (conservative: some fits carry no record of the errors they share)",
            e.fits
        )
    };
    let mut note = format!(
        "{how} (docs/NOISE.md, Rig geometry); +/- one standard error. A parameter that no \
         pose sees keeps the rig file's tolerance as its standard error. The inclinometer \
         offsets are the fork's tilt at home (minus the inclinometer's zero offset)."
    );
    if left_out > 0 {
        let _ = write!(
            note,
            " {left_out} calibration(s) with a singular geometry covariance are left out."
        );
    }
    if z_rate_rel_std > 0.0 {
        let _ = write!(
            note,
            " The sessions state their Z counts per degree to {:.1} ppm (the rig file's, \
             from calibrate-rig --z-rate, or the plan's [z_rate] step): no fit can see that error (it is a gyroscope scale), so every \
             gyroscope S carries it in its standard error.",
            z_rate_rel_std * 1e6
        );
    }
    let mut t = Table::new(
        "rig_geometry_errors",
        "Rig geometry errors seen by the fits",
        &["parameter", "estimate [mdeg]", "rig file tolerance [mdeg]"],
    )
    .with_note(note);
    let md = |v: f64| v.to_degrees() * 1e3;
    for (i, name) in GEOMETRY_NAMES.iter().enumerate() {
        if e.prior_std_rad[i] <= 0.0 {
            continue;
        }
        t.push(vec![
            (*name).to_owned(),
            format!("{:+.2} +/- {:.2}", md(e.value_rad[i]), md(e.std_rad[i])),
            format!("{:.2}", md(e.prior_std_rad[i])),
        ]);
    }
    Part {
        id: "rig-geometry-errors".into(),
        title: "Geometry errors".into(),
        tables: vec![t],
        ..Part::default()
    }
}

/// The section, or `None` when no fit carries a tilt.
pub fn section(fits: &TiltPool, spin_axis_std_deg: Option<f64>) -> Option<Section> {
    let (mean, std, chi2, dof) = fits.pooled()?;
    let mut t = Table::new(
        "rig_geometry",
        "Spin-axis tilt estimated by the gyroscope fits",
        &[
            "fit",
            "tilt e1 [mdeg]",
            "tilt e2 [mdeg]",
            "|tilt| [mdeg]",
            "correlation",
        ],
    )
    .with_note(
        "Estimated jointly with S and b in each rig gyroscope fit (its uncertainty is in \
         S_std and b_std); +/- one standard error. A fit given for several sessions shows \
         the inverse-variance mean of its sessions. The last row is the inverse-variance mean \
         over all fits, with their chi-square about it."
            .to_owned(),
    );
    // A tilt component and its standard error, rad, as `+a.aa +/- s.ss` mdeg.
    let pm = |v: f64, s: f64| {
        format!(
            "{:+.2} +/- {:.2}",
            v.to_degrees() * 1e3,
            s.to_degrees() * 1e3
        )
    };
    for (fit, row) in &fits.by_fit {
        let comp = |k: usize| pm(row.tilt[k].mean(), row.tilt[k].std_error());
        let (name, correlation) = if row.n == 1 {
            (fit.clone(), format!("{:+.2}", row.correlation))
        } else {
            (format!("{fit} (mean of {} sessions)", row.n), String::new())
        };
        let magnitude = row.tilt[0].mean().hypot(row.tilt[1].mean());
        t.push(vec![
            name,
            comp(0),
            comp(1),
            format!("{:.2}", magnitude.to_degrees() * 1e3),
            correlation,
        ]);
    }
    t.push(vec![
        format!("mean (chi-square {chi2:.1} / {dof})"),
        pm(mean[0], std[0]),
        pm(mean[1], std[1]),
        format!("{:.2}", mean[0].hypot(mean[1]).to_degrees() * 1e3),
        String::new(),
    ]);
    let warn = warnings(fits, spin_axis_std_deg);
    let intro = if warn.is_empty() {
        "The rig's spin axis against the gravity-levelled poses, as the fits found it.".to_owned()
    } else {
        format!("WARNING: {}", warn.join("; "))
    };
    Some(Section {
        id: "rig-geometry".into(),
        title: "Rig geometry".into(),
        intro,
        parts: vec![Part {
            id: "rig-geometry-table".into(),
            title: "Spin-axis tilt".into(),
            tables: vec![t],
            ..Part::default()
        }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cal(t: [f64; 2], s: f64) -> FitTilt {
        let json = r#"{"sensor_id":"a","instrument":"gyroscope","range":"250dps","method":"rig",
            "units":"rad/s","convention":"raw = S * ref + b",
            "S":[[1,0,0],[0,1,0],[0,0,1]],"C":[[1,0,0],[0,1,0],[0,0,1]],"b":[0,0,0],
            "S_std":[[0,0,0],[0,0,0],[0,0,0]],"b_std":[0,0,0],"residual_rms":0,
            "windows_used":1,"sessions":[],"software_version":"t","covariance":[]}"#;
        let mut c: Calibration = serde_json::from_str(json).unwrap();
        c.spin_axis_tilt = Some(SpinAxisTilt {
            tilt_rad: t,
            std_rad: [s, s],
            correlation: 0.0,
        });
        FitTilt::of(&c).unwrap()
    }

    #[test]
    fn geometry_beyond_the_rig_files_tolerance_warns() {
        let mrad = 1e-3;
        let est = |v: f64, s: f64| GeometryEstimate {
            parameters: GEOMETRY_NAMES.iter().map(|n| (*n).to_owned()).collect(),
            value_rad: [v, 0.0, 0.0, 0.0, 0.0, 0.0],
            std_rad: [s, mrad, mrad, mrad, mrad, mrad],
            prior_std_rad: [mrad; 6],
            covariance: [[0.0; 6]; 6],
            fits: 2,
            shared_errors: Vec::new(),
            recordings: Vec::new(),
            joint: false,
            rig: None,
        };
        // 2 mrad against a 1 mrad tolerance: within 3 x
        assert!(geometry_warnings(&est(2.0 * mrad, 0.1 * mrad)).is_empty());
        // 4 mrad, well determined: beyond
        let w = geometry_warnings(&est(4.0 * mrad, 0.1 * mrad));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("inclinometer x"), "{w:?}");
        // 4 mrad but uncertain by 1 mrad: not significant
        assert!(geometry_warnings(&est(4.0 * mrad, mrad)).is_empty());
        let fused = GivenGeometry {
            estimates: vec![est(4.0 * mrad, 0.1 * mrad)],
            ..GivenGeometry::default()
        };
        let s = section_checked(&fused, &RigOptions::default()).unwrap();
        assert!(
            s.intro.starts_with("WARNING: the rig's inclinometer x"),
            "{}",
            s.intro
        );
        assert_eq!(s.parts.len(), 1);
    }

    #[test]
    fn agreeing_fits_pool_and_disagreeing_ones_warn() {
        let a = cal([8e-4, -4e-4], 1e-5);
        let b = cal([8.1e-4, -4.1e-4], 1e-5);
        let pool = |fits: &[&FitTilt]| fits.iter().copied().collect::<TiltPool>();
        let (m, s, chi2, dof) = pool(&[&a, &b]).pooled().unwrap();
        assert!((m[0] - 8.05e-4).abs() < 1e-12 && (s[0] - 1e-5 / 2f64.sqrt()).abs() < 1e-12);
        assert!((chi2 - 1.0).abs() < 1e-9 && dof == 2);
        assert!(warnings(&pool(&[&a, &b]), Some(0.06)).is_empty());
        let far = cal([2e-3, 0.0], 1e-5);
        let w = warnings(&pool(&[&a, &far]), Some(0.06));
        assert_eq!(w.len(), 1, "{w:?}");
        // 0.8 mrad = 46 mdeg against a 5 mdeg budget
        assert_eq!(warnings(&pool(&[&a]), Some(0.005)).len(), 1);
        assert!(section(&pool(&[&a, &b]), None).is_some());
        assert!(section(&TiltPool::default(), None).is_none());
    }

    #[test]
    fn one_fit_over_many_sessions_is_one_row_with_the_chi_square_of_all() {
        // The same fit name in 1000 sessions (a fleet), and a second fit once.
        let mut p = TiltPool::default();
        for i in 0..1000 {
            let jitter = if i % 2 == 0 { 1e-5 } else { -1e-5 };
            p.add(&cal([8e-4 + jitter, -4e-4], 1e-5));
        }
        let mut other = cal([8e-4, -4e-4], 2e-5);
        other.fit = "b 250dps".to_owned();
        p.add(&other);
        assert_eq!(p.len(), 1001);
        let (m, _, chi2, dof) = p.pooled().unwrap();
        assert!((m[0] - 8e-4).abs() < 1e-12, "{m:?}");
        // Every one of the 1000 is one standard error from the mean in e1: chi-square 1000.
        assert!((chi2 - 1000.0).abs() < 1e-6, "{chi2}");
        assert_eq!(dof, 2000);
        let s = section(&p, None).unwrap();
        let rows = &s.parts[0].tables[0].rows;
        assert_eq!(rows.len(), 3, "{rows:?}");
        assert_eq!(rows[0][0], "a 250dps (mean of 1000 sessions)");
        assert_eq!(rows[1][0], "b 250dps");
    }
}
