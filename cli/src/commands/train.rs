//! `irispath train DATA... -o MODEL`: the fusion model trained on the pseudo-labels of the data
//! folders (each holding `pairs/` and `labels.parquet`).

use crate::exit;
use indicatif::ProgressBar;
use irispath_model::dataset::split::SplitOptions;
use irispath_model::fit::{fit, FitOptions};
use irispath_model::train::{EpochLoss, TrainProgress};
use irispath_model::{ArchOptions, TrainOptions};
use std::path::PathBuf;
use std::sync::Mutex;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum VariantArg {
    /// RGB and IR encoders (the paper's model).
    Fusion,
    /// RGB only.
    Rgb,
    /// IR only.
    Ir,
}

impl VariantArg {
    pub fn variant(self) -> irispath_model::Variant {
        match self {
            VariantArg::Fusion => irispath_model::Variant::Fusion,
            VariantArg::Rgb => irispath_model::Variant::Rgb,
            VariantArg::Ir => irispath_model::Variant::Ir,
        }
    }
}

/// How the IR patches are normalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum IrNorm {
    Centred,
    Absolute,
}

#[derive(clap::Args)]
pub struct Args {
    /// Data folders, each with pairs/ (irispath pairs) and labels.parquet (irispath labels).
    #[arg(required = true)]
    pub data: Vec<PathBuf>,
    /// The model folder to write.
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value = "fusion")]
    pub variant: VariantArg,
    /// The raw (scaled) speed instead of its Fourier features (the paper's ablation).
    #[arg(long)]
    pub no_fourier: bool,
    #[arg(long, default_value_t = 20)]
    pub epochs: usize,
    #[arg(long, default_value_t = 16)]
    pub batch: usize,
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    #[arg(long, default_value_t = 0.01)]
    pub weight_decay: f64,
    /// Seed of the weights, the Fourier matrix, the shuffling and the validation split.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Side of the square patches, IR pixels (cropped around the footprint, not resized).
    #[arg(long, default_value_t = 64)]
    pub patch_px: usize,
    /// Channels of each encoder's stem: 64 is ResNet-18 as published; fewer give a narrower
    /// network of the same depth (its stages have 1, 2, 4 and 8 times as many), for quick runs.
    #[arg(long, default_value_t = 64)]
    pub encoder_width: usize,
    /// Number of Fourier frequencies m.
    #[arg(long, default_value_t = 16)]
    pub fourier_m: usize,
    /// Standard deviation of the Fourier frequencies.
    #[arg(long, default_value_t = 10.0)]
    pub fourier_sigma: f64,
    /// centred: each IR patch less its own mean before the normalisation, so the thermal
    /// image's absolute level (ambient temperature, day or night, the camera's drift) is left
    /// out and its contrast kept; absolute: the raw counts' level too.
    #[arg(long, value_enum, default_value = "centred")]
    pub ir_norm: IrNorm,
    /// torchvision ResNet-18 weights (safetensors) to start both encoders from.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Epochs without a better validation loss before stopping.
    #[arg(long, default_value_t = 5)]
    pub patience: usize,
    /// Length of the validation split's time blocks, seconds.
    #[arg(long, default_value_t = 5.0)]
    pub val_block_s: f64,
    /// Share of the time blocks that validate.
    #[arg(long, default_value_t = 0.2)]
    pub val_fraction: f64,
    /// One JSON summary (training.json) instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A bar over every batch of every epoch, the last losses as its message.
struct Bar {
    bar: ProgressBar,
    last_val: Mutex<Option<f64>>,
}

impl TrainProgress for Bar {
    fn start(&self, epochs: usize, batches: usize) {
        self.bar.set_length((epochs * batches) as u64);
    }
    fn batch(&self, epoch: usize, loss: f64) {
        self.bar.inc(1);
        let val = self.last_val.lock().ok().and_then(|g| *g);
        self.bar.set_message(match val {
            Some(v) => format!("epoch {epoch} loss {loss:.4} val {v:.4}"),
            None => format!("epoch {epoch} loss {loss:.4}"),
        });
    }
    fn epoch(&self, e: &EpochLoss) {
        if let Ok(mut g) = self.last_val.lock() {
            *g = e.val_loss;
        }
        tracing::info!(epoch = e.epoch, train = e.train_loss, val = ?e.val_loss, seconds = e.seconds, "epoch");
    }
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let opts = FitOptions {
        arch: ArchOptions {
            variant: a.variant.variant(),
            patch_px: a.patch_px,
            encoder_width: a.encoder_width,
            fourier: !a.no_fourier,
            fourier_m: a.fourier_m,
            fourier_sigma: a.fourier_sigma,
            seed: a.seed,
            ir_centred: a.ir_norm == IrNorm::Centred,
        },
        train: TrainOptions {
            epochs: a.epochs,
            batch: a.batch,
            lr: a.lr,
            weight_decay: a.weight_decay,
            patience: a.patience,
        },
        split: SplitOptions {
            block_s: a.val_block_s,
            val_fraction: a.val_fraction,
            seed: a.seed,
        },
        init: a.init.clone(),
    };
    let bar = crate::progress::bar("train", 0);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix:>10} [{bar:40}] {pos}/{len} {elapsed} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    let progress = Bar {
        bar,
        last_val: Mutex::new(None),
    };
    let report = fit(&a.data, &a.out, &opts, &progress)?;
    progress.bar.finish_and_clear();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let last = report.epochs.last();
        println!(
            "{}: {} model, {} training and {} validation samples, {} epochs (best {}), train loss {:.4}, val loss {}, {:.1} samples/s",
            a.out.display(),
            report.variant,
            report.train_samples,
            report.val_samples,
            report.epochs.len(),
            report.best_epoch,
            last.map(|e| e.train_loss).unwrap_or(f64::NAN),
            last.and_then(|e| e.val_loss).map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into()),
            report.samples_per_second
        );
    }
    Ok(exit::SUCCESS)
}
