//! How well a pair of poses (x_ir = T_ir x_lidar, x_rgb = T_rgb x_lidar) makes the two
//! cameras agree with each other: every LiDAR point both see is looked up in both images, and
//! their edges must coincide there (the thermal field shares object boundaries and some inks
//! with the visible). A camera in a wrong basin (a rotation traded for a translation, a poster
//! edge taken for a contour) still aligns its own edges with the LiDAR's nearly as well as in
//! the true one, but its image then lands on the wrong part of the other camera's image: this
//! scores the composed T_rgb_ir = T_rgb T_ir^-1 with the LiDAR's depth for the warp.

use crate::edges::blur;
use crate::image::Gray;
use crate::input::LidarPoint;
use crate::projector::Projector;
use crate::render::{render, Rendering, EMPTY};
use nalgebra::{Isometry3, Point3, Vector2, Vector3};

/// Smoothing of the images for the comparison, degrees of view (both cameras alike).
pub const BLUR_DEG: f64 = 0.25;

/// One camera's image ready for the comparison: smoothed, with its gradient.
pub struct View<'a> {
    /// The camera.
    pub camera: Projector<'a>,
    gx: Gray,
    gy: Gray,
}

impl<'a> View<'a> {
    /// The view of `image` (values 0..1) in `camera`, smoothed by `blur_deg`.
    pub fn new(image: &Gray, camera: Projector<'a>, blur_deg: f64) -> View<'a> {
        let sigma = blur_deg * camera.camera.fx.to_radians();
        let s = blur(image, sigma);
        let (w, h) = (s.width, s.height);
        let (mut gx, mut gy) = (Gray::zeros(w, h), Gray::zeros(w, h));
        for y in 0..h {
            for x in 0..w {
                let (xi, yi) = (x as isize, y as isize);
                gx.data[y * w + x] = 0.5 * (s.at(xi + 1, yi) - s.at(xi - 1, yi));
                gy.data[y * w + x] = 0.5 * (s.at(xi, yi + 1) - s.at(xi, yi - 1));
            }
        }
        View { camera, gx, gy }
    }

    /// The gradient at a pixel, in image units per pixel times the focal length (so that two
    /// cameras of different resolution weigh an edge of the same contrast alike).
    fn gradient(&self, px: &Vector2<f64>) -> Option<Vector2<f64>> {
        let gx = self.gx.sample(px.x, px.y)?;
        let gy = self.gy.sample(px.x, px.y)?;
        Some(Vector2::new(f64::from(gx), f64::from(gy)) * self.camera.camera.fx)
    }

    fn pixel(&self, p: &Point3<f64>) -> Option<Vector2<f64>> {
        let px = self.camera.project(p)?;
        self.camera.contains(&px).then_some(px.coords)
    }
}

/// The agreement of the two images under a pair of poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Agreement {
    /// Normalised correlation of the edges (gradient magnitudes weighted by the squared
    /// cosine between the IR edge's direction carried into the RGB image and the RGB one's).
    pub edges: f64,
    /// LiDAR points seen by both cameras.
    pub samples: usize,
}

/// The indices of the points a rendering shows.
pub fn shown(r: &Rendering) -> Vec<u32> {
    r.index.iter().copied().filter(|&i| i != EMPTY).collect()
}

/// The agreement of the images of `from` and `to` at `t_from`, `t_to` over the points
/// `sample` of `points` (seen by `from` at `t_from`, [`shown`]) that, where given, the
/// rendering `to_render` (made at `t_to`) does not hide.
pub fn agreement(
    from: &View<'_>,
    to: &View<'_>,
    points: &[LidarPoint],
    (t_from, sample): (&Isometry3<f64>, &[u32]),
    (t_to, to_render): (&Isometry3<f64>, Option<&Rendering>),
) -> Agreement {
    let to_from = t_to * t_from.inverse();
    let (mut num, mut sum_from, mut sum_to) = (0.0, 0.0, 0.0);
    let mut samples = 0;
    for &i in sample {
        let Some(lp) = points.get(i as usize) else {
            continue;
        };
        let x_from = t_from * lp.p;
        let x_to = to_from * x_from;
        let (Some(u_from), Some(u_to)) = (from.pixel(&x_from), to.pixel(&x_to)) else {
            continue;
        };
        if to_render.is_some_and(|r| !r.shows(&u_to, x_to.z)) {
            continue;
        }
        let (Some(g_from), Some(g_to)) = (from.gradient(&u_from), to.gradient(&u_to)) else {
            continue;
        };
        samples += 1;
        let (m_from, m_to) = (g_from.norm(), g_to.norm());
        sum_from += m_from * m_from;
        sum_to += m_to * m_to;
        if m_from < 1e-9 || m_to < 1e-9 {
            continue;
        }
        // The edge's tangent carried into the other image (one pixel along it, at the
        // point's depth): its normal there is what the other gradient must point along.
        let tangent = Vector2::new(-g_from.y, g_from.x) / m_from;
        let c = from.camera.camera;
        let step = Vector3::new(
            tangent.x * x_from.z / c.fx,
            tangent.y * x_from.z / c.fy,
            0.0,
        );
        let Some(u_next) = to.camera.project(&(to_from * (x_from + step))) else {
            continue;
        };
        let Some(carried) = (u_next.coords - u_to).try_normalize(1e-12) else {
            continue;
        };
        let sin = carried.perp(&(g_to / m_to));
        num += m_from * m_to * sin * sin;
    }
    let edges = if sum_from > 0.0 && sum_to > 0.0 {
        num / (sum_from * sum_to).sqrt()
    } else {
        0.0
    };
    Agreement { edges, samples }
}

/// The agreement of every pair of candidate poses: `[i][j]` for IR candidate i and RGB j.
pub fn agreements(
    ir: (&View<'_>, &[Isometry3<f64>], f64),
    rgb: (&View<'_>, &[Isometry3<f64>], f64),
    points: &[LidarPoint],
) -> Vec<Vec<Agreement>> {
    let (ir_view, ir_poses, ir_scale) = ir;
    let (rgb_view, rgb_poses, rgb_scale) = rgb;
    let ir_shown: Vec<Vec<u32>> = ir_poses
        .iter()
        .map(|t| shown(&render(points, &ir_view.camera, t, ir_scale)))
        .collect();
    let rgb_renders: Vec<Rendering> = rgb_poses
        .iter()
        .map(|t| render(points, &rgb_view.camera, t, rgb_scale))
        .collect();
    ir_poses
        .iter()
        .zip(&ir_shown)
        .map(|(ti, ri)| {
            rgb_poses
                .iter()
                .zip(&rgb_renders)
                .map(|(tr, rr)| agreement(ir_view, rgb_view, points, (ti, ri), (tr, Some(rr))))
                .collect()
        })
        .collect()
}

/// Weight of the cross-camera agreement against the two LiDAR supports in the joint choice:
/// each term is a share of its best, so 1 puts the three on an equal footing (not tuned; the
/// logged candidates of seeds 1-20 did not rank 0.5-4 apart).
const AGREEMENT_WEIGHT: f64 = 1.0;

/// The IR and RGB candidates (support, pose) that go on together: the combination with the
/// most of each camera's support (a share of its best candidate's) plus the agreement of the
/// two images (a share of the best combination's), [`AGREEMENT_WEIGHT`] times.
pub fn choose(
    ir: (&View<'_>, &[(f64, Isometry3<f64>)], f64),
    rgb: (&View<'_>, &[(f64, Isometry3<f64>)], f64),
    points: &[LidarPoint],
) -> (usize, usize) {
    let poses = |c: &[(f64, Isometry3<f64>)]| c.iter().map(|(_, t)| *t).collect::<Vec<_>>();
    let (ir_poses, rgb_poses) = (poses(ir.1), poses(rgb.1));
    let table = agreements((ir.0, &ir_poses, ir.2), (rgb.0, &rgb_poses, rgb.2), points);
    let best = |c: &[(f64, Isometry3<f64>)]| c.iter().map(|(s, _)| *s).fold(0.0, f64::max);
    let (ir_best, rgb_best) = (best(ir.1), best(rgb.1));
    let edges_best = table.iter().flatten().map(|a| a.edges).fold(0.0, f64::max);
    let share = |v: f64, of: f64| if of > 0.0 { v / of } else { 0.0 };
    let mut chosen = (0, 0, f64::NEG_INFINITY);
    for (i, row) in table.iter().enumerate() {
        for (j, a) in row.iter().enumerate() {
            let score = share(ir.1[i].0, ir_best)
                + share(rgb.1[j].0, rgb_best)
                + AGREEMENT_WEIGHT * share(a.edges, edges_best);
            tracing::debug!(
                ir = i,
                rgb = j,
                edges = a.edges,
                samples = a.samples,
                score,
                "joint candidate"
            );
            if score > chosen.2 {
                chosen = (i, j, score);
            }
        }
    }
    (chosen.0, chosen.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy_scene::{scene, turned};
    use nalgebra::Isometry3;

    #[test]
    fn the_true_poses_agree_better_than_a_turned_or_shifted_one() {
        let s = scene();
        let ir = View::new(&s.ir_img, Projector::new(&s.ir_cam), BLUR_DEG);
        let rgb = View::new(&s.rgb_img, Projector::new(&s.rgb_cam), BLUR_DEG);
        let score = |t_rgb: &Isometry3<f64>| {
            let ri = shown(&render(&s.points, &ir.camera, &s.t_ir, 0.5));
            let rr = render(&s.points, &rgb.camera, t_rgb, 0.5);
            agreement(&ir, &rgb, &s.points, (&s.t_ir, &ri), (t_rgb, Some(&rr)))
        };
        let truth = score(&s.t_rgb);
        assert!(truth.samples > 1000, "{truth:?}");
        let shifted = s.t_rgb * Isometry3::translation(0.05, 0.0, 0.0);
        for wrong in [
            turned(&s.t_rgb, (0.0, 1.0, 0.0)),
            turned(&s.t_rgb, (-1.0, 0.0, 0.0)),
            shifted,
        ] {
            let w = score(&wrong);
            assert!(truth.edges > 1.2 * w.edges, "{truth:?} vs {w:?}");
        }
    }
}
