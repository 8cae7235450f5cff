//! The simulator load used by the speed check (`tests/sim_speed.rs`) and the criterion bench
//! (`benches/sim.rs`): an `EXLs3` fleet at 1 kHz streaming from power-on, X and Y moving, Z
//! spinning at 583 rpm, the fork inclinometer streaming at 20 Hz.

use imurig_capture::sim::{SimRig, SimRigConfig};

/// A simulated rig with `imus` IMUs and every device busy.
pub fn moving_rig(imus: usize) -> SimRig {
    let mut cfg = SimRigConfig::with_exls3_fleet(imus, 1000.0);
    for imu in &mut cfg.imus {
        imu.streaming_at_start = true;
    }
    let Ok(mut rig) = SimRig::new(cfg, 1) else {
        panic!("the EXLs3 fleet configuration is valid");
    };
    for cmd in [
        "2EN",
        "2AC30",
        "2SP3000",
        "2LA122148",
        "2M",
        "1EN",
        "1LA-50000",
        "1M",
    ] {
        rig.host_write(0, format!("{cmd}\r").as_bytes());
    }
    for cmd in ["3EN", "3AC50", "3V583"] {
        rig.host_write(1, format!("{cmd}\r").as_bytes());
    }
    rig.host_write(2, b"S20\r");
    rig
}
