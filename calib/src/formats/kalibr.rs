//! Kalibr's `camchain.yaml` (`camchain-imucam.yaml` with `T_cam_imu`), with a LiDAR
//! extension: `lidarN: {rostopic, T_lidar_imu}` (or `T_lidar_cam0` where there is no IMU).
//!
//! Kalibr names no frames; this writer puts each frame in the `rostopic` of its sensor
//! (`/<frame>/image_raw`, `/<frame>/points`, and an `imu0: {rostopic: /<frame>}` entry),
//! and the reader takes the frame back from there (else `camN`, `lidarN`, `imu0`).

use std::collections::BTreeMap;

use nalgebra::Isometry3;

use super::value::{list, matrix4_rows, parse, At};
use super::yaml::write::scalar;
use crate::{CalibError, Calibration, CameraModel, Distortion};

const KALIBR: &str = "Kalibr camchain";
/// `Calibration::source` of a calibration read from a camchain.
pub const KALIBR_SOURCE: &str = "Kalibr camchain";

/// The sensors of `cal` a camchain describes: cameras (by name), the IMU and the LiDARs.
#[derive(Clone, Debug, Default)]
pub struct KalibrSensors {
    /// Optical frames of cam0, cam1, ...
    pub cameras: Vec<String>,
    /// The IMU frame, if any.
    pub imu: Option<String>,
    /// LiDAR frames.
    pub lidars: Vec<String>,
}

/// Writes `sensors` of `cal` as a camchain. Kalibr's radtan has no k3 and its pinhole no
/// skew: a nonzero one is refused (`lossy` false) or dropped (`lossy` true; the caller says
/// so).
pub fn write_kalibr(cal: &Calibration, sensors: &KalibrSensors) -> Result<String, CalibError> {
    let export = |reason: String| CalibError::Export {
        format: KALIBR,
        reason,
    };
    if sensors.cameras.is_empty() {
        return Err(export("a camchain needs at least one camera".into()));
    }
    let mut out = format!(
        "# {}: Kalibr camchain (calib/README.md)\n",
        cal.source.replace('\n', " ")
    );
    for (i, frame) in sensors.cameras.iter().enumerate() {
        let c = cal
            .cameras
            .get(frame)
            .ok_or_else(|| export(format!("no camera model for `{frame}`")))?;
        let (model, d) = match c.distortion {
            Distortion::None => ("radtan", vec![0.0; 4]),
            Distortion::PlumbBob { k1, k2, p1, p2, .. } => ("radtan", vec![k1, k2, p1, p2]),
            Distortion::Equidistant { k1, k2, k3, k4 } => ("equidistant", vec![k1, k2, k3, k4]),
        };
        out += &format!("cam{i}:\n  camera_model: pinhole\n");
        out += &format!("  intrinsics: {}\n", list([c.fx, c.fy, c.cx, c.cy]));
        out += &format!(
            "  distortion_model: {model}\n  distortion_coeffs: {}\n",
            list(d)
        );
        out += &format!("  resolution: [{}, {}]\n", c.width, c.height);
        out += &format!("  rostopic: {}\n", scalar(&format!("/{frame}/image_raw")));
        if i > 0 {
            let t = cal.graph.pose(&sensors.cameras[i - 1], frame)?;
            out += &format!("  T_cn_cnm1:\n{}", matrix4_rows(&t, "  "));
        }
        if let Some(imu) = &sensors.imu {
            let t = cal.graph.pose(imu, frame)?;
            out += &format!(
                "  T_cam_imu:\n{}  timeshift_cam_imu: 0.0\n",
                matrix4_rows(&t, "  ")
            );
        }
    }
    if let Some(imu) = &sensors.imu {
        out += &format!("imu0:\n  rostopic: {}\n", scalar(&format!("/{imu}")));
    }
    for (i, lidar) in sensors.lidars.iter().enumerate() {
        out += &format!(
            "lidar{i}:\n  rostopic: {}\n",
            scalar(&format!("/{lidar}/points"))
        );
        match &sensors.imu {
            Some(imu) => {
                let t = cal.graph.pose(imu, lidar)?;
                out += &format!("  T_lidar_imu:\n{}", matrix4_rows(&t, "  "));
            }
            None => {
                let t = cal.graph.pose(&sensors.cameras[0], lidar)?;
                out += &format!("  T_lidar_cam0:\n{}", matrix4_rows(&t, "  "));
            }
        }
    }
    Ok(out)
}

fn frame_of(topic: Option<&str>, prefix_strip: &str, default: String) -> String {
    topic
        .and_then(|t| t.strip_prefix('/'))
        .and_then(|t| {
            if prefix_strip.is_empty() {
                Some(t)
            } else {
                t.strip_suffix(prefix_strip)
            }
        })
        .filter(|f| !f.is_empty())
        .map(str::to_owned)
        .unwrap_or(default)
}

/// Reads a camchain: cameras chained by `T_cn_cnm1`, or hung from the IMU by `T_cam_imu`
/// where every camera has one; LiDARs by `T_lidar_imu` / `T_lidar_cam0`.
pub fn read_kalibr(text: &str) -> Result<Calibration, CalibError> {
    let doc = parse(KALIBR, text)?;
    let root = At::root(KALIBR, &doc);
    let Some(map) = doc.as_mapping() else {
        return Err(root.error("expected a mapping with cam0, cam1, ..."));
    };
    for key in map.keys() {
        let k = key.as_str().unwrap_or("");
        let known = ["cam", "lidar", "imu"].iter().any(|p| {
            k.strip_prefix(p)
                .is_some_and(|n| n.parse::<usize>().is_ok())
        });
        if !known {
            return Err(root.error(format!("unknown key `{k}`; expected camN, imu0 or lidarN")));
        }
    }
    let mut cal = Calibration::new(KALIBR_SOURCE);
    let imu = root.get("imu0").map(|i| {
        let topic = i
            .get("rostopic")
            .and_then(|t| t.value.as_str().map(str::to_owned));
        frame_of(topic.as_deref(), "", "imu0".into())
    });
    let mut cams: Vec<(String, At<'_>)> = Vec::new();
    for i in 0.. {
        let Some(cam) = root.get(&format!("cam{i}")) else {
            break;
        };
        let topic = cam
            .get("rostopic")
            .map(|t| t.string("the image topic"))
            .transpose()?;
        cams.push((frame_of(topic, "/image_raw", format!("cam{i}")), cam));
    }
    if cams.is_empty() {
        return Err(root
            .required("cam0", "the first camera")
            .err()
            .unwrap_or_else(|| root.error("no cam0")));
    }
    let mut names: BTreeMap<String, String> = BTreeMap::new();
    for (i, (frame, cam)) in cams.iter().enumerate() {
        if let Some(first) = names.insert(frame.clone(), cam.path.clone()) {
            return Err(cam.error(format!("frame `{frame}` is already used by {first}")));
        }
        cal.cameras.insert(frame.clone(), read_camera(cam)?);
        let t_cam_imu = cam.get("T_cam_imu");
        match (&imu, t_cam_imu) {
            (Some(imu), Some(t)) => {
                let m = t.matrix4("x_cam = T x_imu")?;
                cal.graph
                    .try_insert(imu, frame, m.inverse())
                    .map_err(|e| t.error(e.to_string()))?;
            }
            _ if i > 0 => {
                let t = cam.required("T_cn_cnm1", "the pose of the previous camera in this one")?;
                let m: Isometry3<f64> = t.matrix4("x_cn = T x_cn-1")?;
                cal.graph
                    .try_insert(&cams[i - 1].0, frame, m.inverse())
                    .map_err(|e| t.error(e.to_string()))?;
            }
            _ => {}
        }
    }
    for i in 0.. {
        let Some(lidar) = root.get(&format!("lidar{i}")) else {
            break;
        };
        let topic = lidar
            .get("rostopic")
            .map(|t| t.string("the point cloud topic"))
            .transpose()?;
        let frame = frame_of(topic, "/points", format!("lidar{i}"));
        let (parent, t) = match (&imu, lidar.get("T_lidar_imu")) {
            (Some(imu), Some(t)) => (imu.clone(), t),
            _ => (
                cams[0].0.clone(),
                lidar.required(
                    "T_lidar_cam0",
                    "the pose of cam0 in the LiDAR (or T_lidar_imu)",
                )?,
            ),
        };
        let m = t.matrix4("x_lidar = T x_parent")?;
        cal.graph
            .try_insert(&parent, &frame, m.inverse())
            .map_err(|e| t.error(e.to_string()))?;
    }
    Ok(cal)
}

fn read_camera(cam: &At<'_>) -> Result<CameraModel, CalibError> {
    let model = cam.required("camera_model", "pinhole")?;
    if model.string("the camera model")? != "pinhole" {
        return Err(model.error(format!(
            "unsupported camera model `{}`; expected pinhole",
            model.string("")?
        )));
    }
    let k = cam.required("intrinsics", "[fu, fv, pu, pv]")?;
    let i = k.numbers(Some(4), "fu fv pu pv")?;
    let res = cam.required("resolution", "[width, height]")?;
    let r = res.numbers(Some(2), "width height")?;
    let size =
        |v: f64| (v.fract() == 0.0 && v >= 1.0 && v <= f64::from(u32::MAX)).then_some(v as u32);
    let (Some(w), Some(h)) = (size(r[0]), size(r[1])) else {
        return Err(res.error("expected a whole width and height >= 1"));
    };
    let dm = cam.required("distortion_model", "radtan or equidistant")?;
    let dc = cam.required("distortion_coeffs", "4 numbers")?;
    let d = dc.numbers(Some(4), "distortion coefficients")?;
    let distortion = match dm.string("the distortion model")? {
        "radtan" if d.iter().all(|&v| v == 0.0) => Distortion::None,
        "radtan" => Distortion::PlumbBob {
            k1: d[0],
            k2: d[1],
            p1: d[2],
            p2: d[3],
            k3: 0.0,
        },
        "equidistant" => Distortion::Equidistant {
            k1: d[0],
            k2: d[1],
            k3: d[2],
            k4: d[3],
        },
        "none" => Distortion::None,
        other => {
            return Err(dm.error(format!(
                "unsupported distortion model `{other}`; expected radtan, equidistant or none"
            )))
        }
    };
    let kk = [i[0], 0.0, i[2], 0.0, i[1], i[3], 0.0, 0.0, 1.0];
    CameraModel::from_k(w, h, &kk, distortion).map_err(|e| k.error(e.to_string()))
}
