//! The report's rig-geometry section: the spin-axis tilt each `rig` gyroscope fit estimated
//! (`imurig_core::fit::spin_tilt`), their inverse-variance mean over the fits (one rig, one
//! tilt: the fits should agree), and warnings when they do not agree with each other or
//! exceed the rig file's spin-axis budget (`[geometry] spin_axis_std_deg`, when known).
//! Angles in millidegrees; `e1` / `e2` are the world directions of the fit (for the
//! Z-outer chain world x, the fork's x axis at Z = 0, and world y). A second table gives the
//! rig's geometry errors (inclinometer offsets, spin axis, non-orthogonalities) as the fits
//! with the geometry term saw them, fused over the fits
//! (`imurig_core::fit::rig_geometry`), and warns where one exceeds the rig file's
//! tolerance (its prior) by more than [`WARN_SIGMA`] of both.

use imurig_core::fit::Calibration;
use imurig_core::fit::rig::RigOptions;
use imurig_core::fit::spin_tilt::SpinAxisTilt;

use std::fmt::Write as _;

use crate::html::{Part, Section};
use crate::table::Table;
use imurig_core::fit::rig_geometry::{GEOMETRY_NAMES, GeometryEstimate};

/// What the given calibrations say of the rig: the spin-axis tilts of the gyroscope fits,
/// and the geometry fused over every calibration that carries it
/// ([`imurig_core::fit::rig_geometry::GeometryFusion`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GivenGeometry {
    /// The tilts, one per gyroscope fit that estimated one.
    pub tilts: Vec<FitTilt>,
    /// The fused geometry; `None` when no calibration carries one.
    pub estimate: Option<GeometryEstimate>,
    /// Calibrations left out of the fusion (a geometry covariance that cannot be inverted).
    pub left_out: usize,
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

/// The weighted mean tilt over the fits (rad), its standard errors, and the chi-square of the
/// fits about it with its degrees of freedom.
pub fn pooled_tilt(fits: &[FitTilt]) -> Option<([f64; 2], [f64; 2], f64, usize)> {
    let tilts: Vec<SpinAxisTilt> = fits.iter().map(|f| f.tilt).collect();
    if tilts.is_empty() {
        return None;
    }
    let mut mean = [0.0; 2];
    let mut std = [0.0; 2];
    let mut chi2 = 0.0;
    for k in 0..2 {
        let w: f64 = tilts.iter().map(|t| t.std_rad[k].powi(-2)).sum();
        mean[k] = tilts
            .iter()
            .map(|t| t.tilt_rad[k] * t.std_rad[k].powi(-2))
            .sum::<f64>()
            / w;
        std[k] = w.sqrt().recip();
        chi2 += tilts
            .iter()
            .map(|t| ((t.tilt_rad[k] - mean[k]) / t.std_rad[k]).powi(2))
            .sum::<f64>();
    }
    Some((mean, std, chi2, 2 * (tilts.len() - 1)))
}

/// The warnings of the section (empty when the geometry is as expected).
pub fn warnings(fits: &[FitTilt], spin_axis_std_deg: Option<f64>) -> Vec<String> {
    let mut out = Vec::new();
    let Some((mean, std, chi2, dof)) = pooled_tilt(fits) else {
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
    if let Some(e) = &geometry.estimate {
        let warn = geometry_warnings(e);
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
        s.parts.push(geometry_part(
            e,
            geometry.left_out,
            rig_gyro.spin_rate_rel_std,
        ));
    }
    s
}

/// [`section`] of every given calibration, without a budget to check against.
pub fn section_of(cals: &[Calibration]) -> Option<Section> {
    let fits: Vec<FitTilt> = cals.iter().filter_map(FitTilt::of).collect();
    section(&fits, None)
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
    let mut note = format!(
        "Fused over {} fit(s) with the rig geometry term (docs/NOISE.md, Rig geometry); \
         +/- one standard error. A parameter that no pose sees keeps the rig file's \
         tolerance as its standard error. The inclinometer offsets are the fork's tilt at \
         home (minus the inclinometer's zero offset).",
        e.fits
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
            " The rig file states its Z counts per degree to {:.1} ppm (calibrate-rig \
             --z-rate): no fit can see that error (it is a gyroscope scale), so every \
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
pub fn section(fits: &[FitTilt], spin_axis_std_deg: Option<f64>) -> Option<Section> {
    let (mean, std, chi2, dof) = pooled_tilt(fits)?;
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
         S_std and b_std); +/- one standard error. The last row is the inverse-variance mean \
         over the fits."
            .to_owned(),
    );
    let md = |v: f64| format!("{:+.2}", v.to_degrees() * 1e3);
    for f in fits {
        let s = f.tilt;
        t.push(vec![
            f.fit.clone(),
            format!(
                "{} +/- {:.2}",
                md(s.tilt_rad[0]),
                s.std_rad[0].to_degrees() * 1e3
            ),
            format!(
                "{} +/- {:.2}",
                md(s.tilt_rad[1]),
                s.std_rad[1].to_degrees() * 1e3
            ),
            format!("{:.2}", s.magnitude_rad().to_degrees() * 1e3),
            format!("{:+.2}", s.correlation),
        ]);
    }
    t.push(vec![
        format!("mean (chi-square {chi2:.1} / {dof})"),
        format!("{} +/- {:.2}", md(mean[0]), std[0].to_degrees() * 1e3),
        format!("{} +/- {:.2}", md(mean[1]), std[1].to_degrees() * 1e3),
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
            estimate: Some(est(4.0 * mrad, 0.1 * mrad)),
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
        let (m, s, chi2, dof) = pooled_tilt(&[a.clone(), b.clone()]).unwrap();
        assert!((m[0] - 8.05e-4).abs() < 1e-12 && (s[0] - 1e-5 / 2f64.sqrt()).abs() < 1e-12);
        assert!((chi2 - 1.0).abs() < 1e-9 && dof == 2);
        assert!(warnings(&[a.clone(), b.clone()], Some(0.06)).is_empty());
        let far = cal([2e-3, 0.0], 1e-5);
        let w = warnings(&[a.clone(), far], Some(0.06));
        assert_eq!(w.len(), 1, "{w:?}");
        // 0.8 mrad = 46 mdeg against a 5 mdeg budget
        assert_eq!(warnings(std::slice::from_ref(&a), Some(0.005)).len(), 1);
        assert!(section(&[a, b], None).is_some());
        assert!(section(&[], None).is_none());
    }
}
