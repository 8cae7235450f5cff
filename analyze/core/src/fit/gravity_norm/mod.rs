//! `gravity-norm` method (Tedaldi, Pretto, Menegatti, ICRA 2014): no rig needed.
//!
//! - [`accel`]: over many static poses, fit `C` upper triangular and `b` so that
//!   |C (mean - b)| = local g. The norm cannot see a rotation of the calibrated frame, so a
//!   convention must fix it: `C` upper triangular (Tedaldi's `T K`), i.e. the calibrated z axis
//!   is the sensor's z axis and the calibrated x-z plane contains the sensor's x axis. Hence
//!   `S = C^-1` is upper triangular too; its lower entries are 0 with standard error 0.
//! - [`gyro`]: with the accelerometer calibrated, integrate the gyro between consecutive
//!   static poses and fit a full `C_g` (9 unknowns) so the integrated rotation carries one
//!   pose's gravity direction onto the next. The bias comes from static windows.
//! - [`motions`]: a streaming collector of the gyro samples between static windows (memory
//!   bounded by the motions' length).

pub mod accel;
pub mod gyro;
pub mod motions;

pub use accel::{AccelGravityNormFit, GravityNormOptions, fit_accel_gravity_norm};
pub use gyro::{
    GyroBias, GyroGravityNormFit, GyroGravityNormOptions, fit_gyro_gravity_norm,
    predict_gravity_direction,
};
pub use motions::{GyroMotion, MotionCollector};
