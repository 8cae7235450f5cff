//! imurig recorder and simulated rig (work in progress).
