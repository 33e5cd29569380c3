//! Training data from the folders `pairs` and `labels` write (`DATA/pairs/` and
//! `DATA/labels.parquet`, or a release's `data/`): every IR label row whose frame is a pair
//! gives the patch of `patch_px` centred on the footprint's projected centre in the IR image (moved
//! inside the image near its edges) and the same pixels of the warped RGB, the label's speed and cost.

pub mod images;
pub mod patch;
pub mod sources;
pub mod split;
pub mod tables;

use crate::checkpoint::sha256_hex;
use crate::error::{ModelError, Result};
use crate::sample::Sample;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The calibration `pairs` writes beside its table.
pub const CALIBRATION_FILE: &str = "calibration.json";

/// A sample with what the split needs.
pub struct Labelled {
    pub run_id: String,
    pub window_start_ns: i64,
    pub window_end_ns: i64,
    pub sample: Sample,
}

/// What loading found.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LoadReport {
    /// IR label rows with a patch.
    pub ir_labels: usize,
    /// Of them, rows whose IR frame has no pair.
    pub unpaired: usize,
    /// Rows whose patch centre is off the image, or whose image is smaller than the patch.
    pub outside: usize,
    pub samples: usize,
    /// SHA-256 of every table read, by path.
    pub inputs: BTreeMap<String, String>,
}

fn hash_file(path: &Path, report: &mut LoadReport) -> Result<()> {
    let bytes = std::fs::read(path).map_err(|e| ModelError::io(path, e))?;
    report
        .inputs
        .insert(path.display().to_string(), sha256_hex(&bytes));
    Ok(())
}

/// The samples of every run of one data folder (see [`sources::sources`]).
pub fn load_folder(dir: &Path, patch_px: usize, report: &mut LoadReport) -> Result<Vec<Labelled>> {
    let mut out = Vec::new();
    for s in sources::sources(dir)? {
        out.extend(load_source(&s, patch_px, report)?);
    }
    Ok(out)
}

/// The samples of one run's tables.
fn load_source(
    s: &sources::DataSource,
    patch_px: usize,
    report: &mut LoadReport,
) -> Result<Vec<Labelled>> {
    let (pairs_dir, pairs_path, labels_path) = (&s.pairs_dir, &s.pairs_table, &s.labels_table);
    hash_file(pairs_path, report)?;
    hash_file(labels_path, report)?;
    let pairs: BTreeMap<i64, tables::PairEntry> = tables::read_pairs(pairs_path)?
        .into_iter()
        .map(|p| (p.ir_stamp_ns, p))
        .collect();
    let labels = tables::read_ir_labels(labels_path)?;
    report.ir_labels += labels.len();
    let paired: Vec<(&tables::IrLabel, &tables::PairEntry)> = labels
        .iter()
        .filter_map(|l| pairs.get(&l.image_stamp_ns).map(|p| (l, p)))
        .collect();
    report.unpaired += labels.len() - paired.len();
    let cut: Vec<Option<Labelled>> = paired
        .par_iter()
        .map(|(l, p)| -> Result<Option<Labelled>> {
            let (ir, rgb) = images::read_pair(pairs_dir, &p.ir_path, &p.rgb_path)?;
            let Some((x0, y0)) =
                patch::centred_window(l.patch_u, l.patch_v, patch_px, ir.width, ir.height)
            else {
                return Ok(None);
            };
            Ok(Some(Labelled {
                run_id: p.run_id.clone(),
                window_start_ns: l.window_start_ns,
                window_end_ns: l.window_end_ns,
                sample: Sample {
                    rgb: patch::rgb_patch(&rgb, x0, y0, patch_px),
                    ir: patch::ir_patch(&ir, x0, y0, patch_px),
                    speed_mps: l.speed_mps as f32,
                    cost: l.cost as f32,
                    stamp_ns: l.stamp_ns,
                },
            }))
        })
        .collect::<Result<Vec<_>>>()?;
    report.outside += cut.iter().filter(|c| c.is_none()).count();
    let out: Vec<Labelled> = cut.into_iter().flatten().collect();
    report.samples += out.len();
    Ok(out)
}

/// The samples of every folder, in folder then label order.
pub fn load(dirs: &[PathBuf], patch_px: usize) -> Result<(Vec<Labelled>, LoadReport)> {
    let mut report = LoadReport::default();
    let mut all = Vec::new();
    for d in dirs {
        all.extend(load_folder(d, patch_px, &mut report)?);
    }
    Ok((all, report))
}

/// The samples of runs whose tables are where `sources` say (a release's staged runs), in
/// source then label order.
pub fn load_sources(
    sources: &[sources::DataSource],
    patch_px: usize,
) -> Result<(Vec<Labelled>, LoadReport)> {
    let mut report = LoadReport::default();
    let mut all = Vec::new();
    for s in sources {
        all.extend(load_source(s, patch_px, &mut report)?);
    }
    Ok((all, report))
}
