//! The demo's plan: the thesis's eleven positions (six faces, five 45-degree tilts) with Z
//! spins at 100 and 200 deg/s in both directions at the six faces (two rates, below the
//! smallest gyroscope range of the fleet, 250 deg/s).

use imurig_capture::plan::builtin::eleven_position_poses;
use imurig_capture::plan::{Plan, SpinSpec};

/// Spin rates of the demo, deg/s.
pub const SPIN_RATES_DPS: [f64; 2] = [100.0, 200.0];

/// Static and spin dwell of the full demo, s (the thesis's 10 s).
pub const DWELL_S: f64 = 10.0;

/// Static and spin dwell of `--quick`, s: long enough for the analyzer's margins (1 s settle,
/// 2 s spin ramp) to leave a usable window.
pub const QUICK_DWELL_S: f64 = 4.0;

/// The demo plan; `quick` shortens the dwells.
pub fn demo_plan(quick: bool) -> Plan {
    let dwell = if quick { QUICK_DWELL_S } else { DWELL_S };
    let spins = SPIN_RATES_DPS
        .iter()
        .map(|&r| SpinSpec {
            rate_dps: Some(r),
            rate_fraction: None,
            both_directions: true,
            dwell_s: dwell,
        })
        .collect();
    let poses = eleven_position_poses();
    Plan {
        name: if quick {
            "demo-eleven-position-quick".into()
        } else {
            "demo-eleven-position".into()
        },
        description: "demo: six faces plus five 45-degree tilts; spins at 100 and 200 deg/s, \
                      both directions, at the six faces"
            .into(),
        accel_ranges_g: Vec::new(),
        gyro_ranges_dps: Vec::new(),
        dwell_s: dwell,
        spins,
        home_at_end: true,
        poses,
        temperature: None,
        z_rate: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eleven_poses_and_two_spin_rates() {
        let p = demo_plan(true);
        assert_eq!(p.poses.len(), 11);
        assert_eq!(p.spins.len(), 2);
        assert!((p.dwell_s - QUICK_DWELL_S).abs() < 1e-12);
        assert!((demo_plan(false).dwell_s - DWELL_S).abs() < 1e-12);
    }
}
