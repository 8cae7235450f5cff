//! Sensor mounting on the fixture: a rotation `sensor_from_fixture`.
//!
//! Written either as an axis map, "sensor axis -> fixture axis", e.g. `"x=+y y=-x z=+z"`
//! (the sensor's x axis points along the fixture's +y, ...), `"identity"`, or as a 3x3
//! row-major matrix. Row `i` of `sensor_from_fixture` is the fixture-frame direction of
//! sensor axis `i`, so `v_sensor = sensor_from_fixture * v_fixture`.

/// A signed coordinate axis such as `+x` or `-z`, as a unit vector.
pub fn signed_axis(s: &str) -> Result<[f64; 3], String> {
    let s = s.trim();
    let (sign, name) = match s.as_bytes().first() {
        Some(b'+') => (1.0, &s[1..]),
        Some(b'-') => (-1.0, &s[1..]),
        _ => (1.0, s),
    };
    let i = match name {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        _ => return Err(format!("expected an axis like `+x`, `-y`, `z`, got `{s}`")),
    };
    let mut v = [0.0; 3];
    v[i] = sign;
    Ok(v)
}

/// Parse `"identity"` or an axis map `"x=+y y=-x z=+z"` (separators: spaces or commas).
pub fn parse_axis_map(s: &str) -> Result<[[f64; 3]; 3], String> {
    if s.trim() == "identity" {
        return Ok([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    }
    let mut rows: [Option<[f64; 3]>; 3] = [None; 3];
    for pair in s.split([' ', ',']).filter(|p| !p.is_empty()) {
        let (k, v) = pair
            .split_once('=')
            .ok_or_else(|| format!("expected `sensor_axis=fixture_axis` pairs, got `{pair}`"))?;
        let i = match k.trim() {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => return Err(format!("expected sensor axis x, y or z, got `{other}`")),
        };
        if rows[i].is_some() {
            return Err(format!("sensor axis `{k}` mapped twice"));
        }
        rows[i] = Some(signed_axis(v)?);
    }
    let [Some(a), Some(b), Some(c)] = rows else {
        return Err(format!("axis map `{s}` must map all of x, y, z"));
    };
    let m = [a, b, c];
    check_rotation(&m)?;
    Ok(m)
}

/// Check that `m` is a proper rotation (orthonormal within 1e-6, determinant +1).
pub fn check_rotation(m: &[[f64; 3]; 3]) -> Result<(), String> {
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
            let want = if i == j { 1.0 } else { 0.0 };
            if (dot - want).abs() > 1e-6 || !dot.is_finite() {
                return Err(format!(
                    "expected an orthonormal matrix, rows {i} and {j} have dot product {dot:.6}"
                ));
            }
        }
    }
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    if (det - 1.0).abs() > 1e-6 {
        return Err(format!(
            "expected a rotation (determinant +1), got determinant {det:.6} (a mirrored axis map?)"
        ));
    }
    Ok(())
}
