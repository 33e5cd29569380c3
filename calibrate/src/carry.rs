//! The RGB image's edges carried into the LiDAR frame by the LiDAR's depth at the RGB
//! estimate, for the thermal camera's alignment: the thermal field shares object boundaries
//! and some inks with the visible, and the RGB camera (twice the thermal one's pixels per
//! degree) places those edges finer than the LiDAR's cells do. Aligned with them as well as
//! with the LiDAR's contours, the thermal pose is refined against the RGB one through the
//! LiDAR: the joint refinement of T_rgb_ir.

use crate::edges::EdgeMap;
use crate::input::LidarPoint;
use crate::projector::Projector;
use crate::render::{EdgeKind, ModelEdge, Rendering, EMPTY, JUMP_ABSOLUTE_M, JUMP_RELATIVE};
use nalgebra::{Isometry3, Point2, Point3, Vector2};

/// Fewest LiDAR-backed cells about an edgel for a depth.
const MIN_CELLS: usize = 3;

/// An image edge of one camera as a 3D curve element, LiDAR frame.
#[derive(Clone, Copy, Debug)]
pub struct CarriedEdge {
    /// The edge's point.
    pub point: Point3<f64>,
    /// A point one pixel along the edge at the same depth (for its direction in another
    /// camera).
    pub along: Point3<f64>,
    /// Whether it lies on a silhouette.
    pub silhouette: bool,
}

/// The edgels of `map` (an image of `camera`, x_camera = `pose` x_lidar) with the depth of the
/// LiDAR points `rendering` (made at `pose`) shows about them, in the LiDAR frame, every
/// `keep_every`-th of them (in scan order: about one per pixel of a coarser camera they are
/// carried to, where finer ones say nothing more but weigh the image's edges more against
/// the LiDAR's); edgels on surfaces the LiDAR did not see are left out.
pub fn carry(
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    rendering: &Rendering,
    points: &[LidarPoint],
    keep_every: usize,
) -> Vec<CarriedEdge> {
    let to_lidar = pose.inverse();
    let (w, h) = (rendering.width as i64, rendering.height as i64);
    let mut out = Vec::new();
    for e in map.edgels.iter().step_by(keep_every.max(1)) {
        let (cx, cy) = (
            ((e.pos.x + 0.5) * rendering.scale).floor() as i64,
            ((e.pos.y + 0.5) * rendering.scale).floor() as i64,
        );
        let mut depths = Vec::with_capacity(9);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (x, y) = (cx + dx, cy + dy);
                if x < 0 || y < 0 || x >= w || y >= h {
                    continue;
                }
                let i = rendering.index[(y * w + x) as usize];
                if i != EMPTY {
                    if let Some(lp) = points.get(i as usize) {
                        depths.push((pose * lp.p).z);
                    }
                }
            }
        }
        if depths.len() < MIN_CELLS {
            continue;
        }
        depths.sort_by(f64::total_cmp);
        let (near, far) = (depths[0], depths[depths.len() - 1]);
        // A depth jump among them (as the renderer's contours find one): the edgel lies on a
        // silhouette, which belongs to the near surface.
        let silhouette = far > near * (1.0 + f64::from(JUMP_RELATIVE)) + f64::from(JUMP_ABSOLUTE_M);
        let z = if silhouette {
            near
        } else {
            depths[depths.len() / 2]
        };
        let tangent = Vector2::new(-e.normal.y, e.normal.x);
        let lift = |px: Vector2<f64>| {
            let ray = camera.camera.unproject(&Point2::from(px))?;
            (ray.z > 1e-6).then(|| Point3::from(ray.into_inner() * (z / ray.z)))
        };
        let (Some(p), Some(q)) = (lift(e.pos), lift(e.pos + tangent)) else {
            continue;
        };
        out.push(CarriedEdge {
            point: to_lidar * p,
            along: to_lidar * q,
            silhouette,
        });
    }
    out
}

/// The carried edges that `camera` at `pose` sees (on the surface its `rendering` shows), as
/// model edges with their normals in its image.
pub fn model_edges(
    carried: &[CarriedEdge],
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    rendering: &Rendering,
) -> Vec<ModelEdge> {
    let mut out = Vec::new();
    for c in carried {
        let pc = pose * c.point;
        let (Some(u), Some(v)) = (camera.project(&pc), camera.project(&(pose * c.along))) else {
            continue;
        };
        if !camera.contains(&u) || !rendering.shows(&u.coords, pc.z) {
            continue;
        }
        let Some(t) = (v - u).try_normalize(1e-9) else {
            continue;
        };
        out.push(ModelEdge {
            point: c.point,
            normal: Vector2::new(-t.y, t.x),
            offset_px: 0.0,
            kind: EdgeKind::Carried,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::{delta_between, refine};
    use crate::edges::edge_map;
    use crate::render::render;
    use crate::toy_scene::{scene, turned};

    #[test]
    fn the_thermal_pose_comes_back_from_the_visible_edges_alone() {
        let s = scene();
        let (ir, rgb) = (Projector::new(&s.ir_cam), Projector::new(&s.rgb_cam));
        let rgb_map = edge_map(&s.rgb_img, 0.8, 4);
        let shown = render(&s.points, &rgb, &s.t_rgb, 0.5);
        let carried = carry(&rgb_map, &rgb, &s.t_rgb, &shown, &s.points, 1);
        // The box's outline is a silhouette (the near depth), the square's a surface edge.
        let silhouettes = carried.iter().filter(|c| c.silhouette).count();
        assert!(
            silhouettes > 100 && carried.len() > silhouettes + 100,
            "{silhouettes} of {}",
            carried.len()
        );
        // Carried into the thermal camera at its true pose, they land on its image's edges.
        let ir_map = edge_map(&s.ir_img, 0.8, 4);
        let model_of = |edges: &[CarriedEdge], t: &Isometry3<f64>| {
            model_edges(edges, &ir, t, &render(&s.points, &ir, t, 0.5))
        };
        let model_at = |t: &Isometry3<f64>| model_of(&carried, t);
        let off = |model: &[ModelEdge], t: &Isometry3<f64>| {
            let mut d: Vec<f64> = model
                .iter()
                .filter_map(|m| {
                    let px = ir.project(&(t * m.point))?.coords;
                    let e = ir_map.nearest_to(px.x, px.y)?;
                    Some(e.normal.dot(&(px - e.pos)).abs())
                })
                .collect();
            d.sort_by(f64::total_cmp);
            d[d.len() / 2]
        };
        let all = model_at(&s.t_ir);
        assert!(off(&all, &s.t_ir) < 0.2, "{}", off(&all, &s.t_ir));
        // The silhouettes too (at the far side's depth they would land a few pixels off, or
        // behind the box).
        let outline: Vec<CarriedEdge> = carried.iter().filter(|c| c.silhouette).copied().collect();
        let outline = model_of(&outline, &s.t_ir);
        assert!(outline.len() > 100, "{}", outline.len());
        assert!(off(&outline, &s.t_ir) < 0.2, "{}", off(&outline, &s.t_ir));
        // Aligned with them alone, the thermal pose stays at the truth from it, and comes back
        // from turns and a shift.
        let align_from = |start: Isometry3<f64>| {
            let mut pose = start;
            for gate in [4.0, 2.0, 1.5] {
                for _ in 0..3 {
                    pose = refine(&model_at(&pose), &ir_map, &ir, &pose, gate, 6).expect("refines");
                }
            }
            let d = delta_between(&pose, &s.t_ir);
            (
                d.fixed_rows::<3>(0).norm() * 100.0,
                d.fixed_rows::<3>(3).norm().to_degrees(),
            )
        };
        for start in [
            s.t_ir,
            turned(&s.t_ir, (0.4, -0.4, 0.2)),
            Isometry3::translation(0.01, -0.005, 0.0) * turned(&s.t_ir, (-0.5, 0.3, -0.3)),
        ] {
            let (t_cm, r_deg) = align_from(start);
            assert!(t_cm < 0.3 && r_deg < 0.05, "{t_cm} cm {r_deg} deg");
        }
    }
}
