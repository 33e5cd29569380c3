//! ROS calibration files: one camera_info YAML per camera (as `camera_calibration_parsers`
//! writes it) and the static transforms as `ros2 topic echo /tf_static` prints a
//! `tf2_msgs/TFMessage`, plus (written only) the `static_transform_publisher` command lines.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::value::{list, parse, At};
use super::yaml::write::scalar;
use crate::{CalibError, Calibration, CameraModel, Distortion};

/// The static transforms file of a ROS calibration folder.
pub const STATIC_TRANSFORMS_FILE: &str = "static_transforms.yaml";
/// The `static_transform_publisher` command lines (written, not read).
pub const PUBLISHERS_FILE: &str = "static_transform_publishers.sh";
const CAMERA_INFO: &str = "ROS camera_info";
const TRANSFORMS: &str = "ROS static transforms";

/// The file name of a camera's camera_info YAML: the frame with `/` and spaces replaced.
pub fn camera_info_file(frame: &str) -> String {
    let name: String = frame
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{name}.yaml")
}

/// One camera as `camera_calibration_parsers` writes it; `camera_name` carries the optical
/// frame (camera_info YAML has no frame_id).
pub fn write_camera_info(frame: &str, c: &CameraModel) -> String {
    let (model, d) = c.ros_distortion();
    let k = c.k_row_major();
    let p = [
        k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0,
    ];
    let block = |name: &str, rows: usize, cols: usize, data: &[f64]| {
        format!(
            "{name}:\n  rows: {rows}\n  cols: {cols}\n  data: {}\n",
            list(data.iter().copied())
        )
    };
    let mut out = format!(
        "image_width: {}\nimage_height: {}\ncamera_name: {}\n",
        c.width,
        c.height,
        scalar(frame)
    );
    out += &block("camera_matrix", 3, 3, &k);
    out += &format!("distortion_model: {model}\n");
    out += &block("distortion_coefficients", 1, d.len(), &d);
    out += &block(
        "rectification_matrix",
        3,
        3,
        &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    );
    out += &block("projection_matrix", 3, 4, &p);
    out
}

/// Reads one camera_info YAML: (camera_name, model). A plumb_bob D of zeros is
/// [`Distortion::None`].
pub fn read_camera_info(text: &str) -> Result<(String, CameraModel), CalibError> {
    let doc = parse(CAMERA_INFO, text)?;
    let root = At::root(CAMERA_INFO, &doc);
    let width = root
        .required("image_width", "the image width")?
        .u32("the image width")?;
    let height = root
        .required("image_height", "the image height")?
        .u32("the image height")?;
    let name = root
        .required("camera_name", "the camera name (its optical frame)")?
        .string("the camera name")?
        .to_owned();
    let k = root
        .required("camera_matrix", "{rows: 3, cols: 3, data: [9 numbers]}")?
        .required("data", "9 numbers, row-major")?;
    let k_values = k.numbers(Some(9), "row-major 3x3 camera matrix")?;
    let model = root
        .required("distortion_model", "plumb_bob, equidistant, ...")?
        .string("the distortion model")?;
    let d = match root.get("distortion_coefficients") {
        Some(d) => d
            .required("data", "the coefficients")?
            .numbers(None, "distortion coefficients")?,
        None => Vec::new(),
    };
    let mut kk = [0.0; 9];
    kk.copy_from_slice(&k_values);
    let mut camera =
        CameraModel::from_ros(width, height, model, &d, &kk).map_err(|e| k.error(e.to_string()))?;
    if matches!(camera.distortion, Distortion::PlumbBob { .. })
        && camera.distortion.coefficients().iter().all(|&v| v == 0.0)
    {
        camera.distortion = Distortion::None;
    }
    Ok((name, camera))
}

/// The static transforms of `cal` as a `tf2_msgs/TFMessage` in YAML (edges in order).
pub fn write_static_transforms(cal: &Calibration) -> String {
    let mut out = format!(
        "# {}: tf2_msgs/TFMessage as `ros2 topic echo /tf_static` prints it\ntransforms:\n",
        cal.source.replace('\n', " ")
    );
    if cal.graph.edges().is_empty() {
        return out.replace("transforms:\n", "transforms: []\n");
    }
    for e in cal.graph.edges() {
        let t = e.child_in_parent.translation.vector;
        let q = e.child_in_parent.rotation.coords;
        let n = crate::formats::yaml::write::number;
        out += &format!(
            "- header:\n    stamp: {{sec: 0, nanosec: 0}}\n    frame_id: {}\n  child_frame_id: {}\n  transform:\n    translation: {{x: {}, y: {}, z: {}}}\n    rotation: {{x: {}, y: {}, z: {}, w: {}}}\n",
            scalar(&e.parent),
            scalar(&e.child),
            n(t.x), n(t.y), n(t.z),
            n(q[0]), n(q[1]), n(q[2]), n(q[3])
        );
    }
    out
}

/// One `ros2 run tf2_ros static_transform_publisher` command line per transform.
pub fn write_publishers(cal: &Calibration) -> String {
    let n = crate::formats::yaml::write::number;
    let quote = |s: &str| format!("'{}'", s.replace('\'', "'\\''"));
    let mut out = String::from("#!/bin/sh\n# The static transforms, one publisher each (ROS 2).\n");
    for e in cal.graph.edges() {
        let t = e.child_in_parent.translation.vector;
        let q = e.child_in_parent.rotation.coords;
        out += &format!(
            "ros2 run tf2_ros static_transform_publisher --x {} --y {} --z {} --qx {} --qy {} --qz {} --qw {} --frame-id {} --child-frame-id {} &\n",
            n(t.x), n(t.y), n(t.z), n(q[0]), n(q[1]), n(q[2]), n(q[3]),
            quote(&e.parent), quote(&e.child)
        );
    }
    out + "wait\n"
}

/// Reads a static transforms YAML: (parent, child, pose of child in parent) in order.
pub fn read_static_transforms(
    text: &str,
) -> Result<Vec<(String, String, Isometry3<f64>)>, CalibError> {
    let doc = parse(TRANSFORMS, text)?;
    let root = At::root(TRANSFORMS, &doc);
    let list = root.required("transforms", "a list of geometry_msgs/TransformStamped")?;
    let Some(items) = list.value.as_sequence() else {
        return Err(list.error("expected a list of geometry_msgs/TransformStamped"));
    };
    let mut out = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let at = At {
            format: TRANSFORMS,
            value: item,
            path: format!("transforms[{i}]"),
        };
        let parent = at
            .required("header", "{frame_id: ...}")?
            .required("frame_id", "the parent frame")?
            .string("the parent frame")?;
        let child = at
            .required("child_frame_id", "the child frame")?
            .string("the child frame")?;
        let tf = at.required("transform", "{translation, rotation}")?;
        let t = tf.required("translation", "{x, y, z}")?;
        let r = tf.required("rotation", "{x, y, z, w}")?;
        let c = |a: &At<'_>, k: &str| a.required(k, "a number")?.f64(k);
        let q = Quaternion::new(c(&r, "w")?, c(&r, "x")?, c(&r, "y")?, c(&r, "z")?);
        if (q.norm() - 1.0).abs() > 1e-3 {
            return Err(r.error(format!(
                "expected a unit quaternion, found norm {}",
                q.norm()
            )));
        }
        let pose = Isometry3::from_parts(
            Translation3::new(c(&t, "x")?, c(&t, "y")?, c(&t, "z")?),
            UnitQuaternion::from_quaternion(q),
        );
        out.push((parent.to_owned(), child.to_owned(), pose));
    }
    Ok(out)
}
