//! The report's verification section: calibrations checked out of sample against a
//! verification run (`imurig-analyze verify`'s `verification.json`, given to `report` as an
//! input), each sensor before (the raw sensor) and after (calibrated) on the same run.

use imurig_pipeline::verify::{BankVerification, PASS_SIGMA};

use crate::html::{Part, Section};
use crate::table::Table;

/// The section, or `None` when no verification was given.
pub fn section(rows: &[BankVerification]) -> Option<Section> {
    if rows.is_empty() {
        return None;
    }
    let mut t = Table::new(
        "verification",
        "Before and after, on a run the calibration never saw",
        &[
            "sensor",
            "instrument",
            "range",
            "applied",
            "before: raw error x / y / z [%]",
            "after: error x / y / z [%]",
            "after: std x / y / z [%]",
            "max misalignment [mrad]",
            "max |z|",
            "verdict",
        ],
    )
    .with_note(format!(
        "Before = 100 (S_ii - 1) of the raw sensor; after = 100 (E_ii - 1) of the calibrated \
         transfer E fitted on the verification run, with the standard deviation both fits \
         predict; z = error / predicted std over every percent error, misalignment and bias; \
         PASS when every |z| <= {PASS_SIGMA}. Applied: on board (the sensor stored and applied \
         the calibration) or by the analyzer."
    ));
    let three = |v: [f64; 3], sign: bool| {
        v.iter()
            .map(|x| {
                if sign {
                    format!("{x:+.3}")
                } else {
                    format!("{x:.3}")
                }
            })
            .collect::<Vec<_>>()
            .join(" / ")
    };
    for r in rows {
        let mis = r
            .misalignment_mrad
            .iter()
            .map(|c| c.value.abs())
            .fold(0.0, f64::max);
        t.push(vec![
            r.sensor_id.clone(),
            r.instrument.clone(),
            r.range.clone(),
            if r.onboard { "on board" } else { "analyzer" }.to_owned(),
            three(r.raw_percent_error, true),
            three(r.percent_error.map(|c| c.value), true),
            three(r.percent_error.map(|c| c.std), false),
            format!("{mis:.3}"),
            format!("{:.2}", r.max_abs_z),
            if r.pass { "PASS" } else { "FAIL" }.to_owned(),
        ]);
    }
    Some(Section {
        id: "verification".into(),
        title: "Verification".into(),
        intro: String::new(),
        parts: vec![Part {
            id: "verification-table".into(),
            title: "Out-of-sample errors".into(),
            tables: vec![t],
            ..Part::default()
        }],
    })
}
