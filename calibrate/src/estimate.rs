//! One camera-LiDAR pair: from the guess to the estimate, re-rendering the cloud at each
//! estimate, and the uncertainty of the result.

use crate::align::{
    assess, delta_between, grid_basins, grid_search, refine, support, Alignment, SearchGrid,
};
use crate::edges::{edge_map, EdgeMap};
use crate::image::Gray;
use crate::input::LidarPoint;
use crate::projector::Projector;
use crate::render::{cell_scale, render};
use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Matrix6};

/// Projected LiDAR points per rendered cell.
const POINTS_PER_CELL: f64 = 1.5;
/// Half width of the coarse rotation search about the camera's x and y axes, degrees.
const SEARCH_HALF_DEG: f64 = 6.0;
/// ... about its optical axis, degrees.
const SEARCH_ROLL_DEG: f64 = 3.0;
/// Association gates of the refinement levels, degrees of view.
const GATES_DEG: [f64; 4] = [0.8, 0.4, 0.2, 0.12];
/// Smallest association gate, pixels.
const MIN_GATE_PX: f64 = 1.5;
/// Re-renderings per level.
const RENDERS_PER_LEVEL: usize = 3;
/// Gauss-Newton iterations per rendering.
const ITERATIONS: usize = 6;
/// Candidate basins of the coarse search carried through the first refinement level.
const BASINS: usize = 3;
/// Least separation of two candidate basins, degrees.
const BASINS_APART_DEG: f64 = 1.5;
/// Side of the bootstrap tiles, a share of the image width (an object's edges move together).
const BOOTSTRAP_TILE_SHARE: f64 = 0.2;
/// The change of the estimate over the last level, in sigmas of its bias term.
const LAST_LEVEL_CHANGE_SIGMAS: f64 = 0.5;
/// Rival basins with at least this share of the chosen one's support count in its sigma.
const RIVAL_SUPPORT_SHARE: f64 = 0.5;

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
}

/// Why a pair could not be estimated.
pub enum EstimateFailure {
    /// Too few model edges in view at the guess.
    NoStructure(usize),
    /// Too few edges associated at some level.
    Lost,
}

/// Estimates x_camera = T x_lidar.
pub fn estimate(input: &PairInput<'_>) -> Result<Alignment, EstimateFailure> {
    let camera = &Projector::new(input.camera);
    let image = input.image.normalised(0.01, 0.99);
    let px_per_deg = input.camera.fx.to_radians();
    let scale = cell_scale(input.points, camera, &input.guess, POINTS_PER_CELL);
    let model_at = |pose: &Isometry3<f64>, reflectivity: bool| {
        render(input.points, camera, pose, scale).edges(input.points, pose, reflectivity)
    };
    let edges = input.reflectivity_edges;
    let model = model_at(&input.guess, edges);
    if model.len() < 50 {
        return Err(EstimateFailure::NoStructure(model.len()));
    }
    // Coarse: the rotation basins on a blurred image.
    let coarse_sigma = (0.5 * px_per_deg).max(1.5);
    let coarse = edge_map(&image, coarse_sigma, (4.0 * coarse_sigma).ceil() as usize);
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
    let level = |gate_deg: f64| {
        let gate = (gate_deg * px_per_deg).max(MIN_GATE_PX);
        let sigma = (gate / 3.0).max(0.8);
        (
            gate,
            edge_map(&image, sigma, (2.0 * gate).ceil() as usize + 1),
        )
    };
    let run_level = |pose: Isometry3<f64>, gate: f64, map: &EdgeMap| {
        let mut pose = pose;
        for _ in 0..RENDERS_PER_LEVEL {
            let model = model_at(&pose, edges);
            pose = refine(&model, map, camera, &pose, gate, ITERATIONS)?;
        }
        Some(pose)
    };
    // Each candidate basin through the first level; the one with the most support goes on.
    let (gate0, map0) = level(GATES_DEG[0]);
    let mut basins: Vec<(f64, Isometry3<f64>)> = Vec::new();
    for start in grid_basins(
        &model,
        &coarse,
        camera,
        &input.guess,
        &wide,
        BASINS,
        BASINS_APART_DEG,
    ) {
        let start = grid_search(&model, &coarse, camera, &start, &fine);
        let Some(pose) = run_level(start, gate0, &map0) else {
            continue;
        };
        let s = support(&model_at(&pose, edges), &map0, camera, &pose, gate0);
        tracing::debug!(
            support = s,
            from_guess_deg = (pose * input.guess.inverse()).rotation.angle().to_degrees(),
            "candidate basin"
        );
        basins.push((s, pose));
    }
    // The most support goes on; ties in search order.
    let (best_support, chosen) = basins
        .iter()
        .copied()
        .reduce(|b, c| if c.0 > b.0 { c } else { b })
        .ok_or(EstimateFailure::Lost)?;
    let mut pose = chosen;
    let (mut last_gate, mut map) = (gate0, map0);
    let mut before_last = pose;
    for gate_deg in &GATES_DEG[1..] {
        let (gate, m) = level(*gate_deg);
        before_last = pose;
        pose = run_level(pose, gate, &m).ok_or(EstimateFailure::Lost)?;
        (last_gate, map) = (gate, m);
    }
    let model = model_at(&pose, edges);
    let tile_px = BOOTSTRAP_TILE_SHARE * f64::from(input.camera.width);
    let mut alignment =
        assess(&model, &map, camera, &pose, last_gate, tile_px).ok_or(EstimateFailure::Lost)?;
    alignment.covariance += bias_covariance(&pose, &before_last, &chosen, best_support, &basins);
    Ok(alignment)
}

/// What the tile bootstrap cannot see: how far the last level still moved the estimate (the
/// fit depends on the gate and blur), and the rival basins that the edges support nearly as
/// well as the chosen one (each as far from it as it ended the first level).
fn bias_covariance(
    pose: &Isometry3<f64>,
    before_last: &Isometry3<f64>,
    chosen: &Isometry3<f64>,
    best_support: f64,
    basins: &[(f64, Isometry3<f64>)],
) -> Matrix6<f64> {
    let moved = delta_between(pose, before_last) / LAST_LEVEL_CHANGE_SIGMAS;
    let mut c = moved * moved.transpose();
    for (s, rival) in basins {
        if *s >= RIVAL_SUPPORT_SHARE * best_support && *s < best_support {
            let d = delta_between(rival, chosen);
            c += d * d.transpose();
        }
    }
    c
}
