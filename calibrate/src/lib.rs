//! `irispath calibrate`: targetless camera-LiDAR calibration of a rig standing still in front
//! of structure, the LiDAR as the bridge between the RGB and the thermal camera.
//!
//! The scans of the still segment are accumulated into one dense cloud (the Livox pattern
//! does not repeat), rendered into each camera at the current estimate (z-buffer, points seen
//! through gaps removed, holes filled), and the model edges of the rendering (occluding
//! contours, and for RGB reflectivity steps) are aligned with the edges of the camera's mean
//! frame: a rotation grid search on a chamfer score (of the contours, and for RGB of all
//! edges too; from the guess and from it shifted 8 cm either way along each camera axis),
//! then Gauss-Newton on point-to-edge distances with Tukey weights over shrinking gates,
//! re-rendering at every estimate; at each gate a translation grid (shifts with the rotation
//! that keeps the model in view, so only the near-far parallax changes) is tried, and kept
//! where the edges support it better. Basins are compared by the share of their model edges
//! in view that the image supports; each pair renders only the points it may see over the
//! search ([`frustum`]), and the candidates, and the pairs' last levels, run in parallel. Whole
//! edges and visibility are used, no descriptors: thermal and LiDAR reflectivity share no
//! texture. RGB from IR is composed through the LiDAR; where both cameras are calibrated
//! against one LiDAR, their candidate basins are chosen together, by how well the two images'
//! edges coincide at the LiDAR points both see ([`joint`]) as well as by each one's support;
//! once both are estimated, the IR estimate's last two levels run again with the RGB image's
//! edges carried into the LiDAR frame by the depth of its points at the RGB estimate
//! ([`carry`]): the thermal camera aligned with the visible one through the LiDAR, which
//! refines T_rgb_ir (the RGB camera places the edges both see on twice the IR's pixels per
//! degree, finer than the LiDAR's cells). The uncertainty comes from a tile bootstrap of the
//! final linearisation, plus what it cannot see: the last level's change, rival basins, the
//! edges' systematic placement, and for the polished IR estimate the RGB one's uncertainty.
#![deny(missing_docs)]

pub mod align;
pub mod carry;
pub mod edges;
mod error;
pub mod estimate;
pub mod frustum;
pub mod image;
pub mod input;
pub mod joint;
pub mod outcome;
pub mod overlay;
pub mod pair;
pub mod projector;
pub mod render;
pub mod still;
#[cfg(test)]
mod toy_scene;

pub use error::CalibrateError;
pub use outcome::{change, CalibrationOutcome, Change, PairEstimate};
pub use pair::{CameraRole, LidarRole, Pair, PairSpec};
pub use still::Segment;

use estimate::{basins, finish, Basins, EstimateFailure, PairInput};
use irispath_converters::run::{load_calibration, role_frames};
use irispath_converters::Run;
use irispath_ingest::role::SensorRole;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What to calibrate.
#[derive(Clone, Debug, Default)]
pub struct CalibrateOptions {
    /// The pairs, in order (`rgb:ir` asks for the composition and its overlay).
    pub pairs: Vec<PairSpec>,
    /// The still segment in seconds from the first camera frame; found when None.
    pub segment: Option<(f64, f64)>,
    /// Where to write the overlays.
    pub report: Option<PathBuf>,
}

/// Parses `--segment S..E` (seconds).
pub fn parse_segment(s: &str) -> Result<(f64, f64), CalibrateError> {
    let bad = || CalibrateError::BadSegment {
        given: s.to_owned(),
    };
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let (a, b): (f64, f64) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if !(a.is_finite() && b.is_finite() && a >= 0.0 && a < b) {
        return Err(bad());
    }
    Ok((a, b))
}

/// The camera-LiDAR pairs of the options, each once, and whether RGB-IR was asked.
fn camera_pairs(opts: &CalibrateOptions) -> Result<(Vec<Pair>, bool), CalibrateError> {
    let mut pairs: Vec<Pair> = Vec::new();
    let mut rgb_ir = false;
    for p in &opts.pairs {
        match p {
            PairSpec::CameraLidar(pair) if !pairs.contains(pair) => pairs.push(*pair),
            PairSpec::CameraLidar(_) => {}
            PairSpec::RgbIr => rgb_ir = true,
        }
    }
    if rgb_ir {
        let lidar_of = |c: CameraRole| pairs.iter().find(|p| p.camera == c).map(|p| p.lidar);
        if lidar_of(CameraRole::Rgb).is_none()
            || lidar_of(CameraRole::Rgb) != lidar_of(CameraRole::Ir)
        {
            return Err(CalibrateError::BadPair {
                given: "rgb:ir (it is composed through a LiDAR: also give rgb:LIDAR and ir:LIDAR with the same LIDAR)".to_owned(),
            });
        }
    }
    if pairs.is_empty() {
        return Err(CalibrateError::BadPair {
            given: "(none)".to_owned(),
        });
    }
    Ok((pairs, rgb_ir))
}

/// The error of a pair whose estimation failed.
fn failure(p: &Pair, f: EstimateFailure) -> CalibrateError {
    let what = match f {
        EstimateFailure::NoStructure(n) => format!(
            "only {n} LiDAR edge points in view at the guess: the still segment needs structure \
             (objects with depth edges) in front of the camera"
        ),
        EstimateFailure::Lost => {
            "the alignment lost its edges (too little structure, or the guess is too far off)"
                .to_owned()
        }
    };
    CalibrateError::Degenerate {
        camera: p.camera.name(),
        lidar: p.lidar.name(),
        what,
    }
}

/// A pose as the 12 numbers of its 3x4 matrix, row by row (for the debug log).
fn pose_text(t: &nalgebra::Isometry3<f64>) -> String {
    let m = t.to_homogeneous();
    (0..3)
        .flat_map(|r| (0..4).map(move |c| (r, c)))
        .map(|(r, c)| format!("{:.6}", m[(r, c)]))
        .collect::<Vec<_>>()
        .join(",")
}

/// How far beyond the image's bounds at the guess (degrees) the points a pair's alignment
/// renders reach: the rotation search's 6 degrees, and the parallax of its shifts.
const VIEW_MARGIN_DEG: f64 = 15.0;

/// A pair between its candidate basins and its estimate.
struct Staged<'a> {
    pair: Pair,
    camera_frame: String,
    lidar_frame: String,
    camera: &'a irispath_calib::CameraModel,
    /// x_camera = guess x_lidar.
    guess: nalgebra::Isometry3<f64>,
    /// The LiDAR's points the camera may see over the search ([`frustum::in_view`]).
    points: Vec<input::LidarPoint>,
    basins: Basins,
}

impl Staged<'_> {
    /// What the pair's estimation needs, with no carried edges.
    fn input<'b>(
        &'b self,
        images: &'b BTreeMap<CameraRole, (image::Gray, usize)>,
    ) -> PairInput<'b> {
        PairInput {
            image: &images[&self.pair.camera].0,
            camera: self.camera,
            points: &self.points,
            guess: self.guess,
            reflectivity_edges: self.pair.camera == CameraRole::Rgb,
            carried: &[],
        }
    }
}

/// The basin each staged pair goes on with: where an IR and an RGB pair share a LiDAR, the
/// combination that best agrees across the two cameras as well as with the LiDAR
/// ([`joint::choose`]); otherwise each pair's most supported one.
fn choose_basins(
    staged: &[Staged<'_>],
    images: &BTreeMap<CameraRole, (image::Gray, usize)>,
    clouds: &BTreeMap<LidarRole, (Vec<input::LidarPoint>, usize)>,
) -> Vec<usize> {
    let mut chosen: Vec<usize> = staged
        .iter()
        .map(|s| s.basins.most_supported().unwrap_or(0))
        .collect();
    let at = |c: CameraRole| staged.iter().position(|s| s.pair.camera == c);
    let (Some(i), Some(r)) = (at(CameraRole::Ir), at(CameraRole::Rgb)) else {
        return chosen;
    };
    let (ir, rgb) = (&staged[i], &staged[r]);
    let (Some((ir_img, _)), Some((rgb_img, _)), Some((points, _))) = (
        images.get(&CameraRole::Ir),
        images.get(&CameraRole::Rgb),
        clouds.get(&ir.pair.lidar),
    ) else {
        return chosen;
    };
    if ir.pair.lidar != rgb.pair.lidar {
        return chosen;
    }
    let view = |img: &image::Gray, camera| {
        joint::View::new(
            &img.normalised(0.01, 0.99),
            projector::Projector::new(camera),
            joint::BLUR_DEG,
        )
    };
    let (ir_view, rgb_view) = (view(ir_img, ir.camera), view(rgb_img, rgb.camera));
    let (ci, cr) = joint::choose(
        (&ir_view, &ir.basins.candidates, ir.basins.scale),
        (&rgb_view, &rgb.basins.candidates, rgb.basins.scale),
        points,
    );
    chosen[i] = ci;
    chosen[r] = cr;
    chosen
}

/// Where an IR and an RGB pair share a LiDAR and both finished: the IR estimate's last levels
/// again with the RGB image's edges carried into the LiDAR frame as well ([`carry`]).
fn polish_ir(
    staged: &[Staged<'_>],
    chosen: &[usize],
    finished: &mut [Result<align::Alignment, CalibrateError>],
    images: &BTreeMap<CameraRole, (image::Gray, usize)>,
) {
    let at = |c: CameraRole| staged.iter().position(|s| s.pair.camera == c);
    let (Some(i), Some(r)) = (at(CameraRole::Ir), at(CameraRole::Rgb)) else {
        return;
    };
    if staged[i].pair.lidar != staged[r].pair.lidar {
        return;
    }
    let (Ok(ir), Ok(rgb)) = (&finished[i], &finished[r]) else {
        return;
    };
    let carried = estimate::carried_edges(
        &staged[r].input(images),
        &staged[r].basins,
        &rgb.pose,
        staged[i].camera,
    );
    tracing::debug!(
        edges = carried.len(),
        "RGB edges carried into the LiDAR frame"
    );
    let input = PairInput {
        carried: &carried,
        ..staged[i].input(images)
    };
    let polished = estimate::polish(&input, &staged[i].basins, chosen[i], ir.pose);
    match polished {
        Ok(mut a) => {
            let d = align::delta_between(&a.pose, &ir.pose);
            tracing::debug!(
                cm = d.fixed_rows::<3>(0).norm() * 100.0,
                deg = d.fixed_rows::<3>(3).norm().to_degrees(),
                "the IR estimate polished with the carried edges"
            );
            // The carried edges move with the RGB estimate: its uncertainty carried into the
            // IR frame counts.
            let ad = align::adjoint(&(a.pose * rgb.pose.inverse()));
            a.covariance += ad * rgb.covariance * ad.transpose();
            finished[i] = Ok(a);
        }
        Err(_) => tracing::debug!("the IR polish lost its edges; the estimate before it kept"),
    }
}

/// The UTC date of a stamp, `YYYY-MM-DD`.
fn date_of(stamp_ns: u64) -> String {
    chrono::DateTime::from_timestamp((stamp_ns / 1_000_000_000) as i64, 0)
        .map(|d| d.format("%Y-%m-%d").to_string())
        .unwrap_or_else(|| "1970-01-01".to_owned())
}

/// Calibrates the pairs of `opts` on `run`; `progress(done, total)` after each step.
pub fn calibrate(
    run: &Run,
    opts: &CalibrateOptions,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<CalibrationOutcome, CalibrateError> {
    let (pairs, rgb_ir) = camera_pairs(opts)?;
    // Every role needed must have a topic before anything is read.
    for p in &pairs {
        input::role_connections(run, p.camera.role())?;
        input::role_connections(run, p.lidar.role())?;
    }
    let total = 2 + 2 * pairs.len() as u64;
    let mut done = 0u64;
    let mut step = || {
        done += 1;
        progress(done, total);
    };
    let cal = load_calibration(run)?;
    let frames = role_frames(run)?;
    let missing = |what: String| CalibrateError::MissingCalibration {
        run: run.manifest.path.clone(),
        source_name: cal.source.clone(),
        what,
    };
    let frame_of = |role: SensorRole| {
        frames
            .get(&role)
            .cloned()
            .ok_or_else(|| missing(format!("no frame for role {}", role.name())))
    };
    let segment = input::still_segment(run, pairs[0].camera.role(), opts.segment)?;
    step();
    let mut clouds: BTreeMap<LidarRole, (Vec<input::LidarPoint>, usize)> = BTreeMap::new();
    for p in &pairs {
        if let std::collections::btree_map::Entry::Vacant(slot) = clouds.entry(p.lidar) {
            let (pts, scans) = input::accumulate_scans(run, p.lidar.role(), &segment)?;
            if pts.is_empty() {
                return Err(CalibrateError::NotStill {
                    run: run.manifest.path.clone(),
                    what: format!("no {} points in the still segment", p.lidar.name()),
                });
            }
            tracing::info!(
                lidar = p.lidar.name(),
                scans,
                points = pts.len(),
                "accumulated"
            );
            slot.insert((pts, scans));
        }
    }
    step();
    let mut images: BTreeMap<CameraRole, (image::Gray, usize)> = BTreeMap::new();
    // Each pair's candidate basins first, so that the IR and RGB ones can be chosen together.
    let mut staged = Vec::new();
    for p in &pairs {
        if let std::collections::btree_map::Entry::Vacant(slot) = images.entry(p.camera) {
            slot.insert(input::mean_frame(run, p.camera.role(), &segment)?);
        }
        step();
        let (cf, lf) = (frame_of(p.camera.role())?, frame_of(p.lidar.role())?);
        let camera = cal
            .cameras
            .get(&cf)
            .ok_or_else(|| missing(format!("no camera model for frame `{cf}`")))?;
        let img = &images[&p.camera].0;
        if camera.width as usize != img.width || camera.height as usize != img.height {
            return Err(missing(format!(
                "a {}x{} camera model for `{cf}`, but its images are {}x{}",
                camera.width, camera.height, img.width, img.height
            )));
        }
        let guess = cal
            .graph
            .pose(&lf, &cf)
            .map_err(|e| missing(format!("no transform between `{lf}` and `{cf}` ({e})")))?;
        let points = frustum::in_view(&clouds[&p.lidar].0, camera, &guess, VIEW_MARGIN_DEG);
        tracing::debug!(
            camera = p.camera.name(),
            points = points.len(),
            of = clouds[&p.lidar].0.len(),
            "points the search may see"
        );
        let input = PairInput {
            image: img,
            camera,
            points: &points,
            guess,
            reflectivity_edges: p.camera == CameraRole::Rgb,
            carried: &[],
        };
        let b = basins(&input).map_err(|f| failure(p, f))?;
        for (i, (s, pose)) in b.candidates.iter().enumerate() {
            tracing::debug!(
                camera = p.camera.name(),
                candidate = i,
                support = s,
                pose = %pose_text(pose),
                "candidate basin"
            );
        }
        staged.push(Staged {
            pair: *p,
            camera_frame: cf,
            lidar_frame: lf,
            camera,
            guess,
            points,
            basins: b,
        });
    }
    let chosen = choose_basins(&staged, &images, &clouds);
    // The pairs' later levels side by side (each renders on one thread).
    let mut finished: Vec<Result<align::Alignment, CalibrateError>> = staged
        .par_iter()
        .zip(&chosen)
        .map(|(s, &chosen)| {
            finish(&s.input(&images), &s.basins, chosen).map_err(|f| failure(&s.pair, f))
        })
        .collect();
    polish_ir(&staged, &chosen, &mut finished, &images);
    let mut estimates = Vec::new();
    for (staged, a) in staged.into_iter().zip(finished) {
        let a = a?;
        let Staged {
            pair: p,
            camera_frame: cf,
            lidar_frame: lf,
            guess,
            ..
        } = staged;
        let (_, n_frames) = &images[&p.camera];
        let (points, scans) = &clouds[&p.lidar];
        tracing::info!(
            camera = p.camera.name(),
            lidar = p.lidar.name(),
            residual_px = a.residual_px,
            correspondences = a.correspondences,
            "aligned"
        );
        estimates.push(PairEstimate {
            camera: p.camera,
            lidar: p.lidar,
            camera_frame: cf,
            lidar_frame: lf,
            estimate: a.pose,
            guess,
            covariance: a.covariance,
            residual_px: a.residual_px,
            correspondences: a.correspondences,
            frames: *n_frames,
            scans: *scans,
            points: points.len(),
        });
        step();
    }
    let find = |c: CameraRole| estimates.iter().find(|e| e.camera == c);
    let rgb_from_ir = match (find(CameraRole::Rgb), find(CameraRole::Ir)) {
        (Some(r), Some(i)) if r.lidar == i.lidar => Some(r.estimate * i.estimate.inverse()),
        _ => None,
    };
    let calibration = updated_calibration(&cal, &estimates, &date_of(segment.start_ns))?;
    let outcome = CalibrationOutcome {
        pairs: estimates,
        rgb_from_ir,
        segment,
        calibration,
    };
    if let Some(dir) = &opts.report {
        write_report(dir, &outcome, &images, &clouds, rgb_ir, &cal)?;
    }
    Ok(outcome)
}

/// The run's calibration with each camera's transform replaced by the estimate.
fn updated_calibration(
    cal: &irispath_calib::Calibration,
    estimates: &[PairEstimate],
    date: &str,
) -> Result<irispath_calib::Calibration, CalibrateError> {
    let mut out = cal.clone();
    out.source = "irispath calibrate (targetless)".to_owned();
    for e in estimates {
        let parent = cal
            .graph
            .edges()
            .iter()
            .find(|edge| edge.child == e.camera_frame)
            .map(|edge| edge.parent.clone());
        match parent {
            Some(parent) => {
                let lidar_in_parent = cal.graph.pose(&e.lidar_frame, &parent)?;
                let camera_in_parent = lidar_in_parent * e.estimate.inverse();
                out.graph
                    .try_insert(&parent, &e.camera_frame, camera_in_parent)?;
                out.provenance.insert(
                    e.camera_frame.clone(),
                    outcome::provenance(e, &camera_in_parent, date),
                );
            }
            None => {
                // The camera is the root of its tree: hang the LiDAR's pose on it instead is
                // not possible without moving the root; record the estimate as a new edge.
                out.graph
                    .try_insert(&e.camera_frame, &e.lidar_frame, e.estimate)?;
            }
        }
    }
    Ok(out)
}

fn write_report(
    dir: &Path,
    outcome: &CalibrationOutcome,
    images: &BTreeMap<CameraRole, (image::Gray, usize)>,
    clouds: &BTreeMap<LidarRole, (Vec<input::LidarPoint>, usize)>,
    rgb_ir: bool,
    cal: &irispath_calib::Calibration,
) -> Result<(), CalibrateError> {
    std::fs::create_dir_all(dir).map_err(|e| CalibrateError::Write {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    for e in &outcome.pairs {
        let (Some((img, _)), Some((points, _)), Some(camera)) = (
            images.get(&e.camera),
            clouds.get(&e.lidar),
            cal.cameras.get(&e.camera_frame),
        ) else {
            continue;
        };
        let o = overlay::points_overlay(img, camera, points, &e.estimate);
        overlay::save(
            &o,
            &dir.join(format!(
                "{}_{}_overlay.png",
                e.camera.name(),
                e.lidar.name()
            )),
        )?;
    }
    let find = |c: CameraRole| outcome.pairs.iter().find(|e| e.camera == c);
    if let (true, Some(rgb), Some(ir), Some(t)) = (
        rgb_ir,
        find(CameraRole::Rgb),
        find(CameraRole::Ir),
        outcome.rgb_from_ir,
    ) {
        if let (Some((ri, _)), Some((ii, _)), Some(rc), Some(ic), Some((points, _))) = (
            images.get(&CameraRole::Rgb),
            images.get(&CameraRole::Ir),
            cal.cameras.get(&rgb.camera_frame),
            cal.cameras.get(&ir.camera_frame),
            clouds.get(&ir.lidar),
        ) {
            let o = overlay::rgb_ir_blend(ii, ic, ri, rc, points, &ir.estimate, &t);
            overlay::save(&o, &dir.join("rgb_ir_overlay.png"))?;
        }
    }
    Ok(())
}

/// Writes the calibration YAML to `path` through a temporary name.
pub fn write_calibration_yaml(
    outcome: &CalibrationOutcome,
    path: &Path,
) -> Result<(), CalibrateError> {
    let text = irispath_calib::write_yaml(&outcome.calibration);
    let tmp = path.with_extension("yaml.partial");
    let err = |e: std::io::Error| CalibrateError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(err)
}
