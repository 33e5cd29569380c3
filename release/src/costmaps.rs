//! The `costmaps` layout: the fusion model's baseline costmaps of every run's pairs (what
//! `irispath costmap` writes), with the model that made them. The model is the folder
//! `release build --model` or `[costmaps] model` names, or one trained on the release's own
//! pairs and labels with `[costmaps]`'s options. A copy of it goes into every run's staging
//! folder, so that every part (and every shard's part) carries it; the payload has one
//! `data/costmaps/model/`, whose copies must be equal (a merge of shards built with different
//! models is refused there).

use crate::error::ReleaseError;
use crate::manifest::{CostmapsSection, Layout, ReleaseManifest};
use crate::progress::BuildProgress;
use crate::stage::{StagedRun, LABELS_TABLE, PAIRS_DIR};
use irispath_converters::Problem;
use irispath_model::checkpoint::{load, Loaded, CONFIG_FILE, WEIGHTS_FILE};
use irispath_model::costmap::{write_costmaps, CostmapOptions};
use irispath_model::dataset::sources::DataSource;
use irispath_model::dataset::split::SplitOptions;
use irispath_model::fit::{fit_sources, FitOptions, FitReport, PLOT_FILE, REPORT_FILE};
use irispath_model::train::{EpochLoss, TrainProgress};
use irispath_model::{ArchOptions, ModelError, TrainOptions, Variant};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Where a run's costmaps are staged, under its staging folder.
pub const COSTMAPS_DIR: &str = "costmaps";
/// Where the copy of the model is staged, under a run's staging folder.
pub const MODEL_COPY_DIR: &str = "costmaps-model";
/// The folder of the model in the payload, under `data/costmaps/`.
pub const MODEL_FOLDER: &str = "model";
/// The files of a model folder the release carries (those after the first two if present).
pub const MODEL_FILES: [&str; 4] = [WEIGHTS_FILE, CONFIG_FILE, REPORT_FILE, PLOT_FILE];
/// Where a trained model is written, in the build's staging folder.
const TRAINED_DIR: &str = "costmaps-model-trained";

/// What the costmaps stage wrote for a run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CostmapCounts {
    pub costmaps: usize,
    /// Pairs without a speed (and so without a costmap).
    pub without_speed: usize,
    pub patches: usize,
    /// Patches without a cost (too little warped RGB).
    pub nan_patches: usize,
    /// SHA-256 of the model's weights.
    pub model_sha256: String,
}

/// The model folder the costmaps use: `cli` (`--model`), else `[costmaps] model` relative to
/// release.toml; None where a model is to be trained.
pub fn given_model(m: &ReleaseManifest, cli: Option<&Path>) -> Option<PathBuf> {
    cli.map(Path::to_path_buf)
        .or_else(|| m.costmaps.model.as_ref().map(|p| m.base().join(p)))
}

/// Why a build of `m` with the model `model` (None: to be trained) cannot make its costmaps;
/// `sharded` for a shard's build. Empty without the costmaps layout.
pub fn problems(m: &ReleaseManifest, model: Option<&Path>, sharded: bool) -> Vec<Problem> {
    if !m.includes(Layout::Costmaps) {
        return Vec::new();
    }
    let mut out = Vec::new();
    match model {
        Some(dir) => {
            for f in &MODEL_FILES[..2] {
                if !dir.join(f).is_file() {
                    out.push(Problem::new(
                        "costmaps.model",
                        format!(
                            "a model folder (irispath train's output) holding {f}: {} has none",
                            dir.display()
                        ),
                    ));
                }
            }
        }
        None if sharded => out.push(Problem::new(
            "costmaps.model",
            "a model for a sharded build (`[costmaps] model` or --model): a shard holds only its own runs, and models trained on each shard's runs would differ",
        )),
        None => {
            if !m.includes(Layout::Labels) {
                out.push(Problem::new(
                    "layouts.include",
                    "`labels` beside `costmaps` to train the costmaps' model on, or a model (`[costmaps] model` or --model)",
                ));
            }
            if let Err(p) = fit_options(&m.costmaps) {
                out.push(p);
            }
        }
    }
    out
}

/// The training options of `[costmaps]`.
pub fn fit_options(c: &CostmapsSection) -> Result<FitOptions, Problem> {
    let variant = match c.variant.as_str() {
        "fusion" => Variant::Fusion,
        "rgb" => Variant::Rgb,
        "ir" => Variant::Ir,
        other => {
            return Err(Problem::new(
                "costmaps.variant",
                format!("fusion, rgb or ir, found `{other}`"),
            ))
        }
    };
    Ok(FitOptions {
        arch: ArchOptions {
            variant,
            patch_px: c.patch_px,
            encoder_width: c.encoder_width,
            fourier: c.fourier,
            fourier_m: c.fourier_m,
            fourier_sigma: c.fourier_sigma,
            seed: c.seed,
            ir_centred: c.ir_centred,
        },
        train: TrainOptions {
            epochs: c.epochs,
            batch: c.batch,
            lr: c.lr,
            weight_decay: c.weight_decay,
            patience: c.patience,
        },
        split: SplitOptions {
            block_s: c.val_block_s,
            val_fraction: c.val_fraction,
            seed: c.seed,
        },
        init: None,
    })
}

fn model_error(what: impl Into<String>) -> impl FnOnce(ModelError) -> ReleaseError {
    let what = what.into();
    move |source| ReleaseError::Model {
        what,
        source: Box::new(source),
    }
}

/// The release's names of a staged run's tables.
fn table_names(id: &str) -> (String, String) {
    (
        format!("data/pairs/run_id={id}/part-0.parquet"),
        format!("data/labels/run_id={id}/part-0.parquet"),
    )
}

/// Training reported as build progress: one unit per batch.
struct Batches<'a>(&'a dyn BuildProgress);

impl TrainProgress for Batches<'_> {
    fn start(&self, epochs: usize, batches: usize) {
        self.0.planned((epochs * batches) as u64);
    }
    fn batch(&self, _epoch: usize, _loss: f64) {
        self.0.advance(1);
    }
    fn epoch(&self, e: &EpochLoss) {
        tracing::info!(epoch = e.epoch, train = e.train_loss, val = ?e.val_loss, "costmaps model");
    }
}

/// `training.json` as the release carries it: without what differs from machine to machine
/// (times, speeds, the thread count) and with the tables named as the release names them.
fn release_report(report: &FitReport, names: &[(PathBuf, String)]) -> Result<Vec<u8>, String> {
    let mut v = serde_json::to_value(report).map_err(|e| e.to_string())?;
    let Value::Object(doc) = &mut v else {
        return Err("training report is not an object".into());
    };
    for key in ["seconds", "samples_per_second", "threads"] {
        doc.remove(key);
    }
    if let Some(Value::Array(epochs)) = doc.get_mut("epochs") {
        for e in epochs {
            if let Value::Object(e) = e {
                e.remove("seconds");
            }
        }
    }
    if let Some(Value::Object(inputs)) = doc.get_mut("load").and_then(|l| l.get_mut("inputs")) {
        let renamed: serde_json::Map<String, Value> = std::mem::take(inputs)
            .into_iter()
            .map(|(path, sha)| {
                let name = names
                    .iter()
                    .find(|(p, _)| p.display().to_string() == path)
                    .map_or(path, |(_, n)| n.clone());
                (name, sha)
            })
            .collect();
        *inputs = renamed;
    }
    let mut bytes = serde_json::to_vec_pretty(&v).map_err(|e| e.to_string())?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Trains the costmaps' model on every staged run's pairs and labels into `out`.
fn train(
    m: &ReleaseManifest,
    staged: &[StagedRun],
    out: &Path,
    progress: &dyn BuildProgress,
) -> Result<(), ReleaseError> {
    let opts = fit_options(&m.costmaps).map_err(|p| ReleaseError::Refused {
        path: m.path.clone(),
        problems: vec![p],
    })?;
    let mut sources = Vec::new();
    let mut names = Vec::new();
    let mut data = Vec::new();
    for s in staged {
        let pairs_dir = s.dir.join(PAIRS_DIR);
        let source = DataSource {
            pairs_table: pairs_dir.join("pairs.parquet"),
            pairs_dir,
            labels_table: s.dir.join(LABELS_TABLE),
        };
        let (pairs, labels) = table_names(&s.id);
        names.push((source.pairs_table.clone(), pairs));
        names.push((source.labels_table.clone(), labels));
        data.push(format!("data/pairs/run_id={}", s.id));
        sources.push(source);
    }
    progress.step(&format!(
        "training the costmaps' model on {} runs",
        staged.len()
    ));
    let report = fit_sources(&sources, data, out, &opts, &Batches(progress))
        .map_err(model_error("training the costmaps' model"))?;
    let bytes = release_report(&report, &names).map_err(|message| ReleaseError::Data {
        path: out.join(REPORT_FILE),
        message,
    })?;
    let path = out.join(REPORT_FILE);
    std::fs::write(&path, bytes).map_err(ReleaseError::io(&path))
}

/// Hard-links (or copies) the model's files into `dest`.
fn copy_model(model_dir: &Path, dest: &Path) -> Result<(), ReleaseError> {
    std::fs::create_dir_all(dest).map_err(ReleaseError::io(dest))?;
    for f in MODEL_FILES {
        let from = model_dir.join(f);
        if !from.is_file() {
            continue;
        }
        let to = dest.join(f);
        if std::fs::hard_link(&from, &to).is_err() {
            std::fs::copy(&from, &to).map_err(ReleaseError::io(&from))?;
        }
    }
    Ok(())
}

/// Writes run `s`'s costmaps with `model` (read from `model_dir`) into its staging folder,
/// with a copy of the model.
fn stage_run_costmaps(
    s: &mut StagedRun,
    model: &Loaded,
    model_dir: &Path,
    stride: usize,
) -> Result<(), ReleaseError> {
    let out = s.dir.join(COSTMAPS_DIR);
    let opts = CostmapOptions {
        stride,
        ..CostmapOptions::default()
    };
    let summary = write_costmaps(&s.dir, &out, model, &opts, &irispath_model::costmap::Quiet)
        .map_err(model_error(format!("run `{}`: costmaps", s.id)))?;
    copy_model(model_dir, &s.dir.join(MODEL_COPY_DIR))?;
    s.counts.costmaps = Some(CostmapCounts {
        costmaps: summary.costmaps,
        without_speed: summary.without_speed,
        patches: summary.patches,
        nan_patches: summary.nan_patches,
        model_sha256: model.weights_sha256.clone(),
    });
    Ok(())
}

/// The costmaps of every staged run (release order), with the model `model` or one trained in
/// `work`; nothing without the costmaps layout. The runs' pairs must be staged.
pub fn add_costmaps(
    m: &ReleaseManifest,
    staged: &mut [StagedRun],
    model: Option<&Path>,
    work: &Path,
    progress: &dyn BuildProgress,
) -> Result<(), ReleaseError> {
    if !m.includes(Layout::Costmaps) {
        return Ok(());
    }
    let dir = match model {
        Some(d) => d.to_path_buf(),
        None => {
            let d = work.join(TRAINED_DIR);
            train(m, staged, &d, progress)?;
            d
        }
    };
    let loaded = load(&dir).map_err(model_error("the costmaps' model"))?;
    progress.step(&format!("costmaps of {} runs", staged.len()));
    for s in staged.iter_mut() {
        stage_run_costmaps(s, &loaded, &dir, m.costmaps.stride)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_release_report_drops_times_and_names_tables_as_the_release_does() {
        let report = FitReport {
            format: "irispath-training/1".into(),
            variant: "fusion".into(),
            seed: 0,
            patch_px: 32,
            encoder_width: 8,
            fourier: true,
            epochs_asked: 1,
            batch: 4,
            lr: 1e-3,
            weight_decay: 0.0,
            patience: 1,
            val_block_s: 5.0,
            val_fraction: 0.2,
            init: None,
            threads: 7,
            data: vec!["data/pairs/run_id=a".into()],
            load: Default::default(),
            train_samples: 2,
            val_samples: 1,
            left_out_by_split: 0,
            epochs: vec![EpochLoss {
                epoch: 1,
                train_loss: 0.5,
                val_loss: Some(0.25),
                seconds: 3.5,
            }],
            best_epoch: 1,
            model_sha256: "ab".into(),
            seconds: 9.0,
            samples_per_second: 1.5,
        };
        let mut report = report;
        report
            .load
            .inputs
            .insert("/tmp/x/run-0000/labels/part-0.parquet".into(), "cd".into());
        let names = vec![(
            PathBuf::from("/tmp/x/run-0000/labels/part-0.parquet"),
            "data/labels/run_id=a/part-0.parquet".to_string(),
        )];
        let bytes = release_report(&report, &names).expect("report");
        let v: Value = serde_json::from_slice(&bytes).expect("json");
        for key in ["seconds", "samples_per_second", "threads"] {
            assert!(v.get(key).is_none(), "{key} kept");
        }
        assert!(v["epochs"][0].get("seconds").is_none());
        assert_eq!(v["epochs"][0]["val_loss"], 0.25);
        assert_eq!(
            v["load"]["inputs"]["data/labels/run_id=a/part-0.parquet"],
            "cd"
        );
        assert_eq!(v["model_sha256"], "ab");
    }
}
