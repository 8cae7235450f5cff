//! Reading MCAP files that imurig did not write: any ROS 2 MCAP (profile `ros2`, CDR
//! messages) with `sensor_msgs/msg/Imu` topics, e.g. one file of a rosbag2 directory.
//!
//! [`SessionReader::open_any`] opens such a file without the `imurig.session` record (a
//! file that has one is opened as a session, exactly as [`SessionReader::open`] does). An
//! IMU topic outside `/imu/<id>` is read as the sensor id [`imu_alias`] makes of it
//! (`/camera/imu` -> `camera_imu`), and the session clock starts at the first message's log
//! time (the file's times are usually epoch times). [`ReadOptions::imu_topics`] picks IMU
//! topics; the others are then ignored ([`ChannelInfo::kind`] is `None` for them).

use std::path::Path;

use super::SessionReader;
use crate::error::{Error, Result};
use crate::messages::{Imu, Message};
use crate::metadata::names;
use crate::topics::{self, TopicKind};
use crate::writer::PROFILE;

/// What [`SessionReader::open_any`] reads.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// IMU topics to read (exact topic names); empty: every `sensor_msgs/msg/Imu` topic.
    pub imu_topics: Vec<String>,
}

/// The sensor id of a foreign IMU topic: the topic without its leading `/`, every other `/`
/// as `_` (`/camera/imu` -> `camera_imu`). `None` when that is not a safe sensor id
/// ([`topics::check_name`]).
pub fn imu_alias(topic: &str) -> Option<String> {
    let id = topic.trim_start_matches('/').replace('/', "_");
    topics::check_name(&id).is_ok().then_some(id)
}

impl SessionReader {
    /// Opens an imurig session or any other ROS 2 MCAP file (see the module documentation).
    /// Fails when the file is not MCAP, its profile is neither `ros2` nor empty, a topic of
    /// `options.imu_topics` is missing or not `sensor_msgs/msg/Imu`, or a foreign IMU topic
    /// makes no safe sensor id.
    pub fn open_any(path: impl AsRef<Path>, options: ReadOptions) -> Result<Self> {
        let mut r = Self::load(path.as_ref(), options)?;
        if r.metadata(names::SESSION).is_some() {
            r.check_version()?;
        } else {
            if !(r.profile == PROFILE || r.profile.is_empty()) {
                return Err(r.malformed(
                    8,
                    format!(
                        "expected MCAP profile {PROFILE:?} (ROS 2 data), got {:?}",
                        r.profile
                    ),
                ));
            }
            r.foreign = true;
        }
        let ids: Vec<u16> = r.channels.keys().copied().collect();
        for id in ids {
            let (topic, schema) = {
                let c = &r.channels[&id];
                (c.topic.clone(), c.schema_name.clone())
            };
            let (alias, ignored) = r.imu_role(&topic, &schema, 0)?;
            if let Some(c) = r.channels.get_mut(&id) {
                c.imu_alias = alias;
                c.ignored = ignored;
                c.refresh_route();
            }
        }
        r.check_selection()?;
        if r.foreign {
            // The session clock of a foreign file starts at its first message.
            let first = r.next_message()?.map(|m| m.file_log_time_ns);
            r.rewind();
            r.origin_ns = first.unwrap_or(0);
        }
        Ok(r)
    }

    /// True when the file has no `imurig.session` record (opened by [`Self::open_any`]).
    pub fn is_foreign(&self) -> bool {
        self.foreign
    }

    /// The topics the file holds `sensor_msgs/msg/Imu` on, read or not.
    pub fn imu_topics(&self) -> Vec<&str> {
        self.channels
            .values()
            .filter(|c| c.schema_name == <Imu as Message>::TYPE_NAME)
            .map(|c| c.topic.as_str())
            .collect()
    }

    /// `(alias, ignored)` of a channel: see the module documentation.
    pub(super) fn imu_role(
        &self,
        topic: &str,
        schema_name: &str,
        offset: u64,
    ) -> Result<(Option<String>, bool)> {
        if schema_name != <Imu as Message>::TYPE_NAME {
            return Ok((None, false));
        }
        let wanted = &self.options.imu_topics;
        if !wanted.is_empty() && !wanted.iter().any(|t| t == topic) {
            return Ok((None, true));
        }
        if !self.foreign || matches!(topics::parse(topic), Some(TopicKind::Imu(_))) {
            return Ok((None, false));
        }
        match imu_alias(topic) {
            Some(alias) => Ok((Some(alias), false)),
            None => Err(self.malformed(
                offset,
                format!(
                    "IMU topic {topic:?} makes no sensor id (1 to {} of A-Z a-z 0-9 _ - \
                     once its slashes are underscores)",
                    topics::MAX_NAME_LEN
                ),
            )),
        }
    }

    /// Every topic asked for exists (in a complete file) and carries IMU messages; no two
    /// read IMU topics share a sensor id.
    fn check_selection(&self) -> Result<()> {
        for t in &self.options.imu_topics {
            match self.channel(t) {
                None if self.truncation.is_none() => {
                    return Err(Error::MissingTopic {
                        path: self.path.clone(),
                        topic: format!(
                            "{t} (IMU topics in the file: {})",
                            list_or_none(&self.imu_topics())
                        ),
                    });
                }
                Some(c) if c.schema_name != <Imu as Message>::TYPE_NAME => {
                    return Err(Error::WrongType {
                        path: Some(self.path.clone()),
                        topic: t.clone(),
                        expected: <Imu as Message>::TYPE_NAME.to_owned(),
                        found: c.schema_name.clone(),
                    });
                }
                _ => {}
            }
        }
        let mut seen: std::collections::BTreeMap<String, &str> = std::collections::BTreeMap::new();
        for c in self.channels.values() {
            if let Some(TopicKind::Imu(id)) = c.kind()
                && let Some(first) = seen.insert(id.to_owned(), &c.topic)
                && first != c.topic
            {
                return Err(self.malformed(
                    8,
                    format!(
                        "IMU topics {first:?} and {:?} both read as sensor {id:?}; pick one with --topic",
                        c.topic
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn list_or_none(v: &[&str]) -> String {
    if v.is_empty() {
        "none".to_owned()
    } else {
        v.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::imu_alias;

    #[test]
    fn aliases() {
        assert_eq!(imu_alias("/camera/imu").as_deref(), Some("camera_imu"));
        assert_eq!(imu_alias("/imu").as_deref(), Some("imu"));
        assert_eq!(imu_alias("/"), None);
        assert_eq!(imu_alias(&format!("/{}", "a".repeat(80))), None);
    }
}
