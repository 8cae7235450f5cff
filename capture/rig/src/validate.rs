//! Checks of a parsed rig file, and resolution of IMU presets; each failed check is a
//! [`Problem`] (an IMU's an [`ImuProblem`]).

use std::collections::BTreeSet;

use super::check::{ImuProblem, Problem};
use super::devices::{INCLINOMETER_PARSERS, ImuConfig, ImuProtocol, ImuSpec, preset};
use super::mounting::{check_rotation, parse_axis_map, signed_axis};
use super::{AxisConfig, PortSpec, RigConfig};
use imurig_protocol::text::{AccelUnit, GyroUnit, MagUnit, TextFormat, TimeUnit};

type Check = Result<(), Problem>;

fn is_pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn finite_pos(field: String, v: f64) -> Check {
    if is_pos(v) {
        Ok(())
    } else {
        Err(Problem::NotPositive { field, got: v })
    }
}

fn imu_pos(field: &'static str, v: f64) -> Result<(), ImuProblem> {
    if is_pos(v) {
        Ok(())
    } else {
        Err(ImuProblem::NotPositive { field, got: v })
    }
}

pub(super) fn validate(cfg: &mut RigConfig) -> Check {
    if cfg.name.trim().is_empty() {
        return Err(Problem::EmptyName);
    }
    let g = cfg.site.gravity_mps2;
    if !(9.7..=9.9).contains(&g) {
        return Err(Problem::Gravity { got: g });
    }
    let lat = cfg.site.latitude_deg;
    if !(-90.0..=90.0).contains(&lat) {
        return Err(Problem::Latitude { got: lat });
    }
    for (name, line) in &cfg.lines {
        if line.baud == 0 {
            return Err(Problem::LineZero {
                line: name.clone(),
                field: "baud",
            });
        }
        if line.timeout_ms == 0 {
            return Err(Problem::LineZero {
                line: name.clone(),
                field: "timeout_ms",
            });
        }
    }
    validate_chain(cfg)?;
    let mut nodes = BTreeSet::new();
    for (name, axis) in [("x", &cfg.axes.x), ("y", &cfg.axes.y), ("z", &cfg.axes.z)] {
        validate_axis(cfg, name, axis)?;
        if !nodes.insert((axis.line.clone(), axis.node)) {
            return Err(Problem::NodeTwice {
                axis: name,
                node: axis.node,
                line: axis.line.clone(),
            });
        }
    }
    validate_motion(cfg)?;
    if let Some(c) = &cfg.chamber {
        c.check()?;
    }
    validate_inclinometers(cfg)?;
    let mut specs = Vec::new();
    for (i, imu) in cfg.imus.iter().enumerate() {
        // The id becomes a topic and file names: checked first, and named once.
        imurig_schemas::topics::check_name(&imu.id)
            .map_err(|source| Problem::ImuId { index: i, source })?;
        let spec = resolve_imu(imu).map_err(|problem| Problem::Imu {
            index: i,
            id: imu.id.clone(),
            problem,
        })?;
        if specs.iter().any(|s: &ImuSpec| s.id == spec.id) {
            return Err(Problem::ImuTwice {
                index: i,
                id: spec.id,
            });
        }
        specs.push(spec);
    }
    cfg.imu_specs = specs;
    validate_devices(cfg)
}

fn validate_chain(cfg: &RigConfig) -> Check {
    let mut sorted = cfg.chain.order.clone();
    sorted.sort();
    if sorted != ["x", "y", "z"] {
        return Err(Problem::ChainOrder {
            got: cfg.chain.order.clone(),
        });
    }
    Ok(())
}

fn validate_axis(cfg: &RigConfig, name: &'static str, a: &AxisConfig) -> Check {
    let f = |field: &str| format!("axes.{name}.{field}");
    if !cfg.lines.contains_key(&a.line) {
        return Err(Problem::UnknownLine {
            axis: name,
            line: a.line.clone(),
            have: cfg.lines.keys().cloned().collect(),
        });
    }
    finite_pos(f("counts_per_rev"), a.counts_per_rev)?;
    finite_pos(f("gear_ratio"), a.gear_ratio)?;
    if let Some(c) = a.counts_per_degree {
        finite_pos(f("counts_per_degree"), c)?;
    }
    if let Some(c) = a.counts_per_degree_std
        && !(c.is_finite() && c >= 0.0)
    {
        return Err(Problem::Negative {
            field: f("counts_per_degree_std"),
            got: c,
        });
    }
    if a.direction != 1 && a.direction != -1 {
        return Err(Problem::Direction {
            axis: name,
            got: a.direction,
        });
    }
    if !a.zero_offset_deg.is_finite() {
        return Err(Problem::ZeroOffset { axis: name });
    }
    for (field, v) in [("ac", a.ac), ("dec", a.dec), ("sp", a.sp)] {
        if !(1..=30_000).contains(&v) {
            return Err(Problem::DriveSetting {
                axis: name,
                field,
                got: v,
            });
        }
    }
    if name == "z" {
        if a.min_deg.is_some() || a.max_deg.is_some() {
            return Err(Problem::ZLimits);
        }
        if let Some(r) = a.max_rate_dps {
            finite_pos(f("max_rate_dps"), r)?;
            if r > a.sp_rate_dps() + 1e-9 {
                return Err(Problem::ZRate {
                    got: r,
                    sp: a.sp,
                    allowed: a.sp_rate_dps(),
                });
            }
        }
    } else if let Some((lo, hi)) = cfg.limits_deg(name) {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Problem::LimitsOrder { axis: name, lo, hi });
        }
        if !(lo..=hi).contains(&0.0) {
            return Err(Problem::HomeOutside { axis: name, lo, hi });
        }
    }
    Ok(())
}

fn validate_motion(cfg: &RigConfig) -> Check {
    let m = &cfg.motion;
    finite_pos("motion.tolerance_deg".into(), m.tolerance_deg)?;
    for (field, v) in [
        ("settle_s", m.settle_s),
        ("spin_settle_s", m.spin_settle_s),
        ("correction_allowance_s", m.correction_allowance_s),
        ("range_change_s", m.range_change_s),
        ("move_timeout_margin_s", m.move_timeout_margin_s),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Problem::MotionTime { field, got: v });
        }
    }
    Ok(())
}

fn validate_inclinometers(cfg: &RigConfig) -> Check {
    let mut loops = 0;
    for (name, inc) in &cfg.inclinometers {
        if inc.mounted_on != "base" && cfg.axes.get(&inc.mounted_on).is_none() {
            return Err(Problem::MountedOn {
                name: name.clone(),
                got: inc.mounted_on.clone(),
            });
        }
        let axis = |field: &'static str, text: &str| {
            signed_axis(text).map_err(|reason| Problem::InclinometerAxis {
                name: name.clone(),
                field,
                reason,
            })
        };
        let x = axis("x_axis", &inc.x_axis)?;
        let y = axis("y_axis", &inc.y_axis)?;
        let dot: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        if dot.abs() > 1e-9 {
            return Err(Problem::NotPerpendicular {
                name: name.clone(),
                y: inc.y_axis.clone(),
                x: inc.x_axis.clone(),
            });
        }
        if !INCLINOMETER_PARSERS.contains(&inc.parser.as_str()) {
            return Err(Problem::Parser {
                name: name.clone(),
                got: inc.parser.clone(),
            });
        }
        if !(inc.range_deg > 0.0 && inc.range_deg <= 90.0) {
            return Err(Problem::InclinometerRange {
                name: name.clone(),
                got: inc.range_deg,
            });
        }
        if inc.closes_loop {
            loops += 1;
        }
    }
    if loops > 1 {
        return Err(Problem::TwoLoops);
    }
    Ok(())
}

fn validate_devices(cfg: &RigConfig) -> Check {
    let names = cfg.device_names();
    let mut seen = BTreeSet::new();
    for n in &names {
        // Device names become topics (`/serial/<device>`, `/rig/inclinometer/<name>`).
        imurig_schemas::topics::check_name(n).map_err(Problem::DeviceName)?;
        if !seen.insert(n.clone()) {
            return Err(Problem::DeviceTwice { name: n.clone() });
        }
    }
    let mut ports = BTreeSet::new();
    let all = cfg
        .lines
        .iter()
        .map(|(n, l)| (n.clone(), l.port.clone()))
        .chain(
            cfg.inclinometers
                .iter()
                .map(|(n, i)| (n.clone(), i.port.clone())),
        )
        .chain(cfg.imu_specs.iter().map(|i| (i.id.clone(), i.port.clone())));
    for (name, port) in all {
        if port != PortSpec::Sim && !ports.insert(port.to_string()) {
            return Err(Problem::PortTwice {
                device: name,
                port: port.to_string(),
            });
        }
    }
    Ok(())
}

fn ranges(
    field: &'static str,
    given: Option<&Vec<u16>>,
    preset: &[u16],
) -> Result<Vec<u16>, ImuProblem> {
    let mut v = given.cloned().unwrap_or_else(|| preset.to_vec());
    if v.is_empty() {
        return Err(ImuProblem::NoRanges { field });
    }
    if v.contains(&0) {
        return Err(ImuProblem::ZeroRange { field, got: v });
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

fn resolve_imu(c: &ImuConfig) -> Result<ImuSpec, ImuProblem> {
    if c.id.chars().any(|ch| ch.is_ascii_uppercase()) {
        return Err(ImuProblem::Capitals);
    }
    let p = preset(&c.model)
        .or_else(|| preset("generic"))
        .ok_or(ImuProblem::NoPreset)?;
    let protocol = c.protocol.unwrap_or(p.protocol);
    let accel_ranges_g = ranges(
        "accel_ranges_g",
        c.accel_ranges_g.as_ref(),
        p.accel_ranges_g,
    )?;
    let gyro_ranges_dps = ranges(
        "gyro_ranges_dps",
        c.gyro_ranges_dps.as_ref(),
        p.gyro_ranges_dps,
    )?;
    let accel_range_g = c.accel_range_g.unwrap_or(accel_ranges_g[0]);
    if !accel_ranges_g.contains(&accel_range_g) {
        return Err(ImuProblem::AccelRange {
            range: accel_range_g,
            ranges: accel_ranges_g,
        });
    }
    let gyro_range_dps = c.gyro_range_dps.unwrap_or(gyro_ranges_dps[0]);
    if !gyro_ranges_dps.contains(&gyro_range_dps) {
        return Err(ImuProblem::GyroRange {
            range: gyro_range_dps,
            ranges: gyro_ranges_dps,
        });
    }
    let adc_bits = c.adc_bits.unwrap_or(p.adc_bits);
    if !(8..=24).contains(&adc_bits) {
        return Err(ImuProblem::AdcBits { got: adc_bits });
    }
    let full = f64::from(1u32 << (adc_bits - 1));
    let accel_lsb_per_g = c.accel_lsb_per_g.unwrap_or(full / f64::from(accel_range_g));
    imu_pos("accel_lsb_per_g", accel_lsb_per_g)?;
    let gyro_lsb_per_dps = c
        .gyro_lsb_per_dps
        .unwrap_or(full / f64::from(gyro_range_dps));
    imu_pos("gyro_lsb_per_dps", gyro_lsb_per_dps)?;
    let sample_rate_hz = c.sample_rate_hz.unwrap_or(p.sample_rate_hz);
    imu_pos("sample_rate_hz", sample_rate_hz)?;
    let sensor_from_fixture = mounting(c)?;
    check_csv(protocol, c.csv.as_ref(), accel_range_g, gyro_range_dps)?;
    if let Some(r) = c.radius_m
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(ImuProblem::Radius { got: r });
    }
    Ok(ImuSpec {
        id: c.id.clone(),
        model: c.model.clone(),
        serial: c.serial.clone(),
        port: c.port.clone(),
        baud: c.baud.unwrap_or(p.baud),
        timeout_ms: c.timeout_ms,
        retries: c.retries,
        protocol,
        csv: c.csv.clone(),
        sample_rate_hz,
        accel_ranges_g,
        gyro_ranges_dps,
        accel_range_g,
        gyro_range_dps,
        adc_bits,
        accel_lsb_per_g,
        gyro_lsb_per_dps,
        sensor_from_fixture,
        radius_m: c.radius_m,
        noise: imu_noise(c.noise.as_ref(), p)?,
    })
}

/// The IMU's mounting: an axis map, a rotation matrix, or the identity.
fn mounting(c: &ImuConfig) -> Result<[[f64; 3]; 3], ImuProblem> {
    Ok(match (&c.mounting, &c.mounting_matrix) {
        (Some(_), Some(_)) => {
            return Err(ImuProblem::MountingTwice);
        }
        (Some(s), None) => parse_axis_map(s).map_err(|reason| ImuProblem::Mounting {
            field: "mounting",
            reason,
        })?,
        (None, Some(m)) => {
            check_rotation(m).map_err(|reason| ImuProblem::Mounting {
                field: "mounting_matrix",
                reason,
            })?;
            *m
        }
        (None, None) => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    })
}

/// A `[imus.csv]` table exactly when the protocol is `csv`, and one that describes a line
/// format.
fn check_csv(
    protocol: ImuProtocol,
    csv: Option<&super::CsvConfig>,
    accel_range_g: u16,
    gyro_range_dps: u16,
) -> Result<(), ImuProblem> {
    match (protocol, csv) {
        (ImuProtocol::Csv, None) => {
            return Err(ImuProblem::NoCsvTable);
        }
        (ImuProtocol::Irf1, Some(_)) => {
            return Err(ImuProblem::CsvNotCsv);
        }
        (ImuProtocol::Csv, Some(csv)) => {
            text_format(csv, accel_range_g, gyro_range_dps)
                .map_err(|reason| ImuProblem::CsvTable { reason })?;
        }
        (ImuProtocol::Irf1, None) => {}
    }
    Ok(())
}

/// The file's datasheet noise over the preset's, per instrument; every value finite, >= 0.
fn imu_noise(
    file: Option<&imurig_schemas::ImuNoise>,
    p: &super::devices::ImuPreset,
) -> Result<imurig_schemas::ImuNoise, ImuProblem> {
    let preset = p.noise.map(|n| n.terms()).unwrap_or_default();
    let file = file.copied().unwrap_or_default();
    let pick = |f: Option<imurig_schemas::NoiseTerms>, d, what: &'static str| {
        if let Some(t) = f {
            let ok = [t.n, t.b, t.k].iter().all(|v| v.is_finite() && *v >= 0.0)
                && t.tau_s.is_none_or(|v| v.is_finite() && v > 0.0);
            if !ok {
                return Err(ImuProblem::Noise {
                    instrument: what,
                    terms: format!("{t:?}"),
                });
            }
        }
        Ok(f.or(d))
    };
    Ok(imurig_schemas::ImuNoise {
        accel: pick(file.accel, preset.accel, "accel")?,
        gyro: pick(file.gyro, preset.gyro, "gyro")?,
    })
}

/// Build the text IMU line format from a `[imus.csv]` table.
pub fn text_format(
    csv: &super::CsvConfig,
    accel_range_g: u16,
    gyro_range_dps: u16,
) -> Result<TextFormat, String> {
    let columns =
        TextFormat::parse_columns(&csv.columns).map_err(|m| format!("csv.columns: {m}"))?;
    let delimiter = match csv.delimiter.as_deref() {
        None => None,
        Some(d) => {
            let mut chars = d.chars();
            match (chars.next(), chars.next()) {
                (Some(c), None) => Some(c),
                _ => return Err(format!("csv.delimiter: expected one character, got {d:?}")),
            }
        }
    };
    let unit = |key: &str, e: imurig_schemas::units::UnitError| format!("csv.{key}: {e}");
    let time: TimeUnit = csv.time_unit.parse().map_err(|e| unit("time_unit", e))?;
    let accel: AccelUnit = csv.accel_unit.parse().map_err(|e| unit("accel_unit", e))?;
    let gyro: GyroUnit = csv.gyro_unit.parse().map_err(|e| unit("gyro_unit", e))?;
    let mag: MagUnit = csv.mag_unit.parse().map_err(|e| unit("mag_unit", e))?;
    Ok(TextFormat {
        delimiter,
        columns,
        time,
        accel,
        gyro,
        mag,
        accel_range_g,
        gyro_range_dps,
    })
}
