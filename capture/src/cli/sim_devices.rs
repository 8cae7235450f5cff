//! `imurig-capture sim-devices`: the simulated rig on pseudo-terminals, in real time, until
//! SIGINT, SIGTERM, SIGHUP or SIGQUIT.

use std::process::ExitCode;
use std::time::Duration;

use super::{SimDevicesArgs, load_rig, seed_for};
use crate::error::Result;
use crate::record::safety::install_signal_handlers;
use crate::sim::pty::serve_rig_on_ptys;

pub(super) fn run(a: &SimDevicesArgs) -> Result<ExitCode> {
    let rig = load_rig(a.rig.as_ref(), true)?;
    let seed = seed_for(&rig, a.seed)?;
    let stop = install_signal_handlers();
    let server = serve_rig_on_ptys(&rig, seed)?;
    eprintln!(
        "simulated rig {} (seed {seed}) on pseudo-terminals:",
        rig.name
    );
    for (name, path) in server.paths() {
        eprintln!("  {name:<12} {}", path.display());
    }
    eprintln!("rig configuration pointing at them follows on stdout; Ctrl-C (or SIGTERM) stops");
    match server.rig_toml() {
        Some(t) => println!("{t}"),
        None => println!("{}", server.rig_toml_snippet()),
    }
    while !stop.requested() {
        std::thread::sleep(Duration::from_millis(100));
    }
    server.stop();
    eprintln!("sim-devices: stopped");
    Ok(ExitCode::SUCCESS)
}
