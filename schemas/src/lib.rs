//! imurig session format (work in progress).
