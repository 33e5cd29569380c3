//! `train` as a library function: load the samples of the data folders, split them by time
//! blocks, train, and write the model folder (`model.safetensors`, `config.json`,
//! `training.json`, `loss.png`; training.json last, so a folder with it is complete).

use crate::checkpoint::{save, write_atomic};
use crate::config::ArchOptions;
use crate::dataset::sources::DataSource;
use crate::dataset::split::{split, Side, SplitOptions};
use crate::dataset::{load, load_sources, Labelled, LoadReport};
use crate::error::{ModelError, Result};
use crate::sample::Sample;
use crate::train::{train, EpochLoss, TrainOptions, TrainProgress};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The training report file.
pub const REPORT_FILE: &str = "training.json";
/// The loss plot.
pub const PLOT_FILE: &str = "loss.png";

/// Everything `train` takes.
#[derive(Clone, Debug)]
pub struct FitOptions {
    pub arch: ArchOptions,
    pub train: TrainOptions,
    pub split: SplitOptions,
    /// torchvision ResNet-18 weights to start the encoders from.
    pub init: Option<PathBuf>,
}

/// training.json.
#[derive(Clone, Debug, Serialize)]
pub struct FitReport {
    pub format: String,
    pub variant: String,
    pub seed: u64,
    pub patch_px: usize,
    pub encoder_width: usize,
    pub fourier: bool,
    pub epochs_asked: usize,
    pub batch: usize,
    pub lr: f64,
    pub weight_decay: f64,
    pub patience: usize,
    pub val_block_s: f64,
    pub val_fraction: f64,
    pub init: Option<String>,
    pub threads: usize,
    pub data: Vec<String>,
    pub load: LoadReport,
    pub train_samples: usize,
    pub val_samples: usize,
    pub left_out_by_split: usize,
    pub epochs: Vec<EpochLoss>,
    pub best_epoch: usize,
    pub model_sha256: String,
    pub seconds: f64,
    pub samples_per_second: f64,
}

/// Trains on `dirs` and writes the model folder `out`.
pub fn fit(
    dirs: &[PathBuf],
    out: &Path,
    o: &FitOptions,
    progress: &dyn TrainProgress,
) -> Result<FitReport> {
    let t0 = std::time::Instant::now();
    let loaded = load(dirs, o.arch.patch_px)?;
    let names = dirs.iter().map(|d| d.display().to_string()).collect();
    fit_loaded(loaded, names, t0, out, o, progress)
}

/// Trains on the runs whose tables `sources` locate (`data` names them in training.json) and
/// writes the model folder `out`.
pub fn fit_sources(
    sources: &[DataSource],
    data: Vec<String>,
    out: &Path,
    o: &FitOptions,
    progress: &dyn TrainProgress,
) -> Result<FitReport> {
    let t0 = std::time::Instant::now();
    let loaded = load_sources(sources, o.arch.patch_px)?;
    fit_loaded(loaded, data, t0, out, o, progress)
}

fn fit_loaded(
    (items, load_report): (Vec<Labelled>, LoadReport),
    data: Vec<String>,
    t0: std::time::Instant,
    out: &Path,
    o: &FitOptions,
    progress: &dyn TrainProgress,
) -> Result<FitReport> {
    let keys: Vec<(String, i64, i64)> = items
        .iter()
        .map(|i| (i.run_id.clone(), i.window_start_ns, i.window_end_ns))
        .collect();
    let sides = split(
        &keys,
        &SplitOptions {
            seed: o.arch.seed,
            ..o.split.clone()
        },
    );
    let (mut tr, mut va, mut left) = (Vec::<Sample>::new(), Vec::<Sample>::new(), 0usize);
    for (item, side) in items.into_iter().zip(sides) {
        match side {
            Side::Train => tr.push(item.sample),
            Side::Val => va.push(item.sample),
            Side::LeftOut => left += 1,
        }
    }
    if tr.len() < 2 {
        return Err(ModelError::Options(format!(
            "{} training samples from {} IR labels ({} without a pair, {} off the image or in an image smaller than {} px): at least 2 expected",
            tr.len(),
            load_report.ir_labels,
            load_report.unpaired,
            load_report.outside,
            o.arch.patch_px
        )));
    }
    if o.init.is_some() && o.arch.encoder_width != crate::resnet::RESNET18_WIDTH {
        return Err(ModelError::Options(format!(
            "--init loads ResNet-18 weights, whose stem has {} channels: an encoder width of {} cannot take them",
            crate::resnet::RESNET18_WIDTH,
            o.arch.encoder_width
        )));
    }
    let init = o
        .init
        .as_ref()
        .map(|p| crate::init::torchvision_source(p, o.arch.variant))
        .transpose()?;
    let trained = train(&o.arch, &o.train, &tr, &va, init, progress)?;
    std::fs::create_dir_all(out).map_err(|e| ModelError::io(out, e))?;
    // A rerun over an old folder: its report goes first, so the folder is incomplete until the end.
    let report_path = out.join(REPORT_FILE);
    if report_path.exists() {
        std::fs::remove_file(&report_path).map_err(|e| ModelError::io(&report_path, e))?;
    }
    let sha = save(out, &trained.net.config, &trained.params)?;
    write_atomic(
        &out.join(PLOT_FILE),
        &crate::plot::loss_png(&trained.epochs)?,
    )?;
    let seconds = t0.elapsed().as_secs_f64();
    let train_seconds: f64 = trained.epochs.iter().map(|e| e.seconds).sum();
    let report = FitReport {
        format: "irispath-training/1".into(),
        variant: o.arch.variant.name().into(),
        seed: o.arch.seed,
        patch_px: o.arch.patch_px,
        encoder_width: o.arch.encoder_width,
        fourier: o.arch.fourier,
        epochs_asked: o.train.epochs,
        batch: o.train.batch,
        lr: o.train.lr,
        weight_decay: o.train.weight_decay,
        patience: o.train.patience,
        val_block_s: o.split.block_s,
        val_fraction: o.split.val_fraction,
        init: o.init.as_ref().map(|p| p.display().to_string()),
        threads: rayon::current_num_threads(),
        data,
        load: load_report,
        train_samples: tr.len(),
        val_samples: va.len(),
        left_out_by_split: left,
        best_epoch: trained.best_epoch,
        samples_per_second: (tr.len() * trained.epochs.len()) as f64 / train_seconds.max(1e-9),
        epochs: trained.epochs,
        model_sha256: sha,
        seconds,
    };
    let json = serde_json::to_vec_pretty(&report)
        .map_err(|e| ModelError::Options(format!("training.json: {e}")))?;
    write_atomic(&report_path, &json)?;
    Ok(report)
}
