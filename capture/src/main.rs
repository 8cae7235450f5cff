//! `imurig-capture` command line.
fn main() {}
