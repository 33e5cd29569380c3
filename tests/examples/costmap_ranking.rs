//! How well the costmap ranks the terrain classes of the project's synthetic world: each variant
//! trained on a day run and a night run together, then its costmaps of each run judged on the
//! patches that lie on one class (by the synthetic truth's class of every IR pixel): the mean
//! cost per class, and Kendall's tau between those means and the classes' true vibration
//! order (1: the true order). At night the RGB frame is dark (no headlights).
//!
//!   cargo run --release -p irispath-e2e --example costmap_ranking -- [EPOCHS 6] [ENCODER_WIDTH 16] [SECONDS 40] [LR 0.002] [IR_CENTRED 1|0] [VARIANTS ir,rgb,fusion] [SEEDS 3]
//!
//! With several seeds (`3,4,5`: each the weights', the Fourier matrix's, the shuffling's and the
//! split's), each variant is trained once per seed and the mean tau per variant and condition
//! is printed last: a single training on this little data swings tau by +-0.4.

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
use irispath_synth::recording::{write_recording, RecordingOptions};
use irispath_synth::{Scenario, SensorId, SynthConfig};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const PATCH_PX: usize = 32;
const STRIDE: usize = 16;
/// Share of a patch's pixels on its class.
const PURITY: f64 = 0.9;
/// Patches a class needs in a costmap before its mean counts.
const MIN_PATCHES: usize = 20;

/// The `k`th command-line argument, or `default`.
fn arg<T: std::str::FromStr>(k: usize, default: T) -> T {
    std::env::args()
        .nth(k)
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

struct Condition {
    dir: PathBuf,
    scenario: Scenario,
}

struct World {
    tmp: tempfile::TempDir,
    day: Condition,
    night: Condition,
}

/// A synthetic run, its pairs and its labels in `dir` (a data folder for `train`).
fn condition(dir: &Path, night: bool) -> Condition {
    std::fs::create_dir_all(dir).expect("folder");
    let scenario =
        Scenario::new(&SynthConfig::new(arg(3, 40.0), night, (384, 288))).expect("scenario");
    let written = write_recording(
        &scenario,
        &dir.join("run.bag"),
        &RecordingOptions {
            format: OutputFormat::Ros1,
            rgb_jpeg: false,
        },
        &|_, _| {},
    )
    .expect("synthetic run");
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

fn world() -> &'static World {
    static W: OnceLock<World> = OnceLock::new();
    W.get_or_init(|| {
        let tmp = tempfile::tempdir().expect("tmp");
        let (day, night) = rayon::join(
            || condition(&tmp.path().join("day"), false),
            || condition(&tmp.path().join("night"), true),
        );
        World { tmp, day, night }
    })
}

/// A model of `variant` trained on both runs with `seed`.
fn model(variant: Variant, seed: u64) -> PathBuf {
    let w = world();
    let out = w
        .tmp
        .path()
        .join(format!("model-{}-{seed}", variant.name()));
    let opts = FitOptions {
        arch: ArchOptions {
            variant,
            patch_px: PATCH_PX,
            encoder_width: arg(2, 16),
            fourier_m: 8,
            seed,
            ir_centred: arg(5, 1u8) == 1,
            ..ArchOptions::default()
        },
        train: TrainOptions {
            epochs: arg(1, 6),
            batch: 16,
            lr: arg(4, 2e-3),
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
        &[w.day.dir.clone(), w.night.dir.clone()],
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

/// Trains `variant` with `seed`, prints its class means and tau by day and at night; returns
/// the two taus.
fn report(variant: Variant, seed: u64) -> [f64; 2] {
    let w = world();
    let m = model(variant, seed);
    let mut taus = [0.0; 2];
    for (k, (name, c)) in [("day", &w.day), ("night", &w.night)]
        .into_iter()
        .enumerate()
    {
        let means = class_means(variant, &m, c);
        let tau = kendall(&c.scenario, &means);
        taus[k] = tau;
        let classes: Vec<String> = means
            .iter()
            .map(|(k, (n, mean))| {
                let class = c.scenario.world().class(irispath_synth::TerrainClassId(*k));
                format!("{} {mean:.3} ({n})", class.name)
            })
            .collect();
        println!(
            "  {:6} {name:5} tau {tau:+.2}: {}",
            variant.name(),
            classes.join(", ")
        );
    }
    taus
}

fn main() {
    let t0 = std::time::Instant::now();
    world();
    println!(
        "day and night runs, pairs and labels: {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let variants: String = arg(6, "ir,rgb,fusion".to_string());
    let seeds: Vec<u64> = arg(7, "3".to_string())
        .split(',')
        .filter_map(|s| s.parse().ok())
        .collect();
    let mut means = Vec::new();
    for v in [Variant::Ir, Variant::Rgb, Variant::Fusion] {
        if !variants.split(',').any(|n| n == v.name()) {
            continue;
        }
        let taus: Vec<[f64; 2]> = seeds.iter().map(|&s| report(v, s)).collect();
        let mean = |k: usize| taus.iter().map(|t| t[k]).sum::<f64>() / taus.len().max(1) as f64;
        means.push((v, mean(0), mean(1)));
    }
    println!("mean tau over seeds {seeds:?}:");
    for (v, day, night) in means {
        println!("  {:6} day {day:+.2} night {night:+.2}", v.name());
    }
}
