//! Gimbal chain kinematics: which fixture axis points up for given gimbal angles, and the
//! inverse (gimbal angles that put a chosen fixture axis up).
//!
//! Convention: `world_from_fixture = R_c0(a0) * R_c1(a1) * R_c2(a2)` for the chain order
//! `c0` (outer) .. `c2` (inner), each `R_k(a)` a right-handed rotation by `a` about the
//! coordinate axis `k` (`x`, `y`, `z`). World z is up. A static sensor with identity mounting
//! reads the specific force `fixture_from_world * (0, 0, +g)`, so the fixture axis `u` that
//! points up is the one with `world_from_fixture * u = +z`.
//!
//! With the default chain `z, x, y` (Z outer, X middle, Y inner carrying the fork), as in
//! the simulator: `(x, y) = (0, -90)` puts fixture +x up, `(0, 90)` puts
//! -x up, `(0, 180)` puts -z up, `(90, 0)` puts +y up and `(-90, 0)` puts -y up.

/// A 3x3 row-major matrix.
pub type Mat3 = [[f64; 3]; 3];

/// Right-handed rotation by `angle_rad` about coordinate axis `axis` (0 = x, 1 = y, 2 = z).
pub fn rot(axis: usize, angle_rad: f64) -> Mat3 {
    let (s, c) = angle_rad.sin_cos();
    match axis {
        0 => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        1 => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        _ => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

/// Matrix product.
pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

/// Matrix times vector.
pub fn apply(a: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// Transpose.
pub fn transpose(a: &Mat3) -> Mat3 {
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[j][i]))
}

fn axis_index(name: &str) -> Option<usize> {
    match name {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `world_from_fixture` for gimbal angles (degrees) `x`, `y`, `z` and `chain` (outer first).
pub fn world_from_fixture(chain: &[String], x_deg: f64, y_deg: f64, z_deg: f64) -> Mat3 {
    let mut m = rot(2, 0.0);
    for name in chain {
        let (i, a) = match name.as_str() {
            "x" => (0, x_deg),
            "y" => (1, y_deg),
            _ => (2, z_deg),
        };
        m = mul(&m, &rot(i, a.to_radians()));
    }
    m
}

/// The fixture-frame unit vector that points up at gimbal angles `(x, y)` (Z at 0):
/// what an identity-mounted accelerometer reads, divided by g.
pub fn up_in_fixture(chain: &[String], x_deg: f64, y_deg: f64) -> [f64; 3] {
    apply(
        &transpose(&world_from_fixture(chain, x_deg, y_deg, 0.0)),
        [0.0, 0.0, 1.0],
    )
}

fn wrap_deg(a: f64) -> f64 {
    let mut a = a % 360.0;
    if a > 180.0 {
        a -= 360.0;
    }
    if a <= -180.0 {
        a += 360.0;
    }
    a
}

/// Gimbal angles `(x_deg, y_deg)` that put fixture vector `up` (any length) up, within
/// `x_limits` and `y_limits` (degrees). Among solutions, the one closest to home.
/// `None` when no solution lies within the limits.
pub fn angles_for_up(
    chain: &[String],
    up: [f64; 3],
    x_limits: (f64, f64),
    y_limits: (f64, f64),
) -> Option<(f64, f64)> {
    let n = dot(up, up).sqrt();
    if !(n.is_finite() && n > 0.0) {
        return None;
    }
    let u = up.map(|c| c / n);
    // The two tilt gimbals in chain order (Z does not change which axis is up when it is
    // outermost; elsewhere it is held at 0).
    let tilts: Vec<&str> = chain
        .iter()
        .map(String::as_str)
        .filter(|&c| c != "z")
        .collect();
    let [outer, inner] = tilts.as_slice() else {
        return None;
    };
    let (ia, ib) = (axis_index(outer)?, axis_index(inner)?);
    let mut a = [0.0; 3];
    a[ia] = 1.0;
    let mut b = [0.0; 3];
    b[ib] = 1.0;
    let z = [0.0, 0.0, 1.0];
    // Need R_a(alpha) R_b(beta) u = z. Rotation about b keeps b.u, so b . R_a(-alpha) z = b.u:
    // A cos(alpha) + B sin(alpha) = k.
    let ab = dot(a, b);
    let az = dot(a, z);
    let coef_a = dot(b, z) - ab * az;
    let coef_b = -dot(b, cross(a, z));
    let k = dot(b, u) - ab * az;
    let r = coef_a.hypot(coef_b);
    let mut candidates = Vec::new();
    if r < 1e-12 {
        if k.abs() > 1e-9 {
            return None;
        }
        candidates.push(0.0);
    } else {
        if k.abs() > r + 1e-9 {
            return None;
        }
        let phi = coef_b.atan2(coef_a);
        let d = (k / r).clamp(-1.0, 1.0).acos();
        candidates.push(phi + d);
        candidates.push(phi - d);
    }
    let mut best: Option<(f64, f64, f64)> = None;
    for alpha in candidates {
        // v = R_a(-alpha) z, then beta rotates u onto v about b.
        let v = apply(&rot(ia, -alpha), z);
        let u_perp = [0, 1, 2].map(|i| u[i] - b[i] * dot(b, u));
        let v_perp = [0, 1, 2].map(|i| v[i] - b[i] * dot(b, v));
        let beta = if dot(u_perp, u_perp) < 1e-18 {
            0.0
        } else {
            dot(b, cross(u_perp, v_perp)).atan2(dot(u_perp, v_perp))
        };
        let (ad, bd) = (wrap_deg(alpha.to_degrees()), wrap_deg(beta.to_degrees()));
        // Each angle may also be expressed +/- 360 to fit asymmetric limits (Y to 180).
        for ad in [ad, ad + 360.0, ad - 360.0] {
            for bd in [bd, bd + 360.0, bd - 360.0] {
                let (xd, yd) = if *outer == "x" { (ad, bd) } else { (bd, ad) };
                let within = |v: f64, (lo, hi): (f64, f64)| v >= lo - 1e-9 && v <= hi + 1e-9;
                if within(xd, x_limits) && within(yd, y_limits) {
                    let cost = xd.abs() + yd.abs();
                    if best.is_none_or(|(_, _, c)| cost < c - 1e-9) {
                        best = Some((xd, yd, cost));
                    }
                }
            }
        }
    }
    best.map(|(x, y, _)| (clean(x), clean(y)))
}

/// Round away floating-point dust (1e-9 deg).
fn clean(v: f64) -> f64 {
    let r = (v * 1e9).round() / 1e9;
    if r == 0.0 { 0.0 } else { r }
}

/// Two-axis inclinometer angles (degrees) of a device whose up direction is `up` in its own
/// frame: `X = asin(up_y)` (roll), `Y = asin(-up_x)` (pitch), the simulator's convention
/// (a right-handed tilt about the device x axis reads +X). `None` for an axis the device
/// cannot read: beyond `range_deg`, or upside down.
pub fn inclinometer_angles_deg(up: [f64; 3], range_deg: f64) -> [Option<f64>; 2] {
    let read = |s: f64| {
        let a = s.clamp(-1.0, 1.0).asin().to_degrees();
        (up[2] > 0.0 && a.abs() <= range_deg).then_some(a)
    };
    [read(up[1]), read(-up[0])]
}

/// What inclinometer `name` of `rig` should read at gimbal angles `(x_deg, y_deg)` (Z at 0,
/// base level, zero offsets ignored): its body's orientation from the chain, then its
/// `x_axis`/`y_axis` mounting. `None` when there is no such inclinometer or its mounting is
/// invalid.
pub fn expected_inclinometer_deg(
    rig: &crate::config::RigConfig,
    name: &str,
    x_deg: f64,
    y_deg: f64,
) -> Option<[Option<f64>; 2]> {
    use crate::config::mounting::signed_axis;
    let inc = rig.inclinometers.get(name)?;
    let mut world_from_body = rot(2, 0.0);
    if inc.mounted_on != "base" {
        for axis in &rig.chain.order {
            let (i, a) = match axis.as_str() {
                "x" => (0, x_deg),
                "y" => (1, y_deg),
                _ => (2, 0.0),
            };
            world_from_body = mul(&world_from_body, &rot(i, a.to_radians()));
            if *axis == inc.mounted_on {
                break;
            }
        }
    }
    let up_body = apply(&transpose(&world_from_body), [0.0, 0.0, 1.0]);
    let dx = signed_axis(&inc.x_axis).ok()?;
    let dy = signed_axis(&inc.y_axis).ok()?;
    let dz = cross(dx, dy);
    let up_device = [dot(dx, up_body), dot(dy, up_body), dot(dz, up_body)];
    Some(inclinometer_angles_deg(up_device, inc.range_deg))
}
