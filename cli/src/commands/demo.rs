//! `irispath demo`: synthesises a run and pushes it through every stage that exists: ingest
//! (every recording format, fully verified), the run stages (check, sync, odometry), then the
//! conversion to KITTI raw, KITTI odometry and nuScenes, each checked by its validator.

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
    #[arg(long, default_value_t = 4.0)]
    pub seconds: f64,
    /// RGB size of the synthetic run (the full rig is 2048x1536).
    #[arg(long, default_value = "512x384", value_parser = parse_size)]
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
    Ok(problems.is_empty() && odometry.unavailable.is_empty() && synced.report.complete_frames > 0)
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

pub fn run(a: Args) -> anyhow::Result<u8> {
    if a.out.exists() {
        std::fs::remove_dir_all(&a.out).with_context(|| format!("clearing {}", a.out.display()))?;
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (manifest, ingest_failed) = ingest_stage(&a)?;
    let run_ok = run_stage(&manifest)?;
    let convert_ok = convert_stage(&manifest, &a.out.join("datasets"))?;
    Ok(if ingest_failed || !run_ok || !convert_ok {
        exit::VERIFY_FAILED
    } else {
        exit::SUCCESS
    })
}
