//! A C header for firmware: `C` and `b` as `static const float` arrays, the convention and
//! provenance in a comment, an include guard, and a small inline function applying the
//! correction.

use imurig_core::fit::{Calibration, Instrument};

/// Upper-case C identifier prefix, e.g. `IMURIG_IMU0_ACCEL_2G`.
pub fn prefix(cal: &Calibration) -> String {
    let instr = match cal.instrument {
        Instrument::Accelerometer => "ACCEL",
        Instrument::Gyroscope => "GYRO",
    };
    let raw = format!("IMURIG_{}_{}_{}", cal.sensor_id, instr, cal.range);
    let mut s: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

fn f(v: f64) -> String {
    format!("{v:.9e}f")
}

/// The header text.
pub fn render(cal: &Calibration) -> String {
    let p = prefix(cal);
    let guard = format!("{p}_H");
    let rows: Vec<String> = cal
        .c
        .iter()
        .map(|r| format!("    {{ {}, {}, {} }}", f(r[0]), f(r[1]), f(r[2])))
        .collect();
    format!(
        "/*\n * {prov}\n *\n * Model: raw = S * ref + b. Correction: calibrated = C * (raw - b), C = S^-1.\n \
         * raw, b and calibrated in {units} (nominal device conversion); C dimensionless, row-major\n \
         * ({p}_C[row][col]); axes in the sensor's own frame.\n */\n\
         #ifndef {guard}\n#define {guard}\n\n\
         /* Correction matrix C = S^-1, row-major. */\n\
         static const float {p}_C[3][3] = {{\n{rows}\n}};\n\n\
         /* Bias b, {units}, subtracted before C is applied. */\n\
         static const float {p}_B[3] = {{ {b0}, {b1}, {b2} }};\n\n\
         /* calibrated = C * (raw - b) */\n\
         static inline void {lower}_apply(const float raw[3], float out[3])\n{{\n    \
         const float d[3] = {{ raw[0] - {p}_B[0], raw[1] - {p}_B[1], raw[2] - {p}_B[2] }};\n    \
         for (int i = 0; i < 3; ++i) {{\n        \
         out[i] = {p}_C[i][0] * d[0] + {p}_C[i][1] * d[1] + {p}_C[i][2] * d[2];\n    }}\n}}\n\n\
         #endif /* {guard} */\n",
        prov = super::provenance(cal),
        units = cal.units,
        rows = rows.join(",\n"),
        b0 = f(cal.b[0]),
        b1 = f(cal.b[1]),
        b2 = f(cal.b[2]),
        lower = p.to_ascii_lowercase(),
    )
}
