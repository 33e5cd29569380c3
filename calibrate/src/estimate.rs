//! One camera-LiDAR pair: from the guess to the estimate, re-rendering the cloud at each
//! estimate, and the uncertainty of the result.

use crate::align::{
    assess, centroid_ahead, delta_between, grid_basins, grid_search, refine, shifted_keeping,
    support, translation_search, Alignment, SearchGrid, TranslationGrid,
};
use crate::carry::{self, CarriedEdge};
use crate::edges::{edge_map, EdgeMap};
use crate::image::Gray;
use crate::input::LidarPoint;
use crate::projector::Projector;
use crate::render::{cell_scale, render, EdgeKind, ModelEdge};
use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Matrix6, Vector3};
use rayon::prelude::*;

/// Projected LiDAR points per rendered cell.
const POINTS_PER_CELL: f64 = 1.5;
/// Fewest model edges in view for a search.
const MIN_MODEL_EDGES: usize = 50;
/// Half width of the coarse rotation search about the camera's x and y axes, degrees.
const SEARCH_HALF_DEG: f64 = 6.0;
/// ... about its optical axis, degrees.
const SEARCH_ROLL_DEG: f64 = 3.0;
/// Association gates of the refinement levels, degrees of view (0.6 between 0.8 and 0.4:
/// a thermal estimate 3 cm off after the first level, its near edges 7 px from the image's,
/// lost them at 0.4).
const GATES_DEG: [f64; 5] = [0.8, 0.6, 0.4, 0.2, 0.12];
/// The levels run again with another camera's carried edges ([`polish`]).
const POLISH_LEVELS: usize = 2;
/// Smallest association gate, pixels.
const MIN_GATE_PX: f64 = 1.5;
/// Re-renderings per level.
const RENDERS_PER_LEVEL: usize = 3;
/// Gauss-Newton iterations per rendering.
const ITERATIONS: usize = 6;
/// Candidate basins of the coarse search (on the contours) carried through the first
/// refinement level.
const BASINS: usize = 4;
/// ... and of the coarse search on all model edges, where some are reflectivity edges.
const ALL_EDGE_BASINS: usize = 2;
/// The camera shifts (metres, along each of its axes either way) from which the coarse
/// rotation search also starts, each with the turn that keeps the model in view: a 10 cm
/// error of the guess leaves a parallax between near and far edges that no rotation
/// absorbs (along the optical axis a change of scale), and the rotation search from the
/// guess alone left one camera 1-9 degrees off in 10 of 30 lab scenes.
const SEARCH_SHIFT_M: f64 = 0.08;
/// Least separation of two candidate basins, degrees.
const BASINS_APART_DEG: f64 = 1.5;
/// Side of the bootstrap tiles, a share of the image width (an object's edges move together).
const BOOTSTRAP_TILE_SHARE: f64 = 0.2;
/// The systematic error of the model edges' placement, rendered cells ([`placement_covariance`]).
const PLACEMENT_CELLS: f64 = 0.25;
/// The change of the estimate over the last level, in sigmas of its bias term.
const LAST_LEVEL_CHANGE_SIGMAS: f64 = 0.5;
/// Rival basins with at least this share of the chosen one's support count in its sigma (the
/// supports are shares of the model edges; in nine lab scenes probed, the candidates 5 cm or
/// more off had 5-60 % less support than the best one).
const RIVAL_SUPPORT_SHARE: f64 = 0.95;
/// The translation grids (half width, step; metres) tried at the first level, from each
/// candidate basin (the guess may be 10 cm off, which the rotation search mostly absorbs),
/// and at each later level.
const WIDE_SHIFTS: (f64, f64) = (0.12, 0.03);
const NEAR_SHIFTS: (f64, f64) = (0.04, 0.01);
/// Scale of the translation grids' chamfer score, in association gates.
const SHIFT_SIGMA_GATES: f64 = 0.8;

/// What the estimation of one pair needs.
pub struct PairInput<'a> {
    /// The camera's mean frame over the still segment.
    pub image: &'a Gray,
    /// Its model.
    pub camera: &'a CameraModel,
    /// The accumulated cloud, LiDAR frame.
    pub points: &'a [LidarPoint],
    /// x_camera = guess x_lidar.
    pub guess: Isometry3<f64>,
    /// Whether LiDAR reflectivity edges are expected to show in the image (RGB).
    pub reflectivity_edges: bool,
    /// Another camera's edges carried into the LiDAR frame, aligned with as well.
    pub carried: &'a [CarriedEdge],
}

/// Why a pair could not be estimated.
pub enum EstimateFailure {
    /// Too few model edges in view at the guess.
    NoStructure(usize),
    /// Too few edges associated at some level.
    Lost,
}

/// The candidate basins of one pair after the first refinement level, with what the later
/// levels need.
pub struct Basins {
    /// (support at the first level, pose) per candidate, in search order.
    pub candidates: Vec<(f64, Isometry3<f64>)>,
    /// Rendered cells per image pixel.
    pub scale: f64,
}

impl Basins {
    /// The index of the candidate with the most support; ties in search order.
    pub fn most_supported(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, (s, _)) in self.candidates.iter().enumerate() {
            if best.is_none_or(|b| *s > self.candidates[b].0) {
                best = Some(i);
            }
        }
        best
    }
}

/// How one pair is aligned: the camera, its image's normalised copy and the levels' settings.
struct Setup<'a> {
    input: &'a PairInput<'a>,
    camera: Projector<'a>,
    image: Gray,
    px_per_deg: f64,
}

impl<'a> Setup<'a> {
    fn new(input: &'a PairInput<'a>) -> Setup<'a> {
        Setup {
            input,
            camera: Projector::new(input.camera),
            image: input.image.normalised(0.01, 0.99),
            px_per_deg: input.camera.fx.to_radians(),
        }
    }

    fn model_at(&self, pose: &Isometry3<f64>, scale: f64) -> Vec<ModelEdge> {
        let (points, edges) = (self.input.points, self.input.reflectivity_edges);
        let rendering = render(points, &self.camera, pose, scale);
        let mut model = rendering.edges(points, pose, edges);
        model.extend(carry::model_edges(
            self.input.carried,
            &self.camera,
            pose,
            &rendering,
        ));
        model
    }

    /// The association gate (pixels) and edge map of a level.
    fn level(&self, gate_deg: f64) -> (f64, EdgeMap) {
        let gate = (gate_deg * self.px_per_deg).max(MIN_GATE_PX);
        let sigma = (gate / 3.0).max(0.8);
        (
            gate,
            edge_map(&self.image, sigma, (2.0 * gate).ceil() as usize + 1),
        )
    }

    /// `pose` (refined at this level) and its support, or the pose refined again from its
    /// best translation on `shifts` (half width, step) where that one is better supported.
    fn try_shift(
        &self,
        pose: Isometry3<f64>,
        gate: f64,
        map: &EdgeMap,
        &(half_m, step_m): &(f64, f64),
        scale: f64,
    ) -> (f64, Isometry3<f64>) {
        let model = self.model_at(&pose, scale);
        let s = support(&model, map, &self.camera, &pose, gate);
        let shifts = TranslationGrid {
            half_m,
            step_m,
            sigma_px: SHIFT_SIGMA_GATES * gate,
        };
        let shifted = translation_search(&model, map, &self.camera, &pose, &shifts);
        if shifted == pose {
            return (s, pose);
        }
        let Some(p2) = self.run_level(shifted, gate, map, scale) else {
            return (s, pose);
        };
        let s2 = support(&self.model_at(&p2, scale), map, &self.camera, &p2, gate);
        tracing::debug!("translation search: support {s:.1} -> {s2:.1}");
        if s2 > s {
            (s2, p2)
        } else {
            (s, pose)
        }
    }

    fn run_level(
        &self,
        pose: Isometry3<f64>,
        gate: f64,
        map: &EdgeMap,
        scale: f64,
    ) -> Option<Isometry3<f64>> {
        let mut pose = pose;
        for _ in 0..RENDERS_PER_LEVEL {
            let model = self.model_at(&pose, scale);
            pose = refine(&model, map, &self.camera, &pose, gate, ITERATIONS)?;
        }
        Some(pose)
    }
}

/// Estimates x_camera = T x_lidar, the basin chosen by its own support.
pub fn estimate(input: &PairInput<'_>) -> Result<Alignment, EstimateFailure> {
    let b = basins(input)?;
    let chosen = b.most_supported().ok_or(EstimateFailure::Lost)?;
    finish(input, &b, chosen)
}

/// The coarse rotation search and each of its best basins through the first level.
pub fn basins(input: &PairInput<'_>) -> Result<Basins, EstimateFailure> {
    let setup = Setup::new(input);
    let camera = &setup.camera;
    let scale = cell_scale(input.points, camera, &input.guess, POINTS_PER_CELL);
    let model = setup.model_at(&input.guess, scale);
    if model.len() < MIN_MODEL_EDGES {
        return Err(EstimateFailure::NoStructure(model.len()));
    }
    // Coarse: the rotation basins on a blurred image.
    let coarse_sigma = (0.5 * setup.px_per_deg).max(1.5);
    let coarse = edge_map(
        &setup.image,
        coarse_sigma,
        (4.0 * coarse_sigma).ceil() as usize,
    );
    let wide = SearchGrid {
        half_deg: SEARCH_HALF_DEG,
        half_roll_deg: SEARCH_ROLL_DEG,
        step_deg: 1.0,
        sigma_px: coarse_sigma,
    };
    let fine = SearchGrid {
        half_deg: 1.0,
        half_roll_deg: 1.0,
        step_deg: 0.25,
        sigma_px: coarse_sigma * 0.6,
    };
    let (gate0, map0) = setup.level(GATES_DEG[0]);
    // The coarse search on the occluding contours (a reflectivity pattern repeats, as a
    // striped floor does, and its edges match the image one stripe off), and, where the model
    // has reflectivity edges, on all its edges as well (for scenes with few contours).
    let contours: Vec<ModelEdge> = model
        .iter()
        .filter(|m| m.kind == EdgeKind::Contour)
        .copied()
        .collect();
    let searches: &[(&[ModelEdge], usize)] = if contours.len() < model.len() {
        &[(&contours, BASINS), (&model, ALL_EDGE_BASINS)]
    } else {
        &[(&model, BASINS)]
    };
    let shifts = shifted_starts(&model, &input.guess);
    let mut starts: Vec<(&[ModelEdge], Isometry3<f64>)> = Vec::new();
    for &(edges, count) in searches {
        if edges.len() < MIN_MODEL_EDGES {
            continue;
        }
        let mut found: Vec<(f64, Isometry3<f64>)> = shifts
            .iter()
            .flat_map(|base| {
                grid_basins(edges, &coarse, camera, base, &wide, count, BASINS_APART_DEG)
            })
            .collect();
        // Best first, ties in search order.
        found.sort_by(|a, b| b.0.total_cmp(&a.0));
        starts.extend(found.into_iter().take(count).map(|(_, p)| (edges, p)));
    }
    let refined: Vec<Option<(f64, Isometry3<f64>)>> = starts
        .into_par_iter()
        .map(|(edges, start)| {
            let start = grid_search(edges, &coarse, camera, &start, &fine);
            let pose = setup.run_level(start, gate0, &map0, scale)?;
            Some(setup.try_shift(pose, gate0, &map0, &WIDE_SHIFTS, scale))
        })
        .collect();
    let candidates: Vec<(f64, Isometry3<f64>)> = refined.into_iter().flatten().collect();
    if candidates.is_empty() {
        return Err(EstimateFailure::Lost);
    }
    Ok(Basins { candidates, scale })
}

/// The poses the coarse rotation search starts from: `guess`, and `guess` moved by
/// [`SEARCH_SHIFT_M`] either way along each camera axis, turned to keep the centroid of
/// `model` (in view at the guess) where it was.
fn shifted_starts(model: &[ModelEdge], guess: &Isometry3<f64>) -> Vec<Isometry3<f64>> {
    let mut out = vec![*guess];
    let Some(centroid) = centroid_ahead(model, guess, 1) else {
        return out;
    };
    for axis in 0..3 {
        for sign in [1.0, -1.0] {
            let mut t = Vector3::zeros();
            t[axis] = sign * SEARCH_SHIFT_M;
            out.push(shifted_keeping(guess, &t, &centroid));
        }
    }
    out
}

/// The later levels from candidate `chosen` of `basins`, and the uncertainty.
pub fn finish(
    input: &PairInput<'_>,
    basins: &Basins,
    chosen: usize,
) -> Result<Alignment, EstimateFailure> {
    let &(_, start) = basins.candidates.get(chosen).ok_or(EstimateFailure::Lost)?;
    levels_from(input, basins, chosen, start, &GATES_DEG[1..])
}

/// The last [`POLISH_LEVELS`] levels again from `pose` (the estimate [`finish`] gave from
/// candidate `chosen`), with the input's carried edges, and the uncertainty.
pub fn polish(
    input: &PairInput<'_>,
    basins: &Basins,
    chosen: usize,
    pose: Isometry3<f64>,
) -> Result<Alignment, EstimateFailure> {
    levels_from(
        input,
        basins,
        chosen,
        pose,
        &GATES_DEG[GATES_DEG.len() - POLISH_LEVELS..],
    )
}

/// The edges of the input's image at the last level's smoothing, carried into the LiDAR frame
/// by the depth of its points at `pose` ([`carry::carry`]), about one per pixel of `to` (the
/// camera they are for; on the lab scenes, every edgel of the 1024x768 RGB image for the
/// 320x256 thermal one gave 0.58 cm / 0.140 deg median there, every second 0.53 / 0.139, with
/// the composed T_rgb_ir 0.66 / 0.132 and 0.56 / 0.127).
pub fn carried_edges(
    input: &PairInput<'_>,
    basins: &Basins,
    pose: &Isometry3<f64>,
    to: &CameraModel,
) -> Vec<CarriedEdge> {
    let setup = Setup::new(input);
    let (_, map) = setup.level(GATES_DEG[GATES_DEG.len() - 1]);
    let rendering = render(input.points, &setup.camera, pose, basins.scale);
    let keep_every = (input.camera.fx / to.fx.max(1e-9)).round().max(1.0) as usize;
    carry::carry(
        &map,
        &setup.camera,
        pose,
        &rendering,
        input.points,
        keep_every,
    )
}

/// The levels of `gates_deg` from `start`, and the uncertainty.
fn levels_from(
    input: &PairInput<'_>,
    basins: &Basins,
    chosen: usize,
    start: Isometry3<f64>,
    gates_deg: &[f64],
) -> Result<Alignment, EstimateFailure> {
    let setup = Setup::new(input);
    let scale = basins.scale;
    let mut pose = start;
    let mut before_last = pose;
    let mut last = None;
    for gate_deg in gates_deg {
        let (gate, m) = setup.level(*gate_deg);
        before_last = pose;
        pose = setup
            .run_level(pose, gate, &m, scale)
            .ok_or(EstimateFailure::Lost)?;
        pose = setup.try_shift(pose, gate, &m, &NEAR_SHIFTS, scale).1;
        last = Some((gate, m));
    }
    let (last_gate, map) = last.ok_or(EstimateFailure::Lost)?;
    let model = setup.model_at(&pose, scale);
    let tile_px = BOOTSTRAP_TILE_SHARE * f64::from(input.camera.width);
    let mut alignment = assess(&model, &map, &setup.camera, &pose, last_gate, tile_px)
        .ok_or(EstimateFailure::Lost)?;
    alignment.covariance += bias_covariance(&pose, &before_last, chosen, &basins.candidates)
        + placement_covariance(&model, &setup.camera, &pose, scale);
    Ok(alignment)
}

/// What no resampling of the edges sees: their placement is systematic to a share of a
/// rendered cell ([`PLACEMENT_CELLS`]; the contours' offset into the silhouette is modelled as
/// a quarter cell, which left the thermal estimates 0.08 deg off about one axis where half a
/// cell left none), and such an error moves every edge alike. Each of the six ways it can
/// move them (across the image either way, about the optical axis, in scale) counts once, as
/// the pose change that absorbs it at the model's median depth and radius from the image
/// centre.
fn placement_covariance(
    model: &[ModelEdge],
    camera: &Projector<'_>,
    pose: &Isometry3<f64>,
    scale: f64,
) -> Matrix6<f64> {
    let c = camera.camera;
    let mut depth = Vec::new();
    let mut radius = Vec::new();
    for m in model {
        let p = pose * m.point;
        if let Some(px) = camera.project(&p) {
            depth.push(p.z);
            radius.push((px.x - c.cx).hypot(px.y - c.cy));
        }
    }
    if depth.is_empty() {
        return Matrix6::zeros();
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (z, r) = (median(&mut depth), median(&mut radius).max(1.0));
    let px = PLACEMENT_CELLS / scale.max(1e-3);
    let f = c.fx.max(1e-9);
    let sigmas = [px * z / f, px * z / f, px * z / r, px / f, px / f, px / r];
    Matrix6::from_diagonal(&nalgebra::Vector6::from_iterator(
        sigmas.iter().map(|s| s * s),
    ))
}

/// What the tile bootstrap cannot see: how far the last level still moved the estimate (the
/// fit depends on the gate and blur), and the rival basins that the edges support nearly as
/// well as the chosen one (each as far from it as it ended the first level).
fn bias_covariance(
    pose: &Isometry3<f64>,
    before_last: &Isometry3<f64>,
    chosen: usize,
    basins: &[(f64, Isometry3<f64>)],
) -> Matrix6<f64> {
    let moved = delta_between(pose, before_last) / LAST_LEVEL_CHANGE_SIGMAS;
    let mut c = moved * moved.transpose();
    let (chosen_support, start) = basins[chosen];
    for (i, (s, rival)) in basins.iter().enumerate() {
        if i != chosen && *s >= RIVAL_SUPPORT_SHARE * chosen_support {
            let d = delta_between(rival, &start);
            c += d * d.transpose();
        }
    }
    c
}
