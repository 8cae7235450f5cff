//! Opening the session file: the metadata records of `docs/CONTRACTS.md` (session, site, rig
//! with the whole configuration, one record per IMU, the simulator's ground truth when asked)
//! and the `rig.toml` / `plan.toml` attachments, all before the first message.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

use imurig_schemas::metadata::{MetadataMap, keys, names};
use imurig_schemas::{
    ImuRecord, RigGeometry, RigRecord, SessionRecord, SessionWriter, SiteRecord, Source,
    WriterOptions, attachments,
};

use crate::config::{ImuSpec, RigConfig};
use crate::error::Result;
use crate::plan::Plan;

/// Identity of one session.
#[derive(Debug, Clone)]
pub struct SessionInfo {
    /// Unique id.
    pub session_id: String,
    /// RFC 3339 start time.
    pub start_time: String,
    /// The same instant, Unix epoch ns: the session clock's zero, so that the file's log
    /// times are epoch times (`start_time_ns` of `imurig.session`).
    pub start_time_ns: u64,
    /// Plan name or path as given.
    pub plan_label: String,
    /// Index of this run in a series.
    pub run_index: u32,
    /// `rig` or `sim`.
    pub source: Source,
}

impl SessionInfo {
    /// A session starting now: the id is the rig name, the start second and a suffix from
    /// the sub-second time and the process id, so that sessions started within the same
    /// second (fast simulated runs, several recorders) still get distinct ids.
    pub fn now(rig: &RigConfig, plan_label: &str, source: Source) -> Self {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        let mut info = Self::at(rig, plan_label, source, now.as_secs());
        let pid = std::process::id().wrapping_mul(0x9e37_79b9);
        let suffix = (now.subsec_nanos() ^ pid) & 0xff_ffff;
        info.session_id = format!("{}-{suffix:06x}", info.session_id);
        info
    }

    /// A session starting at `unix_s` (deterministic ids for tests).
    pub fn at(rig: &RigConfig, plan_label: &str, source: Source, unix_s: u64) -> Self {
        let start_time = rfc3339(unix_s);
        let compact: String = start_time.chars().filter(char::is_ascii_digit).collect();
        Self {
            session_id: format!("{}-{compact}", rig.name),
            start_time,
            start_time_ns: unix_s.saturating_mul(1_000_000_000),
            plan_label: plan_label.to_string(),
            run_index: 0,
            source,
        }
    }
}

pub use imurig_schemas::time::rfc3339;

/// The `imurig.imu.<id>` record of a resolved IMU (`serial` as identified when known).
pub fn imu_record(spec: &ImuSpec, serial: &str) -> ImuRecord {
    let mut mounting = [0.0; 9];
    for (i, v) in spec.sensor_from_fixture.iter().flatten().enumerate() {
        mounting[i] = *v;
    }
    ImuRecord {
        model: spec.model.clone(),
        serial: serial.to_string(),
        accel_range_g: spec.accel_range_g,
        gyro_range_dps: spec.gyro_range_dps,
        accel_ranges_g: spec.accel_ranges_g.clone(),
        gyro_ranges_dps: spec.gyro_ranges_dps.clone(),
        adc_bits: u32::from(spec.adc_bits),
        sample_rate_hz: spec.sample_rate_hz,
        accel_lsb_per_g: spec.accel_lsb_per_g,
        gyro_lsb_per_dps: spec.gyro_lsb_per_dps,
        mounting,
    }
}

/// The `imurig.rig` record: name, chain, the whole file, and (format 1.1) the geometry
/// budget of `[geometry]` with its defaults applied and the spin marker policy (the engine
/// writes `SPIN_BEGIN` after the ramp and `motion.spin_settle_s`).
pub fn rig_map(rig: &RigConfig) -> MetadataMap {
    let mut m = RigRecord {
        name: rig.name.clone(),
        joints: rig.chain.order.clone(),
        config_toml: rig.source_text.clone(),
    }
    .to_map();
    let b = rig.geometry.budget();
    m.extend(
        RigGeometry {
            frame_std_deg: Some(b.frame_std_deg),
            spin_axis_std_deg: Some(b.spin_axis_std_deg),
            pointing_std_deg: Some(b.pointing_std_deg),
            run_pointing_std_deg: Some(b.run_pointing_std_deg),
            inclinometer_accuracy_deg: Some(b.inclinometer_accuracy_deg),
            non_orthogonality_std_deg: Some(b.non_orthogonality_std_deg),
            spin_settled_s: Some(rig.motion.spin_settle_s),
            z_rate_std_ppm: Some(rig.axes.z.counts_per_degree_rel_std() * 1e6),
            wobble_std_deg: Some(b.wobble_std_deg),
        }
        .to_map(),
    );
    m
}

/// Create the session file and write every metadata record and both attachments.
/// `serials` maps sensor ids to identified serial numbers (else the configured one).
pub fn create_session(
    out: &Path,
    rig: &RigConfig,
    plan: &Plan,
    info: &SessionInfo,
    serials: &BTreeMap<String, String>,
    truth_json: Option<&str>,
    options: WriterOptions,
) -> Result<SessionWriter> {
    let record = SessionRecord {
        session_id: info.session_id.clone(),
        start_time: info.start_time.clone(),
        start_time_ns: info.start_time_ns,
        software: "imurig-capture".into(),
        software_version: env!("CARGO_PKG_VERSION").into(),
        plan: info.plan_label.clone(),
        run_index: info.run_index,
        source: info.source,
    };
    let mut w = SessionWriter::create_with_options(out, &record, options)?;
    w.write_metadata(
        names::SITE,
        &SiteRecord {
            gravity_mps2: rig.site.gravity_mps2,
            latitude_deg: rig.site.latitude_deg,
        }
        .to_map(),
    )?;
    w.write_metadata(names::RIG, &rig_map(rig))?;
    for spec in &rig.imu_specs {
        let serial = serials
            .get(&spec.id)
            .cloned()
            .or_else(|| spec.serial.clone())
            .unwrap_or_default();
        let mut map = imu_record(spec, &serial).to_map();
        map.extend(spec.noise.to_map());
        w.write_metadata(&names::imu(&spec.id), &map)?;
    }
    if let Some(json) = truth_json {
        let mut m = MetadataMap::new();
        m.insert(keys::truth::JSON.to_string(), json.to_string());
        w.write_metadata(names::TRUTH, &m)?;
    }
    w.attach(
        attachments::RIG_TOML,
        attachments::MEDIA_TYPE_TOML,
        0,
        rig.source_text.as_bytes(),
    )?;
    let plan_toml = plan.to_toml()?;
    w.attach(
        attachments::PLAN_TOML,
        attachments::MEDIA_TYPE_TOML,
        0,
        plan_toml.as_bytes(),
    )?;
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sessions_started_in_the_same_second_get_distinct_ids() {
        let rig =
            RigConfig::from_toml_str(include_str!("../../examples/rigs/sim.toml"), "sim.toml")
                .expect("shipped rig");
        let ids: std::collections::BTreeSet<String> = (0..20)
            .map(|_| SessionInfo::now(&rig, "p", Source::Sim).session_id)
            .collect();
        assert_eq!(ids.len(), 20, "{ids:?}");
        let a = SessionInfo::at(&rig, "p", Source::Sim, 1_800_000_000);
        let b = SessionInfo::at(&rig, "p", Source::Sim, 1_800_000_000);
        assert_eq!(
            a.session_id, b.session_id,
            "explicit starts stay deterministic"
        );
    }
}
