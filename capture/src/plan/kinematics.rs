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
//!
//! The maths is the nominal chain of [`imurig_schemas::rig`], the same code the analyzer
//! evaluates its references with; this module only adds the planner's degree-based helpers
//! and the inverse (angles for a wanted up axis).

use imurig_schemas::rig::{
    self, Axis, Mat3, axis_rotation, chain_product, cross, dot, mat_vec, transpose,
};

/// The joint of chain entry `name` with its angle in radians, from gimbal angles in degrees
/// (a name other than `x` or `y` is the Z rate table).
fn joint(name: &str, x_deg: f64, y_deg: f64, z_deg: f64) -> (Axis, f64) {
    match name {
        "x" => (Axis::X, x_deg.to_radians()),
        "y" => (Axis::Y, y_deg.to_radians()),
        _ => (Axis::Z, z_deg.to_radians()),
    }
}

/// `world_from_fixture` for gimbal angles (degrees) `x`, `y`, `z` and `chain` (outer first):
/// [`imurig_schemas::rig::chain_product`] of the chain's joints.
pub fn world_from_fixture(chain: &[String], x_deg: f64, y_deg: f64, z_deg: f64) -> Mat3 {
    chain_product(chain.iter().map(|n| joint(n, x_deg, y_deg, z_deg)))
}

/// The fixture-frame unit vector that points up at gimbal angles `(x, y)` (Z at 0):
/// what an identity-mounted accelerometer reads, divided by g.
pub fn up_in_fixture(chain: &[String], x_deg: f64, y_deg: f64) -> [f64; 3] {
    mat_vec(
        &transpose(&world_from_fixture(chain, x_deg, y_deg, 0.0)),
        &[0.0, 0.0, 1.0],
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
    let n = dot(&up, &up).sqrt();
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
    let (ia, ib) = (Axis::from_name(outer).ok()?, Axis::from_name(inner).ok()?);
    let a = ia.unit();
    let b = ib.unit();
    let z = [0.0, 0.0, 1.0];
    // Need R_a(alpha) R_b(beta) u = z. Rotation about b keeps b.u, so b . R_a(-alpha) z = b.u:
    // A cos(alpha) + B sin(alpha) = k.
    let ab = dot(&a, &b);
    let az = dot(&a, &z);
    let coef_a = dot(&b, &z) - ab * az;
    let coef_b = -dot(&b, &cross(&a, &z));
    let k = dot(&b, &u) - ab * az;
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
        let v = mat_vec(&axis_rotation(ia, -alpha), &z);
        let u_perp = [0, 1, 2].map(|i| u[i] - b[i] * dot(&b, &u));
        let v_perp = [0, 1, 2].map(|i| v[i] - b[i] * dot(&b, &v));
        let beta = if dot(&u_perp, &u_perp) < 1e-18 {
            0.0
        } else {
            dot(&b, &cross(&u_perp, &v_perp)).atan2(dot(&u_perp, &v_perp))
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
/// frame: [`imurig_schemas::rig::inclinometer_angles_deg`], the convention the simulator's
/// inclinometers read by too.
pub fn inclinometer_angles_deg(up: [f64; 3], range_deg: f64) -> [Option<f64>; 2] {
    rig::inclinometer_angles_deg(&up, range_deg)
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
    // The joints from the base out to the one the inclinometer sits on.
    let carried = if inc.mounted_on == "base" {
        0
    } else {
        rig.chain
            .order
            .iter()
            .position(|axis| *axis == inc.mounted_on)
            .map_or(rig.chain.order.len(), |i| i + 1)
    };
    let world_from_body = chain_product(
        rig.chain.order[..carried]
            .iter()
            .map(|n| joint(n, x_deg, y_deg, 0.0)),
    );
    let up_body = mat_vec(&transpose(&world_from_body), &[0.0, 0.0, 1.0]);
    let dx = signed_axis(&inc.x_axis).ok()?;
    let dy = signed_axis(&inc.y_axis).ok()?;
    let dz = cross(&dx, &dy);
    let up_device = [dot(&dx, &up_body), dot(&dy, &up_body), dot(&dz, &up_body)];
    Some(inclinometer_angles_deg(up_device, inc.range_deg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use imurig_schemas::rig::GimbalChain;

    /// The planner and the analyzer (which evaluates its references with
    /// `GimbalChain::world_from_fixture`) give the same nominal orientation, bit for bit.
    #[test]
    fn planner_and_analyzer_share_the_nominal_orientation() {
        let chains: [[&str; 3]; 3] = [["z", "x", "y"], ["x", "y", "z"], ["y", "z", "x"]];
        let angles = [
            (0.0, 0.0, 0.0),
            (90.0, 0.0, 0.0),
            (0.0, -90.0, 0.0),
            (37.5, 180.0, -12.25),
            (-135.0, 45.0, 270.0),
        ];
        for names in chains {
            let chain: Vec<String> = names.iter().map(|n| (*n).to_owned()).collect();
            let analyzer = GimbalChain::from_names(&names).unwrap();
            for (x, y, z) in angles {
                let planned = world_from_fixture(&chain, x, y, z);
                let nominal = analyzer
                    .world_from_fixture(&[
                        ("x", f64::to_radians(x)),
                        ("y", f64::to_radians(y)),
                        ("z", f64::to_radians(z)),
                    ])
                    .unwrap();
                assert_eq!(planned, nominal, "chain {names:?} at ({x}, {y}, {z})");
            }
        }
    }

    #[test]
    fn up_in_fixture_matches_the_module_doc() {
        let chain: Vec<String> = ["z", "x", "y"].iter().map(|n| (*n).to_owned()).collect();
        let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-12);
        assert!(close(up_in_fixture(&chain, 0.0, -90.0), [1.0, 0.0, 0.0]));
        assert!(close(up_in_fixture(&chain, 90.0, 0.0), [0.0, 1.0, 0.0]));
        assert!(close(up_in_fixture(&chain, 0.0, 180.0), [0.0, 0.0, -1.0]));
    }
}
