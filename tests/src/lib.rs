//! End-to-end tests live in `tests/tests/`; this library holds shared helpers.

pub mod honesty;
pub mod sim_session;
