//! `costmap`: the model's cost on the image-space grid of every pair of a pairs folder, with
//! its 16-bit PNG, its viridis overlay on the 8-bit IR, the bird's-eye grid and an index
//! table (`costmaps.parquet`).

pub mod grid;
pub mod ground;
pub mod npy;
pub mod render;
pub mod table;
pub mod viridis;

use crate::checkpoint::{write_atomic, Loaded};
use crate::dataset::images::{read_ir, read_pair};
use crate::dataset::patch::{ir_patch, rgb_patch};
use crate::dataset::tables::{read_pairs, PairEntry};
use crate::error::{ModelError, Result};
use crate::network::FusionNet;
use crate::sample::{batch, Sample};
use ground::{GroundView, BEV_CELLS, BEV_CELL_M, BEV_X_MIN_M, BEV_Y_MIN_M};
use rayon::prelude::*;
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use table::{CostmapRow, TABLE_FILE};

/// A patch whose warped RGB has no source for more than this share of its pixels has no cost
/// in the variants that read the RGB.
pub const MAX_MISSING_RGB: f64 = 0.5;
/// Patches per forward pass: 64 tiles of 2x2 in the last stage's 2x2 maps (64 px patches), at
/// least [`crate::winograd::MIN_TILES`], so that every 3x3 convolution of stride 1 is a
/// Winograd one.
pub const INFERENCE_BATCH: usize = 64;
/// Pairs whose patches are read, go through the network and are written together: the first
/// group, which tells how many patches a pair has.
pub const PAIRS_PER_GROUP: usize = 8;
/// The patches of one group after the first (enough for full batches, few enough to keep the
/// memory small: about 17 MB at 64 px), and at most this many pairs in one.
pub const PATCHES_PER_GROUP: usize = 4 * INFERENCE_BATCH;
pub const MAX_PAIRS_PER_GROUP: usize = 64;

/// Options of `costmap`.
#[derive(Clone, Debug)]
pub struct CostmapOptions {
    /// Side of the patches (default: the model's).
    pub patch_px: Option<usize>,
    pub stride: usize,
    /// One speed for every pair instead of each pair's.
    pub speed_mps: Option<f64>,
}

impl Default for CostmapOptions {
    fn default() -> Self {
        CostmapOptions {
            patch_px: None,
            stride: 32,
            speed_mps: None,
        }
    }
}

/// What `costmap` did.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct CostmapSummary {
    pub pairs: usize,
    pub costmaps: usize,
    /// Pairs left out: no speed in the table and no --speed.
    pub without_speed: usize,
    pub patches: usize,
    /// Patches without a cost (too little warped RGB).
    pub nan_patches: usize,
    pub table: PathBuf,
}

/// Reports as pairs are done.
pub trait CostmapProgress: Sync {
    fn start(&self, _pairs: usize) {}
    fn pair_done(&self) {}
}

/// No reports.
pub struct Quiet;
impl CostmapProgress for Quiet {}

/// The pairs folder of a data folder (`DATA/pairs/`), or DATA itself when it is one.
pub fn pairs_dir(data: &Path) -> PathBuf {
    let inner = data.join("pairs");
    if inner.join("pairs.parquet").is_file() {
        inner
    } else {
        data.to_path_buf()
    }
}

/// The cost of every sample, in order: batches of INFERENCE_BATCH one after the other, each
/// spread over all cores by the operations themselves (parallel batches would each get a share
/// of the cores and halve the batch the matrix multiplies see).
pub fn infer(net: &FusionNet, samples: &[Sample]) -> Result<Vec<f32>> {
    infer_refs(net, &samples.iter().collect::<Vec<_>>())
}

/// `infer` of samples held elsewhere.
pub fn infer_refs(net: &FusionNet, samples: &[&Sample]) -> Result<Vec<f32>> {
    let mut costs = Vec::with_capacity(samples.len());
    for refs in samples.chunks(INFERENCE_BATCH) {
        let t0 = std::time::Instant::now();
        let b = batch(refs, &net.config.normalisation, patch_side(refs))?;
        let y = net.forward(&b.rgb, &b.ir, &b.speed)?;
        costs.extend(y.flatten_all()?.to_vec1::<f32>()?);
        tracing::trace!(
            patches = refs.len(),
            seconds = t0.elapsed().as_secs_f64(),
            "batch inferred"
        );
    }
    Ok(costs)
}

fn patch_side(chunk: &[&Sample]) -> usize {
    chunk
        .first()
        .map(|s| (s.ir.len() as f64).sqrt().round() as usize)
        .unwrap_or(0)
}

/// The grid's patches of one pair and whether each has enough warped RGB.
pub fn grid_patches(
    pairs_dir: &Path,
    pair: &PairEntry,
    patch_px: usize,
    stride: usize,
    speed_mps: f32,
) -> Result<(usize, usize, Vec<Sample>, Vec<bool>)> {
    let (ir, rgb) = read_pair(pairs_dir, &pair.ir_path, &pair.rgb_path)?;
    let (rows, cols) = grid::grid_shape(ir.width, ir.height, patch_px, stride);
    if rows == 0 {
        return Err(ModelError::Format {
            path: pairs_dir.join(&pair.ir_path),
            what: format!(
                "an image of at least {patch_px}x{patch_px} pixels (the patch), found {}x{}",
                ir.width, ir.height
            ),
        });
    }
    let mut samples = Vec::with_capacity(rows * cols);
    let mut enough = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            let s = Sample {
                rgb: rgb_patch(&rgb, c * stride, r * stride, patch_px),
                ir: ir_patch(&ir, c * stride, r * stride, patch_px),
                speed_mps,
                cost: 0.0,
                stamp_ns: pair.ir_stamp_ns,
            };
            enough.push(s.rgb_missing() <= MAX_MISSING_RGB);
            samples.push(s);
        }
    }
    Ok((rows, cols, samples, enough))
}

/// The patches of one pair that have a cost (all, or those with enough warped RGB where the
/// variant reads it) and the pair's grid.
pub struct PairPatches {
    pub rows: usize,
    pub cols: usize,
    /// Per grid cell, whether its patch is in `kept`.
    pub has_cost: Vec<bool>,
    pub kept: Vec<Sample>,
}

/// One pair's costmap (row-major, rows x cols) and the speed it is for.
struct PairCosts {
    speed: f64,
    rows: usize,
    cols: usize,
    costs: Vec<f32>,
}

/// Reads the patches of one pair that get a cost.
pub fn pair_patches(
    net: &FusionNet,
    pairs_dir: &Path,
    pair: &PairEntry,
    patch_px: usize,
    stride: usize,
    speed_mps: f32,
) -> Result<PairPatches> {
    let (rows, cols, samples, enough) = grid_patches(pairs_dir, pair, patch_px, stride, speed_mps)?;
    let needs_rgb = net.config.variant.uses_rgb();
    let has_cost: Vec<bool> = enough.iter().map(|ok| *ok || !needs_rgb).collect();
    let kept = samples
        .into_iter()
        .zip(&has_cost)
        .filter(|(_, keep)| **keep)
        .map(|(s, _)| s)
        .collect();
    Ok(PairPatches {
        rows,
        cols,
        has_cost,
        kept,
    })
}

/// The costmap (row-major, NaN where a cell has no cost) of a pair's patches from the costs of
/// its kept patches in order.
pub fn costmap_of(patches: &PairPatches, costs: &[f32]) -> Vec<f32> {
    let mut next = costs.iter();
    patches
        .has_cost
        .iter()
        .map(|has| {
            if *has {
                next.next().copied().unwrap_or(f32::NAN)
            } else {
                f32::NAN
            }
        })
        .collect()
}

/// The costmap of one pair: rows x cols, NaN where the variant reads the RGB and the patch
/// has too little of it.
pub fn pair_costmap(
    net: &FusionNet,
    pairs_dir: &Path,
    pair: &PairEntry,
    patch_px: usize,
    stride: usize,
    speed_mps: f32,
) -> Result<(usize, usize, Vec<f32>)> {
    let patches = pair_patches(net, pairs_dir, pair, patch_px, stride, speed_mps)?;
    let costs = infer(net, &patches.kept)?;
    Ok((patches.rows, patches.cols, costmap_of(&patches, &costs)))
}

/// What every pair's outputs share.
struct WrittenAs<'a> {
    patch_px: usize,
    stride: usize,
    png_scale: f64,
    overlay_range: (f32, f32),
    cells: &'a [Option<(usize, usize)>],
    model_sha256: &'a str,
    variant: &'a str,
}

/// Renders and writes one pair's costmap (its 8-bit IR at `ir8`): the table's row, the
/// number of cells and of cells without a cost.
fn write_pair(
    out: &Path,
    ir8: &Path,
    p: &PairEntry,
    r: PairCosts,
    a: &WrittenAs,
) -> Result<(CostmapRow, usize, usize)> {
    let PairCosts {
        speed,
        rows,
        cols,
        costs,
    } = r;
    let ir8 = read_ir(ir8)?;
    let (w, h) = (ir8.width, ir8.height);
    let grey: Vec<u8> = ir8.counts.iter().map(|c| (*c).min(255) as u8).collect();
    let px = grid::pixel_costs(&costs, (rows, cols), (w, h), a.patch_px, a.stride);
    let bev = ground::bev(a.cells, &px, w);
    let stamp = p.ir_stamp_ns;
    let (min, max, mean) = stats(&costs);
    let row = CostmapRow {
        run_id: p.run_id.clone(),
        ir_stamp_ns: stamp,
        npy_path: format!("{stamp}.npy"),
        png_path: format!("{stamp}.png"),
        overlay_path: format!("{stamp}_overlay.png"),
        bev_path: format!("bev/{stamp}.npy"),
        rows,
        cols,
        patch_px: a.patch_px,
        stride: a.stride,
        speed_mps: speed,
        png_scale: a.png_scale,
        bev_cell_m: BEV_CELL_M,
        bev_x_min_m: BEV_X_MIN_M,
        bev_y_min_m: BEV_Y_MIN_M,
        model_sha256: a.model_sha256.to_string(),
        variant: a.variant.to_string(),
        min,
        max,
        mean,
    };
    write_atomic(
        &out.join(&row.npy_path),
        &npy::npy_f32(&[rows, cols], &costs),
    )?;
    write_atomic(
        &out.join(&row.png_path),
        &render::costmap_png(&costs, rows, cols, a.png_scale)?,
    )?;
    write_atomic(
        &out.join(&row.overlay_path),
        &render::overlay_png(&grey, &px, w, h, a.overlay_range)?,
    )?;
    write_atomic(
        &out.join(&row.bev_path),
        &npy::npy_f32(&[BEV_CELLS, BEV_CELLS], &bev),
    )?;
    let nan = costs.iter().filter(|c| c.is_nan()).count();
    Ok((row, costs.len(), nan))
}

/// Seconds spent reading patches, in the network and writing outputs.
#[derive(Default)]
struct Phases {
    read: f64,
    infer: f64,
    write: f64,
}

fn stats(costs: &[f32]) -> (f64, f64, f64) {
    let finite: Vec<f64> = costs
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| *v as f64)
        .collect();
    if finite.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let min = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let max = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, max, finite.iter().sum::<f64>() / finite.len() as f64)
}

/// Writes the costmaps of every pair of `data` (a data folder or a pairs folder) into `out`.
pub fn write_costmaps(
    data: &Path,
    out: &Path,
    model: &Loaded,
    o: &CostmapOptions,
    progress: &dyn CostmapProgress,
) -> Result<CostmapSummary> {
    let dir = pairs_dir(data);
    let table = dir.join("pairs.parquet");
    write_costmaps_of(&dir, &table, out, model, o, progress)
}

/// The costmaps of a release (its bag folder or `data/`): every run's pairs partition into
/// `out/run_id=<id>/`, in run order; empty when `data` holds no pairs partition.
pub fn write_release_costmaps(
    data: &Path,
    out: &Path,
    model: &Loaded,
    o: &CostmapOptions,
    progress: &dyn CostmapProgress,
) -> Result<Vec<(String, CostmapSummary)>> {
    use crate::dataset::sources::{pairs_partitions, PARTITION_TABLE, RUN_PARTITION};
    pairs_partitions(data)?
        .into_iter()
        .map(|(id, dir)| {
            let table = dir.join(PARTITION_TABLE);
            let run_out = out.join(format!("{RUN_PARTITION}{id}"));
            write_costmaps_of(&dir, &table, &run_out, model, o, progress).map(|s| (id, s))
        })
        .collect()
}

/// Writes the costmaps of every pair of the pairs table `table` (its images and calibration in
/// `dir`) into `out`.
pub fn write_costmaps_of(
    dir: &Path,
    table: &Path,
    out: &Path,
    model: &Loaded,
    o: &CostmapOptions,
    progress: &dyn CostmapProgress,
) -> Result<CostmapSummary> {
    let pairs = read_pairs(table)?;
    let view = GroundView::read(&dir.join(crate::dataset::CALIBRATION_FILE))?;
    let cells = view.cell_pixels();
    let net = &model.net;
    let patch_px = o.patch_px.unwrap_or(net.config.patch_px);
    if patch_px < crate::config::MIN_PATCH_PX || o.stride == 0 {
        return Err(ModelError::Options(format!(
            "patches of {patch_px} px every {} px: at least {} px and a stride of 1 expected",
            o.stride,
            crate::config::MIN_PATCH_PX
        )));
    }
    let scale = render::png_scale(&net.config.normalisation);
    let range = render::overlay_range(&net.config.normalisation);
    std::fs::create_dir_all(out.join("bev")).map_err(|e| ModelError::io(out, e))?;
    progress.start(pairs.len());
    let written_as = WrittenAs {
        patch_px,
        stride: o.stride,
        png_scale: scale,
        overlay_range: range,
        cells: &cells,
        model_sha256: &model.weights_sha256,
        variant: net.config.variant.name(),
    };
    let mut done = Vec::with_capacity(pairs.len());
    // Group by group: the patches read in parallel and queued; every full batch of the queue
    // through the network (every core inside each), the rest kept for the next group (the
    // last group's all at once); the pairs whose patches all have their costs rendered and
    // written in parallel, in pair order.
    let mut rest: &[PairEntry] = &pairs;
    let mut group_pairs = PAIRS_PER_GROUP;
    let mut queue: VecDeque<(&PairEntry, Option<(f64, PairPatches)>)> = VecDeque::new();
    // The costs of the queue's first kept patches, in order.
    let mut costs: Vec<f32> = Vec::new();
    let mut phases = Phases::default();
    while !rest.is_empty() {
        let (group, after) = rest.split_at(group_pairs.min(rest.len()));
        rest = after;
        let t0 = std::time::Instant::now();
        let read = group
            .par_iter()
            .map(|p| -> Result<Option<(f64, PairPatches)>> {
                let Some(speed) = o.speed_mps.or(p.speed_mps) else {
                    return Ok(None);
                };
                let patches = pair_patches(net, dir, p, patch_px, o.stride, speed as f32)?;
                Ok(Some((speed, patches)))
            })
            .collect::<Result<Vec<_>>>()?;
        if let Some((_, first)) = read.iter().flatten().next() {
            let per_pair = (first.rows * first.cols).max(1);
            group_pairs = PATCHES_PER_GROUP
                .div_ceil(per_pair)
                .clamp(1, MAX_PAIRS_PER_GROUP);
        }
        queue.extend(group.iter().zip(read));
        let t1 = std::time::Instant::now();
        let waiting: Vec<&Sample> = queue
            .iter()
            .filter_map(|(_, r)| r.as_ref())
            .flat_map(|(_, patches)| patches.kept.iter())
            .skip(costs.len())
            .collect();
        let now = if rest.is_empty() {
            waiting.len()
        } else {
            waiting.len() / INFERENCE_BATCH * INFERENCE_BATCH
        };
        costs.extend(infer_refs(net, &waiting[..now])?);
        let t2 = std::time::Instant::now();
        // The pairs at the front whose kept patches all have costs.
        let mut jobs = Vec::new();
        while let Some((_, r)) = queue.front() {
            let n = r.as_ref().map_or(0, |(_, patches)| patches.kept.len());
            if n > costs.len() {
                break;
            }
            let Some((p, r)) = queue.pop_front() else {
                break;
            };
            let mine: Vec<f32> = costs.drain(..n).collect();
            let r = r.map(|(speed, patches)| PairCosts {
                speed,
                rows: patches.rows,
                cols: patches.cols,
                costs: costmap_of(&patches, &mine),
            });
            jobs.push((p, r));
        }
        let written = jobs
            .into_par_iter()
            .map(|(p, r)| {
                let row = match r {
                    Some(r) => Some(write_pair(out, &dir.join(&p.ir8_path), p, r, &written_as)?),
                    None => None,
                };
                progress.pair_done();
                Ok(row)
            })
            .collect::<Result<Vec<_>>>()?;
        done.extend(written);
        phases.read += (t1 - t0).as_secs_f64();
        phases.infer += (t2 - t1).as_secs_f64();
        phases.write += t2.elapsed().as_secs_f64();
    }
    if !queue.is_empty() {
        // The last group infers every queued patch: a pair left here would be missing from
        // the table without a word.
        return Err(ModelError::Options(format!(
            "costmap: {} pairs left without costs ({} costs for them)",
            queue.len(),
            costs.len()
        )));
    }
    tracing::debug!(
        read_s = phases.read,
        infer_s = phases.infer,
        write_s = phases.write,
        "costmap phases"
    );
    let mut summary = CostmapSummary {
        pairs: pairs.len(),
        table: out.join(TABLE_FILE),
        ..CostmapSummary::default()
    };
    let mut rows = Vec::new();
    for d in done {
        match d {
            Some((row, n, nan)) => {
                summary.patches += n;
                summary.nan_patches += nan;
                rows.push(row);
            }
            None => summary.without_speed += 1,
        }
    }
    summary.costmaps = rows.len();
    let mut meta = BTreeMap::new();
    meta.insert("grid_definition".to_string(), "cell (r, c) is the cost of the patch_px x patch_px IR patch whose top-left pixel is (c * stride, r * stride); rows = floor((h - patch_px) / stride + 1), cols = floor((w - patch_px) / stride + 1)".to_string());
    meta.insert("nan_rule".into(), format!("NaN where the variant reads the RGB and more than {MAX_MISSING_RGB} of the patch's warped RGB pixels have no source"));
    meta.insert(
        "png_definition".into(),
        format!(
            "16-bit grey, round(cost * png_scale) clamped to 0..{}, {} where the cost is NaN",
            render::PNG_NODATA - 1,
            render::PNG_NODATA
        ),
    );
    meta.insert("overlay_definition".into(), format!("viridis of each pixel's cost (the mean of the patches holding it) from {} to {}, blended {} over the 8-bit IR; IR alone where no patch holds the pixel", range.0, range.1, render::OVERLAY_ALPHA));
    meta.insert("bev_definition".into(), format!("{BEV_CELLS} x {BEV_CELLS} float32, bev[i, j] the cost at the IR pixel that sees the ground point x = bev_x_min_m + (i + 0.5) * bev_cell_m ahead of the vehicle frame, y = bev_y_min_m + (j + 0.5) * bev_cell_m (y to the left), z = ground_z_m; NaN where no patch holds that pixel or the camera does not see the point"));
    meta.insert("ground_z_m".into(), view.ground_z_m.to_string());
    meta.insert(
        "model_config".into(),
        serde_json::to_string(&net.config).unwrap_or_default(),
    );
    meta.insert(
        "speed_source".into(),
        match o.speed_mps {
            Some(v) => format!("--speed {v}"),
            None => "each pair's speed_mps (pairs without one left out)".into(),
        },
    );
    table::write(&summary.table, &rows, &meta)?;
    Ok(summary)
}
