//! Pose files: 12 floats a line, the row-major 3x4 pose of cam0 frame i in cam0 frame 0; the
//! first line the identity.

use crate::geometry::{
    distance_from_identity, norm, rotation_defect, rows3, EXPECTED_ROTATION, ROTATION_TOLERANCE,
};
use crate::problem::{line, Findings};
use crate::text::{parse_numbers, read_checked, report_line_issues, split_lines};
use crate::tree::Tree;

const CHECK: &str = "kitti-odometry poses";
const MAX_POSES_BYTES: u64 = 1024 * 1024 * 1024;
const VALUES: usize = 12;
const ROW_STRIDE: usize = 4;
const TRANSLATION_COLUMN: usize = 3;

/// Checks the pose file `rel`; returns its frame count, None when unreadable.
pub(crate) fn check_poses(tree: &Tree, rel: &str, findings: &mut Findings) -> Option<usize> {
    let text = read_checked(
        tree,
        rel,
        MAX_POSES_BYTES,
        CHECK,
        "a pose file, 12 floats per frame",
        findings,
    )?;
    let lines = split_lines(&text);
    report_line_issues(findings, CHECK, rel, &lines.issues, false);
    for (i, l) in lines.lines.iter().enumerate() {
        findings.records_checked += 1;
        let values = match parse_numbers(l.text) {
            Ok(values) if values.len() == VALUES => values,
            Ok(values) => {
                findings.add(
                    CHECK,
                    rel,
                    line(l.number),
                    format!("{VALUES} numbers"),
                    format!("{}", values.len()),
                );
                continue;
            }
            Err(why) => {
                findings.add(
                    CHECK,
                    rel,
                    line(l.number),
                    format!("{VALUES} finite numbers"),
                    why,
                );
                continue;
            }
        };
        let Some(rotation) = rows3(&values, ROW_STRIDE) else {
            continue;
        };
        if let Some(defect) = rotation_defect(&rotation) {
            findings.add(
                CHECK,
                rel,
                line(l.number),
                format!("a pose whose rotation part is {EXPECTED_ROTATION}"),
                defect,
            );
        }
        if i == 0 {
            let translation: Vec<f64> = (0..3)
                .map(|r| values[r * ROW_STRIDE + TRANSLATION_COLUMN])
                .collect();
            let off = distance_from_identity(&rotation).max(norm(&translation));
            if off > ROTATION_TOLERANCE {
                findings.add(
                    CHECK,
                    rel,
                    line(l.number),
                    "the identity (pose of cam0 frame 0 in cam0 frame 0, within 1e-6)",
                    format!("{:?}", values),
                );
            }
        }
    }
    if lines.lines.is_empty() {
        findings.add(CHECK, rel, None, "at least one pose", "no lines");
    }
    Some(lines.lines.len())
}
