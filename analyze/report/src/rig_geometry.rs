//! The report's rig-geometry section: the spin-axis tilt each `rig` gyroscope fit estimated
//! (`imurig_core::fit::spin_tilt`), their inverse-variance mean over the fits (one rig, one
//! tilt: the fits should agree), and warnings when they do not agree with each other or
//! exceed the rig file's spin-axis budget (`[geometry] spin_axis_std_deg`, when known).
//! Angles in millidegrees; `e1` / `e2` are the world directions of the fit (for the
//! Z-outer chain world x, the fork's x axis at Z = 0, and world y).

use imurig_core::fit::Calibration;
use imurig_core::fit::rig::RigOptions;
use imurig_core::fit::spin_tilt::SpinAxisTilt;

use crate::html::{Part, Section};
use crate::table::Table;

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
pub fn section_checked(fits: &[FitTilt], rig_gyro: &RigOptions) -> Option<Section> {
    let budget_deg = Some(rig_gyro.spin_axis_std_rad.to_degrees()).filter(|b| *b > 0.0);
    section(fits, budget_deg)
}

/// [`section`] of every given calibration, without a budget to check against.
pub fn section_of(cals: &[Calibration]) -> Option<Section> {
    let fits: Vec<FitTilt> = cals.iter().filter_map(FitTilt::of).collect();
    section(&fits, None)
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
