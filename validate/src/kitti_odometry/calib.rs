//! calib.txt: `P0:` .. `P3:` and `Tr:` (velodyne -> rectified cam0), 12 floats each.

use crate::geometry::{rotation_defect, rows3, EXPECTED_ROTATION};
use crate::kitti_text::parse_key_file;
use crate::problem::Findings;
use crate::text::read_checked;
use crate::tree::Tree;

const CHECK: &str = "kitti-odometry calibration";
const MAX_CALIB_BYTES: u64 = 1024 * 1024;
/// pykitti reads all five (KeyError 'Tr' without Tr).
const KEYS: [&str; 5] = ["P0", "P1", "P2", "P3", "Tr"];
const RIGID_KEY: &str = "Tr";
const VALUES: usize = 12;
const ROW_STRIDE: usize = 4;

/// Checks the calib.txt at `rel`.
pub(crate) fn check_calib(tree: &Tree, rel: &str, findings: &mut Findings) {
    let Some(text) = read_checked(
        tree,
        rel,
        MAX_CALIB_BYTES,
        CHECK,
        "a calib.txt with P0..P3 and Tr",
        findings,
    ) else {
        return;
    };
    let file = parse_key_file(&text, CHECK, rel, findings);
    for key in KEYS {
        let Some(values) = file.numbers(key, VALUES, findings) else {
            continue;
        };
        if key == RIGID_KEY {
            if let Some(defect) = rows3(&values, ROW_STRIDE).and_then(|m| rotation_defect(&m)) {
                file.complain(
                    key,
                    format!("a rigid transform, its {EXPECTED_ROTATION}"),
                    defect,
                    findings,
                );
            }
        }
    }
}
