//! The simulated rig (work in progress).
