//! How a window's rig reference moves with the rig's fixed geometry errors: the columns of
//! [`imurig_core::fit::window_noise::WindowContext::geometry`].
//!
//! The references are computed from the encoder angles with the nominal chain `z, x, y`
//! (orthogonal axes, level base). The real rig differs by small fixed angles `g`
//! ([`GEOMETRY_PARAMS`] of them, radians, in this order):
//!
//! - `g[0]`, `g[1]`: the loop inclinometer's zero offset about the fixture's x and y: homing
//!   takes the position where it reads level as encoder zero, so at home the fixture is
//!   tilted by it;
//! - `g[2]`, `g[3]`: the spin axis against gravity, as a tilt of the base about world x and
//!   y (a tilt of the Z axis in the base gives the same references: only the axis against
//!   gravity shows);
//! - `g[4]`: the X axis tilted toward the Z axis (Z-X non-orthogonality);
//! - `g[5]`: the Y axis tilted toward the X axis (X-Y non-orthogonality).
//!
//! The true chain is `world_from_fixture = B Rz(z) R(x_axis, x + zx) R(y_axis, y + zy)`; the
//! encoder zero errors `zx`, `zy` are not free: homing fixes them, so that at the home pose
//! (`z` = 0, the Z encoder's zero, and X = Y = 0) gravity in the fixture is tilted by the
//! inclinometer's offsets only. Everything else the geometry does to a pose follows: a base
//! tilt seen from another Z angle than at homing, the non-orthogonalities at large X and Y,
//! the spin axis in the fixture frame. Other chains than the nominal one get no columns.
//!
//! Parameters outside this list (a tilt of the X axis toward y, of the Y axis toward z) are
//! the same as a Z or X angle offset, which homing or the unknown heading absorb.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use imurig_core::fit::window_noise::GEOMETRY_PARAMS;
use imurig_schemas::rig::earth_rate_vertical_radps;

/// Columns of a reference's derivative by the rig geometry, one per parameter.
pub type GeometryColumns = [[f64; 3]; GEOMETRY_PARAMS];

/// Step of the central differences, rad (the errors are below a milliradian; the references
/// are smooth, so the truncation is of order `h^2`).
const STEP_RAD: f64 = 1e-6;

/// The true fixture-frame orientation of the rig with geometry `g` at the encoder angles
/// `(z, x, y)` and encoder zero errors `zero`: `world_from_fixture`, and the X/Y part alone
/// (`z_frame_from_fixture`, which the spin axis sees).
fn chain(
    g: &[f64; GEOMETRY_PARAMS],
    angles: [f64; 3],
    zero: [f64; 2],
) -> (Matrix3<f64>, Matrix3<f64>) {
    let base = Rotation3::from_axis_angle(&Vector3::x_axis(), g[2])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), g[3]);
    let x_axis = Unit::new_normalize(Vector3::x() * g[4].cos() + Vector3::z() * g[4].sin());
    let y_axis = Unit::new_normalize(Vector3::y() * g[5].cos() + Vector3::x() * g[5].sin());
    let [z, x, y] = angles;
    let xy = Rotation3::from_axis_angle(&x_axis, x + zero[0])
        * Rotation3::from_axis_angle(&y_axis, y + zero[1]);
    let w = base * Rotation3::from_axis_angle(&Vector3::z_axis(), z) * xy;
    (w.into_inner(), xy.into_inner())
}

/// Gravity's direction in the fixture at the home pose, less the inclinometer's tilt: what
/// homing drives to zero (x and y components).
fn home_error(g: &[f64; GEOMETRY_PARAMS], zero: [f64; 2]) -> [f64; 2] {
    let (w, _) = chain(g, [0.0; 3], zero);
    let up = w.transpose() * Vector3::z();
    let level = Rotation3::from_axis_angle(&Vector3::x_axis(), g[0])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), g[1]);
    let want = level.inverse() * Vector3::z();
    [up.x - want.x, up.y - want.y]
}

/// The encoder zero errors homing leaves with geometry `g` (Newton on [`home_error`]).
fn homed_zero(g: &[f64; GEOMETRY_PARAMS]) -> [f64; 2] {
    let mut zero = [0.0; 2];
    for _ in 0..4 {
        let e = home_error(g, zero);
        let h = 1e-7;
        let dx = home_error(g, [zero[0] + h, zero[1]]);
        let dy = home_error(g, [zero[0], zero[1] + h]);
        let j = nalgebra::Matrix2::new(
            (dx[0] - e[0]) / h,
            (dy[0] - e[0]) / h,
            (dx[1] - e[1]) / h,
            (dy[1] - e[1]) / h,
        );
        let Some(inv) = j.try_inverse() else { break };
        let step = inv * nalgebra::Vector2::new(e[0], e[1]);
        zero = [zero[0] - step[0], zero[1] - step[1]];
    }
    zero
}

/// What a window's reference is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// Specific force of a static window, m/s^2.
    Gravity(f64),
    /// Gyro reference of a static window: the vertical Earth rate at this latitude, deg.
    EarthRate(f64),
    /// Gyro reference of a spin at this rate (rad/s) and latitude (deg).
    Spin(f64, f64),
}

#[cfg(test)]
fn fixture_reference(
    g: &[f64; GEOMETRY_PARAMS],
    angles: [f64; 3],
    what: Reference,
) -> Vector3<f64> {
    fixture_reference_homed(g, homed_zero(g), angles, what)
}

/// The reference in the true fixture frame with geometry `g` and the encoder zeros `zero`
/// homing leaves with it.
fn fixture_reference_homed(
    g: &[f64; GEOMETRY_PARAMS],
    zero: [f64; 2],
    angles: [f64; 3],
    what: Reference,
) -> Vector3<f64> {
    let (w, xy) = chain(g, angles, zero);
    match what {
        Reference::Gravity(gravity) => w.transpose() * Vector3::z() * gravity,
        Reference::EarthRate(lat) => w.transpose() * Vector3::z() * earth_rate_vertical_radps(lat),
        Reference::Spin(rate, lat) => {
            xy.transpose() * Vector3::z() * rate
                + w.transpose() * Vector3::z() * earth_rate_vertical_radps(lat)
        }
    }
}

/// One perturbation of `g` and the encoder zeros homing leaves with it.
type Step = ([f64; GEOMETRY_PARAMS], [f64; 2]);

/// The `+-STEP_RAD` perturbations of each parameter with their homed zeros: the same for every
/// window, so homing is solved once per process, not once per window.
fn steps() -> &'static [[Step; 2]; GEOMETRY_PARAMS] {
    static STEPS: std::sync::OnceLock<[[Step; 2]; GEOMETRY_PARAMS]> = std::sync::OnceLock::new();
    STEPS.get_or_init(|| {
        std::array::from_fn(|k| {
            [STEP_RAD, -STEP_RAD].map(|h| {
                let mut g = [0.0; GEOMETRY_PARAMS];
                g[k] = h;
                (g, homed_zero(&g))
            })
        })
    })
}

/// The columns `d reference / d g_k` in the sensor frame (`sensor_from_fixture` the nominal
/// mounting) at the encoder angles `(z, x, y)`, rad.
pub fn geometry_columns(
    sensor_from_fixture: &Matrix3<f64>,
    angles: [f64; 3],
    what: Reference,
) -> GeometryColumns {
    let steps = steps();
    std::array::from_fn(|k| {
        let [(plus, zp), (minus, zm)] = &steps[k];
        let d = (fixture_reference_homed(plus, *zp, angles, what)
            - fixture_reference_homed(minus, *zm, angles, what))
            / (2.0 * STEP_RAD);
        let s = sensor_from_fixture * d;
        [s.x, s.y, s.z]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.8;

    #[test]
    fn without_errors_it_is_the_nominal_chain() {
        use imurig_schemas::rig::{GimbalChain, mat_vec, transpose};
        let angles = [2.1, 0.7, -1.2];
        let w = GimbalChain::nominal()
            .world_from_fixture(&[("z", angles[0]), ("x", angles[1]), ("y", angles[2])])
            .unwrap();
        let nominal = Vector3::from(mat_vec(&transpose(&w), &[0.0, 0.0, G]));
        let ours = fixture_reference(&[0.0; GEOMETRY_PARAMS], angles, Reference::Gravity(G));
        assert!((nominal - ours).norm() < 1e-12, "{nominal} {ours}");
    }

    #[test]
    fn homing_cancels_a_base_tilt_at_home_and_not_half_a_turn_away() {
        let m = Matrix3::identity();
        let at = |z: f64| geometry_columns(&m, [z, 0.0, 0.0], Reference::Gravity(G));
        // At home a base tilt does not move gravity in the fixture (homing levelled it) ...
        let home = at(0.0);
        for k in [2, 3] {
            assert!(Vector3::from(home[k]).norm() < 1e-6, "{k}: {:?}", home[k]);
        }
        // ... but after half a turn of Z the fixture sees it twice, about its own axes.
        let half = at(std::f64::consts::PI);
        assert!(
            (Vector3::from(half[2]).norm() - 2.0 * G).abs() < 1e-4,
            "{:?}",
            half[2]
        );
        // The inclinometer offset tilts the fixture everywhere by the offset.
        assert!((Vector3::from(home[0]).norm() - G).abs() < 1e-4);
        assert!((Vector3::from(half[0]).norm() - G).abs() < 1e-4);
    }

    #[test]
    fn the_spin_axis_in_the_fixture_follows_the_base_tilt_through_homing() {
        let m = Matrix3::identity();
        let rate = 1.0;
        let c = geometry_columns(&m, [0.0, 0.0, 0.0], Reference::Spin(rate, 0.0));
        // Homing tilts X and Y to level the fixture: the spin axis is then off by the tilt.
        assert!(
            (Vector3::from(c[2]).norm() - rate).abs() < 1e-4,
            "{:?}",
            c[2]
        );
        assert!(
            (Vector3::from(c[3]).norm() - rate).abs() < 1e-4,
            "{:?}",
            c[3]
        );
        // The X-Y non-orthogonality shows on a spin only with Y turned away from zero.
        assert!(Vector3::from(c[5]).norm() < 1e-6);
        let c = geometry_columns(
            &m,
            [0.0, 0.0, 0.5 * std::f64::consts::PI],
            Reference::Spin(rate, 0.0),
        );
        assert!(Vector3::from(c[5]).norm() > 0.5, "{:?}", c[5]);
    }

    #[test]
    fn columns_match_a_finite_perturbation_of_the_true_chain() {
        // g of 0.05 deg on every parameter: the linear prediction equals the true change to
        // second order.
        let g = [0.05f64.to_radians(); GEOMETRY_PARAMS];
        let m = Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let angles = [2.1, 0.7, -1.2];
        let what = Reference::Gravity(G);
        let cols = geometry_columns(&m, angles, what);
        let truth = m
            * (fixture_reference(&g, angles, what)
                - fixture_reference(&[0.0; GEOMETRY_PARAMS], angles, what));
        let lin: Vector3<f64> = (0..GEOMETRY_PARAMS)
            .map(|k| Vector3::from(cols[k]) * g[k])
            .sum();
        assert!((truth - lin).norm() < 1e-3 * truth.norm(), "{truth} {lin}");
        assert!(truth.norm() > 1e-3);
    }
}
