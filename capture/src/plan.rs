//! Placeholder; see docs/CONTRACTS.md.
