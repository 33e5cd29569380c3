//! Sensor samples as ROS message values, in either dialect (ROS1 `Header` carries `seq` and a
//! primitive `time`; ROS2 a `builtin_interfaces/Time` struct). Field order follows the
//! standard definitions; the encoder checks every field against them.

use crate::data::{
    CameraInfoData, CloudData, FixData, ImageData, ImuData, LivoxScan, OdometryData, TransformData,
};
use irispath_ingest::codec::{PrimSlice, Value};
use irispath_ingest::msgdef::Dialect;
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::borrow::Cow;

fn s(text: &str) -> Value<'static> {
    Value::String(Cow::Owned(text.to_string()))
}

fn f64s(values: &[f64]) -> Value<'static> {
    Value::Prims(PrimSlice::from_f64s(values))
}

/// A time stamp.
pub fn time(d: Dialect, ns: u64) -> Value<'static> {
    let sec = (ns / 1_000_000_000) as u32;
    let nsec = (ns % 1_000_000_000) as u32;
    match d {
        Dialect::Ros1 => Value::Time { sec, nsec },
        Dialect::Ros2 => Value::Struct(vec![Value::I32(sec as i32), Value::U32(nsec)]),
    }
}

/// A `std_msgs/Header`.
pub fn header(d: Dialect, seq: u32, stamp_ns: u64, frame: &str) -> Value<'static> {
    match d {
        Dialect::Ros1 => Value::Struct(vec![Value::U32(seq), time(d, stamp_ns), s(frame)]),
        Dialect::Ros2 => Value::Struct(vec![time(d, stamp_ns), s(frame)]),
    }
}

fn vector3(v: &Vector3<f64>) -> Value<'static> {
    Value::Struct(vec![Value::F64(v.x), Value::F64(v.y), Value::F64(v.z)])
}

fn quaternion(q: &UnitQuaternion<f64>) -> Value<'static> {
    Value::Struct(vec![
        Value::F64(q.i),
        Value::F64(q.j),
        Value::F64(q.k),
        Value::F64(q.w),
    ])
}

fn pose(p: &Isometry3<f64>) -> Value<'static> {
    let t = p.translation.vector;
    Value::Struct(vec![
        Value::Struct(vec![Value::F64(t.x), Value::F64(t.y), Value::F64(t.z)]),
        quaternion(&p.rotation),
    ])
}

/// `sensor_msgs/Image`.
pub fn image<'a>(d: Dialect, seq: u32, stamp_ns: u64, img: &'a ImageData) -> Value<'a> {
    Value::Struct(vec![
        header(d, seq, stamp_ns, &img.frame_id),
        Value::U32(img.height),
        Value::U32(img.width),
        s(img.encoding),
        Value::U8(0),
        Value::U32(img.step),
        Value::Prims(PrimSlice::from_u8s(&img.data)),
    ])
}

/// `sensor_msgs/CompressedImage`.
pub fn compressed_image<'a>(
    d: Dialect,
    seq: u32,
    stamp_ns: u64,
    frame: &str,
    format: &str,
    data: &'a [u8],
) -> Value<'a> {
    Value::Struct(vec![
        header(d, seq, stamp_ns, frame),
        s(format),
        Value::Prims(PrimSlice::from_u8s(data)),
    ])
}

/// `sensor_msgs/CameraInfo`.
pub fn camera_info(d: Dialect, seq: u32, stamp_ns: u64, c: &CameraInfoData) -> Value<'static> {
    let roi = Value::Struct(vec![
        Value::U32(0),
        Value::U32(0),
        Value::U32(0),
        Value::U32(0),
        Value::Bool(false),
    ]);
    Value::Struct(vec![
        header(d, seq, stamp_ns, &c.frame_id),
        Value::U32(c.height),
        Value::U32(c.width),
        s(&c.distortion_model),
        f64s(&c.d),
        f64s(&c.k),
        f64s(&c.r),
        f64s(&c.p),
        Value::U32(0),
        Value::U32(0),
        roi,
    ])
}

/// `sensor_msgs/PointCloud2`.
pub fn point_cloud2<'a>(d: Dialect, seq: u32, stamp_ns: u64, c: &'a CloudData) -> Value<'a> {
    let fields = c
        .fields
        .iter()
        .map(|f| {
            Value::Struct(vec![
                s(&f.name),
                Value::U32(f.offset),
                Value::U8(f.datatype),
                Value::U32(f.count),
            ])
        })
        .collect();
    Value::Struct(vec![
        header(d, seq, stamp_ns, &c.frame_id),
        Value::U32(c.height),
        Value::U32(c.width),
        Value::Array(fields),
        Value::Bool(false),
        Value::U32(c.point_step),
        Value::U32(c.point_step * c.width),
        Value::Prims(PrimSlice::from_u8s(&c.data)),
        Value::Bool(c.is_dense),
    ])
}

/// `livox_ros_driver2/CustomMsg`.
pub fn livox_custom(d: Dialect, seq: u32, stamp_ns: u64, scan: &LivoxScan) -> Value<'static> {
    let points = scan
        .points
        .iter()
        .map(|p| {
            Value::Struct(vec![
                Value::U32(p.offset_time),
                Value::F32(p.x),
                Value::F32(p.y),
                Value::F32(p.z),
                Value::U8(p.reflectivity),
                Value::U8(p.tag),
                Value::U8(p.line),
            ])
        })
        .collect();
    Value::Struct(vec![
        header(d, seq, stamp_ns, &scan.frame_id),
        Value::U64(scan.timebase_ns),
        Value::U32(scan.points.len() as u32),
        Value::U8(scan.lidar_id),
        Value::Prims(PrimSlice::from_u8_vec(vec![0; 3])),
        Value::Array(points),
    ])
}

/// `sensor_msgs/Imu`.
pub fn imu(d: Dialect, seq: u32, stamp_ns: u64, m: &ImuData) -> Value<'static> {
    Value::Struct(vec![
        header(d, seq, stamp_ns, &m.frame_id),
        quaternion(&m.orientation),
        f64s(&m.orientation_covariance),
        vector3(&m.angular_velocity),
        f64s(&m.angular_velocity_covariance),
        vector3(&m.linear_acceleration),
        f64s(&m.linear_acceleration_covariance),
    ])
}

/// `sensor_msgs/NavSatFix`.
pub fn nav_sat_fix(d: Dialect, seq: u32, stamp_ns: u64, f: &FixData) -> Value<'static> {
    Value::Struct(vec![
        header(d, seq, stamp_ns, &f.frame_id),
        Value::Struct(vec![Value::I8(f.status), Value::U16(f.service)]),
        Value::F64(f.latitude),
        Value::F64(f.longitude),
        Value::F64(f.altitude),
        f64s(&f.position_covariance),
        Value::U8(f.position_covariance_type),
    ])
}

/// `nav_msgs/Odometry`.
pub fn odometry(d: Dialect, seq: u32, stamp_ns: u64, o: &OdometryData) -> Value<'static> {
    Value::Struct(vec![
        header(d, seq, stamp_ns, &o.frame_id),
        s(&o.child_frame_id),
        Value::Struct(vec![pose(&o.pose), f64s(&o.pose_covariance)]),
        Value::Struct(vec![
            Value::Struct(vec![
                vector3(&o.linear_velocity),
                vector3(&o.angular_velocity),
            ]),
            f64s(&o.twist_covariance),
        ]),
    ])
}

/// `tf2_msgs/TFMessage`.
pub fn tf_message(d: Dialect, stamp_ns: u64, transforms: &[TransformData]) -> Value<'static> {
    let items = transforms
        .iter()
        .map(|t| {
            let v = t.transform.translation.vector;
            Value::Struct(vec![
                header(d, 0, stamp_ns, &t.parent),
                s(&t.child),
                Value::Struct(vec![vector3(&v), quaternion(&t.transform.rotation)]),
            ])
        })
        .collect();
    Value::Struct(vec![Value::Array(items)])
}
