//! `irispath demo`: synthesises a run and pushes it through every stage that exists: ingest
//! (every recording format, fully verified), the run stages (check, sync, odometry), then the
//! conversion to KITTI raw, KITTI odometry and nuScenes, each checked by its validator, then
//! the RGB-IR pairs and the pseudo-labels with a summary per terrain, a small fusion model
//! trained on them with its costmaps (mean cost per terrain next to the labels') and its ONNX
//! export, then the run as a BagIt + Croissant release with its archive, validated as a folder
//! and as the archive.

use crate::commands::synth::{parse_size, synthesise};
use crate::exit;
use crate::text;
use anyhow::Context;
use irispath_converters::assemble::{odometry_report, synchronise_run};
use irispath_converters::run::{check, load_calibration};
use irispath_converters::Run;
use irispath_ingest::inspect::inspect;
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::{OpenOptions, Recording};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Work folder (replaced if it exists).
    #[arg(long, default_value = "irispath-demo")]
    pub out: PathBuf,
    /// Length of the synthetic run.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// RGB size of the synthetic run (the full rig is 2048x1536).
    #[arg(long, default_value = "256x192", value_parser = parse_size)]
    pub rgb_size: (u32, u32),
}

fn recording_name(format: OutputFormat) -> String {
    match format {
        OutputFormat::Ros1 | OutputFormat::Ros1Bz2 | OutputFormat::Ros1Lz4 => {
            format!("run-{}.bag", format.name())
        }
        OutputFormat::Mcap => "run.mcap".to_string(),
        _ => format!("run-{}", format.name()),
    }
}

/// Ingest: every format written and verified; returns the ROS1 run's manifest.
fn ingest_stage(a: &Args) -> anyhow::Result<(PathBuf, bool)> {
    let mut failed = false;
    let mut manifest = None;
    for format in OutputFormat::ALL {
        let path = a.out.join(recording_name(format));
        let night = format == OutputFormat::Ros2Mcap;
        let written = synthesise(&path, format, a.seconds, night, a.rgb_size, false, None)?;
        let rec = Recording::open(
            std::slice::from_ref(&written.recording),
            &OpenOptions::default(),
        )?;
        let report = inspect(&rec, true)?;
        println!(
            "== ingest {} ({}{})",
            written.recording.display(),
            format.name(),
            if night { ", night" } else { "" }
        );
        if format == OutputFormat::Ros1 {
            print!("{}", text::inspect_report(&report));
            manifest = Some(written.manifest.clone());
        } else {
            println!(
                "{} messages on {} topics, {} problems",
                report.message_count,
                report.topics.len(),
                report.problems()
            );
        }
        if report.problems() > 0 || report.message_count as usize != written.messages {
            failed = true;
            eprintln!("verification failed for {}", written.recording.display());
        }
    }
    Ok((manifest.context("the ROS1 run")?, failed))
}

/// Runs: check, sync, odometry.
fn run_stage(manifest: &Path) -> anyhow::Result<bool> {
    println!("== run {}", manifest.display());
    let run = Run::open(manifest, &OpenOptions::default())?;
    let problems = check(&run);
    print!("{}", text::roles(&run));
    for p in &problems {
        println!("problem: {p}");
    }
    let cal = load_calibration(&run)?;
    println!(
        "calibration: {} ({} frames, {} cameras)",
        cal.source,
        cal.graph.frames().len(),
        cal.cameras.len()
    );
    let synced = synchronise_run(&run)?;
    print!("{}", text::sync_report(&synced.report));
    let (odometry, _, _) = odometry_report(&run, &cal, &synced)?;
    print!("{}", text::odometry_report(&odometry));
    let reference_ok = reference_stage(run, &cal)?;
    Ok(problems.is_empty()
        && odometry.unavailable.is_empty()
        && synced.report.complete_frames > 0
        && reference_ok)
}

/// The bundled reference calibration (`[calibration] source = "reference"`, what a run
/// without /tf_static gets) for the same run, against the run's own /tf_static and
/// camera_info: the synthetic rig is the reference, so they must agree.
fn reference_stage(mut run: Run, recorded: &irispath_calib::Calibration) -> anyhow::Result<bool> {
    use irispath_converters::run::manifest::CalibrationSource;
    run.manifest.calibration.source = Some(CalibrationSource::Reference);
    let reference = load_calibration(&run)?;
    let frames = irispath_converters::run::role_frames(&run)?;
    let vehicle = &run.manifest.odometry.frames.vehicle;
    let (mut dt, mut dr, mut shared) = (0.0f64, 0.0f64, 0);
    for frame in frames.values() {
        let (Ok(a), Ok(b)) = (
            recorded.graph.pose(frame, vehicle),
            reference.graph.pose(frame, vehicle),
        ) else {
            continue;
        };
        dt = dt.max((a.translation.vector - b.translation.vector).norm());
        dr = dr.max(a.rotation.angle_to(&b.rotation).to_degrees());
        shared += 1;
    }
    let cameras_agree = recorded.cameras.iter().all(|(f, c)| {
        reference
            .cameras
            .get(f)
            .is_some_and(|r| irispath_calib::calibration::cameras_close(c, r, 1e-9))
    });
    println!(
        "reference calibration: {} ({} frames, {} cameras, {} with provenance); against /tf_static: {} role frames, max {:.3} mm, {:.4} deg; camera models {}",
        reference.source,
        reference.graph.frames().len(),
        reference.cameras.len(),
        reference.provenance.len(),
        shared,
        dt * 1e3,
        dr,
        if cameras_agree { "equal" } else { "DIFFERENT" }
    );
    Ok(shared > 0 && dt < 1e-6 && dr < 1e-6 && cameras_agree)
}

/// Conversion to every layout, then the independent validators on what was written.
fn convert_stage(manifest: &Path, out: &Path) -> anyhow::Result<bool> {
    use irispath_converters::convert::{convert, ConvertOptions, Silent, Target};
    println!("== convert {}", manifest.display());
    let run = Run::open(manifest, &OpenOptions::default())?;
    let targets = vec![Target::KittiRaw, Target::KittiOdometry, Target::Nuscenes];
    let summary = convert(
        &run,
        &ConvertOptions::new(out.to_path_buf(), targets),
        &Silent,
    )?;
    print!("{}", text::convert_summary(&summary));
    let mut ok = true;
    for (layout, dir) in [
        (
            crate::commands::validate::Layout::KittiRaw,
            out.join("kitti-raw"),
        ),
        (
            crate::commands::validate::Layout::KittiOdometry,
            out.join("kitti-odometry"),
        ),
        (
            crate::commands::validate::Layout::Nuscenes,
            out.join("nuscenes"),
        ),
    ] {
        let report = crate::commands::validate::validate(layout, &dir, None);
        println!("{report}");
        ok &= report.ok();
    }
    Ok(ok)
}

/// Windows (or patches) and their summed cost per true terrain class.
type ClassCosts = std::collections::BTreeMap<u8, (usize, f64)>;

/// RGB-IR pairs and pseudo-labels, with the mean cost per true terrain class of the run; gives
/// the labels' windows and cost per class of the windows that stay on one class, and the
/// run's synthetic truth.
fn labels_stage(
    manifest: &Path,
    out: &Path,
) -> anyhow::Result<(bool, ClassCosts, irispath_synth::Scenario)> {
    use irispath_converters::convert::Silent;
    use irispath_converters::labels::{write_labels, LabelOptions};
    use irispath_converters::pairs::{
        write_pairs, PairsOptions, WarpModel, HIGH_PERCENTILE, LOW_PERCENTILE,
    };
    println!("== pairs and labels {}", manifest.display());
    let run = Run::open(manifest, &OpenOptions::default())?;
    let warp = WarpModel::Ground {
        z_m: run.manifest.ground_z_m,
    };
    let (_, pairs) = write_pairs(
        &run,
        &PairsOptions {
            out: out.join("pairs"),
            warp,
            ir8_low_percentile: LOW_PERCENTILE,
            ir8_high_percentile: HIGH_PERCENTILE,
        },
        &Silent,
    )?;
    println!(
        "{}: {} pairs, {:.1}% of IR pixels with an RGB source",
        pairs.table.display(),
        pairs.pairs,
        pairs.mean_coverage * 100.0
    );
    let opts = LabelOptions {
        ground_z_m: run.manifest.ground_z_m,
        ..LabelOptions::default()
    };
    let (rows, summary) = write_labels(&run, &out.join("labels/labels.parquet"), &opts, &Silent)?;
    print!("{}", text::label_summary(&summary, &rows));
    // The synthetic truth says which terrain each window drove on.
    let truth_path = irispath_synth::recording::truth_path(&run.manifest.recordings[0]);
    let truth: irispath_synth::Truth = serde_json::from_slice(
        &std::fs::read(&truth_path).with_context(|| truth_path.display().to_string())?,
    )?;
    let scenario = irispath_synth::Scenario::from_truth(&truth)?;
    // Windows that stay on one class from start to end; the others cross a boundary.
    let class_at = |t: i64| {
        let p = scenario
            .trajectory()
            .pose_at(t.max(0) as u64)
            .translation
            .vector;
        scenario.world().class_at(p.x, p.y).0
    };
    let mut per: std::collections::BTreeMap<Option<u8>, (usize, f64)> =
        std::collections::BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| r.camera == irispath_ingest::role::SensorRole::Rgb)
    {
        let (s0, s1) = (r.window.window_start_ns, r.window.window_end_ns);
        let c = class_at(s0);
        let one = (0..=10).all(|k| class_at(s0 + (s1 - s0) * k / 10) == c);
        let e = per.entry(one.then_some(c)).or_default();
        e.0 += 1;
        e.1 += r.window.cost;
    }
    println!("  terrain (true class under the robot)   windows   mean cost   vibration RMS m/s^2");
    for (c, (n, sum)) in &per {
        match c {
            Some(c) => {
                let class = &scenario.world().classes()[*c as usize];
                println!(
                    "  {:38} {:>7}   {:>9.4}   {:>6.2}",
                    class.name,
                    n,
                    sum / *n as f64,
                    class.vibration_rms
                );
            }
            None => println!(
                "  {:38} {:>7}   {:>9.4}",
                "(window crosses a class boundary)",
                n,
                sum / *n as f64
            ),
        }
    }
    let one_class = per
        .into_iter()
        .filter_map(|(c, v)| c.map(|c| (c, v)))
        .collect();
    Ok((pairs.pairs > 0 && summary.rows > 0, one_class, scenario))
}

/// Patch side, stride and encoder width of the demo's model: a narrow ResNet-18 that trains in
/// seconds (the paper's network is `irispath train` with its defaults).
const DEMO_PATCH_PX: usize = 32;
const DEMO_STRIDE: usize = 16;
const DEMO_ENCODER_WIDTH: usize = 16;
const DEMO_EPOCHS: usize = 6;
/// Share of a patch's pixels on one terrain class for the patch to count for that class.
const DEMO_PURITY: f64 = 0.9;

/// The fusion model trained on the pairs and labels in `out`, its costmaps, the mean costmap
/// cost per true terrain class (patches that lie on one class, by the synthetic truth) next
/// to the labels', and the ONNX export.
fn model_stage(
    out: &Path,
    labels: &ClassCosts,
    scenario: &irispath_synth::Scenario,
) -> anyhow::Result<bool> {
    use irispath_model::costmap::{write_costmaps, CostmapOptions};
    use irispath_model::dataset::split::SplitOptions;
    use irispath_model::fit::{fit, FitOptions};
    use irispath_model::{ArchOptions, TrainOptions, Variant};
    println!(
        "== model (fusion, encoder width {DEMO_ENCODER_WIDTH}, {DEMO_PATCH_PX} px patches, {DEMO_EPOCHS} epochs)"
    );
    // A data folder is pairs/ and labels.parquet side by side.
    let table = out.join("labels.parquet");
    std::fs::copy(out.join("labels/labels.parquet"), &table)
        .with_context(|| format!("writing {}", table.display()))?;
    let model = out.join("model");
    let opts = FitOptions {
        arch: ArchOptions {
            variant: Variant::Fusion,
            patch_px: DEMO_PATCH_PX,
            encoder_width: DEMO_ENCODER_WIDTH,
            fourier_m: 8,
            ..ArchOptions::default()
        },
        train: TrainOptions {
            epochs: DEMO_EPOCHS,
            lr: 2e-3,
            patience: DEMO_EPOCHS,
            ..TrainOptions::default()
        },
        split: SplitOptions::default(),
        init: None,
    };
    let report = fit(
        &[out.to_path_buf()],
        &model,
        &opts,
        &irispath_model::train::Silent,
    )?;
    let best = report
        .epochs
        .get(report.best_epoch.saturating_sub(1))
        .and_then(|e| e.val_loss);
    println!(
        "{}: {} training and {} validation samples, {} epochs in {:.1} s ({:.1} samples/s), best epoch {} (validation loss {})",
        model.display(),
        report.train_samples,
        report.val_samples,
        report.epochs.len(),
        report.seconds,
        report.samples_per_second,
        report.best_epoch,
        best.map_or("-".into(), |v| format!("{v:.4}"))
    );
    let loaded = irispath_model::checkpoint::load(&model)?;
    let costmaps = out.join("costmaps");
    let summary = write_costmaps(
        out,
        &costmaps,
        &loaded,
        &CostmapOptions {
            stride: DEMO_STRIDE,
            ..CostmapOptions::default()
        },
        &irispath_model::costmap::Quiet,
    )?;
    println!(
        "{}: {} costmaps of {} pairs, {} patches ({} without a cost: too little warped RGB)",
        summary.table.display(),
        summary.costmaps,
        summary.pairs,
        summary.patches,
        summary.nan_patches
    );
    let per = costmap_class_costs(&costmaps, scenario)?;
    println!(
        "  terrain (true class)   label windows   label cost   costmap patches   costmap cost"
    );
    for (c, class) in scenario.world().classes().iter().enumerate() {
        let c = c as u8;
        let mean = |v: Option<&(usize, f64)>| match v {
            Some((n, s)) if *n > 0 => (*n, format!("{:.4}", s / *n as f64)),
            _ => (0, "-".into()),
        };
        let (ln, lc) = mean(labels.get(&c));
        let (pn, pc) = mean(per.get(&c));
        println!("  {:20} {ln:>15} {lc:>12} {pn:>17} {pc:>14}", class.name);
    }
    let onnx = out.join("model.onnx");
    let bytes = irispath_model::onnx::export_folder(&model, &onnx)?;
    println!("{}: the model as ONNX, {bytes} bytes", onnx.display());
    Ok(summary.costmaps > 0 && report.train_samples > 0 && !per.is_empty())
}

/// Patches and summed cost per true terrain class over every costmap in `dir` (the .npy files
/// `costmap` wrote, read back), counting the patches that lie on one class.
fn costmap_class_costs(
    dir: &Path,
    scenario: &irispath_synth::Scenario,
) -> anyhow::Result<ClassCosts> {
    let mut per = ClassCosts::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))?;
    let mut stamps: Vec<u64> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            name.strip_suffix(".npy")?.parse().ok()
        })
        .collect();
    stamps.sort_unstable();
    for stamp in stamps {
        let (shape, costs) =
            irispath_model::costmap::npy::read_f32(&dir.join(format!("{stamp}.npy")))?;
        let (Some(classes), &[rows, cols]) = (
            scenario.class_image(irispath_synth::SensorId::Ir, stamp),
            shape.as_slice(),
        ) else {
            continue;
        };
        for r in 0..rows {
            for c in 0..cols {
                let cost = costs[r * cols + c];
                let (u, v) = ((c * DEMO_STRIDE) as u32, (r * DEMO_STRIDE) as u32);
                let class = classes.window_class(u, v, DEMO_PATCH_PX as u32, DEMO_PURITY);
                if let (true, Some(class)) = (cost.is_finite(), class) {
                    let e = per.entry(class).or_default();
                    e.0 += 1;
                    e.1 += f64::from(cost);
                }
            }
        }
    }
    Ok(per)
}

/// The run built into a release (BagIt bag, Croissant card, pax archive; every layout, the
/// costmaps of the model stage's model among them) and that release
/// validated twice: the bag folder and the archive, read as a stream; then built again as two
/// shards (the second empty) and merged, which must give the same archives.
fn release_stage(manifest: &Path, out: &Path, model: &Path) -> anyhow::Result<bool> {
    use irispath_release::{build, build_shard, merge, BuildOptions, Quiet, ReleaseError};
    use irispath_validate::release::{validate_release, ReleaseOptions};
    println!("== release {}", manifest.display());
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let run_toml = std::fs::canonicalize(manifest)
        .with_context(|| format!("resolving {}", manifest.display()))?;
    // A JSON string is a TOML basic string.
    let run_toml = serde_json::to_string(&run_toml.display().to_string())?;
    let model =
        std::fs::canonicalize(model).with_context(|| format!("resolving {}", model.display()))?;
    let model = serde_json::to_string(&model.display().to_string())?;
    let release_toml = out.join("release.toml");
    std::fs::write(
        &release_toml,
        format!(
            "runs = [{run_toml}]\n\n[release]\nname = \"irispath-demo\"\nversion = \"0.1.0\"\n\
             description = \"The demo's synthetic run as a release\"\nlicense = \"CC-BY-4.0\"\n\
             url = \"https://example.org/irispath-demo\"\n\
             creators = [{{ name = \"irispath demo\", affiliation = \"irispath\" }}]\n\
             date_published = 2026-12-16\ncitation = \"irispath demo release\"\n\n\
             [layouts]\ninclude = [\"kitti-raw\", \"kitti-odometry\", \"nuscenes\", \"pairs\", \"labels\", \"costmaps\"]\n\n\
             [costmaps]\nmodel = {model}\nstride = {DEMO_STRIDE}\n"
        ),
    )
    .with_context(|| format!("writing {}", release_toml.display()))?;
    let opts = BuildOptions::new(release_toml, out.join("dist"));
    let summary = match build(&opts, &Quiet) {
        Ok(s) => s,
        Err(ReleaseError::Refused { path, problems }) => {
            println!("{}: refused", path.display());
            for p in problems {
                println!("  {p}");
            }
            return Ok(false);
        }
        Err(e) => return Err(e.into()),
    };
    let mut ok = true;
    for (id, counts) in &summary.runs {
        if let Some(c) = &counts.costmaps {
            println!(
                "  run {id}: {} costmaps ({} patches) in data/costmaps/run_id={id}/, model sha256 {} in data/costmaps/model/",
                c.costmaps, c.patches, c.model_sha256
            );
            ok &= c.costmaps > 0;
        }
    }
    for part in &summary.parts {
        println!(
            "{}: {} payload files, {} bytes; archive {} ({} bytes, sha256 {})",
            part.bag.display(),
            part.files,
            part.bytes,
            part.archive.display(),
            part.archive_bytes,
            part.archive_sha256
        );
        for path in [&part.bag, &part.archive] {
            let report = validate_release(std::slice::from_ref(path), &ReleaseOptions::default())?;
            print!("{report}");
            ok &= report.valid;
        }
    }
    let parts: Vec<std::path::PathBuf> = (0..2)
        .map(|k| {
            let part = out.join(format!("dist.parts/shard-{k}"));
            build_shard(&BuildOptions::new(&opts.manifest, &part), k, 2, &Quiet).map(|_| part)
        })
        .collect::<Result<_, _>>()?;
    let merged = merge(&parts, &out.join("dist-sharded"), &Quiet)?;
    let read = |p: &Path| std::fs::read(p).with_context(|| format!("reading {}", p.display()));
    let same = read(&summary.sha256sums)? == read(&merged.sha256sums)?;
    println!(
        "{}: the release as 2 shards merged, archives {} the one-process build's",
        merged.sha256sums.display(),
        if same {
            "identical to"
        } else {
            "DIFFERENT from"
        }
    );
    Ok(ok && same)
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    if a.out.exists() {
        std::fs::remove_dir_all(&a.out).with_context(|| format!("clearing {}", a.out.display()))?;
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (manifest, ingest_failed) = ingest_stage(&a)?;
    let run_ok = run_stage(&manifest)?;
    let convert_ok = convert_stage(&manifest, &a.out.join("datasets"))?;
    let (labels_ok, label_costs, scenario) = labels_stage(&manifest, &a.out)?;
    let model_ok = model_stage(&a.out, &label_costs, &scenario)?;
    let release_ok = release_stage(&manifest, &a.out.join("release"), &a.out.join("model"))?;
    let ok = !ingest_failed && run_ok && convert_ok && labels_ok && model_ok && release_ok;
    Ok(if ok {
        exit::SUCCESS
    } else {
        exit::VERIFY_FAILED
    })
}
