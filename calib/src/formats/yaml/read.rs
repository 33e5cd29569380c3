//! Reading the calibration YAML, with errors that name the key path.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use serde_yaml::Value;

use super::node::{error_at, Map, Node};
use super::{FORMAT_VERSION, MODEL_EQUIDISTANT, MODEL_NONE, MODEL_PLUMB_BOB, QUATERNION_TOLERANCE};
use crate::calibration::Provenance;
use crate::{CalibError, Calibration, CameraModel, Distortion};

const TOP_KEYS: &[&str] = &["version", "rig", "transforms", "cameras"];
const TRANSFORM_KEYS: &[&str] = &[
    "parent",
    "child",
    "translation",
    "rotation",
    "rpy_deg",
    "provenance",
];
const PROVENANCE_KEYS: &[&str] = &[
    "method",
    "date",
    "sigma_translation_m",
    "sigma_rotation_deg",
];
const CAMERA_KEYS: &[&str] = &["width", "height", "model", "K", "D"];

/// Reads a calibration from the YAML format described in the crate README; `rig` becomes
/// [`Calibration::source`]. Errors name the key path and what was expected there.
pub fn read_yaml(text: &str) -> Result<Calibration, CalibError> {
    let value: Value = serde_yaml::from_str(text).map_err(|e| CalibError::YamlSyntax {
        message: e.to_string(),
    })?;
    let root = Node {
        value: &value,
        path: String::new(),
    };
    let top = root.mapping(TOP_KEYS)?;
    if let Some(version) = top.get("version") {
        let found = match version.value {
            Value::Number(n) => n.as_u64(),
            _ => None,
        };
        if found != Some(FORMAT_VERSION) {
            return Err(version.error(format!(
                "unsupported version; this reader knows version {FORMAT_VERSION}"
            )));
        }
    }
    let rig = top.required("rig", "the rig name (a string)")?;
    let mut cal = Calibration::new(rig.string("the rig name (a string)")?);
    read_transforms(&top, &mut cal)?;
    if let Some(cameras) = top.get("cameras") {
        cal.cameras = read_cameras(&cameras)?;
    }
    Ok(cal)
}

fn read_transforms(top: &Map<'_>, cal: &mut Calibration) -> Result<(), CalibError> {
    let what = "a list of transforms {parent, child, translation, rotation | rpy_deg}";
    let list = top.required("transforms", what)?;
    // Where each frame pair was first given, to refuse a second transform between them.
    let mut pairs: BTreeMap<(String, String), String> = BTreeMap::new();
    for (i, item) in list.sequence(what)?.iter().enumerate() {
        let node = Node {
            value: item,
            path: format!("{}[{i}]", list.path),
        };
        let map = node.mapping(TRANSFORM_KEYS)?;
        let parent = map.required("parent", "the parent frame name")?;
        let parent = parent.string("the parent frame name")?;
        let child = map.required("child", "the child frame name")?;
        let child = child.string("the child frame name")?;
        if parent == child {
            return Err(node.error(format!("parent and child are both `{parent}`")));
        }
        let key = if parent < child {
            (parent.to_owned(), child.to_owned())
        } else {
            (child.to_owned(), parent.to_owned())
        };
        if let Some(first) = pairs.get(&key) {
            return Err(node.error(format!(
                "a transform between `{parent}` and `{child}` is already given at {first}"
            )));
        }
        pairs.insert(key, node.path.clone());
        let translation = map.required("translation", "[x, y, z] in metres")?;
        let t = translation.numbers(Some(3), "x y z, metres")?;
        let rotation = read_rotation(&map)?;
        let pose = Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), rotation);
        cal.graph
            .try_insert(parent, child, pose)
            .map_err(|e| node.error(e.to_string()))?;
        if let Some(p) = map.get("provenance") {
            if cal.provenance.contains_key(child) {
                return Err(p.error(format!(
                    "a provenance for child `{child}` is already given (provenance is kept per \
                     child frame, as in a tf tree)"
                )));
            }
            cal.provenance
                .insert(child.to_owned(), read_provenance(&p)?);
        }
    }
    Ok(())
}

fn read_provenance(node: &Node<'_>) -> Result<Provenance, CalibError> {
    let map = node.mapping(PROVENANCE_KEYS)?;
    let method = map.required("method", "how the transform was obtained (a string)")?;
    let method = method.string("how the transform was obtained (a string)")?;
    let date_what = "the date as YYYY-MM-DD (a string)";
    let date_node = map.required("date", date_what)?;
    let date = date_node.string(date_what)?;
    let is_date = date.len() == 10
        && date.char_indices().all(|(i, c)| {
            if i == 4 || i == 7 {
                c == '-'
            } else {
                c.is_ascii_digit()
            }
        });
    if !is_date {
        return Err(date_node.error(format!("expected {date_what}, found {date:?}")));
    }
    let sigmas = |key: &str, what: &str| -> Result<[f64; 3], CalibError> {
        let n = map.required(key, &format!("3 numbers ({what})"))?;
        let v = n.numbers(Some(3), what)?;
        if v.iter().any(|x| *x < 0.0) {
            return Err(n.error(format!("expected 3 numbers >= 0 ({what})")));
        }
        Ok([v[0], v[1], v[2]])
    };
    Ok(Provenance {
        method: method.to_owned(),
        date: date.to_owned(),
        sigma_translation_m: sigmas("sigma_translation_m", "x y z, metres")?,
        sigma_rotation_deg: sigmas("sigma_rotation_deg", "roll pitch yaw, degrees")?,
    })
}

/// `rotation` (quaternion x y z w) or `rpy_deg` (roll pitch yaw, degrees), exactly one.
fn read_rotation(map: &Map<'_>) -> Result<UnitQuaternion<f64>, CalibError> {
    match (map.get("rotation"), map.get("rpy_deg")) {
        (Some(_), Some(_)) => Err(error_at(
            map.path(),
            "give either rotation or rpy_deg, not both",
        )),
        (None, None) => Err(map.missing(
            "rotation",
            "a quaternion [x, y, z, w] (or rpy_deg [roll, pitch, yaw] in degrees)",
        )),
        (Some(q), None) => {
            let c = q.numbers(Some(4), "x y z w")?;
            let raw = Quaternion::new(c[3], c[0], c[1], c[2]);
            let norm = raw.norm();
            let near_unit = (norm - 1.0).abs() <= QUATERNION_TOLERANCE;
            if !near_unit {
                return Err(q.error(format!(
                    "expected a unit quaternion (x y z w), found norm {norm} (more than \
                     {QUATERNION_TOLERANCE} from 1)"
                )));
            }
            Ok(UnitQuaternion::from_quaternion(raw))
        }
        (None, Some(rpy)) => {
            let a = rpy.numbers(Some(3), "roll pitch yaw, degrees")?;
            Ok(UnitQuaternion::from_euler_angles(
                a[0].to_radians(),
                a[1].to_radians(),
                a[2].to_radians(),
            ))
        }
    }
}

fn read_cameras(node: &Node<'_>) -> Result<BTreeMap<String, CameraModel>, CalibError> {
    let Value::Mapping(mapping) = node.value else {
        return Err(node.error("expected a mapping from optical frame name to camera"));
    };
    let mut cameras = BTreeMap::new();
    for (key, value) in mapping {
        let Value::String(frame) = key else {
            return Err(node.error("camera keys must be frame names (strings)"));
        };
        let camera = Node {
            value,
            path: format!("{}.{frame}", node.path),
        };
        cameras.insert(frame.clone(), read_camera(&camera)?);
    }
    Ok(cameras)
}

fn read_camera(node: &Node<'_>) -> Result<CameraModel, CalibError> {
    let map = node.mapping(CAMERA_KEYS)?;
    let width = map.required("width", "the image width in pixels")?;
    let width = width.positive_u32("the image width in pixels")?;
    let height = map.required("height", "the image height in pixels")?;
    let height = height.positive_u32("the image height in pixels")?;
    let models = "plumb_bob, equidistant or none";
    let model_node = map.required("model", models)?;
    let model = model_node.string(models)?;
    let k_node = map.required("K", "9 numbers (row-major fx s cx 0 fy cy 0 0 1)")?;
    let k = k_node.numbers(Some(9), "row-major fx s cx 0 fy cy 0 0 1")?;
    let d_node = map.get("D");
    let distortion = match model {
        MODEL_PLUMB_BOB => {
            let d = required_d(&map, d_node, 5, "k1 k2 p1 p2 k3")?;
            Distortion::PlumbBob {
                k1: d[0],
                k2: d[1],
                p1: d[2],
                p2: d[3],
                k3: d[4],
            }
        }
        MODEL_EQUIDISTANT => {
            let d = required_d(&map, d_node, 4, "k1 k2 k3 k4")?;
            Distortion::Equidistant {
                k1: d[0],
                k2: d[1],
                k3: d[2],
                k4: d[3],
            }
        }
        MODEL_NONE => {
            if let Some(d) = d_node {
                d.numbers(Some(0), "none for model none")?;
            }
            Distortion::None
        }
        other => {
            return Err(
                model_node.error(format!("unknown camera model `{other}`; expected {models}"))
            )
        }
    };
    let k: [f64; 9] = [k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8]];
    CameraModel::from_k(width, height, &k, distortion).map_err(|e| k_node.error(e.to_string()))
}

fn required_d(
    map: &Map<'_>,
    d: Option<Node<'_>>,
    count: usize,
    what: &str,
) -> Result<Vec<f64>, CalibError> {
    match d {
        Some(d) => d.numbers(Some(count), what),
        None => Err(map.missing("D", &format!("{count} numbers ({what})"))),
    }
}
