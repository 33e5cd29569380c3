//! The accumulated cloud rendered into a camera at a pose: a z-buffer of the nearest return
//! per (coarser) pixel with the points seen through gaps between nearer ones removed, holes
//! filled for depth and reflectivity images, and the model edges the alignment uses:
//! occluding contours (foreground side of depth jumps) and reflectivity edges.

use crate::input::LidarPoint;
use crate::projector::Projector;
use nalgebra::{Isometry3, Point3, Vector2};

/// Marks an empty z-buffer cell.
pub const EMPTY: u32 = u32::MAX;
/// Relative depth step between neighbours that makes an occluding contour.
pub(crate) const JUMP_RELATIVE: f32 = 0.06;
/// Absolute depth step added to it, metres.
pub(crate) const JUMP_ABSOLUTE_M: f32 = 0.05;
/// Relative depth difference within which neighbours lie on one surface.
const SMOOTH_RELATIVE: f32 = 0.03;
/// A cell is hidden if this many of its 5x5 neighbours are nearer by [`HIDDEN_RELATIVE`].
const HIDDEN_NEIGHBOURS: usize = 6;
/// Relative depth by which neighbours must be nearer to hide a cell.
const HIDDEN_RELATIVE: f32 = 0.08;
/// Relative depth within which a point counts as the surface a rendering shows ...
const SAME_SURFACE_RELATIVE: f64 = 0.03;
/// ... plus this, metres.
const SAME_SURFACE_M: f64 = 0.03;
/// Reflectivity gradient (units per cell) below which no reflectivity edge is taken.
const MIN_REFLECTIVITY_GRADIENT: f32 = 12.0;

/// What made a model edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeKind {
    /// The near side of a depth jump.
    Contour,
    /// A reflectivity step on one surface.
    Reflectivity,
    /// Another camera's image edge carried by the LiDAR's depth ([`crate::carry`]).
    Carried,
}

/// A LiDAR point on an edge, with the edge's normal in the image.
#[derive(Clone, Copy, Debug)]
pub struct ModelEdge {
    /// The point, LiDAR frame.
    pub point: Point3<f64>,
    /// Unit normal of the edge in the image (towards the far side for contours).
    pub normal: Vector2<f64>,
    /// Where the edge lies beyond the point's projection along `normal`, pixels: a contour's
    /// point is the near surface's in the last cell before the jump, anywhere in that cell, so
    /// the silhouette lies past it (a quarter of a cell for a contour; none for a reflectivity
    /// edge). Without it every contour sits inside its object, which the two sides of an
    /// object cancel; but a camera beside the LiDAR sees a shadow beside each object on one
    /// side (no LiDAR points behind it, no contour there), and the other sides' contours alone
    /// turned the thermal camera's estimate about its y axis by -0.11 deg (median over 17 lab
    /// scenes; -0.08 with a quarter cell, 0.00 with half a cell, which biases z instead).
    pub offset_px: f64,
    /// What made it.
    pub kind: EdgeKind,
}

impl ModelEdge {
    /// The edge's pixel, given its point's projection `px`.
    pub fn at(&self, px: Vector2<f64>) -> Vector2<f64> {
        px + self.normal * self.offset_px
    }
}

/// The cloud as a camera sees it.
#[derive(Clone, Debug)]
pub struct Rendering {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Cells per image pixel.
    pub scale: f64,
    /// Index of the nearest visible point per cell, or [`EMPTY`].
    pub index: Vec<u32>,
    /// Depth (camera z) per cell, holes filled; infinite where nothing.
    pub depth: Vec<f32>,
    /// Reflectivity per cell, holes filled.
    pub reflectivity: Vec<f32>,
}

/// The cell scale that gives about `points_per_cell` projected points per cell.
pub fn cell_scale(
    points: &[LidarPoint],
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    points_per_cell: f64,
) -> f64 {
    let inside = points
        .iter()
        .filter(|lp| {
            camera
                .project(&(pose * lp.p))
                .is_some_and(|px| camera.contains(&px))
        })
        .count();
    let pixels = f64::from(camera.camera.width) * f64::from(camera.camera.height);
    ((inside as f64 / points_per_cell) / pixels)
        .sqrt()
        .clamp(0.05, 1.0)
}

/// Renders `points` (LiDAR frame) into `camera` at `pose` (x_camera = pose x_lidar).
pub fn render(
    points: &[LidarPoint],
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    scale: f64,
) -> Rendering {
    let w = ((f64::from(camera.camera.width) * scale).round() as usize).max(1);
    let h = ((f64::from(camera.camera.height) * scale).round() as usize).max(1);
    let mut index = vec![EMPTY; w * h];
    let mut zbuf = vec![f32::INFINITY; w * h];
    for (i, lp) in points.iter().enumerate() {
        let pc = pose * lp.p;
        let Some(px) = camera.project(&pc) else {
            continue;
        };
        let (x, y) = (
            ((px.x + 0.5) * scale).floor(),
            ((px.y + 0.5) * scale).floor(),
        );
        if x < 0.0 || y < 0.0 || x >= w as f64 || y >= h as f64 {
            continue;
        }
        let c = y as usize * w + x as usize;
        let z = pc.z as f32;
        if z < zbuf[c] {
            zbuf[c] = z;
            index[c] = i as u32;
        }
    }
    // Points seen through gaps between nearer ones.
    let mut visible = index.clone();
    for y in 0..h {
        for x in 0..w {
            let c = y * w + x;
            if index[c] == EMPTY {
                continue;
            }
            let z = zbuf[c];
            let mut nearer = 0;
            for dy in -2i32..=2 {
                for dx in -2i32..=2 {
                    let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i32 || ny >= h as i32 {
                        continue;
                    }
                    if zbuf[ny as usize * w + nx as usize] < z * (1.0 - HIDDEN_RELATIVE) {
                        nearer += 1;
                    }
                }
            }
            if nearer >= HIDDEN_NEIGHBOURS {
                visible[c] = EMPTY;
            }
        }
    }
    let mut depth: Vec<f32> = visible
        .iter()
        .map(|&i| {
            if i == EMPTY {
                f32::INFINITY
            } else {
                (pose * points[i as usize].p).z as f32
            }
        })
        .collect();
    let mut refl: Vec<f32> = visible
        .iter()
        .map(|&i| {
            if i == EMPTY {
                0.0
            } else {
                points[i as usize].reflectivity
            }
        })
        .collect();
    fill_holes(&mut depth, &mut refl, w, h);
    Rendering {
        width: w,
        height: h,
        scale,
        index: visible,
        depth,
        reflectivity: refl,
    }
}

/// Two passes filling each empty cell with the nearest of its 3x3 neighbours.
fn fill_holes(depth: &mut [f32], refl: &mut [f32], w: usize, h: usize) {
    for _ in 0..2 {
        let (d0, r0) = (depth.to_vec(), refl.to_vec());
        for y in 0..h {
            for x in 0..w {
                let c = y * w + x;
                if d0[c].is_finite() {
                    continue;
                }
                let mut best = (f32::INFINITY, 0.0);
                for dy in -1i32..=1 {
                    for dx in -1i32..=1 {
                        let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                        if nx < 0 || ny < 0 || nx >= w as i32 || ny >= h as i32 {
                            continue;
                        }
                        let n = ny as usize * w + nx as usize;
                        if d0[n] < best.0 {
                            best = (d0[n], r0[n]);
                        }
                    }
                }
                depth[c] = best.0;
                refl[c] = best.1;
            }
        }
    }
}

impl Rendering {
    /// Whether the surface shown at image pixel `px` is at camera depth `z` or behind it (the
    /// point is not hidden by something nearer, which another camera standing elsewhere may
    /// see past).
    pub fn shows(&self, px: &Vector2<f64>, z: f64) -> bool {
        let (x, y) = (
            ((px.x + 0.5) * self.scale).floor(),
            ((px.y + 0.5) * self.scale).floor(),
        );
        if x < 0.0 || y < 0.0 || x >= self.width as f64 || y >= self.height as f64 {
            return false;
        }
        let d = f64::from(self.depth[y as usize * self.width + x as usize]);
        z <= d * (1.0 + SAME_SURFACE_RELATIVE) + SAME_SURFACE_M
    }

    fn raw_depth(
        &self,
        points: &[LidarPoint],
        pose: &Isometry3<f64>,
        x: i32,
        y: i32,
    ) -> Option<f32> {
        if x < 0 || y < 0 || x >= self.width as i32 || y >= self.height as i32 {
            return None;
        }
        let i = self.index[y as usize * self.width + x as usize];
        (i != EMPTY).then(|| (pose * points[i as usize].p).z as f32)
    }

    /// The model edges: occluding contours always, reflectivity edges where `reflectivity`.
    pub fn edges(
        &self,
        points: &[LidarPoint],
        pose: &Isometry3<f64>,
        reflectivity: bool,
    ) -> Vec<ModelEdge> {
        let mut out = Vec::new();
        let (w, h) = (self.width as i32, self.height as i32);
        for y in 0..h {
            for x in 0..w {
                let Some(z) = self.raw_depth(points, pose, x, y) else {
                    continue;
                };
                let i = self.index[y as usize * self.width + x as usize] as usize;
                let mut toward = Vector2::zeros();
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    // The far side within two cells, the near side continuing the surface.
                    let far =
                        (1..=2).find_map(|k| self.raw_depth(points, pose, x + k * dx, y + k * dy));
                    let near =
                        (1..=2).find_map(|k| self.raw_depth(points, pose, x - k * dx, y - k * dy));
                    let (Some(zf), Some(zn)) = (far, near) else {
                        continue;
                    };
                    let jump = zf > z * (1.0 + JUMP_RELATIVE) + JUMP_ABSOLUTE_M;
                    let smooth = (zn - z).abs() < z * SMOOTH_RELATIVE + 0.02;
                    if jump && smooth {
                        toward += Vector2::new(f64::from(dx), f64::from(dy));
                    }
                }
                if let Some(n) = toward.try_normalize(1e-9) {
                    out.push(ModelEdge {
                        point: points[i].p,
                        normal: n,
                        offset_px: 0.25 / self.scale,
                        kind: EdgeKind::Contour,
                    });
                    continue;
                }
                if !reflectivity {
                    continue;
                }
                if let Some(e) = self.reflectivity_edge(x, y) {
                    out.push(ModelEdge {
                        point: points[i].p,
                        normal: e,
                        offset_px: 0.0,
                        kind: EdgeKind::Reflectivity,
                    });
                }
            }
        }
        out
    }

    /// The unit reflectivity gradient at a cell on a smooth surface where it is a local
    /// maximum across the edge.
    fn reflectivity_edge(&self, x: i32, y: i32) -> Option<Vector2<f64>> {
        let (w, h) = (self.width as i32, self.height as i32);
        if x < 2 || y < 2 || x >= w - 2 || y >= h - 2 {
            return None;
        }
        let at = |xx: i32, yy: i32| self.reflectivity[yy as usize * self.width + xx as usize];
        let d = |xx: i32, yy: i32| self.depth[yy as usize * self.width + xx as usize];
        let z = d(x, y);
        for dy in -1..=1 {
            for dx in -1..=1 {
                if (d(x + dx, y + dy) - z).abs() > z * SMOOTH_RELATIVE + 0.02 {
                    return None;
                }
            }
        }
        let grad = |xx: i32, yy: i32| {
            let gx = (at(xx + 1, yy - 1) + 2.0 * at(xx + 1, yy) + at(xx + 1, yy + 1))
                - (at(xx - 1, yy - 1) + 2.0 * at(xx - 1, yy) + at(xx - 1, yy + 1));
            let gy = (at(xx - 1, yy + 1) + 2.0 * at(xx, yy + 1) + at(xx + 1, yy + 1))
                - (at(xx - 1, yy - 1) + 2.0 * at(xx, yy - 1) + at(xx + 1, yy - 1));
            Vector2::new(f64::from(gx) / 8.0, f64::from(gy) / 8.0)
        };
        let g = grad(x, y);
        let m = g.norm();
        if m < f64::from(MIN_REFLECTIVITY_GRADIENT) {
            return None;
        }
        let n = g / m;
        let (sx, sy) = (n.x.round() as i32, n.y.round() as i32);
        let ahead = grad(x + sx, y + sy).norm();
        let behind = grad(x - sx, y - sy).norm();
        (m >= ahead && m > behind).then_some(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use irispath_calib::{CameraModel, Distortion};

    #[test]
    fn contour_edges_sit_on_the_silhouette_not_inside_it() {
        // A 0.5 m plate 2 m ahead of a wall 4 m ahead, points on jittered grids (camera =
        // LiDAR frame), rendered at the estimator's density (1.5 points per cell).
        let (w, h, f) = (200u32, 160u32, 200.0);
        let k = [f, 0.0, 100.0, 0.0, f, 80.0, 0.0, 0.0, 1.0];
        let model = CameraModel::from_k(w, h, &k, Distortion::None).expect("camera");
        let camera = Projector::new(&model);
        let mut state = 7u64;
        let mut jitter = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut points = Vec::new();
        for (half, z, step) in [(0.25, 2.0, 0.012), (1.2, 4.0, 0.024)] {
            let n = (2.0 * half / step) as i32;
            for i in 0..=n {
                for j in 0..=n {
                    let x = -half + step * (f64::from(i) + jitter());
                    let y = -half + step * (f64::from(j) + jitter());
                    points.push(LidarPoint {
                        p: Point3::new(x, y, z),
                        reflectivity: 100.0,
                    });
                }
            }
        }
        let pose = Isometry3::identity();
        let scale = cell_scale(&points, &camera, &pose, 1.5);
        let edges = render(&points, &camera, &pose, scale).edges(&points, &pose, false);
        // Signed distance along each contour's normal from the plate's silhouette (its sides
        // at 100 +- 25 px and 80 +- 25 px), by the point's projection and by the edge's place.
        let silhouette = |px: Vector2<f64>, n: Vector2<f64>| {
            let side = if n.x.abs() > n.y.abs() {
                (100.0 + 25.0 * n.x.signum(), px.x, n.x.signum())
            } else {
                (80.0 + 25.0 * n.y.signum(), px.y, n.y.signum())
            };
            (side.1 - side.0) * side.2
        };
        let (mut raw, mut placed, mut count) = (0.0, 0.0, 0.0);
        for e in edges.iter().filter(|e| e.kind == EdgeKind::Contour) {
            let px = camera.project(&e.point).expect("in front").coords;
            raw += silhouette(px, e.normal);
            placed += silhouette(e.at(px), e.normal);
            count += 1.0;
        }
        assert!(count > 60.0, "{count} contour edges");
        let (raw, placed) = (raw / count, placed / count);
        let cell = 1.0 / scale;
        // The points lie inside the plate; the edges, on average, on its outline.
        assert!(
            raw < -0.15 * cell,
            "projections {raw:.3} px, cell {cell:.2} px"
        );
        assert!(
            placed.abs() < 0.5 * raw.abs() && placed.abs() < 0.15 * cell,
            "edges {placed:.3} px against projections {raw:.3} px, cell {cell:.2} px"
        );
    }
}
