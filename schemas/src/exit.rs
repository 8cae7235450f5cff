//! The process exit codes of both binaries, `imurig-capture` and `imurig-analyze`: one table
//! (documented in `docs/CONTRACTS.md`, "Exit codes"), so a script reads both the same way.

/// Success.
pub const OK: u8 = 0;
/// Failure: a device fault, an I/O error, a stop signal, or output that could not be written.
pub const FAILURE: u8 = 1;
/// Bad usage or bad input (a rig, plan, session or import file that does not parse or fit).
pub const BAD_INPUT: u8 = 2;
/// Completed, but some data was lost or skipped (stderr says what; the analyzer also lists it
/// in `summary.json`).
pub const DATA_LOST: u8 = 3;
/// `imurig-capture` only: the rig may still be moving, because a drive did not confirm that
/// it is at rest and disabled after the safe stop (stderr names it).
pub const RIG_MAY_BE_MOVING: u8 = 4;
/// `imurig-analyze report --fail-on-reject` only: the report was written, but at least one
/// calibration was rejected (its residuals, chi-square, uncertainty or repeatability exceed
/// the spec; stdout names each with its reason). Takes precedence over [`DATA_LOST`].
pub const CALIBRATION_REJECTED: u8 = 5;
