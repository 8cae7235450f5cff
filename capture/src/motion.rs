//! Motion-profile maths shared by the planner (duration estimate) and the Faulhaber axis
//! driver (move-time bound): a leaf module, so that neither has to import the other.

/// Time of a move over `distance` (any unit) with top speed `v_max`, acceleration `acc` and
/// deceleration `dec` (same unit per s, per s^2): trapezoidal when the top speed is reached,
/// else triangular.
pub fn trapezoid_time_s(distance: f64, v_max: f64, acc: f64, dec: f64) -> f64 {
    let d = distance.abs();
    if d == 0.0 || !(v_max > 0.0 && acc > 0.0 && dec > 0.0) {
        return 0.0;
    }
    let ramp_d = v_max * v_max / (2.0 * acc) + v_max * v_max / (2.0 * dec);
    if ramp_d <= d {
        v_max / acc + v_max / dec + (d - ramp_d) / v_max
    } else {
        let v_peak = (2.0 * d * acc * dec / (acc + dec)).sqrt();
        v_peak / acc + v_peak / dec
    }
}
