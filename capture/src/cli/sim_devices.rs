//! `imurig-capture sim-devices`: the simulated rig on pseudo-terminals, in real time, until
//! SIGINT, SIGTERM, SIGHUP or SIGQUIT.

use std::process::ExitCode;
use std::time::Duration;

use imurig_cli::Console;
use imurig_cli::output::{is_stdout, write_or_stdout};

use super::{SimDevicesArgs, from_cli, load_rig, seed_for};
use crate::error::Result;
use crate::record::safety::install_signal_handlers;
use crate::sim::pty::serve_rig_on_ptys;

pub(super) fn run(a: &SimDevicesArgs, console: &Console) -> Result<ExitCode> {
    let rig = load_rig(a.rig.as_ref(), true)?;
    let seed = seed_for(&rig, a.seed)?;
    let stop = install_signal_handlers();
    let server = serve_rig_on_ptys(&rig, seed)?;
    console.note(&format!(
        "simulated rig {} (seed {seed}) on pseudo-terminals:",
        rig.name
    ));
    for (name, path) in server.paths() {
        console.note(&format!("  {name:<12} {}", path.display()));
    }
    let toml = server
        .rig_toml()
        .unwrap_or_else(|| server.rig_toml_snippet());
    // Written (or printed: `-`, the default) whatever -q says: it is the command's data.
    write_or_stdout(&a.out, format!("{toml}\n").as_bytes()).map_err(from_cli)?;
    let place = if is_stdout(&a.out) {
        "on stdout".to_owned()
    } else {
        format!("in {}", a.out.display())
    };
    console.note(&format!(
        "rig configuration pointing at them {place}; Ctrl-C (or SIGTERM) stops"
    ));
    while !stop.requested() {
        std::thread::sleep(Duration::from_millis(100));
    }
    server.stop();
    console.note("sim-devices: stopped");
    Ok(ExitCode::SUCCESS)
}
