//! The bundled reference calibration of the Copernicus rig
//! (`manifests/copernicus/calibration.yaml`), and its frames matched to a run's roles.

use std::collections::BTreeMap;

use crate::{load_yaml, CalibError, Calibration, CameraModel};

/// `manifests/copernicus/calibration.yaml`, bundled in the binary.
pub const REFERENCE_YAML: &str = include_str!("../../manifests/copernicus/calibration.yaml");

/// The vehicle frame of the reference.
pub const REFERENCE_VEHICLE_FRAME: &str = "base_link";

/// The reference frame of each sensor role (role name, frame).
pub const REFERENCE_ROLE_FRAMES: &[(&str, &str)] = &[
    ("rgb", "rgb_camera_optical"),
    ("ir", "ir_camera_optical"),
    ("velodyne", "velodyne"),
    ("mid360", "livox_mid360"),
    ("hap", "livox_hap"),
    ("imu", "imu_link"),
    ("gnss", "gnss_link"),
];

/// The bundled reference calibration, checked against the schema; every transform of it
/// must have a provenance (optional in user files, required here).
pub fn reference() -> Result<Calibration, CalibError> {
    let wrap = |e: CalibError| CalibError::File {
        file: "manifests/copernicus/calibration.yaml (bundled)".to_owned(),
        source: Box::new(e),
    };
    let cal = load_yaml(REFERENCE_YAML).map_err(wrap)?;
    let missing: Vec<String> = cal
        .graph
        .edges()
        .iter()
        .enumerate()
        .filter(|(_, e)| !cal.provenance.contains_key(&e.child))
        .map(|(i, e)| {
            format!(
                "transforms[{i}].provenance: missing for `{}` -> `{}`",
                e.parent, e.child
            )
        })
        .collect();
    if !missing.is_empty() {
        return Err(wrap(CalibError::Schema { problems: missing }));
    }
    Ok(cal)
}

/// The reference with its frames renamed to a run's: `role_frames` maps role names (`rgb`,
/// `velodyne`...) to the run's frame of that role, `vehicle` is the run's vehicle frame.
/// Roles the reference does not know are ignored; frames of roles the run lacks keep their
/// reference name.
pub fn reference_for(
    role_frames: &BTreeMap<String, String>,
    vehicle: &str,
) -> Result<Calibration, CalibError> {
    let cal = reference()?;
    let mut names = BTreeMap::new();
    names.insert(REFERENCE_VEHICLE_FRAME.to_owned(), vehicle.to_owned());
    for (role, frame) in REFERENCE_ROLE_FRAMES {
        if let Some(run_frame) = role_frames.get(*role) {
            names.insert((*frame).to_owned(), run_frame.clone());
        }
    }
    cal.renamed(&names)
}

/// `camera` for images of `width` x `height` taken through the same lens (a binned or
/// resized image): focal lengths scaled by `width / camera.width`, the principal point's
/// offset from the image centre scaled likewise (the synthetic rig's rule), distortion
/// unchanged (it acts on normalised coordinates). The same camera where the size is its own.
pub fn scaled_camera(
    camera: &CameraModel,
    width: u32,
    height: u32,
) -> Result<CameraModel, CalibError> {
    if (width, height) == (camera.width, camera.height) {
        return Ok(camera.clone());
    }
    let s = f64::from(width) / f64::from(camera.width);
    let centre = |n: u32| (f64::from(n) - 1.0) / 2.0;
    let k = [
        camera.fx * s,
        camera.skew * s,
        centre(width) + (camera.cx - centre(camera.width)) * s,
        0.0,
        camera.fy * s,
        centre(height) + (camera.cy - centre(camera.height)) * s,
        0.0,
        0.0,
        1.0,
    ];
    CameraModel::from_k(width, height, &k, camera.distortion)
}
