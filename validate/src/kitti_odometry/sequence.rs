//! One sequence: camera and velodyne folders, calib.txt, times.txt and its pose files, all with
//! one frame count.

use image::ColorType;

use crate::frames::{check_sequence as check_frames_sequence, list_frames, FrameNaming};
use crate::image_stream::{check_png_frames, PixelRule};
use crate::points::{check_point_frames, KITTI_POINTS};
use crate::problem::Findings;
use crate::tree::{join, Kind, Tree};

use super::{calib, poses, times, PoseFile};

const CHECK_FRAMES: &str = "kitti-odometry frame files";
const CHECK_COUNTS: &str = "kitti-odometry frame counts";
const FRAME_DIGITS: usize = 6;
const CALIB: &str = "calib.txt";
const TIMES: &str = "times.txt";
const VELODYNE: &str = "velodyne";

/// Camera folders; image_0 (cam0, the pose reference) is required. image_0 / image_1 are
/// grayscale (irispath's IR camera is 16-bit), image_2 / image_3 colour.
const CAMERAS: [(&str, bool, PixelRule); 4] = [
    ("image_0", true, PixelRule::Gray),
    ("image_1", false, PixelRule::Gray),
    (
        "image_2",
        false,
        PixelRule::Exactly(ColorType::Rgb8, "image_2 is the colour camera"),
    ),
    (
        "image_3",
        false,
        PixelRule::Exactly(ColorType::Rgb8, "image_3 is the colour camera"),
    ),
];

/// Checks `sequences/<seq>/`; `poses` are its pose files (None when poses/ is missing).
pub(crate) fn check_sequence(
    tree: &Tree,
    seq: &str,
    poses: Option<&[PoseFile]>,
    findings: &mut Findings,
) {
    let dir = join(super::SEQUENCES, seq);
    calib::check_calib(tree, &join(&dir, CALIB), findings);
    let times_rel = join(&dir, TIMES);
    let times = times::check_times(tree, &times_rel, findings);
    let mut counts: Vec<(String, usize)> = Vec::new();
    if let Some(n) = times {
        counts.push((times_rel.clone(), n));
    }
    for (name, required, rule) in CAMERAS {
        let folder = join(&dir, name);
        let naming = FrameNaming {
            digits: FRAME_DIGITS,
            extension: ".png",
        };
        if let Some(files) = stream_files(
            tree, &folder, required, &naming, times, &times_rel, findings,
        ) {
            check_png_frames(tree, &folder, &files, rule, findings);
            counts.push((folder, files.len()));
        }
    }
    let folder = join(&dir, VELODYNE);
    let naming = FrameNaming {
        digits: FRAME_DIGITS,
        extension: ".bin",
    };
    if let Some(files) = stream_files(tree, &folder, false, &naming, times, &times_rel, findings) {
        check_point_frames(tree, &folder, &files, &KITTI_POINTS, findings);
        counts.push((folder, files.len()));
    }
    if let Some(poses) = poses {
        if !poses.iter().any(|p| p.source.is_none()) {
            let rel = join(super::POSES, &format!("{seq}.txt"));
            findings.add(
                CHECK_COUNTS,
                &rel,
                None,
                "the pose file of this sequence",
                "missing",
            );
        }
        for pose in poses {
            if let Some(n) = poses::check_poses(tree, &pose.rel, findings) {
                counts.push((pose.rel.clone(), n));
            }
        }
    }
    let Some(((reference, expected), others)) = counts.split_first() else {
        return;
    };
    for (rel, n) in others {
        if n != expected {
            findings.add(
                CHECK_COUNTS,
                rel,
                None,
                format!("{expected} frames, as {reference}"),
                format!("{n} frames"),
            );
        }
    }
}

/// Lists a frame folder and reports holes against times.txt (or the highest frame number).
fn stream_files(
    tree: &Tree,
    folder: &str,
    required: bool,
    naming: &FrameNaming,
    times: Option<usize>,
    times_rel: &str,
    findings: &mut Findings,
) -> Option<crate::frames::FrameFiles> {
    match tree.kind(folder) {
        Some(Kind::Dir) => {}
        None if !required => return None,
        other => {
            let found = if other.is_none() {
                "missing"
            } else {
                "not a folder"
            };
            findings.add(
                CHECK_FRAMES,
                folder,
                None,
                "a folder of NNNNNN frame files (no data/ folder)",
                found,
            );
            return None;
        }
    }
    let files = list_frames(tree, folder, naming, CHECK_FRAMES, findings)?;
    match times {
        Some(n) => check_frames_sequence(
            &files,
            n as u64,
            folder,
            naming,
            times_rel,
            CHECK_FRAMES,
            findings,
        ),
        None => check_frames_sequence(
            &files,
            files.end(),
            folder,
            naming,
            "the highest frame number",
            CHECK_FRAMES,
            findings,
        ),
    }
    if files.len() == 0 {
        findings.add(CHECK_FRAMES, folder, None, "at least one frame", "0 frames");
    }
    Some(files)
}
