//! Conversion between the calibration formats, files and folders: the format of an input
//! detected from what it holds, what each format cannot carry said in words.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::kalibr::{read_kalibr, write_kalibr, KalibrSensors};
use super::kitti::{CAM_TO_CAM_FILE, IMU_TO_VELO_FILE, KITTI_CAMERAS, VELO_TO_CAM_FILE};
use super::ros_files::{
    camera_info_file, read_camera_info, read_static_transforms, write_camera_info,
    write_publishers, write_static_transforms, PUBLISHERS_FILE, STATIC_TRANSFORMS_FILE,
};
use super::urdf::{read_urdf, write_urdf};
use crate::{
    load_yaml, read_kitti, write_kitti, write_yaml, CalibError, Calibration, Distortion,
    KittiCalibFiles, KittiFrameNames,
};

/// A calibration format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Format {
    /// The project's YAML (one file).
    Yaml,
    /// KITTI raw calib files (a folder).
    Kitti,
    /// Kalibr camchain (one file).
    Kalibr,
    /// ROS camera_info YAMLs + static transforms (a folder).
    Ros,
    /// URDF links and fixed joints (one file).
    Urdf,
}

impl Format {
    /// Every format.
    pub const ALL: [Format; 5] = [
        Format::Yaml,
        Format::Kitti,
        Format::Kalibr,
        Format::Ros,
        Format::Urdf,
    ];

    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Yaml => "yaml",
            Format::Kitti => "kitti",
            Format::Kalibr => "kalibr",
            Format::Ros => "ros",
            Format::Urdf => "urdf",
        }
    }

    /// The format of a name.
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether it is written as a folder of files.
    pub fn is_folder(self) -> bool {
        matches!(self, Format::Kitti | Format::Ros)
    }
}

/// Files of one calibration in one format: (relative name, contents), and what the format
/// could not carry, one sentence each.
#[derive(Clone, Debug, Default)]
pub struct Written {
    /// Files, by name relative to the output (one entry with an empty name for one-file
    /// formats).
    pub files: Vec<(String, String)>,
    /// What was lost, in words.
    pub lost: Vec<String>,
    /// Frames renamed on the way (our name -> the format's), e.g. KITTI's `cam00`.
    pub renamed: BTreeMap<String, String>,
}

fn io(path: &Path, e: std::io::Error) -> CalibError {
    CalibError::Io {
        file: path.display().to_string(),
        message: e.to_string(),
    }
}

fn in_file(path: &Path, e: CalibError) -> CalibError {
    match e {
        CalibError::File { .. } | CalibError::Io { .. } => e,
        e => CalibError::File {
            file: path.display().to_string(),
            source: Box::new(e),
        },
    }
}

fn read_text(path: &Path) -> Result<String, CalibError> {
    std::fs::read_to_string(path).map_err(|e| io(path, e))
}

/// The format of `path`: a folder with `calib_cam_to_cam.txt` is KITTI, one with
/// `static_transforms.yaml` ROS; a file is told by its contents (`<` URDF, `cam0:` Kalibr,
/// `image_width` or `child_frame_id` ROS, `transforms` + `rig` ours) or its name
/// (`calib_*.txt` KITTI, `.urdf`).
pub fn detect(path: &Path) -> Result<Format, CalibError> {
    let unknown = |why: &str| CalibError::Io {
        file: path.display().to_string(),
        message: format!("cannot tell the calibration format ({why}); give --from"),
    };
    if path.is_dir() {
        if path.join(CAM_TO_CAM_FILE).is_file() {
            return Ok(Format::Kitti);
        }
        if path.join(STATIC_TRANSFORMS_FILE).is_file() {
            return Ok(Format::Ros);
        }
        return Err(unknown(&format!(
            "a folder with neither {CAM_TO_CAM_FILE} nor {STATIC_TRANSFORMS_FILE}"
        )));
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.starts_with("calib_") && name.ends_with(".txt") {
        return Ok(Format::Kitti);
    }
    let text = read_text(path)?;
    let trimmed = text.trim_start();
    if trimmed.starts_with('<') || name.ends_with(".urdf") {
        return Ok(Format::Urdf);
    }
    let top: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with([' ', '\t', '#', '-']) && l.contains(':'))
        .filter_map(|l| l.split(':').next())
        .collect();
    if top.contains(&"cam0") {
        Ok(Format::Kalibr)
    } else if top.contains(&"image_width") || text.contains("child_frame_id") {
        Ok(Format::Ros)
    } else if top.contains(&"transforms") || top.contains(&"rig") {
        Ok(Format::Yaml)
    } else {
        Err(unknown("no key of a known format at the top level"))
    }
}

/// Reads the calibration at `path` in `format` (a file or, for KITTI and ROS, a folder or
/// one of its files). Errors name the file.
pub fn read(path: &Path, format: Format) -> Result<Calibration, CalibError> {
    let folder = |p: &Path| -> PathBuf {
        if p.is_dir() {
            p.to_path_buf()
        } else {
            p.parent().map(Path::to_path_buf).unwrap_or_default()
        }
    };
    match format {
        Format::Yaml => load_yaml(&read_text(path)?).map_err(|e| in_file(path, e)),
        Format::Kalibr => read_kalibr(&read_text(path)?).map_err(|e| in_file(path, e)),
        Format::Urdf => read_urdf(&read_text(path)?).map_err(|e| in_file(path, e)),
        Format::Kitti => {
            let dir = folder(path);
            let files = KittiCalibFiles {
                cam_to_cam: read_text(&dir.join(CAM_TO_CAM_FILE))?,
                velo_to_cam: read_text(&dir.join(VELO_TO_CAM_FILE))?,
                imu_to_velo: std::fs::read_to_string(dir.join(IMU_TO_VELO_FILE)).ok(),
            };
            read_kitti(&files, &KittiFrameNames::default()).map_err(|e| in_file(&dir, e))
        }
        Format::Ros => {
            if path.is_file() && !path.ends_with(STATIC_TRANSFORMS_FILE) {
                let text = read_text(path)?;
                if !text.contains("child_frame_id") {
                    let mut cal = Calibration::new("ROS camera_info");
                    let (name, camera) = read_camera_info(&text).map_err(|e| in_file(path, e))?;
                    cal.cameras.insert(name, camera);
                    return Ok(cal);
                }
            }
            let dir = folder(path);
            let tf = dir.join(STATIC_TRANSFORMS_FILE);
            let transforms =
                read_static_transforms(&read_text(&tf)?).map_err(|e| in_file(&tf, e))?;
            let mut cal = Calibration::new("ROS calibration files");
            for (p, c, pose) in transforms {
                cal.graph
                    .try_insert(&p, &c, pose)
                    .map_err(|e| in_file(&tf, e))?;
            }
            let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
                .map_err(|e| io(&dir, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension().is_some_and(|x| x == "yaml")
                        && !p.ends_with(STATIC_TRANSFORMS_FILE)
                })
                .collect();
            entries.sort();
            for p in entries {
                let (name, camera) =
                    read_camera_info(&read_text(&p)?).map_err(|e| in_file(&p, e))?;
                if cal.cameras.insert(name.clone(), camera).is_some() {
                    return Err(in_file(
                        &p,
                        CalibError::ConflictingCameraInfo { frame: name },
                    ));
                }
            }
            Ok(cal)
        }
    }
}

fn looks_like(frame: &str, words: &[&str]) -> bool {
    let f = frame.to_ascii_lowercase();
    words.iter().any(|w| f.contains(w))
}

const LIDAR_WORDS: &[&str] = &[
    "velodyne", "lidar", "livox", "mid360", "hap", "ouster", "hesai",
];

/// The IMU frame of `cal`: `imu` itself, else the first frame whose name holds `imu`.
pub fn imu_frame(cal: &Calibration) -> Option<String> {
    let frames = cal.graph.frames();
    frames
        .iter()
        .find(|f| f.as_str() == "imu")
        .or_else(|| frames.iter().find(|f| looks_like(f, &["imu"])))
        .cloned()
}

/// The LiDAR frames of `cal` (names holding velodyne, lidar, livox, ...), in name order.
pub fn lidar_frames(cal: &Calibration) -> Vec<String> {
    cal.graph
        .frames()
        .into_iter()
        .filter(|f| looks_like(f, LIDAR_WORDS))
        .collect()
}

fn provenance_note(cal: &Calibration, lost: &mut Vec<String>, format: Format) {
    if !cal.provenance.is_empty() {
        lost.push(format!(
            "{}: the provenance of {} transforms (method, date, uncertainty) is not carried",
            format.name(),
            cal.provenance.len()
        ));
    }
}

/// Writes `cal` in `format`: the files and what was lost.
pub fn write(cal: &Calibration, format: Format) -> Result<Written, CalibError> {
    let mut w = Written::default();
    match format {
        Format::Yaml => w.files.push((String::new(), write_yaml(cal))),
        Format::Urdf => {
            w.files.push((String::new(), write_urdf(cal)?));
            if !cal.cameras.is_empty() {
                w.lost.push(format!(
                    "urdf: the intrinsics of {} cameras ({}) are not carried",
                    cal.cameras.len(),
                    cal.cameras.keys().cloned().collect::<Vec<_>>().join(", ")
                ));
            }
            provenance_note(cal, &mut w.lost, format);
        }
        Format::Ros => {
            w.files.push((
                STATIC_TRANSFORMS_FILE.to_owned(),
                write_static_transforms(cal),
            ));
            w.files
                .push((PUBLISHERS_FILE.to_owned(), write_publishers(cal)));
            for (frame, camera) in &cal.cameras {
                w.files
                    .push((camera_info_file(frame), write_camera_info(frame, camera)));
            }
            w.lost
                .push(format!("ros: the rig name `{}` is not carried", cal.source));
            provenance_note(cal, &mut w.lost, format);
        }
        Format::Kitti => {
            let cameras: Vec<String> = cal.cameras.keys().cloned().collect();
            if cameras.is_empty() {
                return Err(CalibError::KittiExport {
                    reason: "no camera (KITTI's cam00 is the reference of every pose)".to_owned(),
                });
            }
            let names = KittiFrameNames::default();
            let lidars = lidar_frames(cal);
            let velodyne = lidars
                .iter()
                .find(|f| looks_like(f, &["velodyne"]))
                .or(lidars.first())
                .cloned()
                .ok_or_else(|| CalibError::KittiExport {
                    reason: "no LiDAR frame (a name holding velodyne, lidar, livox, ...)"
                        .to_owned(),
                })?;
            let imu = imu_frame(cal);
            let mut ours = KittiFrameNames {
                velodyne: velodyne.clone(),
                imu: imu.clone().unwrap_or_else(|| "imu (none)".to_owned()),
                ..KittiFrameNames::default()
            };
            for i in 0..KITTI_CAMERAS {
                ours.cameras[i] = cameras
                    .get(i)
                    .cloned()
                    .unwrap_or_else(|| format!("(no camera {i:02})"));
                if let Some(c) = cameras.get(i) {
                    w.renamed.insert(c.clone(), names.cameras[i].clone());
                }
            }
            w.renamed.insert(velodyne.clone(), names.velodyne.clone());
            if let Some(imu) = &imu {
                w.renamed.insert(imu.clone(), names.imu.clone());
            }
            for c in cameras.iter().skip(KITTI_CAMERAS) {
                w.lost.push(format!(
                    "kitti: camera `{c}` is left out (KITTI has 4 cameras)"
                ));
            }
            for (frame, c) in &cal.cameras {
                if matches!(c.distortion, Distortion::Equidistant { .. }) {
                    return Err(CalibError::KittiExport {
                        reason: format!("camera `{frame}` is equidistant; KITTI's D is plumb_bob"),
                    });
                }
            }
            let files = write_kitti(cal, &ours)?;
            w.files.push((CAM_TO_CAM_FILE.to_owned(), files.cam_to_cam));
            w.files
                .push((VELO_TO_CAM_FILE.to_owned(), files.velo_to_cam));
            if let Some(t) = files.imu_to_velo {
                w.files.push((IMU_TO_VELO_FILE.to_owned(), t));
            }
            let renamed: Vec<String> = w
                .renamed
                .iter()
                .map(|(a, b)| format!("{a} -> {b}"))
                .collect();
            w.lost.push(format!(
                "kitti: frame names are not carried ({})",
                renamed.join(", ")
            ));
            let others: Vec<String> = cal
                .graph
                .frames()
                .into_iter()
                .filter(|f| !w.renamed.contains_key(f))
                .collect();
            if !others.is_empty() {
                w.lost.push(format!(
                    "kitti: frames other than the cameras, the Velodyne and the IMU are not carried: {}",
                    others.join(", ")
                ));
            }
            provenance_note(cal, &mut w.lost, format);
        }
        Format::Kalibr => {
            let sensors = KalibrSensors {
                cameras: cal.cameras.keys().cloned().collect(),
                imu: imu_frame(cal),
                lidars: lidar_frames(cal),
            };
            w.files.push((String::new(), write_kalibr(cal, &sensors)?));
            for (frame, c) in &cal.cameras {
                if let Distortion::PlumbBob { k3, .. } = c.distortion {
                    if k3 != 0.0 {
                        w.lost.push(format!(
                            "kalibr: k3 = {k3} of `{frame}` is not carried (radtan has k1 k2 p1 p2)"
                        ));
                    }
                }
                if c.skew != 0.0 {
                    w.lost.push(format!(
                        "kalibr: the skew {} of `{frame}` is not carried",
                        c.skew
                    ));
                }
            }
            let mut carried: Vec<String> = sensors.cameras.clone();
            carried.extend(sensors.imu.clone());
            carried.extend(sensors.lidars.clone());
            let others: Vec<String> = cal
                .graph
                .frames()
                .into_iter()
                .filter(|f| !carried.contains(f))
                .collect();
            if !others.is_empty() {
                w.lost.push(format!(
                    "kalibr: frames other than cameras, IMU and LiDARs are not carried: {}",
                    others.join(", ")
                ));
            }
            w.lost.push(format!(
                "kalibr: the rig name `{}` is not carried",
                cal.source
            ));
            provenance_note(cal, &mut w.lost, format);
        }
    }
    Ok(w)
}

/// Writes `written` at `out`: a file for one-file formats, a folder (created) for the
/// others.
pub fn save(written: &Written, out: &Path) -> Result<(), CalibError> {
    let folder = written.files.iter().any(|(n, _)| !n.is_empty());
    if folder {
        std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
    } else if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
    }
    for (name, text) in &written.files {
        let path = if name.is_empty() {
            out.to_path_buf()
        } else {
            out.join(name)
        };
        std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    }
    Ok(())
}
