//! The bird's-eye grid for planners, from the calibration `pairs` writes beside its table
//! (`calibration.json`: the IR camera model, the IR pose in the vehicle frame, the ground
//! plane): cell (i, j) is the ground point x = (i + 0.5) * cell ahead of base_link,
//! y = y_min + (j + 0.5) * cell (y to the left), projected into the IR image.

use crate::error::{ModelError, Result};
use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};
use serde::Deserialize;
use std::path::Path;

/// Cells along each side of the bird's-eye grid.
pub const BEV_CELLS: usize = 100;
/// Side of a cell, metres.
pub const BEV_CELL_M: f64 = 0.2;
/// Nearest edge of the grid ahead of base_link, metres.
pub const BEV_X_MIN_M: f64 = 0.0;
/// Rightmost edge of the grid (y to the left), metres.
pub const BEV_Y_MIN_M: f64 = -10.0;

#[derive(Deserialize)]
struct Pose {
    translation_m: [f64; 3],
    rotation_xyzw: [f64; 4],
}

#[derive(Deserialize)]
struct File {
    format: String,
    ir_camera: CameraModel,
    ir_in_vehicle: Pose,
    ground_z_m: f64,
}

/// What the bird's-eye grid needs.
#[derive(Clone, Debug)]
pub struct GroundView {
    pub ir: CameraModel,
    /// p_vehicle = ir_in_vehicle * p_ir.
    pub ir_in_vehicle: Isometry3<f64>,
    pub ground_z_m: f64,
}

impl GroundView {
    /// Reads `calibration.json`.
    pub fn read(path: &Path) -> Result<GroundView> {
        let bytes = std::fs::read(path).map_err(|e| ModelError::io(path, e))?;
        let f: File = serde_json::from_slice(&bytes).map_err(|e| ModelError::Format {
            path: path.to_path_buf(),
            what: format!("the calibration irispath pairs writes: {e}"),
        })?;
        if f.format != "irispath-pairs-calibration/1" {
            return Err(ModelError::Format {
                path: path.to_path_buf(),
                what: format!(
                    "format `irispath-pairs-calibration/1` expected, found `{}`",
                    f.format
                ),
            });
        }
        let [x, y, z, w] = f.ir_in_vehicle.rotation_xyzw;
        let q = Quaternion::new(w, x, y, z);
        if !(q.norm() > 0.5 && q.norm() < 2.0) {
            return Err(ModelError::Format {
                path: path.to_path_buf(),
                what: format!(
                    "a unit rotation quaternion, found {:?}",
                    f.ir_in_vehicle.rotation_xyzw
                ),
            });
        }
        let [tx, ty, tz] = f.ir_in_vehicle.translation_m;
        Ok(GroundView {
            ir: f.ir_camera,
            ir_in_vehicle: Isometry3::from_parts(
                Translation3::new(tx, ty, tz),
                UnitQuaternion::from_quaternion(q),
            ),
            ground_z_m: f.ground_z_m,
        })
    }

    /// The IR pixel (column, row) that sees each bird's-eye cell, row-major over (i, j); None
    /// where the ground point is behind the camera or off the image.
    pub fn cell_pixels(&self) -> Vec<Option<(usize, usize)>> {
        let to_ir = self.ir_in_vehicle.inverse();
        let mut out = Vec::with_capacity(BEV_CELLS * BEV_CELLS);
        for i in 0..BEV_CELLS {
            for j in 0..BEV_CELLS {
                let p = Point3::new(
                    BEV_X_MIN_M + (i as f64 + 0.5) * BEV_CELL_M,
                    BEV_Y_MIN_M + (j as f64 + 0.5) * BEV_CELL_M,
                    self.ground_z_m,
                );
                let q = to_ir * p;
                let px = if q.z > 1e-6 {
                    self.ir.project(&q).filter(|px| self.ir.contains(px))
                } else {
                    None
                };
                out.push(px.map(|px| (px.x.round() as usize, px.y.round() as usize)));
            }
        }
        out
    }
}

/// The bird's-eye grid: each cell the cost at the pixel that sees it (`pixel_costs`, the mean
/// of the patches holding it), NaN where no patch does.
pub fn bev(cells: &[Option<(usize, usize)>], pixel_costs: &[f32], width: usize) -> Vec<f32> {
    cells
        .iter()
        .map(|c| match c {
            Some((u, v)) => pixel_costs.get(v * width + u).copied().unwrap_or(f32::NAN),
            None => f32::NAN,
        })
        .collect()
}
