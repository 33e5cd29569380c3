//! A calibration from what a ROS recording carries: /tf_static and camera_info.

use nalgebra::Isometry3;

use crate::{CalibError, Calibration, CameraModel};

/// `Calibration::source` of a calibration built by [`from_ros`].
pub const ROS_SOURCE: &str = "ROS /tf_static and camera_info";

/// One camera_info: (frame_id, width, height, distortion_model, D, K).
pub type CameraInfoFields = (String, u32, u32, String, Vec<f64>, [f64; 9]);

/// One transform: (parent, child, pose of child in parent).
pub type TransformFields = (String, String, Isometry3<f64>);

/// Builds a calibration from /tf_static transforms (parent, child, pose of child in parent)
/// and camera_info (frame_id, width, height, distortion_model, D, K).
///
/// Frame ids lose a leading `/` (ROS1 tf_prefix style), as tf2 does. A transform given again
/// between the same two frames replaces the earlier one (latched /tf_static is often
/// recorded more than once). camera_info given more than once for a frame must agree.
pub fn from_ros(
    transforms: &[TransformFields],
    camera_infos: &[CameraInfoFields],
) -> Result<Calibration, CalibError> {
    let mut cal = Calibration::new(ROS_SOURCE);
    for (parent, child, pose) in transforms {
        cal.graph
            .try_insert(frame_id(parent), frame_id(child), *pose)?;
    }
    for (frame, width, height, model, d, k) in camera_infos {
        let id = frame_id(frame);
        let wrap = |source: CalibError| CalibError::CameraInfo {
            frame: frame.clone(),
            source: Box::new(source),
        };
        if id.is_empty() {
            return Err(wrap(CalibError::BadIntrinsics {
                reason: "empty frame_id".to_owned(),
            }));
        }
        let camera = CameraModel::from_ros(*width, *height, model, d, k).map_err(wrap)?;
        match cal.cameras.get(id) {
            Some(known) if *known != camera => {
                return Err(CalibError::ConflictingCameraInfo {
                    frame: id.to_owned(),
                })
            }
            Some(_) => {}
            None => {
                cal.cameras.insert(id.to_owned(), camera);
            }
        }
    }
    Ok(cal)
}

/// The transforms and camera_info fields of `cal`, as [`from_ros`] takes them (edges in
/// order, cameras by frame name).
pub fn to_ros(cal: &Calibration) -> (Vec<TransformFields>, Vec<CameraInfoFields>) {
    let transforms = cal
        .graph
        .edges()
        .iter()
        .map(|e| (e.parent.clone(), e.child.clone(), e.child_in_parent))
        .collect();
    let infos = cal
        .cameras
        .iter()
        .map(|(frame, c)| {
            let (model, d) = c.ros_distortion();
            (
                frame.clone(),
                c.width,
                c.height,
                model.to_owned(),
                d,
                c.k_row_major(),
            )
        })
        .collect();
    (transforms, infos)
}

/// A frame id without its leading `/`.
fn frame_id(id: &str) -> &str {
    id.strip_prefix('/').unwrap_or(id)
}
