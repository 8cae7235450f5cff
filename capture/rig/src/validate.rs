//! Checks of a parsed rig file, and resolution of IMU presets.

use std::collections::BTreeSet;

use super::devices::{INCLINOMETER_PARSERS, ImuConfig, ImuProtocol, ImuSpec, preset};
use super::mounting::{check_rotation, parse_axis_map, signed_axis};
use super::{AxisConfig, PortSpec, RigConfig};
use imurig_protocol::text::{AccelUnit, GyroUnit, MagUnit, TextFormat, TimeUnit};

type Check = Result<(), String>;

fn finite_pos(field: &str, v: f64) -> Check {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{field}: expected a positive number, got {v}"))
    }
}

pub(super) fn validate(cfg: &mut RigConfig) -> Check {
    if cfg.name.trim().is_empty() {
        return Err("name: expected a rig name, got an empty string".into());
    }
    let g = cfg.site.gravity_mps2;
    if !(9.7..=9.9).contains(&g) {
        return Err(format!(
            "site.gravity_mps2: expected local gravity in [9.7, 9.9] m/s^2, got {g}"
        ));
    }
    let lat = cfg.site.latitude_deg;
    if !(-90.0..=90.0).contains(&lat) {
        return Err(format!("site.latitude_deg: expected [-90, 90], got {lat}"));
    }
    for (name, line) in &cfg.lines {
        if line.baud == 0 {
            return Err(format!("lines.{name}.baud: expected > 0, got 0"));
        }
        if line.timeout_ms == 0 {
            return Err(format!("lines.{name}.timeout_ms: expected > 0, got 0"));
        }
    }
    validate_chain(cfg)?;
    let mut nodes = BTreeSet::new();
    for (name, axis) in [("x", &cfg.axes.x), ("y", &cfg.axes.y), ("z", &cfg.axes.z)] {
        validate_axis(cfg, name, axis)?;
        if !nodes.insert((axis.line.clone(), axis.node)) {
            return Err(format!(
                "axes.{name}.node: node {} is already used on line `{}`",
                axis.node, axis.line
            ));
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
        imurig_schemas::topics::check_name(&imu.id).map_err(|e| format!("imus[{i}].id: {e}"))?;
        let spec = resolve_imu(imu).map_err(|m| format!("imus[{i}] (id `{}`): {m}", imu.id))?;
        if specs.iter().any(|s: &ImuSpec| s.id == spec.id) {
            return Err(format!("imus[{i}].id: `{}` is used twice", spec.id));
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
        return Err(format!(
            "chain.order: expected the axes x, y, z each once (outer to inner), got {:?}",
            cfg.chain.order
        ));
    }
    Ok(())
}

fn validate_axis(cfg: &RigConfig, name: &str, a: &AxisConfig) -> Check {
    let f = |field: &str| format!("axes.{name}.{field}");
    if !cfg.lines.contains_key(&a.line) {
        return Err(format!(
            "{}: line `{}` is not defined in [lines] (have: {})",
            f("line"),
            a.line,
            cfg.lines.keys().cloned().collect::<Vec<_>>().join(", ")
        ));
    }
    finite_pos(&f("counts_per_rev"), a.counts_per_rev)?;
    finite_pos(&f("gear_ratio"), a.gear_ratio)?;
    if let Some(c) = a.counts_per_degree {
        finite_pos(&f("counts_per_degree"), c)?;
    }
    if a.direction != 1 && a.direction != -1 {
        return Err(format!(
            "{}: expected 1 or -1, got {}",
            f("direction"),
            a.direction
        ));
    }
    if !a.zero_offset_deg.is_finite() {
        return Err(format!(
            "{}: expected a finite number",
            f("zero_offset_deg")
        ));
    }
    for (field, v) in [("ac", a.ac), ("dec", a.dec), ("sp", a.sp)] {
        if !(1..=30_000).contains(&v) {
            return Err(format!("{}: expected 1..30000, got {v}", f(field)));
        }
    }
    if name == "z" {
        if a.min_deg.is_some() || a.max_deg.is_some() {
            return Err(format!(
                "{}: the Z axis turns without limit; remove min_deg/max_deg",
                f("min_deg")
            ));
        }
        if let Some(r) = a.max_rate_dps {
            finite_pos(&f("max_rate_dps"), r)?;
            if r > a.sp_rate_dps() + 1e-9 {
                return Err(format!(
                    "{}: {r} deg/s exceeds what sp = {} rpm allows ({:.1} deg/s)",
                    f("max_rate_dps"),
                    a.sp,
                    a.sp_rate_dps()
                ));
            }
        }
    } else if let Some((lo, hi)) = cfg.limits_deg(name) {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(format!(
                "{}/max_deg: expected min < max, got [{lo}, {hi}]",
                f("min_deg")
            ));
        }
        if !(lo..=hi).contains(&0.0) {
            return Err(format!(
                "{}/max_deg: the home pose 0 deg must lie inside the limits, got [{lo}, {hi}]",
                f("min_deg")
            ));
        }
    }
    Ok(())
}

fn validate_motion(cfg: &RigConfig) -> Check {
    let m = &cfg.motion;
    finite_pos("motion.tolerance_deg", m.tolerance_deg)?;
    for (field, v) in [
        ("settle_s", m.settle_s),
        ("spin_settle_s", m.spin_settle_s),
        ("correction_allowance_s", m.correction_allowance_s),
        ("range_change_s", m.range_change_s),
        ("move_timeout_margin_s", m.move_timeout_margin_s),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("motion.{field}: expected a number >= 0, got {v}"));
        }
    }
    Ok(())
}

fn validate_inclinometers(cfg: &RigConfig) -> Check {
    let mut loops = 0;
    for (name, inc) in &cfg.inclinometers {
        let f = |field: &str| format!("inclinometers.{name}.{field}");
        if inc.mounted_on != "base" && cfg.axes.get(&inc.mounted_on).is_none() {
            return Err(format!(
                "{}: expected `base`, `x`, `y` or `z`, got `{}`",
                f("mounted_on"),
                inc.mounted_on
            ));
        }
        let x = signed_axis(&inc.x_axis).map_err(|m| format!("{}: {m}", f("x_axis")))?;
        let y = signed_axis(&inc.y_axis).map_err(|m| format!("{}: {m}", f("y_axis")))?;
        let dot: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        if dot.abs() > 1e-9 {
            return Err(format!(
                "{}: `{}` is not perpendicular to x_axis `{}`",
                f("y_axis"),
                inc.y_axis,
                inc.x_axis
            ));
        }
        if !INCLINOMETER_PARSERS.contains(&inc.parser.as_str()) {
            return Err(format!(
                "{}: expected `default`, `fallback` or `auto`, got `{}`",
                f("parser"),
                inc.parser
            ));
        }
        if !(inc.range_deg > 0.0 && inc.range_deg <= 90.0) {
            return Err(format!(
                "{}: expected (0, 90], got {}",
                f("range_deg"),
                inc.range_deg
            ));
        }
        if inc.closes_loop {
            loops += 1;
        }
    }
    if loops > 1 {
        return Err("inclinometers: at most one may have closes_loop = true".into());
    }
    Ok(())
}

fn validate_devices(cfg: &RigConfig) -> Check {
    let names = cfg.device_names();
    let mut seen = BTreeSet::new();
    for n in &names {
        // Device names become topics (`/serial/<device>`, `/rig/inclinometer/<name>`).
        imurig_schemas::topics::check_name(n).map_err(|e| format!("device name: {e}"))?;
        if !seen.insert(n.clone()) {
            return Err(format!(
                "device name `{n}` is used twice (lines, inclinometers and IMU ids share one namespace)"
            ));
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
            return Err(format!(
                "device `{name}`: port `{port}` is already used by another device"
            ));
        }
    }
    Ok(())
}

fn ranges(field: &str, given: Option<&Vec<u16>>, preset: &[u16]) -> Result<Vec<u16>, String> {
    let mut v = given.cloned().unwrap_or_else(|| preset.to_vec());
    if v.is_empty() {
        return Err(format!(
            "{field}: expected at least one range (no preset value)"
        ));
    }
    if v.contains(&0) {
        return Err(format!("{field}: ranges must be > 0, got {v:?}"));
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

fn resolve_imu(c: &ImuConfig) -> Result<ImuSpec, String> {
    if c.id.chars().any(|ch| ch.is_ascii_uppercase()) {
        return Err("id: expected lowercase letters, digits, `_` or `-`, got capitals".into());
    }
    let p = preset(&c.model)
        .or_else(|| preset("generic"))
        .ok_or("no generic preset")?;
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
        return Err(format!(
            "accel_range_g: {accel_range_g} g is not one of accel_ranges_g {accel_ranges_g:?}"
        ));
    }
    let gyro_range_dps = c.gyro_range_dps.unwrap_or(gyro_ranges_dps[0]);
    if !gyro_ranges_dps.contains(&gyro_range_dps) {
        return Err(format!(
            "gyro_range_dps: {gyro_range_dps} deg/s is not one of gyro_ranges_dps {gyro_ranges_dps:?}"
        ));
    }
    let adc_bits = c.adc_bits.unwrap_or(p.adc_bits);
    if !(8..=24).contains(&adc_bits) {
        return Err(format!("adc_bits: expected 8..24, got {adc_bits}"));
    }
    let full = f64::from(1u32 << (adc_bits - 1));
    let accel_lsb_per_g = c.accel_lsb_per_g.unwrap_or(full / f64::from(accel_range_g));
    finite_pos("accel_lsb_per_g", accel_lsb_per_g)?;
    let gyro_lsb_per_dps = c
        .gyro_lsb_per_dps
        .unwrap_or(full / f64::from(gyro_range_dps));
    finite_pos("gyro_lsb_per_dps", gyro_lsb_per_dps)?;
    let sample_rate_hz = c.sample_rate_hz.unwrap_or(p.sample_rate_hz);
    finite_pos("sample_rate_hz", sample_rate_hz)?;
    let sensor_from_fixture = match (&c.mounting, &c.mounting_matrix) {
        (Some(_), Some(_)) => {
            return Err("mounting / mounting_matrix: give one of them, not both".into());
        }
        (Some(s), None) => parse_axis_map(s).map_err(|m| format!("mounting: {m}"))?,
        (None, Some(m)) => {
            check_rotation(m).map_err(|e| format!("mounting_matrix: {e}"))?;
            *m
        }
        (None, None) => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    match (protocol, &c.csv) {
        (ImuProtocol::Csv, None) => {
            return Err("csv: protocol `csv` needs a [imus.csv] table with the column map".into());
        }
        (ImuProtocol::Irf1, Some(_)) => {
            return Err("csv: a [imus.csv] table is only for protocol `csv`".into());
        }
        (ImuProtocol::Csv, Some(csv)) => {
            text_format(csv, accel_range_g, gyro_range_dps)?;
        }
        (ImuProtocol::Irf1, None) => {}
    }
    if let Some(r) = c.radius_m
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(format!("radius_m: expected >= 0, got {r}"));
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

/// The file's datasheet noise over the preset's, per instrument; every value finite, >= 0.
fn imu_noise(
    file: Option<&imurig_schemas::ImuNoise>,
    p: &super::devices::ImuPreset,
) -> Result<imurig_schemas::ImuNoise, String> {
    let preset = p.noise.map(|n| n.terms()).unwrap_or_default();
    let file = file.copied().unwrap_or_default();
    let pick = |f: Option<imurig_schemas::NoiseTerms>, d, what: &str| {
        if let Some(t) = f {
            let ok = [t.n, t.b, t.k].iter().all(|v| v.is_finite() && *v >= 0.0)
                && t.tau_s.is_none_or(|v| v.is_finite() && v > 0.0);
            if !ok {
                return Err(format!(
                    "noise.{what}: N, B, K must be finite and >= 0, tau_s > 0, got {t:?}"
                ));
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
