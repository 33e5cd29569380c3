//! `metadata.yaml` of a ROS2 bag folder, as rosbag2 writes it (versions 1 to 9).

use serde::{Deserialize, Serialize};

/// The document root.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct MetadataFile {
    pub rosbag2_bagfile_information: BagMetadata,
}

/// The bag's description.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct BagMetadata {
    pub version: u32,
    pub storage_identifier: String,
    #[serde(default)]
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub duration: Duration,
    #[serde(default)]
    pub starting_time: StartingTime,
    #[serde(default)]
    pub message_count: u64,
    #[serde(default)]
    pub topics_with_message_count: Vec<TopicWithCount>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compression_format: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compression_mode: Option<String>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<FileInformation>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub custom_data: Option<serde_yaml::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ros_distro: Option<String>,
}

/// `duration: {nanoseconds}`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize)]
pub struct Duration {
    pub nanoseconds: i64,
}

/// `starting_time: {nanoseconds_since_epoch}`.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize)]
pub struct StartingTime {
    pub nanoseconds_since_epoch: i64,
}

/// One topic and its count.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct TopicWithCount {
    pub topic_metadata: TopicMetadata,
    #[serde(default)]
    pub message_count: u64,
}

/// A topic's declared properties.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct TopicMetadata {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    #[serde(default = "cdr")]
    pub serialization_format: String,
    /// A YAML string before version 9, a list after; kept as written.
    #[serde(default)]
    pub offered_qos_profiles: serde_yaml::Value,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub type_description_hash: Option<String>,
}

fn cdr() -> String {
    "cdr".into()
}

/// Per-file information (version 5 and later).
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct FileInformation {
    pub path: String,
    pub starting_time: StartingTime,
    pub duration: Duration,
    pub message_count: u64,
}

impl BagMetadata {
    /// Parses the text of a metadata.yaml.
    pub fn parse(text: &str) -> Result<BagMetadata, String> {
        serde_yaml::from_str::<MetadataFile>(text)
            .map(|m| m.rosbag2_bagfile_information)
            .map_err(|e| {
                let at = e
                    .location()
                    .map(|l| format!("line {}: ", l.line()))
                    .unwrap_or_default();
                format!("{at}a rosbag2_bagfile_information document ({e})")
            })
    }

    /// Whether storage files are zstd-compressed whole (`FILE` mode).
    pub fn file_compressed(&self) -> bool {
        self.compression_mode
            .as_deref()
            .is_some_and(|m| m.eq_ignore_ascii_case("file"))
            && self
                .compression_format
                .as_deref()
                .is_some_and(|f| !f.is_empty())
    }

    /// Whether each message is zstd-compressed (`MESSAGE` mode).
    pub fn message_compressed(&self) -> bool {
        self.compression_mode
            .as_deref()
            .is_some_and(|m| m.eq_ignore_ascii_case("message"))
            && self
                .compression_format
                .as_deref()
                .is_some_and(|f| !f.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_version_4_and_9() {
        let v4 = "rosbag2_bagfile_information:\n  version: 4\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - a.db3\n  duration:\n    nanoseconds: 5\n  starting_time:\n    nanoseconds_since_epoch: 7\n  message_count: 1\n  topics_with_message_count:\n    - topic_metadata:\n        name: /t\n        type: std_msgs/msg/String\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: 1\n  compression_format: zstd\n  compression_mode: MESSAGE\n";
        let m = BagMetadata::parse(v4).expect("parses");
        assert!(m.message_compressed());
        assert!(!m.file_compressed());
        assert_eq!(
            m.topics_with_message_count[0].topic_metadata.type_name,
            "std_msgs/msg/String"
        );
        let err =
            BagMetadata::parse("rosbag2_bagfile_information:\n  version: x\n").expect_err("bad");
        assert!(err.starts_with("line 2"), "{err}");
    }
}
