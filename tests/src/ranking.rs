//! How well the costmap ranks the terrain classes of the project's synthetic world: each variant
//! trained on a day run and a night run together, then its costmaps of each run judged on the
//! patches that lie on one class (by the synthetic truth's class of every IR pixel): the mean
//! cost per class, and Kendall's tau between those means and the classes' true vibration
//! order (1: the true order). At night the RGB frame is dark (no headlights). Used by the
//! `costmap_ranking` test (one world, one seed) and example (any settings, several seeds).

use irispath_converters::convert::Silent;
use irispath_converters::labels::{write_labels, LabelOptions};
use irispath_converters::pairs::{
    write_pairs, PairsOptions, WarpModel, HIGH_PERCENTILE, LOW_PERCENTILE,
};
use irispath_converters::Run;
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;
use irispath_model::costmap::{write_costmaps, CostmapOptions};
use irispath_model::dataset::split::SplitOptions;
use irispath_model::fit::{fit, FitOptions};
use irispath_model::{ArchOptions, TrainOptions, Variant};
use irispath_synth::{Scenario, SensorId};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const PATCH_PX: usize = 32;
const STRIDE: usize = 16;
/// Share of a patch's pixels on its class.
const PURITY: f64 = 0.9;
/// Patches a class needs in a costmap before its mean counts.
const MIN_PATCHES: usize = 20;

/// The settings of one judgement.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Length of each run, seconds.
    pub seconds: f64,
    pub epochs: usize,
    pub encoder_width: usize,
    pub lr: f64,
    /// `--ir-norm centred` (else absolute).
    pub ir_centred: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            seconds: 40.0,
            epochs: 6,
            encoder_width: 16,
            lr: 2e-3,
            ir_centred: true,
        }
    }
}

/// One run's folder (a data folder for `train`) and its scenario (the truth).
pub struct Condition {
    pub dir: PathBuf,
    pub scenario: Scenario,
}

/// The day and night runs, their pairs and labels, in a temporary folder.
pub struct World {
    tmp: tempfile::TempDir,
    pub day: Condition,
    pub night: Condition,
    settings: Settings,
}

/// A synthetic run, its pairs and its labels in `dir`.
fn condition(dir: &Path, night: bool, seconds: f64) -> Condition {
    std::fs::create_dir_all(dir).expect("folder");
    let (scenario, written) =
        crate::synth_run_at(dir, seconds, night, (384, 288), OutputFormat::Ros1);
    let run = Run::open(&written.manifest, &OpenOptions::default()).expect("open");
    write_pairs(
        &run,
        &PairsOptions {
            out: dir.join("pairs"),
            warp: WarpModel::Ground {
                z_m: run.manifest.ground_z_m,
            },
            ir8_low_percentile: LOW_PERCENTILE,
            ir8_high_percentile: HIGH_PERCENTILE,
        },
        &Silent,
    )
    .expect("pairs");
    let opts = LabelOptions {
        ground_z_m: run.manifest.ground_z_m,
        hop_s: 0.25,
        ..LabelOptions::default()
    };
    write_labels(&run, &dir.join("labels.parquet"), &opts, &Silent).expect("labels");
    Condition {
        dir: dir.to_path_buf(),
        scenario,
    }
}

impl World {
    /// The day and night runs of `settings` (synthesised side by side).
    pub fn new(settings: &Settings) -> World {
        let tmp = tempfile::tempdir().expect("tmp");
        let (day, night) = rayon::join(
            || condition(&tmp.path().join("day"), false, settings.seconds),
            || condition(&tmp.path().join("night"), true, settings.seconds),
        );
        World {
            tmp,
            day,
            night,
            settings: settings.clone(),
        }
    }

    /// A model of `variant` trained on both runs with `seed`.
    fn model(&self, variant: Variant, seed: u64) -> PathBuf {
        let s = &self.settings;
        let out = self
            .tmp
            .path()
            .join(format!("model-{}-{seed}", variant.name()));
        let opts = FitOptions {
            arch: ArchOptions {
                variant,
                patch_px: PATCH_PX,
                encoder_width: s.encoder_width,
                fourier_m: 8,
                seed,
                ir_centred: s.ir_centred,
                ..ArchOptions::default()
            },
            train: TrainOptions {
                epochs: s.epochs,
                batch: 16,
                lr: s.lr,
                patience: 100,
                ..TrainOptions::default()
            },
            split: SplitOptions {
                val_fraction: 0.15,
                seed,
                ..SplitOptions::default()
            },
            init: None,
        };
        let report = fit(
            &[self.day.dir.clone(), self.night.dir.clone()],
            &out,
            &opts,
            &irispath_model::train::Silent,
        )
        .expect("training");
        println!(
            "{} (seed {seed}): {} training and {} validation samples, {} epochs in {:.1} s, best {} (validation loss {:.3})",
            variant.name(),
            report.train_samples,
            report.val_samples,
            report.epochs.len(),
            report.seconds,
            report.best_epoch,
            report
                .epochs
                .get(report.best_epoch.saturating_sub(1))
                .and_then(|e| e.val_loss)
                .unwrap_or(f64::NAN)
        );
        out
    }

    /// Trains `variant` with `seed` and judges its costmaps by day and at night (printed as
    /// they come).
    pub fn judge(&self, variant: Variant, seed: u64) -> [Judged; 2] {
        let m = self.model(variant, seed);
        [("day", &self.day), ("night", &self.night)].map(|(name, c)| {
            let means = class_means(variant, &m, c);
            let judged = Judged {
                tau: kendall(&c.scenario, &means),
                spread: spread(&means),
            };
            let classes: Vec<String> = means
                .iter()
                .map(|(k, (n, mean))| {
                    let class = c.scenario.world().class(irispath_synth::TerrainClassId(*k));
                    format!("{} {mean:.3} ({n})", class.name)
                })
                .collect();
            println!(
                "  {:6} {name:5} tau {:+.2}, spread {:.3}: {}",
                variant.name(),
                judged.tau,
                judged.spread,
                classes.join(", ")
            );
            judged
        })
    }
}

/// One costmap set judged: Kendall's tau of the class means against the true order, and their
/// spread (the largest mean less the smallest).
#[derive(Clone, Copy, Debug)]
pub struct Judged {
    pub tau: f64,
    pub spread: f64,
}

/// Mean costmap value per true terrain class (id -> (patches, mean)) over the patches of every
/// costmap of `condition` that lie on one class.
fn class_means(
    variant: Variant,
    model: &Path,
    condition: &Condition,
) -> BTreeMap<u8, (usize, f64)> {
    let out = model.with_file_name(format!(
        "costmaps-{}-{}",
        variant.name(),
        condition
            .dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
    ));
    let loaded = irispath_model::checkpoint::load(model).expect("model");
    write_costmaps(
        &condition.dir,
        &out,
        &loaded,
        &CostmapOptions {
            patch_px: None,
            stride: STRIDE,
            speed_mps: None,
        },
        &irispath_model::costmap::Quiet,
    )
    .expect("costmap");
    let mut sums: BTreeMap<u8, (usize, f64)> = BTreeMap::new();
    for entry in std::fs::read_dir(&out).expect("costmaps") {
        let path = entry.expect("entry").path();
        let Some(stamp) = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_suffix(".npy"))
            .and_then(|n| n.parse::<u64>().ok())
        else {
            continue;
        };
        let (shape, costs) = irispath_model::costmap::npy::read_f32(&path).expect("npy");
        let classes = condition
            .scenario
            .class_image(SensorId::Ir, stamp)
            .expect("IR classes");
        for r in 0..shape[0] {
            for c in 0..shape[1] {
                let cost = costs[r * shape[1] + c];
                let at = |k: usize| (k * STRIDE) as u32;
                if let (true, Some(class)) = (
                    cost.is_finite(),
                    classes.window_class(at(c), at(r), PATCH_PX as u32, PURITY),
                ) {
                    let e = sums.entry(class).or_default();
                    e.0 += 1;
                    e.1 += f64::from(cost);
                }
            }
        }
    }
    sums.into_iter()
        .filter(|(_, (n, _))| *n >= MIN_PATCHES)
        .map(|(k, (n, s))| (k, (n, s / n as f64)))
        .collect()
}

/// Kendall's tau between the classes' vibration order and their mean costs.
fn kendall(scenario: &Scenario, means: &BTreeMap<u8, (usize, f64)>) -> f64 {
    let v: Vec<(f64, f64)> = means
        .iter()
        .map(|(k, (_, m))| {
            (
                scenario
                    .world()
                    .class(irispath_synth::TerrainClassId(*k))
                    .vibration_rms,
                *m,
            )
        })
        .collect();
    let (mut concordant, mut pairs) = (0.0, 0.0);
    for i in 0..v.len() {
        for j in i + 1..v.len() {
            let s = (v[i].0 - v[j].0).signum() * (v[i].1 - v[j].1).signum();
            concordant += s;
            pairs += 1.0;
        }
    }
    concordant / pairs
}

/// The largest class mean less the smallest.
fn spread(means: &BTreeMap<u8, (usize, f64)>) -> f64 {
    let m = means.values().map(|(_, m)| *m);
    m.clone().fold(f64::MIN, f64::max) - m.fold(f64::MAX, f64::min)
}
