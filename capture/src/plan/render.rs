//! Text table of a plan's steps, as printed by `imurig-capture plan NAME`.

use std::fmt::Write;

use super::duration::step_times_s;
use super::model::Plan;
use super::step::{Step, expand};
use crate::config::RigConfig;
use crate::error::Result;

fn hms(s: f64) -> String {
    let t = s.round() as u64;
    format!("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60)
}

/// The steps of `steps` as a table with per-step and cumulative times.
pub fn render_steps(steps: &[Step], rig: &RigConfig) -> String {
    let times = step_times_s(steps, rig);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:>4}  {:<7}  {:<10}  {:>8}  {:>8}  {:>9}  {:>7}  {:>8}  {:>8}  {:>8}",
        "#", "kind", "name", "x_deg", "y_deg", "rate_dps", "dwell_s", "range", "time_s", "at"
    );
    let mut total = 0.0;
    for (i, (s, t)) in steps.iter().zip(&times).enumerate() {
        let (x, y) = match s {
            Step::Move { x_deg, y_deg, .. } => (format!("{x_deg:.2}"), format!("{y_deg:.2}")),
            Step::Home => ("0.00".into(), "0.00".into()),
            _ => (String::new(), String::new()),
        };
        let rate = match s {
            Step::Spin { rate_dps, .. } => format!("{rate_dps:+.1}"),
            Step::ZRate(z) => format!("{:.1}", z.z_rate_dps),
            _ => String::new(),
        };
        let dwell = match s {
            Step::Static { dwell_s, .. } | Step::Spin { dwell_s, .. } => format!("{dwell_s:.1}"),
            Step::Chamber { stable_s, .. } => format!("{stable_s:.1}"),
            _ => String::new(),
        };
        let range = match s {
            Step::Static {
                accel_range_g: Some(r),
                ..
            } => format!("{r}g"),
            Step::Spin {
                gyro_range_dps: Some(r),
                ..
            } => format!("{r}dps"),
            Step::Range { .. } => s.name(),
            _ => String::new(),
        };
        let _ = writeln!(
            out,
            "{:>4}  {:<7}  {:<10}  {:>8}  {:>8}  {:>9}  {:>7}  {:>8}  {:>8.1}  {:>8}",
            i,
            s.kind(),
            s.name(),
            x,
            y,
            rate,
            dwell,
            range,
            t,
            hms(total)
        );
        total += t;
    }
    let _ = writeln!(
        out,
        "{} steps, estimated duration {} ({total:.0} s)",
        steps.len(),
        hms(total)
    );
    if steps.iter().any(|s| matches!(s, Step::Chamber { .. })) {
        out.push_str(
            "chamber steps count their settling window only: the chamber's ramp and the IMUs' lag add to it\n",
        );
    }
    out
}

/// Expand `plan` for `rig` and render it with a heading.
pub fn render_plan(plan: &Plan, rig: &RigConfig) -> Result<String> {
    let steps = expand(plan, rig)?;
    let mut out = format!(
        "plan {}: {}\nrig {}\n",
        plan.name, plan.description, rig.name
    );
    out.push_str(&render_steps(&steps, rig));
    Ok(out)
}
