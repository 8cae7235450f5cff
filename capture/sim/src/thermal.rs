//! Temperature of a simulated IMU and what it does to the accelerometer and gyroscope.
//!
//! **Profile** (`[sim.temperature]`, shared by the rig): the ambient temperature at time `t`
//! (s since power-on) is the chamber `schedule` (piecewise linear through `[t_s, deg C]`
//! points, constant before the first and after the last) when one is given, else
//! `ambient_c + drift_c_per_h * t / 3600`; each IMU adds its self-heating
//! `self_heating_c * (1 - exp(-t / self_heating_tau_s))`. Without an ambient or a schedule
//! the ambient is the IMU's own power-on temperature drawn per seed (24..27 deg C), as
//! before this model existed.
//!
//! **Commanded chamber** (a plan's temperature steps, [`TemperatureProfile::command`]): from
//! the first command on, the chamber air ramps from where the ambient was toward each new
//! set point at `chamber_ramp_c_per_min` and holds it; the IMU on its fixture follows the
//! air as a first-order lag of `chamber_lag_s` (exact for the piecewise-linear air), plus
//! its self-heating. Before the first command the profile is as above, so a session that
//! commands nothing is unchanged.
//!
//! **Coefficients** (`[sim.imus.<id>.thermal]`): with `dT = T - reference_c`,
//! `S(T) = (I + diag(s1 dT + s2 dT^2)) * S0` and `b(T) = b0 + k1 dT + k2 dT^2`, per axis
//! (`k` in SI per deg C and per deg C^2, `s` dimensionless per deg C and per deg C^2). They
//! are drawn per seed uniform in +/- the configured magnitudes from their own random
//! stream. Off by default (`enabled = false`): the default sessions keep their
//! accelerometer and gyroscope behaviour.

use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The rig's temperature profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TemperatureProfile {
    /// Ambient at power-on, deg C (None = each IMU's drawn power-on temperature).
    pub ambient_c: Option<f64>,
    /// Ambient drift, deg C per hour.
    pub drift_c_per_h: f64,
    /// Chamber schedule `[t_s, deg C]` (times increasing); replaces `ambient_c` and drift.
    pub schedule: Vec<[f64; 2]>,
    /// Self-heating of each IMU above ambient at equilibrium, deg C.
    pub self_heating_c: f64,
    /// Self-heating time constant, s.
    pub self_heating_tau_s: f64,
    /// Ramp rate of the commanded chamber air, deg C per minute (default 1).
    pub chamber_ramp_c_per_min: f64,
    /// Thermal time constant of an IMU on its fixture behind the commanded air, s
    /// (default 120).
    pub chamber_lag_s: f64,
    /// Set points commanded so far, `[t_s, deg C]` (times increasing): the recorder's
    /// chamber steps, not part of the rig file.
    #[serde(skip)]
    pub commands: Vec<[f64; 2]>,
}

impl Default for TemperatureProfile {
    fn default() -> Self {
        Self {
            ambient_c: None,
            drift_c_per_h: 0.0,
            schedule: Vec::new(),
            self_heating_c: 0.0,
            self_heating_tau_s: 0.0,
            chamber_ramp_c_per_min: 1.0,
            chamber_lag_s: 120.0,
            commands: Vec::new(),
        }
    }
}

impl TemperatureProfile {
    /// Temperature of an IMU whose own power-on ambient is `own_c`, at `t_s`, deg C.
    pub fn at(&self, own_c: f64, t_s: f64) -> f64 {
        let ambient = match self.commands.first() {
            Some(&[t0, _]) if t_s > t0 => self.commanded_at(own_c, t_s),
            _ => self.ambient_at(own_c, t_s),
        };
        let heat = if self.self_heating_tau_s > 0.0 {
            self.self_heating_c * (1.0 - (-t_s / self.self_heating_tau_s).exp())
        } else {
            self.self_heating_c
        };
        ambient + heat
    }

    /// Ambient without chamber commands, deg C.
    fn ambient_at(&self, own_c: f64, t_s: f64) -> f64 {
        if self.schedule.is_empty() {
            self.ambient_c.unwrap_or(own_c) + self.drift_c_per_h * t_s / 3600.0
        } else {
            schedule_at(&self.schedule, t_s)
        }
    }

    /// Command the chamber to `set_c` at `t_s` (not before the last command).
    pub fn command(&mut self, t_s: f64, set_c: f64) {
        let t = self.commands.last().map_or(t_s, |&[last, _]| t_s.max(last));
        self.commands.push([t, set_c]);
    }

    /// The chamber air's breakpoints from the first command up to `t_s`: piecewise linear.
    fn air_points(&self, own_c: f64, t_s: f64) -> Vec<[f64; 2]> {
        let rate = self.chamber_ramp_c_per_min / 60.0;
        let t0 = self.commands[0][0];
        let mut pts = vec![[t0, self.ambient_at(own_c, t0)]];
        for (i, &[tc, set]) in self.commands.iter().enumerate() {
            if tc >= t_s {
                break;
            }
            let end = self.commands.get(i + 1).map_or(t_s, |c| c[0].min(t_s));
            let [_, from] = *pts.last().unwrap_or(&[tc, set]);
            pts.push([tc, from]);
            let reach = tc + (set - from).abs() / rate;
            if reach < end {
                pts.push([reach, set]);
                pts.push([end, set]);
            } else {
                pts.push([end, from + (set - from).signum() * rate * (end - tc)]);
            }
        }
        pts
    }

    /// The IMU's ambient under chamber commands: the air through the fixture's first-order
    /// lag, integrated exactly segment by segment (equilibrium at the first command).
    fn commanded_at(&self, own_c: f64, t_s: f64) -> f64 {
        let pts = self.air_points(own_c, t_s);
        let tau = self.chamber_lag_s;
        let mut y = pts[0][1];
        for w in pts.windows(2) {
            let ([ta, xa], [tb, xb]) = (w[0], w[1]);
            let dt = tb - ta;
            if dt <= 0.0 {
                continue;
            }
            if tau <= 0.0 {
                y = xb;
                continue;
            }
            // y' = (x - y) / tau with x = xa + r (t - ta): y follows x - r tau, and the
            // difference decays with tau
            let r = (xb - xa) / dt;
            let e = (-dt / tau).exp();
            y = xb - r * tau + (y - xa + r * tau) * e;
        }
        y
    }

    /// `Err(message)` naming the field when a value is unusable.
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.schedule.windows(2).any(|w| w[1][0] <= w[0][0]) {
            return Err("temperature.schedule: times must increase".into());
        }
        let finite = self
            .schedule
            .iter()
            .flatten()
            .chain([
                &self.drift_c_per_h,
                &self.self_heating_c,
                &self.self_heating_tau_s,
                &self.chamber_ramp_c_per_min,
                &self.chamber_lag_s,
            ])
            .all(|v| v.is_finite());
        if !finite || self.self_heating_tau_s < 0.0 || self.chamber_lag_s < 0.0 {
            return Err(
                "temperature: expected finite values, self_heating_tau_s >= 0 and chamber_lag_s >= 0"
                    .into(),
            );
        }
        if self.chamber_ramp_c_per_min <= 0.0 {
            return Err("temperature.chamber_ramp_c_per_min: expected > 0".into());
        }
        Ok(())
    }
}

fn schedule_at(s: &[[f64; 2]], t: f64) -> f64 {
    let first = s[0];
    if t <= first[0] {
        return first[1];
    }
    for w in s.windows(2) {
        let ([t0, c0], [t1, c1]) = (w[0], w[1]);
        if t <= t1 {
            return c0 + (c1 - c0) * (t - t0) / (t1 - t0);
        }
    }
    s[s.len() - 1][1]
}

/// Magnitudes of the thermal coefficients drawn per seed (`[sim.imus.<id>.thermal]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ThermalConfig {
    /// Apply the coefficients (default false).
    pub enabled: bool,
    /// Temperature at which `S0` and `b0` hold, deg C.
    pub reference_c: f64,
    /// Largest accelerometer bias coefficient, m/s^2 per deg C.
    pub accel_bias_per_c: f64,
    /// Largest quadratic accelerometer bias coefficient, m/s^2 per deg C^2.
    pub accel_bias_per_c2: f64,
    /// Largest gyroscope bias coefficient, rad/s per deg C.
    pub gyro_bias_per_c: f64,
    /// Largest quadratic gyroscope bias coefficient, rad/s per deg C^2.
    pub gyro_bias_per_c2: f64,
    /// Largest relative scale coefficient (both instruments), per deg C.
    pub scale_per_c: f64,
    /// Largest quadratic relative scale coefficient, per deg C^2.
    pub scale_per_c2: f64,
}

impl Default for ThermalConfig {
    fn default() -> Self {
        // typical MEMS magnitudes: 0.5 mg/C, 0.02 deg/s/C, 200 ppm/C
        Self {
            enabled: false,
            reference_c: 25.0,
            accel_bias_per_c: 0.5e-3 * 9.806_65,
            accel_bias_per_c2: 0.01e-3 * 9.806_65,
            gyro_bias_per_c: 0.02f64.to_radians(),
            gyro_bias_per_c2: 0.0004f64.to_radians(),
            scale_per_c: 200e-6,
            scale_per_c2: 4e-6,
        }
    }
}

/// Thermal coefficients of one instrument.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InstrumentThermal {
    /// Linear bias coefficient per axis, SI per deg C.
    pub bias_c1: [f64; 3],
    /// Quadratic bias coefficient per axis, SI per deg C^2.
    pub bias_c2: [f64; 3],
    /// Linear relative scale coefficient per axis, per deg C.
    pub scale_c1: [f64; 3],
    /// Quadratic relative scale coefficient per axis, per deg C^2.
    pub scale_c2: [f64; 3],
}

impl InstrumentThermal {
    fn draw(r: &mut ChaCha8Rng, k1: f64, k2: f64, s1: f64, s2: f64) -> Self {
        let mut d = |m: f64| [0; 3].map(|_| r.random_range(-1.0..1.0) * m);
        Self {
            bias_c1: d(k1),
            bias_c2: d(k2),
            scale_c1: d(s1),
            scale_c2: d(s2),
        }
    }

    /// `(S(T), b(T))` from `(S0, b0)` at `dT = T - reference`.
    pub fn apply(
        &self,
        s0: &Matrix3<f64>,
        b0: &Vector3<f64>,
        dt: f64,
    ) -> (Matrix3<f64>, Vector3<f64>) {
        let scale =
            Vector3::from_fn(|i, _| 1.0 + self.scale_c1[i] * dt + self.scale_c2[i] * dt * dt);
        let b = Vector3::from_fn(|i, _| b0[i] + self.bias_c1[i] * dt + self.bias_c2[i] * dt * dt);
        (Matrix3::from_diagonal(&scale) * s0, b)
    }
}

/// Truth of one IMU's thermal behaviour (in `imurig.truth`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThermalTruth {
    /// Temperature at which the ranges' `S` and `b` hold, deg C.
    pub reference_c: f64,
    /// The IMU's own power-on ambient (used when the profile gives none), deg C.
    pub power_on_c: f64,
    /// Accelerometer coefficients (SI m/s^2).
    pub accel: InstrumentThermal,
    /// Gyroscope coefficients (SI rad/s).
    pub gyro: InstrumentThermal,
}

/// Draws the coefficients of one IMU; `None` when disabled.
pub fn draw_thermal(
    cfg: &ThermalConfig,
    power_on_c: f64,
    r: &mut ChaCha8Rng,
) -> Option<ThermalTruth> {
    cfg.enabled.then(|| ThermalTruth {
        reference_c: cfg.reference_c,
        power_on_c,
        accel: InstrumentThermal::draw(
            r,
            cfg.accel_bias_per_c,
            cfg.accel_bias_per_c2,
            cfg.scale_per_c,
            cfg.scale_per_c2,
        ),
        gyro: InstrumentThermal::draw(
            r,
            cfg.gyro_bias_per_c,
            cfg.gyro_bias_per_c2,
            cfg.scale_per_c,
            cfg.scale_per_c2,
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    // exact: the schedule's own points and constants come back unchanged
    #[allow(clippy::float_cmp)]
    #[test]
    fn profile_follows_schedule_drift_and_self_heating() {
        let p = TemperatureProfile {
            schedule: vec![[0.0, 10.0], [100.0, 30.0], [200.0, 30.0]],
            ..TemperatureProfile::default()
        };
        assert_eq!(p.at(25.0, -1.0), 10.0);
        assert!((p.at(25.0, 50.0) - 20.0).abs() < 1e-12);
        assert_eq!(p.at(25.0, 1e6), 30.0);
        let d = TemperatureProfile {
            drift_c_per_h: 2.0,
            self_heating_c: 4.0,
            self_heating_tau_s: 600.0,
            ..TemperatureProfile::default()
        };
        assert_eq!(d.at(25.0, 0.0), 25.0);
        assert!((d.at(25.0, 3600.0) - (27.0 + 4.0 * (1.0 - (-6f64).exp()))).abs() < 1e-12);
        assert!(TemperatureProfile::default().check().is_ok());
        let bad = TemperatureProfile {
            schedule: vec![[10.0, 1.0], [5.0, 2.0]],
            ..TemperatureProfile::default()
        };
        assert!(bad.check().is_err());
    }

    #[test]
    fn commanded_chamber_ramps_lags_and_settles() {
        let mut p = TemperatureProfile {
            ambient_c: Some(20.0),
            chamber_ramp_c_per_min: 2.0,
            chamber_lag_s: 60.0,
            ..TemperatureProfile::default()
        };
        assert!((p.at(25.0, 500.0) - 20.0).abs() < 1e-12);
        p.command(100.0, 40.0);
        // before the command: unchanged
        assert!((p.at(25.0, 50.0) - 20.0).abs() < 1e-12);
        // the air reaches 40 after 600 s; the IMU lags a ramp of 1/30 deg C/s by r tau = 2
        let mid = p.at(25.0, 400.0);
        let air = 20.0 + 300.0 / 30.0;
        assert!((mid - (air - 2.0 * (1.0 - (-300f64 / 60.0).exp()))).abs() < 1e-9);
        // long after: at the set point
        assert!((p.at(25.0, 5000.0) - 40.0).abs() < 1e-9);
        // a second command ramps down from where the air is
        p.command(5000.0, 30.0);
        assert!((p.at(25.0, 20_000.0) - 30.0).abs() < 1e-9);
        assert!(p.at(25.0, 5100.0) < 40.0 && p.at(25.0, 5100.0) > 30.0);
        // no lag: the IMU follows the air
        let mut q = TemperatureProfile {
            ambient_c: Some(20.0),
            chamber_lag_s: 0.0,
            ..TemperatureProfile::default()
        };
        q.command(0.0, 25.0);
        assert!((q.at(25.0, 120.0) - 22.0).abs() < 1e-9);
        let bad = TemperatureProfile {
            chamber_ramp_c_per_min: 0.0,
            ..TemperatureProfile::default()
        };
        assert!(bad.check().is_err());
    }

    #[test]
    fn coefficients_scale_rows_and_shift_the_bias() {
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let off = draw_thermal(&ThermalConfig::default(), 25.0, &mut r);
        assert!(off.is_none());
        let cfg = ThermalConfig {
            enabled: true,
            ..ThermalConfig::default()
        };
        let t = draw_thermal(&cfg, 25.0, &mut r).unwrap();
        let s0 = Matrix3::new(1.0, 0.01, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let (s, b) = t.accel.apply(&s0, &Vector3::zeros(), 10.0);
        let k = 1.0 + t.accel.scale_c1[0] * 10.0 + t.accel.scale_c2[0] * 100.0;
        assert!((s[(0, 1)] - 0.01 * k).abs() < 1e-15);
        assert!((b[2] - (t.accel.bias_c1[2] * 10.0 + t.accel.bias_c2[2] * 100.0)).abs() < 1e-15);
    }
}
