//! The fit method when none is asked for: it follows from the data. Windows with rig
//! references (poses of a recorded session) -> `rig`; windows labelled with Ferraris faces
//! (`x_p` ... `z_a`) or turns (`x_rot` ...) -> `ferraris`; otherwise `gravity-norm`, which
//! needs nothing but static windows in many orientations.

use imurig_core::fit::Method;
use imurig_core::fit::ferraris::{FACE_LABELS, TURN_LABELS};

use crate::replay::SessionReplay;

/// The method the data calls for, and why (one line, for the user).
pub fn method_for(sessions: &[SessionReplay]) -> (Method, String) {
    let windows = || sessions.iter().flat_map(|s| &s.windows);
    let referenced = windows()
        .filter(|w| w.accel_reference.is_some() || w.gyro_reference.is_some())
        .count();
    if referenced > 0 {
        return (
            Method::Rig,
            format!("{referenced} window(s) have rig references"),
        );
    }
    let labelled = windows()
        .filter(|w| {
            FACE_LABELS.contains(&w.mean.label.as_str())
                || w.turn
                    .as_ref()
                    .is_some_and(|t| TURN_LABELS.contains(&t.label.as_str()))
        })
        .count();
    if labelled > 0 {
        return (
            Method::Ferraris,
            format!("no rig references; {labelled} window(s) carry Ferraris face or turn labels"),
        );
    }
    (
        Method::GravityNorm,
        "no rig references and no face or turn labels: static windows against |g|".to_owned(),
    )
}
