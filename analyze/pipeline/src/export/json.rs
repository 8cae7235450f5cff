//! The canonical calibration JSON (fields of `docs/CONTRACTS.md`, in the order of
//! [`Calibration`]), validated by [`super::validate`] and pretty-printed.

use crate::error::{Error, Result};
use imurig_core::fit::Calibration;

/// The JSON text (no warnings: JSON has no comments).
pub fn render(cal: &Calibration) -> Result<(String, Vec<String>)> {
    let mut text = serde_json::to_string_pretty(cal)
        .map_err(|e| Error::invalid("calibration", "serialisable numbers", e))?;
    text.push('\n');
    Ok((text, Vec::new()))
}
