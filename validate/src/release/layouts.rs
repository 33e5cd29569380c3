//! The layouts inside a bag's payload, checked by the crate's own validators on the folder or
//! on the archive's contents alike.

use crate::report::Report;
use crate::tree::{Kind, Tree};
use crate::{kitti_odometry, kitti_raw, nuscenes};
use crate::{LAYOUT_KITTI_ODOMETRY, LAYOUT_KITTI_RAW, LAYOUT_NUSCENES};

use super::report::{check, Problems};

/// (folder in the bag, layout name), in report order.
pub const LAYOUTS: [(&str, &str); 3] = [
    ("data/kitti-raw", LAYOUT_KITTI_RAW),
    ("data/kitti-odometry", LAYOUT_KITTI_ODOMETRY),
    ("data/nuscenes", LAYOUT_NUSCENES),
];

/// Runs the validator of every layout folder present in the bag folder `root`; returns the
/// check names run.
pub fn check_layouts(root: &Tree, p: &mut Problems) -> Vec<String> {
    let Tree::Dir(dir) = root else {
        return Vec::new();
    };
    (0..LAYOUTS.len())
        .filter(|&i| root.kind(LAYOUTS[i].0) == Some(Kind::Dir))
        .map(|i| check_layout(i, &Tree::new(&dir.join(LAYOUTS[i].0)), p))
        .collect()
}

/// Runs the validator of layout `index` of [`LAYOUTS`] on `tree` (its folder); returns the
/// check's name.
pub fn check_layout(index: usize, tree: &Tree, p: &mut Problems) -> String {
    let (folder, layout) = LAYOUTS[index];
    let report: Report = match layout {
        LAYOUT_KITTI_RAW => kitti_raw::kitti_raw_in(tree),
        LAYOUT_KITTI_ODOMETRY => kitti_odometry::kitti_odometry_in(tree),
        _ => nuscenes::nuscenes_in(tree, None),
    };
    let name = format!("{}{layout}", check::LAYOUT_PREFIX);
    for problem in report.problems {
        let path = if problem.path == "." {
            folder.to_string()
        } else {
            format!("{folder}/{}", problem.path)
        };
        let record = problem
            .record
            .map(|r| format!("[{r}] "))
            .unwrap_or_default();
        p.add(
            &name,
            &path,
            format!(
                "{record}expected {}, found {}",
                problem.expected, problem.found
            ),
        );
    }
    name
}
