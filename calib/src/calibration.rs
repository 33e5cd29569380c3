//! A rig calibration: extrinsics plus camera models.

use std::collections::BTreeMap;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::{CameraModel, ExtrinsicGraph};

/// A rig calibration: the extrinsic graph plus camera models keyed by their optical frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// The frames and the transforms between them.
    pub graph: ExtrinsicGraph,
    /// Camera models keyed by their optical frame.
    pub cameras: BTreeMap<String, CameraModel>,
    /// Where it came from, for reports (the YAML format's `rig`).
    pub source: String,
}

impl Calibration {
    /// An empty calibration.
    pub fn new(source: impl Into<String>) -> Self {
        Calibration {
            graph: ExtrinsicGraph::new(),
            cameras: BTreeMap::new(),
            source: source.into(),
        }
    }

    /// Whether `other` holds the same source, edges (same frames, same order) and cameras,
    /// every number within `tolerance` (rotations compared as quaternions, sign-free).
    pub fn approx_eq(&self, other: &Calibration, tolerance: f64) -> bool {
        let edges_match = self.graph.edges().len() == other.graph.edges().len()
            && self
                .graph
                .edges()
                .iter()
                .zip(other.graph.edges())
                .all(|(a, b)| {
                    a.parent == b.parent
                        && a.child == b.child
                        && poses_close(&a.child_in_parent, &b.child_in_parent, tolerance)
                });
        let cameras_match = self.cameras.len() == other.cameras.len()
            && self
                .cameras
                .iter()
                .zip(&other.cameras)
                .all(|((fa, a), (fb, b))| fa == fb && cameras_close(a, b, tolerance));
        self.source == other.source && edges_match && cameras_match
    }
}

/// Whether two poses agree within `tolerance` in translation and quaternion components (q
/// and -q are the same rotation).
pub fn poses_close(a: &Isometry3<f64>, b: &Isometry3<f64>, tolerance: f64) -> bool {
    let dt = (a.translation.vector - b.translation.vector).amax();
    let qa = a.rotation.coords;
    let qb = b.rotation.coords;
    let dq = (qa - qb).amax().min((qa + qb).amax());
    dt <= tolerance && dq <= tolerance
}

/// Whether two camera models agree: same size and distortion model, numbers within
/// `tolerance`.
pub fn cameras_close(a: &CameraModel, b: &CameraModel, tolerance: f64) -> bool {
    let same_kind = std::mem::discriminant(&a.distortion) == std::mem::discriminant(&b.distortion);
    let numbers = |c: &CameraModel| {
        let mut v = vec![c.fx, c.fy, c.cx, c.cy, c.skew];
        v.extend(c.distortion.coefficients());
        v
    };
    let (na, nb) = (numbers(a), numbers(b));
    a.width == b.width
        && a.height == b.height
        && same_kind
        && na.len() == nb.len()
        && na.iter().zip(&nb).all(|(x, y)| (x - y).abs() <= tolerance)
}
