//! One drive folder: its streams and the frame count they must share.

use crate::problem::Findings;
use crate::tree::{join, Kind, Tree};

use super::calib::{CameraFacts, CameraSize};
use super::streams::{check_stream, StreamKind, STREAMS};

const CHECK_STREAMS: &str = "kitti-raw streams";

/// Checks every stream of the drive folder `drive`, noting the cameras it has in `cameras`.
pub(crate) fn check_drive(
    tree: &Tree,
    drive: &str,
    cameras: &mut CameraFacts,
    findings: &mut Findings,
) {
    let mut counts: Vec<(&'static str, usize)> = Vec::new();
    for spec in &STREAMS {
        let dir = join(drive, spec.name);
        match tree.kind(&dir) {
            Some(Kind::Dir) => {}
            None if !spec.required => continue,
            None => {
                findings.add(
                    CHECK_STREAMS,
                    &dir,
                    None,
                    format!("a {} folder ({})", spec.name, spec.why),
                    "missing",
                );
                continue;
            }
            Some(_) => {
                findings.add(
                    CHECK_STREAMS,
                    &dir,
                    None,
                    format!("a {} folder", spec.name),
                    "not a folder",
                );
                continue;
            }
        }
        let summary = check_stream(tree, &dir, spec, findings);
        if let StreamKind::Camera(camera) = spec.kind {
            cameras.present[camera] = true;
            if let Some(size) = summary.image_size {
                cameras.sizes.push(CameraSize {
                    dir: dir.clone(),
                    camera,
                    size,
                });
            }
        }
        if let Some(frames) = summary.frames {
            counts.push((spec.name, frames));
        }
    }
    let Some((&(reference, expected), others)) = counts.split_first() else {
        return;
    };
    for &(name, frames) in others {
        if frames != expected {
            findings.add(
                CHECK_STREAMS,
                &join(drive, name),
                None,
                format!(
                    "{expected} frames, as {reference} (frame i is synced frame i in every stream)"
                ),
                format!("{frames} frames"),
            );
        }
    }
}
