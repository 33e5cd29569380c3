//! The sensor role a topic plays on the Copernicus rig, guessed from its type and name (the
//! run manifest can override it).

use crate::msgdef::TypeName;
use serde::{Deserialize, Serialize};

/// What a stream is for the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorRole {
    Rgb,
    Ir,
    Velodyne,
    Mid360,
    Hap,
    Imu,
    Gnss,
    Wheel,
    Fastlio2,
    Liosam,
    Tf,
    CameraInfo,
}

impl SensorRole {
    /// Every role, in a fixed order.
    pub const ALL: [SensorRole; 12] = [
        SensorRole::Rgb,
        SensorRole::Ir,
        SensorRole::Velodyne,
        SensorRole::Mid360,
        SensorRole::Hap,
        SensorRole::Imu,
        SensorRole::Gnss,
        SensorRole::Wheel,
        SensorRole::Fastlio2,
        SensorRole::Liosam,
        SensorRole::Tf,
        SensorRole::CameraInfo,
    ];

    /// The name used in reports and manifests.
    pub fn name(self) -> &'static str {
        match self {
            SensorRole::Rgb => "rgb",
            SensorRole::Ir => "ir",
            SensorRole::Velodyne => "velodyne",
            SensorRole::Mid360 => "mid360",
            SensorRole::Hap => "hap",
            SensorRole::Imu => "imu",
            SensorRole::Gnss => "gnss",
            SensorRole::Wheel => "wheel",
            SensorRole::Fastlio2 => "fastlio2",
            SensorRole::Liosam => "liosam",
            SensorRole::Tf => "tf",
            SensorRole::CameraInfo => "camera_info",
        }
    }

    /// Parses a role name.
    pub fn parse(s: &str) -> Option<SensorRole> {
        SensorRole::ALL.into_iter().find(|r| r.name() == s)
    }

    /// Guesses the role of a topic from its message type and name.
    pub fn guess(topic: &str, type_name: &TypeName) -> Option<SensorRole> {
        let t = topic.to_ascii_lowercase();
        let has = |words: &[&str]| words.iter().any(|w| t.contains(w));
        let ty = format!("{}/{}", type_name.package(), type_name.short());
        Some(match ty.as_str() {
            "tf2_msgs/TFMessage" | "tf/tfMessage" => SensorRole::Tf,
            "sensor_msgs/CameraInfo" => SensorRole::CameraInfo,
            "sensor_msgs/Image" | "sensor_msgs/CompressedImage" => {
                if has(&[
                    "thermal", "lwir", "flir", "hadron", "/ir/", "_ir", "ir_", "infrared",
                ]) {
                    SensorRole::Ir
                } else if has(&["rgb", "color", "colour", "blackfly", "camera", "image"]) {
                    SensorRole::Rgb
                } else {
                    return None;
                }
            }
            "livox_ros_driver/CustomMsg" | "livox_ros_driver2/CustomMsg" => {
                if has(&["hap"]) {
                    SensorRole::Hap
                } else {
                    SensorRole::Mid360
                }
            }
            "sensor_msgs/PointCloud2" => {
                if has(&["velodyne", "vlp", "velo"]) {
                    SensorRole::Velodyne
                } else if has(&["hap"]) {
                    SensorRole::Hap
                } else if has(&["mid360", "mid_360", "livox"]) {
                    SensorRole::Mid360
                } else {
                    return None;
                }
            }
            "sensor_msgs/Imu" => SensorRole::Imu,
            "sensor_msgs/NavSatFix" => SensorRole::Gnss,
            "nav_msgs/Odometry" => {
                if has(&["lio_sam", "liosam"]) {
                    SensorRole::Liosam
                } else if t == "/odometry" || has(&["fast_lio", "fastlio", "aft_mapped"]) {
                    SensorRole::Fastlio2
                } else if has(&["wheel", "odom"]) {
                    SensorRole::Wheel
                } else {
                    return None;
                }
            }
            "geometry_msgs/TwistStamped" if has(&["wheel"]) => SensorRole::Wheel,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guess(topic: &str, ty: &str) -> Option<SensorRole> {
        SensorRole::guess(topic, &TypeName::parse(ty).expect("type"))
    }

    #[test]
    fn copernicus_topics() {
        assert_eq!(
            guess("/camera/rgb/image_raw", "sensor_msgs/msg/Image"),
            Some(SensorRole::Rgb)
        );
        assert_eq!(
            guess("/thermal/image_raw", "sensor_msgs/Image"),
            Some(SensorRole::Ir)
        );
        assert_eq!(
            guess("/velodyne_points", "sensor_msgs/msg/PointCloud2"),
            Some(SensorRole::Velodyne)
        );
        assert_eq!(
            guess("/livox/lidar", "livox_ros_driver2/msg/CustomMsg"),
            Some(SensorRole::Mid360)
        );
        assert_eq!(
            guess("/livox/hap/points", "sensor_msgs/msg/PointCloud2"),
            Some(SensorRole::Hap)
        );
        assert_eq!(
            guess("/Odometry", "nav_msgs/msg/Odometry"),
            Some(SensorRole::Fastlio2)
        );
        assert_eq!(
            guess("/lio_sam/mapping/odometry", "nav_msgs/msg/Odometry"),
            Some(SensorRole::Liosam)
        );
        assert_eq!(
            guess("/wheel/odometry", "nav_msgs/msg/Odometry"),
            Some(SensorRole::Wheel)
        );
        assert_eq!(
            guess("/gnss/fix", "sensor_msgs/msg/NavSatFix"),
            Some(SensorRole::Gnss)
        );
        assert_eq!(
            guess("/tf_static", "tf2_msgs/msg/TFMessage"),
            Some(SensorRole::Tf)
        );
        assert_eq!(
            guess("/thermal/camera_info", "sensor_msgs/msg/CameraInfo"),
            Some(SensorRole::CameraInfo)
        );
        assert_eq!(guess("/chatter", "std_msgs/msg/String"), None);
    }
}
