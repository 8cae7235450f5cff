//! The point of `import`: archived logs re-fitted. The Xsens accelerometer log (IMU-TK, ASCII
//! raw counts) imported with a nominal sensitivity and fitted by `gravity-norm` must give the
//! dataset's published accelerometer result (`datasets/README.md`): 38 static windows, RMS
//! 0.00098 m/s^2, and diagonal scales of 414.422 / 412.031 / 414.620 counts per m/s^2 once the
//! nominal sensitivity is multiplied back in (the fitted S absorbs nominal versus true).

#![allow(clippy::unwrap_used)] // tests: panics are failures

use std::path::PathBuf;

use imurig_core::Method;
use imurig_pipeline::import::columns::parse_column_list;
use imurig_pipeline::import::units::{AccelUnit, STANDARD_GRAVITY_MPS2};
use imurig_pipeline::import::{ImportOptions, import_file};
use imurig_pipeline::pipeline::{FitOptions, InstrumentKey, fit_sessions};

#[test]
fn imported_xsens_log_refits_to_the_published_accelerometer_result() {
    let src =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../datasets/imu_tk_xsens/xsens_acc.mat");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("xsens.mcap");
    let lsb_per_g = 4060.0;
    let opts = ImportOptions {
        columns: Some(parse_column_list("t,ax,ay,az").unwrap()),
        accel_unit: AccelUnit::Counts { lsb_per_g },
        gravity_mps2: Some(9.81744),
        ..ImportOptions::default()
    };
    import_file(&src, &opts, &out).unwrap();

    let fit_opts = FitOptions {
        method: Method::GravityNorm,
        ..FitOptions::default()
    };
    let report = fit_sessions(&[out], &fit_opts).unwrap();
    let acc = report
        .fits
        .iter()
        .find(|f| f.key.instrument == InstrumentKey::Accelerometer)
        .expect("an accelerometer fit");
    let cal = &acc.calibration;
    println!(
        "windows {}, rms {:.6}, S = {:.5}",
        cal.windows_used,
        cal.residual_rms,
        cal.s_matrix()
    );
    assert_eq!(cal.windows_used, 38);
    assert!(
        (cal.residual_rms - 0.00098).abs() < 0.00005,
        "{}",
        cal.residual_rms
    );
    // counts per m/s^2 = S_ii * (LSB per g) / g0.
    let s = cal.s_matrix();
    for (i, want) in [414.422, 412.031, 414.620].into_iter().enumerate() {
        let got = s[(i, i)] * lsb_per_g / STANDARD_GRAVITY_MPS2;
        assert!((got / want - 1.0).abs() < 5e-4, "axis {i}: {got} vs {want}");
    }
}
