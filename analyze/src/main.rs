//! `imurig-analyze` command line.
fn main() {}
