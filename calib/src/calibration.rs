//! A rig calibration: extrinsics plus camera models.

use std::collections::BTreeMap;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::{CalibError, CameraModel, ExtrinsicGraph};

/// A rig calibration: the extrinsic graph plus camera models keyed by their optical frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// The frames and the transforms between them.
    pub graph: ExtrinsicGraph,
    /// Camera models keyed by their optical frame.
    pub cameras: BTreeMap<String, CameraModel>,
    /// Where it came from, for reports (the YAML format's `rig`).
    pub source: String,
    /// How each transform was obtained, keyed by the transform's child frame (in a tf tree
    /// every frame but the root is the child of exactly one transform). Optional: formats
    /// other than the YAML do not carry it.
    #[serde(default)]
    pub provenance: BTreeMap<String, Provenance>,
}

/// How a transform was obtained and how far it can be trusted.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// How it was obtained (`cad`, `datasheet`, `tape measure`, `targetless calibration`...).
    pub method: String,
    /// When, `YYYY-MM-DD`.
    pub date: String,
    /// One-sigma uncertainty of the translation along the parent's x, y, z axes, metres.
    pub sigma_translation_m: [f64; 3],
    /// One-sigma uncertainty of the rotation about the parent's x, y, z axes (roll, pitch,
    /// yaw), degrees.
    pub sigma_rotation_deg: [f64; 3],
}

impl Calibration {
    /// An empty calibration.
    pub fn new(source: impl Into<String>) -> Self {
        Calibration {
            graph: ExtrinsicGraph::new(),
            cameras: BTreeMap::new(),
            source: source.into(),
            provenance: BTreeMap::new(),
        }
    }

    /// The same calibration with frames renamed by `names` (frames not in it keep their
    /// name), in the graph, the camera keys and the provenance. Fails where two frames would
    /// get one name.
    pub fn renamed(&self, names: &BTreeMap<String, String>) -> Result<Calibration, CalibError> {
        let new = |f: &str| names.get(f).cloned().unwrap_or_else(|| f.to_owned());
        let mut taken: BTreeMap<String, String> = BTreeMap::new();
        for f in self.graph.frames().iter().chain(self.cameras.keys()) {
            if let Some(other) = taken.insert(new(f), f.clone()) {
                if &other != f {
                    return Err(CalibError::Rename {
                        reason: format!("`{other}` and `{f}` would both be named `{}`", new(f)),
                    });
                }
            }
        }
        let mut out = Calibration::new(self.source.clone());
        for e in self.graph.edges() {
            out.graph
                .try_insert(&new(&e.parent), &new(&e.child), e.child_in_parent)?;
        }
        out.cameras = self
            .cameras
            .iter()
            .map(|(f, c)| (new(f), c.clone()))
            .collect();
        out.provenance = self
            .provenance
            .iter()
            .map(|(f, p)| (new(f), p.clone()))
            .collect();
        Ok(out)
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
        let provenance_match = self.provenance.len() == other.provenance.len()
            && self
                .provenance
                .iter()
                .zip(&other.provenance)
                .all(|((fa, a), (fb, b))| {
                    let numbers_close = a
                        .sigma_translation_m
                        .iter()
                        .chain(&a.sigma_rotation_deg)
                        .zip(b.sigma_translation_m.iter().chain(&b.sigma_rotation_deg))
                        .all(|(x, y)| (x - y).abs() <= tolerance);
                    fa == fb && a.method == b.method && a.date == b.date && numbers_close
                });
        self.source == other.source && edges_match && cameras_match && provenance_match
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
