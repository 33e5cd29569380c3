//! Motion and pose messages: IMU, GNSS fixes, odometry, twists, transforms.

use super::{header, Header, MessageView, StructRef, ViewError};
use crate::codec::Value;
use crate::msgdef::Schema;

/// `sensor_msgs/Imu`.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuView {
    pub header: Header,
    /// x y z w.
    pub orientation: [f64; 4],
    pub orientation_covariance: [f64; 9],
    pub angular_velocity: [f64; 3],
    pub angular_velocity_covariance: [f64; 9],
    pub linear_acceleration: [f64; 3],
    pub linear_acceleration_covariance: [f64; 9],
}

impl<'a> MessageView<'a> for ImuView {
    const TYPE: &'static str = "sensor_msgs/Imu";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        Ok(ImuView {
            header: header(&s)?,
            orientation: s.quaternion(&["orientation"])?,
            orientation_covariance: s.f64s(&["orientation_covariance"])?,
            angular_velocity: s.vector3(&["angular_velocity"])?,
            angular_velocity_covariance: s.f64s(&["angular_velocity_covariance"])?,
            linear_acceleration: s.vector3(&["linear_acceleration"])?,
            linear_acceleration_covariance: s.f64s(&["linear_acceleration_covariance"])?,
        })
    }
}

/// `sensor_msgs/NavSatFix`.
#[derive(Clone, Debug, PartialEq)]
pub struct NavSatFixView {
    pub header: Header,
    pub status: i8,
    pub service: u16,
    pub latitude: f64,
    pub longitude: f64,
    pub altitude: f64,
    pub position_covariance: [f64; 9],
    pub position_covariance_type: u8,
}

impl<'a> MessageView<'a> for NavSatFixView {
    const TYPE: &'static str = "sensor_msgs/NavSatFix";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let st = s.child(&["status"])?;
        Ok(NavSatFixView {
            header: header(&s)?,
            status: st.int(&["status"])? as i8,
            service: st.int(&["service"])? as u16,
            latitude: s.f64(&["latitude"])?,
            longitude: s.f64(&["longitude"])?,
            altitude: s.f64(&["altitude"])?,
            position_covariance: s.f64s(&["position_covariance"])?,
            position_covariance_type: s.int(&["position_covariance_type"])? as u8,
        })
    }
}

/// `nav_msgs/Odometry`: pose of `child_frame_id` in `header.frame_id`, twist in the child.
#[derive(Clone, Debug, PartialEq)]
pub struct OdometryView {
    pub header: Header,
    pub child_frame_id: String,
    pub position: [f64; 3],
    /// x y z w.
    pub orientation: [f64; 4],
    pub pose_covariance: [f64; 36],
    pub linear_velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
    pub twist_covariance: [f64; 36],
}

impl<'a> MessageView<'a> for OdometryView {
    const TYPE: &'static str = "nav_msgs/Odometry";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let pose_cov = s.child(&["pose"])?;
        let pose = pose_cov.child(&["pose"])?;
        let twist_cov = s.child(&["twist"])?;
        let twist = twist_cov.child(&["twist"])?;
        Ok(OdometryView {
            header: header(&s)?,
            child_frame_id: s.string(&["child_frame_id"])?,
            position: pose.vector3(&["position"])?,
            orientation: pose.quaternion(&["orientation"])?,
            pose_covariance: pose_cov.f64s(&["covariance"])?,
            linear_velocity: twist.vector3(&["linear"])?,
            angular_velocity: twist.vector3(&["angular"])?,
            twist_covariance: twist_cov.f64s(&["covariance"])?,
        })
    }
}

/// `geometry_msgs/TwistStamped`.
#[derive(Clone, Debug, PartialEq)]
pub struct TwistStampedView {
    pub header: Header,
    pub linear: [f64; 3],
    pub angular: [f64; 3],
}

impl<'a> MessageView<'a> for TwistStampedView {
    const TYPE: &'static str = "geometry_msgs/TwistStamped";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let t = s.child(&["twist"])?;
        Ok(TwistStampedView {
            header: header(&s)?,
            linear: t.vector3(&["linear"])?,
            angular: t.vector3(&["angular"])?,
        })
    }
}

/// One `geometry_msgs/TransformStamped`: pose of `child_frame_id` in `header.frame_id`.
#[derive(Clone, Debug, PartialEq)]
pub struct TransformView {
    pub header: Header,
    pub child_frame_id: String,
    pub translation: [f64; 3],
    /// x y z w.
    pub rotation: [f64; 4],
}

/// `tf2_msgs/TFMessage`.
#[derive(Clone, Debug, PartialEq)]
pub struct TfMessageView {
    pub transforms: Vec<TransformView>,
}

impl<'a> MessageView<'a> for TfMessageView {
    const TYPE: &'static str = "tf2_msgs/TFMessage";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let (items, _) = s.items(&["transforms"])?;
        let transforms = items
            .iter()
            .map(|t| {
                let tf = t.child(&["transform"])?;
                Ok(TransformView {
                    header: header(t)?,
                    child_frame_id: t.string(&["child_frame_id"])?,
                    translation: tf.vector3(&["translation"])?,
                    rotation: tf.quaternion(&["rotation"])?,
                })
            })
            .collect::<Result<Vec<_>, ViewError>>()?;
        Ok(TfMessageView { transforms })
    }
}
