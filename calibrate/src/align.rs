//! The 6-DoF alignment of model edges (LiDAR points on contours and reflectivity steps) with
//! image edges: a rotation grid search on a chamfer score for the basin, a translation grid
//! (each shift with the rotation that keeps the model where it was, so that only the parallax
//! between near and far edges changes), then Gauss-Newton on point-to-edge distances along the
//! image edge normal with Tukey weights, over shrinking association gates; the uncertainty from
//! a tile bootstrap of the last linearisation.
//!
//! Pose updates are left-multiplied in the camera frame: T <- exp(delta) T, delta = (v, w)
//! with v a translation and w a rotation vector, both in the camera's axes.

use crate::edges::EdgeMap;
use crate::projector::Projector;
use crate::render::ModelEdge;
use nalgebra::{
    Isometry3, Matrix6, Point3, Translation3, UnitQuaternion, Vector2, Vector3, Vector6,
};

/// Edges whose normals differ by more than this (cosine) are not associated.
const MIN_NORMAL_COSINE: f64 = 0.8;
/// Most model edges used by the grid search (a fixed stride through them).
const SEARCH_EDGES: usize = 4000;
/// Gauss-Newton damping added to the normal equations' diagonal.
const DAMPING: f64 = 1e-6;
/// Bootstrap resamples.
const BOOTSTRAP_DRAWS: usize = 200;
/// Fewest associated edges for a solve.
pub const MIN_CORRESPONDENCES: usize = 30;

/// exp(delta) as an isometry.
pub fn exp(delta: &Vector6<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(delta[0], delta[1], delta[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(delta[3], delta[4], delta[5])),
    )
}

/// Pixel of a camera-frame point.
fn pixel(camera: &Projector<'_>, p: &Point3<f64>) -> Option<Vector2<f64>> {
    let px = camera.project(p)?;
    camera.contains(&px).then_some(px.coords)
}

/// d pixel / d point (2x3), by central differences.
fn projection_jacobian(camera: &Projector<'_>, p: &Point3<f64>) -> Option<[Vector3<f64>; 2]> {
    let h = 1e-6 * p.coords.norm().max(1.0);
    let mut cols = [Vector2::zeros(); 3];
    for (a, col) in cols.iter_mut().enumerate() {
        let mut lo = *p;
        let mut hi = *p;
        lo[a] -= h;
        hi[a] += h;
        *col = (camera.project(&hi)?.coords - camera.project(&lo)?.coords) / (2.0 * h);
    }
    Some([
        Vector3::new(cols[0].x, cols[1].x, cols[2].x),
        Vector3::new(cols[0].y, cols[1].y, cols[2].y),
    ])
}

/// The chamfer score of a pose: how many model edges land near a compatible image edge.
fn score(
    model: &[ModelEdge],
    stride: usize,
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    sigma_px: f64,
) -> f64 {
    let mut s = 0.0;
    for m in model.iter().step_by(stride) {
        let Some(px) = pixel(camera, &(pose * m.point)).map(|px| m.at(px)) else {
            continue;
        };
        let Some(e) = map.nearest_to(px.x, px.y) else {
            continue;
        };
        if m.normal.dot(&e.normal).abs() < MIN_NORMAL_COSINE {
            continue;
        }
        let d2 = (px - e.pos).norm_squared();
        s += (-0.5 * d2 / (sigma_px * sigma_px)).exp();
    }
    s
}

/// A grid of rotations about the camera centre.
#[derive(Clone, Copy, Debug)]
pub struct SearchGrid {
    /// Half width about the camera's x and y axes, degrees.
    pub half_deg: f64,
    /// Half width about its optical axis, degrees.
    pub half_roll_deg: f64,
    /// Step, degrees.
    pub step_deg: f64,
    /// Scale of the chamfer score, pixels.
    pub sigma_px: f64,
}

/// The points (i, j, k) step of the lattice |i|, |j| <= n, |k| <= nz, in grid order.
fn lattice(n: i32, nz: i32, step: f64) -> Vec<Vector3<f64>> {
    (-n..=n)
        .flat_map(|i| (-n..=n).flat_map(move |j| (-nz..=nz).map(move |k| (i, j, k))))
        .map(|(i, j, k)| Vector3::new(f64::from(i), f64::from(j), f64::from(k)) * step)
        .collect()
}

/// The order of scored grid points (score, index): best score first, ties in grid order, so
/// the choice is the same whatever the thread count (no two points are equal in it).
fn best_first(a: &(f64, usize), b: &(f64, usize)) -> std::cmp::Ordering {
    b.0.total_cmp(&a.0).then(a.1.cmp(&b.1))
}

/// The best rotation of `pose` about the camera centre on `grid` by the chamfer score.
pub fn grid_search(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    grid: &SearchGrid,
) -> Isometry3<f64> {
    grid_basins(model, map, camera, pose, grid, 1, 0.0)
        .into_iter()
        .next()
        .map_or(*pose, |(_, p)| p)
}

/// The `count` best rotations of `pose` on `grid` by the chamfer score, each at least
/// `apart_deg` from the better ones, with their scores: the candidate basins, best first.
/// The unrotated pose is among the candidates.
pub fn grid_basins(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    grid: &SearchGrid,
    count: usize,
    apart_deg: f64,
) -> Vec<(f64, Isometry3<f64>)> {
    let SearchGrid {
        half_deg,
        half_roll_deg,
        step_deg,
        sigma_px,
    } = *grid;
    let stride = model.len().div_ceil(SEARCH_EDGES).max(1);
    let n = (half_deg / step_deg).round() as i32;
    let nr = (half_roll_deg / step_deg).round() as i32;
    let candidates = lattice(n, nr, step_deg);
    use rayon::prelude::*;
    let mut scored: Vec<(f64, usize)> = candidates
        .par_iter()
        .enumerate()
        .map(|(idx, w_deg)| {
            let w = w_deg.map(f64::to_radians);
            let cand = exp(&Vector6::new(0.0, 0.0, 0.0, w.x, w.y, w.z)) * pose;
            (score(model, stride, map, camera, &cand, sigma_px), idx)
        })
        .collect();
    scored.sort_by(best_first);
    let mut picked: Vec<(f64, Vector3<f64>)> = Vec::new();
    for (s, idx) in scored {
        if picked.len() >= count {
            break;
        }
        let w = candidates[idx];
        if picked.iter().all(|(_, p)| (p - w).norm() >= apart_deg) {
            picked.push((s, w));
        }
    }
    picked
        .into_iter()
        .map(|(s, w)| {
            let w = w.map(f64::to_radians);
            (s, exp(&Vector6::new(0.0, 0.0, 0.0, w.x, w.y, w.z)) * pose)
        })
        .collect()
}

/// A grid of camera translations, each with the rotation that keeps the model's centroid
/// where it was: a translation error of the guess is mostly absorbed by a rotation (the
/// rotation search finds that one), and what is left is the parallax between near and far
/// edges, which this grid looks for.
#[derive(Clone, Copy, Debug)]
pub struct TranslationGrid {
    /// Half width along each camera axis, metres.
    pub half_m: f64,
    /// Step, metres.
    pub step_m: f64,
    /// Scale of the chamfer score, pixels.
    pub sigma_px: f64,
}

/// The best translation of `pose` on `grid` (with its centroid-keeping rotation) by the
/// chamfer score; `pose` itself where nothing scores better.
pub fn translation_search(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    grid: &TranslationGrid,
) -> Isometry3<f64> {
    let stride = model.len().div_ceil(SEARCH_EDGES).max(1);
    let Some(centroid) = centroid_ahead(model, pose, stride) else {
        return *pose;
    };
    let n = (grid.half_m / grid.step_m).round() as i32;
    let offsets = lattice(n, n, grid.step_m);
    let candidate = |t: &Vector3<f64>| shifted_keeping(pose, t, &centroid);
    use rayon::prelude::*;
    let best = offsets
        .par_iter()
        .enumerate()
        .map(|(idx, t)| {
            let s = score(model, stride, map, camera, &candidate(t), grid.sigma_px);
            (s, idx)
        })
        .min_by(best_first);
    let unmoved = score(model, stride, map, camera, pose, grid.sigma_px);
    match best {
        Some((s, idx)) if s > unmoved => candidate(&offsets[idx]),
        _ => *pose,
    }
}

/// The mean camera-frame position at `pose` of every `stride`-th model edge in front of the
/// camera; None where none is, or where the mean is the camera centre.
pub fn centroid_ahead(
    model: &[ModelEdge],
    pose: &Isometry3<f64>,
    stride: usize,
) -> Option<Vector3<f64>> {
    let ahead: Vec<Vector3<f64>> = model
        .iter()
        .step_by(stride.max(1))
        .map(|m| (pose * m.point).coords)
        .filter(|p| p.z > 0.0)
        .collect();
    if ahead.is_empty() {
        return None;
    }
    let centroid = ahead.iter().sum::<Vector3<f64>>() / ahead.len() as f64;
    (centroid.norm_squared() > 0.0).then_some(centroid)
}

/// `pose` moved by `t` (camera axes) and turned so that the camera-frame point `centroid`
/// keeps its direction to first order: the point moves by t + w x c, and w = (t x c) / |c|^2
/// cancels the part of t across c.
pub fn shifted_keeping(
    pose: &Isometry3<f64>,
    t: &Vector3<f64>,
    centroid: &Vector3<f64>,
) -> Isometry3<f64> {
    let w = t.cross(centroid) / centroid.norm_squared();
    exp(&Vector6::new(t.x, t.y, t.z, w.x, w.y, w.z)) * pose
}

/// One associated model edge, linearised.
#[derive(Clone, Copy, Debug)]
struct Row {
    j: Vector6<f64>,
    r: f64,
    w: f64,
    tile: (i32, i32),
}

fn associate(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    gate_px: f64,
    tile_px: f64,
) -> Vec<Row> {
    let mut rows = Vec::new();
    for m in model {
        let pc = pose * m.point;
        let Some(px) = pixel(camera, &pc).map(|px| m.at(px)) else {
            continue;
        };
        let Some(e) = map.nearest_to(px.x, px.y) else {
            continue;
        };
        if m.normal.dot(&e.normal).abs() < MIN_NORMAL_COSINE {
            continue;
        }
        let r = e.normal.dot(&(px - e.pos));
        if r.abs() > gate_px || (px - e.pos).norm() > 2.0 * gate_px {
            continue;
        }
        let Some([dx, dy]) = projection_jacobian(camera, &pc) else {
            continue;
        };
        let dn = dx * e.normal.x + dy * e.normal.y;
        // d point / d delta = [I | -[p]x].
        let p = pc.coords;
        let jr = p.cross(&dn);
        let u = (r / gate_px).clamp(-1.0, 1.0);
        let w = (1.0 - u * u).powi(2);
        rows.push(Row {
            j: Vector6::new(dn.x, dn.y, dn.z, jr.x, jr.y, jr.z),
            r,
            w,
            tile: (
                (px.x / tile_px).floor() as i32,
                (px.y / tile_px).floor() as i32,
            ),
        });
    }
    rows
}

fn normal_equations<'a>(
    rows: impl Iterator<Item = (&'a Row, f64)>,
) -> (Matrix6<f64>, Vector6<f64>) {
    let mut h = Matrix6::zeros();
    let mut g = Vector6::zeros();
    for (row, k) in rows {
        let w = row.w * k;
        h += row.j * row.j.transpose() * w;
        g += row.j * (row.r * w);
    }
    (h, g)
}

/// The outcome of an alignment.
#[derive(Clone, Debug)]
pub struct Alignment {
    /// x_camera = pose x_lidar.
    pub pose: Isometry3<f64>,
    /// Covariance of delta (translation m, rotation rad) in the camera's axes.
    pub covariance: Matrix6<f64>,
    /// Weighted RMS of the point-to-edge residuals, pixels.
    pub residual_px: f64,
    /// Associated model edges at the end.
    pub correspondences: usize,
}

/// Gauss-Newton on the point-to-edge distances within `gate_px`, `iterations` times.
pub fn refine(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    gate_px: f64,
    iterations: usize,
) -> Option<Isometry3<f64>> {
    let mut pose = *pose;
    for _ in 0..iterations {
        let rows = associate(model, map, camera, &pose, gate_px, f64::INFINITY);
        if rows.len() < MIN_CORRESPONDENCES {
            return None;
        }
        let (mut h, g) = normal_equations(rows.iter().map(|r| (r, 1.0)));
        for i in 0..6 {
            h[(i, i)] += DAMPING * (1.0 + h[(i, i)]);
        }
        let delta = h.cholesky()?.solve(&(-g));
        pose = exp(&delta) * pose;
        if delta.norm() < 1e-7 {
            break;
        }
    }
    Some(pose)
}

/// The support of `pose`: the Tukey-weighted share of the model edges in view that find a
/// compatible image edge within `gate_px`, to compare candidate basins on one edge map. A
/// share and not a sum: a camera put in the wrong place sees depth jumps the LiDAR's own
/// viewpoint hides (its shadows), and a wrong basin that turns dense structure into view has
/// more model edges, so summed weights favoured such basins (a thermal scene whose true pose
/// has 137 contours in view, 79 % of them supported, lost to basins with 248-281 contours,
/// 65-67 % supported).
pub fn support(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    gate_px: f64,
) -> f64 {
    let weight: f64 = associate(model, map, camera, pose, gate_px, f64::INFINITY)
        .iter()
        .map(|r| r.w)
        .sum();
    let in_view = model
        .iter()
        .filter(|m| pixel(camera, &(pose * m.point)).is_some())
        .count();
    if in_view == 0 {
        0.0
    } else {
        weight / in_view as f64
    }
}

/// The 6-vector delta (translation, rotation vector; camera axes) with exp(delta) b = a.
pub fn delta_between(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Vector6<f64> {
    let d = a * b.inverse();
    let (t, w) = (d.translation.vector, d.rotation.scaled_axis());
    Vector6::new(t.x, t.y, t.z, w.x, w.y, w.z)
}

/// The adjoint of `t` for deltas (translation, rotation vector) left-multiplied: exp(Ad d) t
/// = t exp(d) to first order, so a delta of the frame `t` maps from is Ad d in the frame it
/// maps to (a covariance C there is Ad C Ad^T).
pub fn adjoint(t: &Isometry3<f64>) -> Matrix6<f64> {
    let r = t.rotation.to_rotation_matrix().into_inner();
    let tx = t.translation.vector.cross_matrix();
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    a.fixed_view_mut::<3, 3>(0, 3).copy_from(&(tx * r));
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    a
}

/// A small deterministic generator for the bootstrap.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// Residual and uncertainty at `pose`: the weighted RMS and a bootstrap over image tiles of
/// `tile_px` of the Gauss-Newton step (tiles keep the correlation of points along one edge,
/// and of the edges of one object, together).
pub fn assess(
    model: &[ModelEdge],
    map: &EdgeMap,
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    gate_px: f64,
    tile_px: f64,
) -> Option<Alignment> {
    let rows = associate(model, map, camera, pose, gate_px, tile_px);
    if rows.len() < MIN_CORRESPONDENCES {
        return None;
    }
    let wsum: f64 = rows.iter().map(|r| r.w).sum();
    let residual_px = (rows.iter().map(|r| r.w * r.r * r.r).sum::<f64>() / wsum.max(1e-12)).sqrt();
    let mut tiles: Vec<(i32, i32)> = rows.iter().map(|r| r.tile).collect();
    tiles.sort_unstable();
    tiles.dedup();
    let tile_of: Vec<usize> = rows
        .iter()
        .map(|r| tiles.binary_search(&r.tile).unwrap_or(0))
        .collect();
    let mut per_tile = vec![(Matrix6::zeros(), Vector6::zeros()); tiles.len()];
    for (row, &t) in rows.iter().zip(&tile_of) {
        per_tile[t].0 += row.j * row.j.transpose() * row.w;
        per_tile[t].1 += row.j * (row.r * row.w);
    }
    let mut rng = SplitMix(0x5eed_ca11_b4a7_e000 ^ rows.len() as u64);
    let mut draws = Vec::with_capacity(BOOTSTRAP_DRAWS);
    for _ in 0..BOOTSTRAP_DRAWS {
        let mut h = Matrix6::zeros();
        let mut g = Vector6::zeros();
        for _ in 0..tiles.len() {
            let t = (rng.next() % tiles.len() as u64) as usize;
            h += per_tile[t].0;
            g += per_tile[t].1;
        }
        for i in 0..6 {
            h[(i, i)] += DAMPING * (1.0 + h[(i, i)]);
        }
        if let Some(c) = h.cholesky() {
            draws.push(c.solve(&(-g)));
        }
    }
    if draws.len() < BOOTSTRAP_DRAWS / 2 {
        return None;
    }
    let mean = draws.iter().sum::<Vector6<f64>>() / draws.len() as f64;
    let covariance = draws
        .iter()
        .map(|d| (d - mean) * (d - mean).transpose())
        .sum::<Matrix6<f64>>()
        / (draws.len() - 1) as f64;
    Some(Alignment {
        pose: *pose,
        covariance,
        residual_px,
        correspondences: rows.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shift_keeps_the_centroid_in_view_and_moves_the_near_against_the_far() {
        let pose = Isometry3::translation(0.1, -0.2, 0.05);
        let centroid = Vector3::new(0.3, -0.2, 3.0);
        let t = Vector3::new(0.04, -0.03, 0.02);
        let moved = shifted_keeping(&pose, &t, &centroid);
        // The centroid, carried back to the pose's input frame and through the moved pose.
        let at = |p: &Isometry3<f64>, c: &Vector3<f64>| {
            let x = pose.inverse() * Point3::from(*c);
            (p * x).coords
        };
        let dir = |v: Vector3<f64>| v / v.norm();
        let kept = dir(at(&moved, &centroid)).dot(&dir(centroid));
        // Second order only: 1 - cos is about (|t| / |c|)^2 / 2 at most.
        assert!(1.0 - kept < 1e-4, "{kept}");
        // A point twice as near along the same ray moves across it: the parallax is left.
        let near = centroid * 0.5;
        let across = 1.0 - dir(at(&moved, &near)).dot(&dir(near));
        assert!(across > 10.0 * (1.0 - kept), "{across} vs {kept}");
        // The adjoint carries a delta through a pose.
        let t = Isometry3::from_parts(
            Translation3::new(0.3, -0.1, 0.2),
            UnitQuaternion::from_euler_angles(0.2, -0.4, 0.1),
        );
        let d = Vector6::new(1e-3, -2e-3, 5e-4, 1e-3, 2e-3, -3e-3);
        let carried = exp(&(adjoint(&t) * d)) * t;
        let direct = t * exp(&d);
        let gap = (carried.to_homogeneous() - direct.to_homogeneous()).norm();
        // Second order in d (the exp here is not SE(3)'s); d itself moves t by ~4e-3.
        assert!(gap < 1e-4, "{gap}");
        assert!((t.to_homogeneous() - direct.to_homogeneous()).norm() > 1e-3);
        // No shift, no change.
        assert_eq!(shifted_keeping(&pose, &Vector3::zeros(), &centroid), pose);
    }
}
