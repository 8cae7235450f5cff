//! The report checks the fitted spin-axis tilt against the rig file's spin-axis budget that
//! the gyroscope fit options carry (`[geometry] spin_axis_std_deg` of the sessions).
#![allow(clippy::unwrap_used)]

use imurig_core::fit::Calibration;
use imurig_core::fit::rig::RigOptions;
use imurig_core::fit::spin_tilt::SpinAxisTilt;
use imurig_report::{ReportInput, ReportOptions, build_report};

/// A gyroscope calibration whose fit found a spin-axis tilt of 0.8 mrad (46 mdeg) +- 10 urad.
fn tilted(session: &str) -> Calibration {
    let json = r#"{"sensor_id":"a","instrument":"gyroscope","range":"250dps","method":"rig",
        "units":"rad/s","convention":"raw = S * ref + b",
        "S":[[1,0,0],[0,1,0],[0,0,1]],"C":[[1,0,0],[0,1,0],[0,0,1]],"b":[0,0,0],
        "S_std":[[1e-4,1e-4,1e-4],[1e-4,1e-4,1e-4],[1e-4,1e-4,1e-4]],"b_std":[1e-4,1e-4,1e-4],
        "residual_rms":0,"windows_used":12,"sessions":[],"software_version":"t","covariance":[]}"#;
    let mut c: Calibration = serde_json::from_str(json).unwrap();
    c.sessions = vec![session.to_owned()];
    c.spin_axis_tilt = Some(SpinAxisTilt {
        tilt_rad: [8e-4, 0.0],
        std_rad: [1e-5, 1e-5],
        correlation: 0.0,
    });
    c
}

fn report_html(spin_axis_std_deg: f64) -> String {
    let dir = tempfile::tempdir().unwrap();
    let input = ReportInput {
        calibrations: vec![tilted("s1"), tilted("s2")],
        ..ReportInput::default()
    };
    let rig_gyro = RigOptions {
        spin_axis_std_rad: spin_axis_std_deg.to_radians(),
        ..RigOptions::default()
    };
    let opts = ReportOptions {
        spec: imurig_report::spec::Spec::default(),
        rig_accel: RigOptions::default(),
        rig_gyro,
        progress: false,
    };
    let summary = build_report(&input, &opts, dir.path()).unwrap();
    std::fs::read_to_string(summary.html).unwrap()
}

#[test]
fn a_tilt_beyond_the_rig_files_budget_is_a_warning_in_the_report() {
    let tight = report_html(0.005);
    assert!(
        tight.contains("re-level the base"),
        "no warning against a 5 mdeg budget"
    );
    let loose = report_html(0.06);
    assert!(loose.contains("Rig geometry"));
    assert!(!loose.contains("re-level the base"));
}
