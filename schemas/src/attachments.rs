//! Attachment names and media types.

/// The rig configuration file used for the session.
pub const RIG_TOML: &str = "rig.toml";
/// The plan file used for the session.
pub const PLAN_TOML: &str = "plan.toml";
/// Media type of both TOML attachments.
pub const MEDIA_TYPE_TOML: &str = "application/toml";
