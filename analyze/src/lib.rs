//! imurig analyzer (work in progress).
