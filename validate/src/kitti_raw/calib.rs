//! The three calibration files of a date folder, with every key pykitti 0.3.1 and kitti2bag read.

use crate::geometry::{close, rotation_defect, rows3, EXPECTED_ROTATION};
use crate::kitti_text::{parse_key_file, KeyFile};
use crate::problem::Findings;
use crate::text::read_checked;
use crate::tree::{join, Tree};

const CHECK: &str = "kitti-raw calibration";
const MAX_CALIB_BYTES: u64 = 1024 * 1024;

const CAM_TO_CAM: &str = "calib_cam_to_cam.txt";
/// Rigid transforms: velodyne -> unrectified cam0, IMU -> velodyne.
const RIGID_FILES: [&str; 2] = ["calib_velo_to_cam.txt", "calib_imu_to_velo.txt"];
const CAMERAS: usize = 4;

/// A per-camera key of calib_cam_to_cam.txt: `<prefix>_0X`.
struct CameraKey {
    prefix: &'static str,
    values: usize,
    rotation: bool,
}

/// pykitti needs P_rect and R_rect for all four cameras; kitti2bag also S_rect, K and D.
const CAMERA_KEYS: [CameraKey; 8] = [
    CameraKey {
        prefix: "S",
        values: 2,
        rotation: false,
    },
    CameraKey {
        prefix: "K",
        values: 9,
        rotation: false,
    },
    CameraKey {
        prefix: "D",
        values: 5,
        rotation: false,
    },
    CameraKey {
        prefix: "R",
        values: 9,
        rotation: true,
    },
    CameraKey {
        prefix: "T",
        values: 3,
        rotation: false,
    },
    CameraKey {
        prefix: "S_rect",
        values: 2,
        rotation: false,
    },
    CameraKey {
        prefix: "R_rect",
        values: 9,
        rotation: true,
    },
    CameraKey {
        prefix: "P_rect",
        values: 12,
        rotation: false,
    },
];

/// The size of one camera's frames in one drive.
#[derive(Clone, Debug)]
pub(crate) struct CameraSize {
    /// The camera folder.
    pub dir: String,
    /// Camera index (image_0X).
    pub camera: usize,
    /// Width and height of its frames.
    pub size: (u32, u32),
}

/// What the drives of a date tell about its cameras.
#[derive(Clone, Debug, Default)]
pub(crate) struct CameraFacts {
    /// Whether some drive has image_0X.
    pub present: [bool; CAMERAS],
    /// Frame sizes seen.
    pub sizes: Vec<CameraSize>,
}

/// Checks the calibration files of the date folder `date`.
pub(crate) fn check_calib(tree: &Tree, date: &str, cameras: &CameraFacts, findings: &mut Findings) {
    let rel = join(date, CAM_TO_CAM);
    if let Some(text) = read(tree, &rel, findings) {
        let file = parse_key_file(&text, CHECK, &rel, findings);
        check_cam_to_cam(&file, cameras, findings);
    }
    for name in RIGID_FILES {
        let rel = join(date, name);
        if let Some(text) = read(tree, &rel, findings) {
            let file = parse_key_file(&text, CHECK, &rel, findings);
            check_rigid(&file, findings);
        }
    }
}

fn read(tree: &Tree, rel: &str, findings: &mut Findings) -> Option<String> {
    let expected = "a calibration file (pykitti needs all three)";
    read_checked(tree, rel, MAX_CALIB_BYTES, CHECK, expected, findings)
}

fn check_rotation(
    file: &KeyFile<'_>,
    key: &str,
    values: &[f64],
    stride: usize,
    findings: &mut Findings,
) {
    if let Some(defect) = rows3(values, stride).and_then(|m| rotation_defect(&m)) {
        file.complain(key, EXPECTED_ROTATION, defect, findings);
    }
}

fn check_rigid(file: &KeyFile<'_>, findings: &mut Findings) {
    if let Some(r) = file.numbers("R", 9, findings) {
        check_rotation(file, "R", &r, 3, findings);
    }
    file.numbers("T", 3, findings);
}

fn check_cam_to_cam(file: &KeyFile<'_>, cameras: &CameraFacts, findings: &mut Findings) {
    file.require("calib_time", "any text", findings);
    file.numbers("corner_dist", 1, findings);
    for camera in 0..CAMERAS {
        let mut values: Vec<Option<Vec<f64>>> = Vec::new();
        for key in &CAMERA_KEYS {
            let name = format!("{}_{camera:02}", key.prefix);
            let found = file.numbers(&name, key.values, findings);
            if let (true, Some(v)) = (key.rotation, &found) {
                check_rotation(file, &name, v, 3, findings);
            }
            values.push(found);
        }
        if cameras.present[camera] {
            let [_, k, _, _, _, s_rect, r_rect, p_rect] = values.as_slice() else {
                continue;
            };
            check_present_camera(
                file,
                camera,
                k.as_deref(),
                r_rect.as_deref(),
                p_rect.as_deref(),
                findings,
            );
            if let Some(s_rect) = s_rect {
                check_rect_size(file, camera, s_rect, cameras, findings);
            }
        }
    }
}

/// irispath's encoding for its unrectified cameras: P_rect = K [I | 0], R_rect = I, K a real
/// intrinsic matrix.
fn check_present_camera(
    file: &KeyFile<'_>,
    camera: usize,
    k: Option<&[f64]>,
    r_rect: Option<&[f64]>,
    p_rect: Option<&[f64]>,
    findings: &mut Findings,
) {
    if let Some(&[k0, k1, k2, k3, k4, k5, k6, k7, k8]) = k {
        let k = [k0, k1, k2, k3, k4, k5, k6, k7, k8];
        let (fx, fy) = (k[0], k[4]);
        let shape_ok =
            fx > 0.0 && fy > 0.0 && k[3] == 0.0 && k[6] == 0.0 && k[7] == 0.0 && close(k[8], 1.0);
        if !shape_ok {
            file.complain(
                &format!("K_{camera:02}"),
                "an intrinsic matrix [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0",
                format!("{k:?}"),
                findings,
            );
        }
        if let Some(p) = p_rect {
            let expected = [
                k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0,
            ];
            if !p.iter().zip(expected).all(|(a, b)| close(*a, b)) {
                file.complain(
                    &format!("P_rect_{camera:02}"),
                    format!("K_{camera:02} [I | 0] = {expected:?} (irispath's cameras are not rectified)"),
                    format!("{p:?}"),
                    findings,
                );
            }
        }
    }
    if let Some(r) = r_rect {
        let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        if !r.iter().zip(identity).all(|(a, b)| close(*a, b)) {
            file.complain(
                &format!("R_rect_{camera:02}"),
                "the identity (irispath's cameras are not rectified)",
                format!("{r:?}"),
                findings,
            );
        }
    }
}

/// kitti2bag takes the camera_info width and height from S_rect.
fn check_rect_size(
    file: &KeyFile<'_>,
    camera: usize,
    s_rect: &[f64],
    cameras: &CameraFacts,
    findings: &mut Findings,
) {
    let &[width, height] = s_rect else {
        return;
    };
    for seen in cameras.sizes.iter().filter(|s| s.camera == camera) {
        let (w, h) = seen.size;
        if !(close(width, f64::from(w)) && close(height, f64::from(h))) {
            file.complain(
                &format!("S_rect_{camera:02}"),
                format!("{w} {h}, the size of the frames in {}", seen.dir),
                format!("{width} {height}"),
                findings,
            );
        }
    }
}
