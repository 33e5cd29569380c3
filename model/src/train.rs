//! Training: AdamW on the mean squared error of the normalised cost, BatchNorm in training mode,
//! seeded shuffling, early stopping on the validation loss (the best epoch's weights are kept).

use crate::adamw::{AdamW, AdamWConfig};
use crate::config::{ArchOptions, ModelConfig};
use crate::error::{ModelError, Result};
use crate::network::FusionNet;
use crate::params::{Params, Source};
use crate::sample::{batch, normalisation_of, Sample};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Options of one training.
#[derive(Clone, Debug)]
pub struct TrainOptions {
    pub epochs: usize,
    pub batch: usize,
    pub lr: f64,
    pub weight_decay: f64,
    /// Epochs without a better validation loss before stopping.
    pub patience: usize,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            epochs: 20,
            batch: 16,
            lr: 1e-3,
            weight_decay: 0.01,
            patience: 5,
        }
    }
}

/// One epoch's losses (normalised-cost MSE).
#[derive(Clone, Debug, Serialize)]
pub struct EpochLoss {
    pub epoch: usize,
    pub train_loss: f64,
    pub val_loss: Option<f64>,
    pub seconds: f64,
}

/// What the loop reports as it goes.
pub trait TrainProgress {
    /// Before the first epoch: the number of batches per epoch.
    fn start(&self, _epochs: usize, _batches: usize) {}
    /// After every batch.
    fn batch(&self, _epoch: usize, _loss: f64) {}
    /// After every epoch.
    fn epoch(&self, _loss: &EpochLoss) {}
}

/// No reports.
pub struct Silent;
impl TrainProgress for Silent {}

/// A trained model.
pub struct Trained {
    pub net: FusionNet,
    pub params: Params,
    pub epochs: Vec<EpochLoss>,
    /// The epoch whose weights were kept (1-based).
    pub best_epoch: usize,
}

/// Batches of one epoch: a seeded permutation; a last batch of one sample is left out
/// (BatchNorm needs two).
pub fn epoch_batches(n: usize, batch: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        idx.swap(i, j);
    }
    idx.chunks(batch.max(2))
        .filter(|c| c.len() >= 2)
        .map(|c| c.to_vec())
        .collect()
}

/// The mean validation loss (running statistics).
pub fn evaluate(net: &FusionNet, samples: &[Sample], batch_size: usize) -> Result<f64> {
    let norm = &net.config.normalisation;
    let (mut sum, mut n) = (0f64, 0usize);
    for chunk in samples.chunks(batch_size.max(1)) {
        let refs: Vec<&Sample> = chunk.iter().collect();
        let b = batch(&refs, norm, net.config.patch_px)?;
        let y = net.forward_normalised(&b.rgb, &b.ir, &b.speed, false)?;
        let se = (y - &b.target)?.sqr()?.sum_all()?.to_scalar::<f32>()?;
        sum += se as f64;
        n += chunk.len();
    }
    Ok(if n == 0 { f64::NAN } else { sum / n as f64 })
}

/// One optimiser step on one batch; returns the batch loss.
pub fn step(net: &FusionNet, opt: &mut AdamW, samples: &[&Sample]) -> Result<f64> {
    let b = batch(samples, &net.config.normalisation, net.config.patch_px)?;
    let y = net.forward_normalised(&b.rgb, &b.ir, &b.speed, true)?;
    let loss = (y - &b.target)?.sqr()?.mean_all()?;
    opt.backward_step(&loss)?;
    Ok(loss.to_scalar::<f32>()? as f64)
}

/// A new network for these options, normalised on `train` (weights from `init` where given).
pub fn build(
    arch: &ArchOptions,
    train: &[Sample],
    init: Option<Source>,
) -> Result<(FusionNet, Params)> {
    let config = ModelConfig::new(arch, normalisation_of(train, arch.ir_centred))?;
    let mut params = match init {
        Some(s) => Params::with_source(arch.seed, s),
        None => Params::seeded(arch.seed),
    };
    let net = FusionNet::new(&config, &mut params)?;
    Ok((net, params))
}

/// Trains on `train`, stopping early on `val` (when it has samples).
pub fn train(
    arch: &ArchOptions,
    opts: &TrainOptions,
    train: &[Sample],
    val: &[Sample],
    init: Option<Source>,
    progress: &dyn TrainProgress,
) -> Result<Trained> {
    if train.len() < 2 {
        return Err(ModelError::Options(format!(
            "{} training samples: at least 2 expected",
            train.len()
        )));
    }
    let expected = arch.patch_px * arch.patch_px;
    if let Some(bad) = train
        .iter()
        .chain(val)
        .find(|s| s.ir.len() != expected || s.rgb.len() != 3 * expected)
    {
        return Err(ModelError::Options(format!(
            "a sample of {} IR values: patches of {} px expected",
            bad.ir.len(),
            arch.patch_px
        )));
    }
    let (net, params) = build(arch, train, init)?;
    let mut opt = AdamW::new(
        params.trainable(),
        AdamWConfig {
            lr: opts.lr,
            weight_decay: opts.weight_decay,
            ..AdamWConfig::default()
        },
    );
    let mut rng = ChaCha8Rng::seed_from_u64(arch.seed ^ 0x5348_5546_464c_4521);
    let batches_per_epoch =
        train.len() / opts.batch.max(2) + usize::from(train.len() % opts.batch.max(2) >= 2);
    progress.start(opts.epochs, batches_per_epoch);
    let mut epochs = Vec::new();
    let mut best: Option<(
        f64,
        usize,
        std::collections::BTreeMap<String, candle_core::Tensor>,
    )> = None;
    for epoch in 1..=opts.epochs {
        let t0 = std::time::Instant::now();
        let (mut sum, mut n) = (0f64, 0usize);
        for idx in epoch_batches(train.len(), opts.batch, &mut rng) {
            let refs: Vec<&Sample> = idx.iter().map(|&i| &train[i]).collect();
            let loss = step(&net, &mut opt, &refs)?;
            if !loss.is_finite() {
                return Err(ModelError::Options(format!(
                    "the training loss became {loss} in epoch {epoch}: lower --lr"
                )));
            }
            progress.batch(epoch, loss);
            sum += loss * refs.len() as f64;
            n += refs.len();
        }
        let val_loss = if val.is_empty() {
            None
        } else {
            Some(evaluate(&net, val, opts.batch)?)
        };
        let e = EpochLoss {
            epoch,
            train_loss: sum / n.max(1) as f64,
            val_loss,
            seconds: t0.elapsed().as_secs_f64(),
        };
        progress.epoch(&e);
        epochs.push(e);
        // The loss that picks the kept weights: validation where there is one.
        let score = val_loss.unwrap_or(f64::NEG_INFINITY);
        let better = best.as_ref().is_none_or(|(b, _, _)| score < *b);
        if val_loss.is_none() || better {
            best = Some((score, epoch, params.snapshot()?));
        } else if best
            .as_ref()
            .is_some_and(|(_, be, _)| epoch - be >= opts.patience)
        {
            break;
        }
    }
    let best_epoch = match &best {
        Some((_, e, snap)) => {
            params.restore(snap)?;
            *e
        }
        None => 0,
    };
    Ok(Trained {
        net,
        params,
        epochs,
        best_epoch,
    })
}
