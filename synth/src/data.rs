//! Sensor sample contents, shaped like the ROS messages they become (the recording module
//! turns them into messages; nothing here knows about serialisation).

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// `sensor_msgs/PointField` datatype UINT8.
pub const POINT_FIELD_UINT8: u8 = 2;
/// `sensor_msgs/PointField` datatype UINT16.
pub const POINT_FIELD_UINT16: u8 = 4;
/// `sensor_msgs/PointField` datatype FLOAT32.
pub const POINT_FIELD_FLOAT32: u8 = 7;
/// `sensor_msgs/PointField` datatype FLOAT64.
pub const POINT_FIELD_FLOAT64: u8 = 8;

/// The content of one sample of one sensor.
// The variants mirror the messages; a sample is rendered once and moved on, so their sizes
// differing (odometry carries two 6x6 covariances) costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum SensorData {
    /// RGB (`rgb8`) or IR (`mono16`) image.
    Image(ImageData),
    /// Camera calibration published with every image.
    CameraInfo(CameraInfoData),
    /// `sensor_msgs/PointCloud2` content (Velodyne, HAP).
    Cloud(CloudData),
    /// `livox_ros_driver2/CustomMsg` content (Mid360).
    Livox(LivoxScan),
    /// `sensor_msgs/Imu` content.
    Imu(ImuData),
    /// `sensor_msgs/NavSatFix` content.
    Fix(FixData),
    /// `nav_msgs/Odometry` content.
    Odometry(OdometryData),
    /// `tf2_msgs/TFMessage` content of `/tf_static`.
    TfStatic(Vec<TransformData>),
}

/// `sensor_msgs/Image` content.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageData {
    /// Optical frame id.
    pub frame_id: String,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `"rgb8"` or `"mono16"`.
    pub encoding: &'static str,
    /// Bytes per row.
    pub step: u32,
    /// Row-major pixels (mono16 little-endian, is_bigendian = 0).
    pub data: Vec<u8>,
}

/// `sensor_msgs/CameraInfo` content.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfoData {
    /// Optical frame id.
    pub frame_id: String,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `"plumb_bob"`.
    pub distortion_model: String,
    /// k1 k2 p1 p2 k3.
    pub d: Vec<f64>,
    /// Row-major camera matrix.
    pub k: [f64; 9],
    /// Rectification rotation (identity).
    pub r: [f64; 9],
    /// Projection matrix [K | 0].
    pub p: [f64; 12],
}

/// `sensor_msgs/PointField` content.
#[derive(Clone, Debug, PartialEq)]
pub struct PointFieldData {
    /// Field name.
    pub name: String,
    /// Byte offset in the point.
    pub offset: u32,
    /// Datatype constant (`POINT_FIELD_*`).
    pub datatype: u8,
    /// Elements.
    pub count: u32,
}

/// `sensor_msgs/PointCloud2` content (unorganised: height 1, little-endian).
#[derive(Clone, Debug, PartialEq)]
pub struct CloudData {
    /// Sensor frame id.
    pub frame_id: String,
    /// Point layout.
    pub fields: Vec<PointFieldData>,
    /// Bytes per point.
    pub point_step: u32,
    /// Points.
    pub width: u32,
    /// 1.
    pub height: u32,
    /// Packed points, little-endian.
    pub data: Vec<u8>,
    /// No invalid points.
    pub is_dense: bool,
}

/// One `livox_ros_driver2/CustomPoint`: the type the ingest views decode to.
pub use irispath_ingest::views::LivoxPoint;

/// `livox_ros_driver2/CustomMsg` content (point_num = points.len()).
#[derive(Clone, Debug, PartialEq)]
pub struct LivoxScan {
    /// Sensor frame id.
    pub frame_id: String,
    /// Scan start, Unix nanoseconds.
    pub timebase_ns: u64,
    /// Lidar index.
    pub lidar_id: u8,
    /// Returns in firing order.
    pub points: Vec<LivoxPoint>,
}

/// `sensor_msgs/Imu` content.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuData {
    /// imu_link.
    pub frame_id: String,
    /// Orientation of imu_link in the ENU world.
    pub orientation: UnitQuaternion<f64>,
    /// rad/s in imu_link.
    pub angular_velocity: Vector3<f64>,
    /// Specific force, m/s^2 in imu_link (+9.81 up when level and still).
    pub linear_acceleration: Vector3<f64>,
    /// Row-major 3x3.
    pub orientation_covariance: [f64; 9],
    /// Row-major 3x3.
    pub angular_velocity_covariance: [f64; 9],
    /// Row-major 3x3.
    pub linear_acceleration_covariance: [f64; 9],
}

/// `sensor_msgs/NavSatFix` content.
#[derive(Clone, Debug, PartialEq)]
pub struct FixData {
    /// gnss_link.
    pub frame_id: String,
    /// Degrees north.
    pub latitude: f64,
    /// Degrees east.
    pub longitude: f64,
    /// Metres above the WGS84 ellipsoid.
    pub altitude: f64,
    /// Row-major 3x3, ENU, m^2.
    pub position_covariance: [f64; 9],
    /// `COVARIANCE_TYPE_*` (2: diagonal known).
    pub position_covariance_type: u8,
    /// `NavSatStatus.status` (2: GBAS fix, i.e. RTK).
    pub status: i8,
    /// `NavSatStatus.service` bit mask.
    pub service: u16,
}

/// `nav_msgs/Odometry` content.
#[derive(Clone, Debug, PartialEq)]
pub struct OdometryData {
    /// Fixed frame id.
    pub frame_id: String,
    /// Moving frame id.
    pub child_frame_id: String,
    /// Pose of the child in the fixed frame.
    pub pose: Isometry3<f64>,
    /// Row-major 6x6 (x y z rot_x rot_y rot_z).
    pub pose_covariance: [f64; 36],
    /// m/s in the child frame.
    pub linear_velocity: Vector3<f64>,
    /// rad/s in the child frame.
    pub angular_velocity: Vector3<f64>,
    /// Row-major 6x6.
    pub twist_covariance: [f64; 36],
}

/// One `geometry_msgs/TransformStamped` of `/tf_static`.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformData {
    /// Parent frame id.
    pub parent: String,
    /// Child frame id.
    pub child: String,
    /// Pose of the child in the parent.
    pub transform: Isometry3<f64>,
}

/// Builds the packed bytes of a PointCloud2.
pub(crate) struct CloudWriter {
    data: Vec<u8>,
    points: u32,
}

impl CloudWriter {
    /// A writer with room for `capacity` points of `point_step` bytes.
    pub fn with_capacity(capacity: usize, point_step: u32) -> Self {
        Self {
            data: Vec::with_capacity(capacity * point_step as usize),
            points: 0,
        }
    }

    /// Appends an f32.
    pub fn f32(&mut self, v: f32) -> &mut Self {
        self.data.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// Appends an f64.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.data.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// Appends a u16.
    pub fn u16(&mut self, v: u16) -> &mut Self {
        self.data.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// Appends a u8.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.data.push(v);
        self
    }

    /// Marks the end of one point.
    pub fn end_point(&mut self) {
        self.points += 1;
    }

    /// The finished cloud.
    pub fn finish(self, frame_id: &str, fields: Vec<PointFieldData>, point_step: u32) -> CloudData {
        CloudData {
            frame_id: frame_id.to_owned(),
            fields,
            point_step,
            width: self.points,
            height: 1,
            data: self.data,
            is_dense: true,
        }
    }
}

/// A point field of `count` 1.
pub(crate) fn field(name: &str, offset: u32, datatype: u8) -> PointFieldData {
    PointFieldData {
        name: name.to_owned(),
        offset,
        datatype,
        count: 1,
    }
}
