//! Error model of one simulated IMU: true `S` and `b` per full-scale range drawn from the
//! seed, white noise, bias instability (Gauss-Markov) and random walk, ADC quantisation and
//! saturation, device clock drift and timestamp jitter, dropped samples, magnetometer
//! ([`super::magnetometer`]), temperature and its effect on `S` and `b` ([`super::thermal`]).
//! `raw_SI = S(T) * true_SI + b(T) + noise`; `counts = round(raw_SI * counts_per_si)`,
//! clipped (`S(T) = S`, `b(T) = b` unless the thermal model is enabled).

use imurig_schemas::units::DEG_TO_RAD;
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::gimbal::rotation_from_rpy_deg;
use super::magnetometer::{MagErrorConfig, MagModel};
use super::presets::ImuSpec;
use super::rig_config::SimImuConfig;
use super::thermal::{TemperatureProfile, ThermalTruth};
use super::truth::{ImuTruth, RangeNoiseTruth, RangeTruth};
use imurig_protocol::irf1::{
    FLAG_ACCEL_SAT, FLAG_GYRO_SAT, FLAG_MAG, ImuFrame, STANDARD_GRAVITY_MPS2, lsb_per_unit,
};

/// Correlation time of the bias-instability process, s.
const BIAS_TAU_S: f64 = 100.0;

/// Mixed into the noise stream's first value to seed the bias instability's starting draw.
const GM_START_STREAM: u64 = 0x6a09_e667_f3bc_c908;

/// Truth of one instrument at one range.
#[derive(Debug, Clone)]
pub struct RangeParams {
    /// Full scale (g or deg/s).
    pub range: u16,
    /// Scale and misalignment.
    pub s: Matrix3<f64>,
    /// Bias, SI.
    pub b: Vector3<f64>,
    /// Counts per SI unit.
    pub counts_per_si: f64,
}

/// One IMU's physics.
#[derive(Debug, Clone)]
pub struct ImuModel {
    /// Sensor id.
    pub id: String,
    /// Model characteristics.
    pub spec: ImuSpec,
    /// Serial number.
    pub serial: String,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// True `sensor_from_fork` (fixture = fork).
    pub sensor_from_fork: Rotation3<f64>,
    nominal_sensor_from_fork: Rotation3<f64>,
    /// Lever arm in the fork frame, m.
    pub lever_fork_m: Vector3<f64>,
    /// Accelerometer truth per range.
    pub accel: Vec<RangeParams>,
    /// Gyroscope truth per range.
    pub gyro: Vec<RangeParams>,
    /// Current accelerometer range index.
    pub accel_idx: usize,
    /// Current gyroscope range index.
    pub gyro_idx: usize,
    /// Device clock drift, ppm.
    pub drift_ppm: f64,
    period_true_ns: f64,
    period_dev_ns: f64,
    k: u64,
    seq: u32,
    bias_gm: [Vector3<f64>; 2],
    bias_rw: [Vector3<f64>; 2],
    sigma: [f64; 2],
    gm_phi: f64,
    dt_s: f64,
    bias_every: u64,
    drop_rate: f64,
    bias_drift: bool,
    /// Forced saturation (fault).
    pub force_saturation: bool,
    rng: ChaCha8Rng,
    /// Magnetometer physics (used when the preset has one).
    pub mag: MagModel,
    /// Thermal coefficients (None = temperature has no effect).
    pub thermal: Option<ThermalTruth>,
    profile: TemperatureProfile,
    power_on_c: f64,
}

fn draw_s(rng: &mut ChaCha8Rng, off: f64) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| {
        if r == c {
            rng.random_range(0.97..1.08)
        } else {
            rng.random_range(-off..off)
        }
    })
}

fn perturb(rng: &mut ChaCha8Rng, base: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| {
        base[(r, c)]
            + if r == c {
                rng.random_range(-0.004..0.004)
            } else {
                rng.random_range(-0.002..0.002)
            }
    })
}

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::new(
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    )
}

/// Uniform in [-1, 1) on each axis.
fn uniform3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
}

/// Per full scale `ranges` (g or deg/s, `si_per_unit` SI each): `base` perturbed, bias `b`
/// times a factor in [0.8, 1.2), and the ADC counts per SI unit.
fn range_params(
    rng: &mut ChaCha8Rng,
    ranges: &[u16],
    base: &Matrix3<f64>,
    b: &Vector3<f64>,
    adc_bits: u8,
    si_per_unit: f64,
) -> Vec<RangeParams> {
    ranges
        .iter()
        .map(|&range| RangeParams {
            range,
            s: perturb(rng, base),
            b: b * rng.random_range(0.8..1.2),
            counts_per_si: lsb_per_unit(adc_bits, f64::from(range)) / si_per_unit,
        })
        .collect()
}

fn quantize(raw_si: &Vector3<f64>, counts_per_si: f64, bits: u8) -> ([i16; 3], bool) {
    let hi = f64::from((1u32 << (u32::from(bits.clamp(2, 16)) - 1)) - 1);
    let lo = -hi - 1.0;
    let mut sat = false;
    let c = [0, 1, 2].map(|i| {
        let v = (raw_si[i] * counts_per_si).round();
        if v > hi || v < lo {
            sat = true;
        }
        v.clamp(lo, hi) as i16
    });
    (c, sat)
}

/// The bias instability's value at the first sample (accelerometer, gyroscope) of a sensor
/// that has been on for a while: already stationary about the truth's `b`, a draw of its own
/// (seeded from the noise stream's first value, which the stream still yields: the noise
/// stays what it was); zero without bias drift. The random walk starts at the first sample.
fn stationary_start(spec: &ImuSpec, noise_rng: &ChaCha8Rng, drift: bool) -> [Vector3<f64>; 2] {
    if !drift {
        return [Vector3::zeros(); 2];
    }
    let mut r0 = ChaCha8Rng::seed_from_u64(noise_rng.clone().random::<u64>() ^ GM_START_STREAM);
    [
        normal3(&mut r0) * spec.accel_bias_instability,
        normal3(&mut r0) * spec.gyro_bias_instability,
    ]
}

fn to_rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]])
}

impl ImuModel {
    /// Build from configuration; truth drawn from `truth_rng`, noise from `noise_rng`.
    pub fn new(cfg: &SimImuConfig, truth_rng: &mut ChaCha8Rng, noise_rng: ChaCha8Rng) -> Self {
        let spec = cfg.spec();
        let rate_hz = cfg.sample_rate_hz.unwrap_or(spec.sample_rate_hz);
        let r = truth_rng;
        let base_a = draw_s(r, 0.03);
        let base_g = draw_s(r, 0.03);
        let ba = uniform3(r) * 0.025 * STANDARD_GRAVITY_MPS2;
        let bg = uniform3(r) * 0.25 * DEG_TO_RAD;
        let accel = range_params(
            r,
            &spec.accel_ranges_g,
            &base_a,
            &ba,
            spec.adc_bits,
            STANDARD_GRAVITY_MPS2,
        );
        let gyro = range_params(
            r,
            &spec.gyro_ranges_dps,
            &base_g,
            &bg,
            spec.adc_bits,
            DEG_TO_RAD,
        );
        let drift_ppm = cfg
            .clock_drift_ppm
            .unwrap_or_else(|| r.random_range(-1.0..=1.0) * spec.clock_drift_ppm_max);
        let nominal = cfg.mounting_matrix.map_or_else(
            || rotation_from_rpy_deg(cfg.mounting_rpy_deg),
            |m| Rotation3::from_matrix_unchecked(Matrix3::from_fn(|r, c| m[r][c])),
        );
        let e = cfg.mounting_error_deg;
        let err = if e > 0.0 {
            let n: Vector3<f64> = normal3(r) * e.to_radians();
            Rotation3::new(n)
        } else {
            Rotation3::identity()
        };
        let accel_idx = cfg
            .accel_range_g
            .and_then(|g| spec.accel_ranges_g.iter().position(|&x| x == g))
            .unwrap_or(0);
        let gyro_idx = cfg
            .gyro_range_dps
            .and_then(|g| spec.gyro_ranges_dps.iter().position(|&x| x == g))
            .unwrap_or(0);
        let temperature_centi_c = r.random_range(2400..2700);
        let period_dev_ns = 1e9 / rate_hz;
        let sigma = [
            spec.accel_noise_density * (rate_hz / 2.0).sqrt(),
            spec.gyro_noise_density * (rate_hz / 2.0).sqrt(),
        ];
        // the slow bias processes are updated at about 100 Hz (every `bias_every` samples)
        let bias_every = (rate_hz / 100.0).round().max(1.0) as u64;
        let dt_s = bias_every as f64 / rate_hz;
        let bias_gm = stationary_start(&spec, &noise_rng, cfg.bias_drift);
        Self {
            id: cfg.id.clone(),
            serial: cfg.serial.clone(),
            rate_hz,
            sensor_from_fork: err * nominal,
            nominal_sensor_from_fork: nominal,
            lever_fork_m: Vector3::from(cfg.lever_arm_m),
            accel,
            gyro,
            accel_idx,
            gyro_idx,
            drift_ppm,
            period_true_ns: period_dev_ns / (1.0 + drift_ppm * 1e-6),
            period_dev_ns,
            k: 1,
            seq: 0,
            bias_gm,
            bias_rw: [Vector3::zeros(); 2],
            sigma,
            gm_phi: (-dt_s / BIAS_TAU_S).exp(),
            dt_s,
            bias_every,
            drop_rate: cfg.drop_sample_rate,
            bias_drift: cfg.bias_drift,
            force_saturation: false,
            rng: noise_rng,
            mag: MagModel::new(
                &MagErrorConfig {
                    errors: false,
                    noise_ut: 0.0,
                    ..MagErrorConfig::default()
                },
                &mut ChaCha8Rng::seed_from_u64(0),
                ChaCha8Rng::seed_from_u64(0),
            ),
            thermal: None,
            profile: TemperatureProfile::default(),
            power_on_c: f64::from(temperature_centi_c) / 100.0,
            spec,
        }
    }

    /// The same IMU with its magnetometer, thermal coefficients and the rig's temperature
    /// profile (each drawn from its own random stream by the rig, so that the accelerometer
    /// and gyroscope truth and noise of a seed do not depend on them).
    #[must_use]
    pub fn with_environment(
        mut self,
        mag: MagModel,
        thermal: Option<ThermalTruth>,
        profile: TemperatureProfile,
    ) -> Self {
        self.mag = mag;
        self.thermal = thermal;
        self.profile = profile;
        self
    }

    /// The IMU's power-on ambient drawn per seed, deg C.
    pub fn power_on_c(&self) -> f64 {
        self.power_on_c
    }

    /// Command the rig's chamber to `set_c` at true time `t_s` (s since power-on).
    pub fn command_chamber(&mut self, t_s: f64, set_c: f64) {
        self.profile.command(t_s, set_c);
    }

    /// Temperature of the IMU at true time `t_s` (s since power-on), deg C.
    pub fn temperature_at(&self, t_s: f64) -> f64 {
        self.profile.at(self.power_on_c, t_s)
    }

    /// True time of the next sample, ns.
    pub fn next_sample_ns(&self) -> u64 {
        (self.k as f64 * self.period_true_ns).round() as u64
    }

    /// Current accelerometer truth.
    pub fn accel_params(&self) -> &RangeParams {
        &self.accel[self.accel_idx]
    }

    /// Current gyroscope truth.
    pub fn gyro_params(&self) -> &RangeParams {
        &self.gyro[self.gyro_idx]
    }

    /// Select the accelerometer range; false if the model lacks it.
    pub fn set_accel_range(&mut self, g: u16) -> bool {
        self.accel
            .iter()
            .position(|p| p.range == g)
            .map(|i| self.accel_idx = i)
            .is_some()
    }

    /// Select the gyroscope range; false if the model lacks it.
    pub fn set_gyro_range(&mut self, dps: u16) -> bool {
        self.gyro
            .iter()
            .position(|p| p.range == dps)
            .map(|i| self.gyro_idx = i)
            .is_some()
    }

    /// Noiseless raw SI readings for true specific force `f` and rate `w` (sensor frame).
    pub fn expected_raw_si(
        &self,
        f: &Vector3<f64>,
        w: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let a = self.accel_params();
        let g = self.gyro_params();
        (a.s * f + a.b, g.s * w + g.b)
    }

    /// Noiseless raw SI readings at temperature `t_c` (deg C): [`Self::expected_raw_si`]
    /// with the thermal coefficients applied when there are any.
    pub fn raw_si_at(
        &self,
        f: &Vector3<f64>,
        w: &Vector3<f64>,
        t_c: f64,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let Some(th) = &self.thermal else {
            return self.expected_raw_si(f, w);
        };
        let dt = t_c - th.reference_c;
        let (a, g) = (self.accel_params(), self.gyro_params());
        let (sa, ba) = th.accel.apply(&a.s, &a.b, dt);
        let (sg, bg) = th.gyro.apply(&g.s, &g.b, dt);
        (sa * f + ba, sg * w + bg)
    }

    /// Per-sample white-noise sigma (accel m/s^2, gyro rad/s).
    pub fn sample_sigma(&self) -> [f64; 2] {
        self.sigma
    }

    /// Skip the sample at `next_sample_ns` without computing it (stream off).
    pub fn skip_sample(&mut self) {
        self.k += 1;
    }

    /// Produce the sample due at `next_sample_ns`, given the true specific force and angular
    /// rate in the sensor frame and the magnetic field (sensor frame, T). `None` if dropped.
    pub fn sample(
        &mut self,
        f: &Vector3<f64>,
        w: &Vector3<f64>,
        mag_t: &Vector3<f64>,
    ) -> Option<ImuFrame> {
        let k = self.k;
        self.k += 1;
        self.seq = self.seq.wrapping_add(1);
        if self.drop_rate > 0.0 && self.rng.random::<f64>() < self.drop_rate {
            return None;
        }
        if self.bias_drift && k.is_multiple_of(self.bias_every) {
            let q = (1.0 - self.gm_phi * self.gm_phi).sqrt();
            let bi = [
                self.spec.accel_bias_instability,
                self.spec.gyro_bias_instability,
            ];
            let rw = [self.spec.accel_random_walk, self.spec.gyro_random_walk];
            for i in 0..2 {
                let n1 = normal3(&mut self.rng);
                let n2 = normal3(&mut self.rng);
                self.bias_gm[i] = self.bias_gm[i] * self.gm_phi + n1 * (bi[i] * q);
                self.bias_rw[i] += n2 * (rw[i] * self.dt_s.sqrt());
            }
        }
        let t_c = self.temperature_at(k as f64 * self.period_true_ns * 1e-9);
        let (ea, eg) = self.raw_si_at(f, w, t_c);
        let na = normal3(&mut self.rng) * self.sigma[0];
        let ng = normal3(&mut self.rng) * self.sigma[1];
        let mut ra = ea + na + self.bias_gm[0] + self.bias_rw[0];
        let mut rg = eg + ng + self.bias_gm[1] + self.bias_rw[1];
        let (a_range, a_cps) = (self.accel_params().range, self.accel_params().counts_per_si);
        let (g_range, g_cps) = (self.gyro_params().range, self.gyro_params().counts_per_si);
        if self.force_saturation {
            ra = Vector3::repeat(2.0 * f64::from(a_range) * STANDARD_GRAVITY_MPS2);
            rg = Vector3::repeat(2.0 * f64::from(g_range) * DEG_TO_RAD);
        }
        let bits = self.spec.adc_bits;
        let (accel, sat_a) = quantize(&ra, a_cps, bits);
        let (gyro, sat_g) = quantize(&rg, g_cps, bits);
        let mag = if self.spec.has_mag {
            let raw_mag = self.mag.sample(mag_t);
            quantize(
                &raw_mag,
                1.0 / self.spec.mag_tesla_per_count,
                self.spec.mag_bits,
            )
            .0
        } else {
            [0; 3]
        };
        let jitter: f64 = self.rng.sample(StandardNormal);
        let dev_ns = k as f64 * self.period_dev_ns + jitter * self.spec.timestamp_jitter_us * 1e3;
        let flags = if self.spec.has_mag { FLAG_MAG } else { 0 }
            | if sat_a { FLAG_ACCEL_SAT } else { 0 }
            | if sat_g { FLAG_GYRO_SAT } else { 0 };
        Some(ImuFrame {
            device_time_us: (dev_ns.max(0.0) / 1e3).round() as u64,
            seq: self.seq.wrapping_sub(1),
            accel,
            gyro,
            mag,
            accel_range_g: a_range,
            gyro_range_dps: g_range,
            temperature_centi_c: (t_c * 100.0).round().clamp(-32768.0, 32767.0) as i16,
            adc_bits: bits,
            flags,
        })
    }

    /// The noise this model simulates at one range, in IEEE 952 terms ([`RangeNoiseTruth`]
    /// states the conversions). `nd` is the preset's one-sided white density, `bi` the
    /// Gauss-Markov sigma and `rw` the bias random walk.
    fn noise_truth(&self, p: &RangeParams, nd: f64, bi: f64, rw: f64) -> RangeNoiseTruth {
        use imurig_core::noise::gauss_markov::bias_instability_of_gauss_markov;
        use imurig_core::noise::json::{AxisNoise, ParamJson, TWO_SIDED};
        let exact = |value: f64| Some(ParamJson { value, std: 0.0 });
        let sigma = nd * (self.rate_hz / 2.0).sqrt();
        let lsb = 1.0 / p.counts_per_si;
        let q2 = if sigma >= 0.5 * lsb {
            lsb * lsb / 12.0
        } else {
            0.0
        };
        let axis = AxisNoise {
            n: exact(((sigma * sigma + q2) / self.rate_hz).sqrt()),
            b: if self.bias_drift {
                exact(bias_instability_of_gauss_markov(bi))
            } else {
                None
            },
            k: if self.bias_drift { exact(rw) } else { None },
            k_upper: None,
            r: None,
            q: None,
            tau_c_s: self.bias_drift.then_some(BIAS_TAU_S),
        };
        RangeNoiseTruth {
            density_convention: TWO_SIDED.to_owned(),
            sample_rate_hz: self.rate_hz,
            quantization_lsb: lsb,
            white_sigma: sigma,
            axes: ["x", "y", "z"]
                .into_iter()
                .map(|a| (a.to_owned(), axis))
                .collect(),
        }
    }

    /// Ground truth of this IMU.
    pub fn truth(&self) -> ImuTruth {
        let range = |p: &RangeParams, unit: &str, nd: f64, bi: f64, rw: f64| RangeTruth {
            range: p.range,
            label: format!("{}{unit}", p.range),
            s: to_rows(&p.s),
            b: [p.b.x, p.b.y, p.b.z],
            counts_per_si: p.counts_per_si,
            noise_density: nd,
            bias_instability: if self.bias_drift { bi } else { 0.0 },
            random_walk: if self.bias_drift { rw } else { 0.0 },
            noise: Some(self.noise_truth(p, nd, bi, rw)),
        };
        let sp = &self.spec;
        ImuTruth {
            id: self.id.clone(),
            model: sp.model.clone(),
            serial: self.serial.clone(),
            sample_rate_hz: self.rate_hz,
            adc_bits: sp.adc_bits,
            clock_drift_ppm: self.drift_ppm,
            sensor_from_fixture: to_rows(self.sensor_from_fork.matrix()),
            nominal_sensor_from_fixture: to_rows(self.nominal_sensor_from_fork.matrix()),
            lever_arm_m: [
                self.lever_fork_m.x,
                self.lever_fork_m.y,
                self.lever_fork_m.z,
            ],
            accel: self
                .accel
                .iter()
                .map(|p| {
                    range(
                        p,
                        "g",
                        sp.accel_noise_density,
                        sp.accel_bias_instability,
                        sp.accel_random_walk,
                    )
                })
                .collect(),
            gyro: self
                .gyro
                .iter()
                .map(|p| {
                    range(
                        p,
                        "dps",
                        sp.gyro_noise_density,
                        sp.gyro_bias_instability,
                        sp.gyro_random_walk,
                    )
                })
                .collect(),
            magnetometer: sp
                .has_mag
                .then(|| self.mag.truth(sp.mag_tesla_per_count, sp.mag_bits)),
            thermal: self.thermal,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::ImuPreset;
    use rand::SeedableRng;

    #[test]
    fn noise_truth_is_two_sided_and_states_the_gauss_markov_b() {
        let cfg = SimImuConfig {
            sample_rate_hz: Some(1000.0),
            ..SimImuConfig::default()
        };
        let mut r = ChaCha8Rng::seed_from_u64(1);
        let m = ImuModel::new(&cfg, &mut r, ChaCha8Rng::seed_from_u64(2));
        let t = m.truth();
        let sp = ImuPreset::Exls3.spec();
        let g = &t.gyro[0];
        let nt = g.noise.as_ref().map(|n| n.axes["y"]);
        let ax = nt.unwrap_or_default();
        // per-sample sigma = nd sqrt(f/2); N = sigma / sqrt(f) = nd / sqrt(2) (+ LSB^2/12)
        let n = ax.n.map_or(0.0, |p| p.value);
        assert!(
            (n / (sp.gyro_noise_density / 2f64.sqrt()) - 1.0).abs() < 1e-3,
            "{n}"
        );
        assert!((m.sample_sigma()[1] / 1000f64.sqrt() / n - 1.0).abs() < 1e-3);
        let b = ax.b.map_or(0.0, |p| p.value);
        assert!(
            (b / (0.9298 * sp.gyro_bias_instability) - 1.0).abs() < 1e-3,
            "{b}"
        );
        assert_eq!(ax.k.map(|p| p.value), Some(sp.gyro_random_walk));
        assert!(ax.q.is_none() && ax.r.is_none());
        assert_eq!(ax.tau_c_s, Some(BIAS_TAU_S));
    }

    /// The bias instability starts stationary: over many noise seeds its value at the first
    /// sample spreads with the stated 1-sigma on every axis, and a model without bias drift
    /// starts at 0.
    #[test]
    fn the_bias_instability_starts_from_its_stationary_spread() {
        let cfg = SimImuConfig::default();
        let sp = cfg.spec();
        let n = 2000u64;
        let mut sum_sq = [0.0f64; 2];
        for seed in 0..n {
            let mut r = ChaCha8Rng::seed_from_u64(1);
            let m = ImuModel::new(&cfg, &mut r, ChaCha8Rng::seed_from_u64(seed));
            for (i, acc) in sum_sq.iter_mut().enumerate() {
                *acc += m.bias_gm[i].norm_squared();
            }
        }
        let want = [sp.accel_bias_instability, sp.gyro_bias_instability];
        for i in 0..2 {
            let std = (sum_sq[i] / (3 * n) as f64).sqrt();
            assert!(
                (std / want[i] - 1.0).abs() < 0.05,
                "{i}: {std} vs {}",
                want[i]
            );
        }
        let still = SimImuConfig {
            bias_drift: false,
            ..SimImuConfig::default()
        };
        let m = ImuModel::new(
            &still,
            &mut ChaCha8Rng::seed_from_u64(1),
            ChaCha8Rng::seed_from_u64(3),
        );
        assert_eq!(m.bias_gm, [Vector3::zeros(); 2]);
    }
}
