//! `irispath synth`: a deterministic synthetic Copernicus run and its ground truth.

use crate::exit;
use crate::progress;
use anyhow::Context;
use irispath_ingest::writer::OutputFormat;
use irispath_synth::lab::{write_lab_recording, LabConfig};
use irispath_synth::recording::{write_recording, RecordingOptions, WrittenRun};
use irispath_synth::{Scenario, SynthConfig, DEFAULT_SEED};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Output: a .bag or .mcap file, or a folder for ROS2 bags.
    pub out: PathBuf,
    /// ros1 | ros1-bz2 | ros1-lz4 | ros2-db3 | ros2-mcap | mcap (default: ros1 for a .bag,
    /// mcap for a .mcap, ros2-mcap for a folder).
    #[arg(long, value_parser = parse_format)]
    pub format: Option<OutputFormat>,
    /// drive: a run along the off-road route; lab: the rig standing still in a room, for
    /// targetless calibration.
    #[arg(long, value_enum, default_value_t = Scene::Drive)]
    pub scene: Scene,
    /// Length of the run in seconds (default 10 for a drive, 2 for the lab).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Lab: rotation of each camera's /tf_static away from the truth, degrees.
    #[arg(long, default_value_t = 3.0)]
    pub perturb_deg: f64,
    /// Lab: translation of each camera's /tf_static away from the truth, centimetres.
    #[arg(long, default_value_t = 10.0)]
    pub perturb_cm: f64,
    /// A night run (dark RGB, night thermal signatures, IST evening start).
    #[arg(long)]
    pub night: bool,
    /// RGB image size; the IR size scales with it (2048x1536 -> 640x512).
    #[arg(long, default_value = "2048x1536", value_parser = parse_size)]
    pub rgb_size: (u32, u32),
    /// RGB as JPEG CompressedImage instead of raw rgb8.
    #[arg(long)]
    pub rgb_jpeg: bool,
    /// Seed of the world, route and noise.
    #[arg(long)]
    pub seed: Option<u64>,
}

/// What `synth` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scene {
    /// A drive along the route.
    Drive,
    /// The still rig in a lab.
    Lab,
}

/// Default length of a lab run, seconds.
const LAB_SECONDS: f64 = 2.0;
/// Default length of a drive, seconds.
const DRIVE_SECONDS: f64 = 10.0;

/// The format named, else the one `out` suggests.
fn format_for(out: &Path, format: Option<OutputFormat>) -> anyhow::Result<OutputFormat> {
    if let Some(f) = format {
        return Ok(f);
    }
    match out.extension().and_then(|e| e.to_str()) {
        Some("bag") => Ok(OutputFormat::Ros1),
        Some("mcap") => Ok(OutputFormat::Mcap),
        None => Ok(OutputFormat::Ros2Mcap),
        Some(other) => anyhow::bail!(
            "{}: no format for a `.{other}` output; give --format ({})",
            out.display(),
            OutputFormat::ALL.map(|f| f.name()).join(", ")
        ),
    }
}

/// Writes a lab run.
fn synthesise_lab(a: &Args, format: OutputFormat) -> anyhow::Result<WrittenRun> {
    let cfg = LabConfig {
        seed: a.seed.unwrap_or(DEFAULT_SEED),
        perturb_deg: a.perturb_deg,
        perturb_cm: a.perturb_cm,
        rgb_size: a.rgb_size,
        seconds: a.seconds.unwrap_or(LAB_SECONDS),
    };
    cfg.validate().context("lab scene options")?;
    let bar = progress::bar("synth lab", 0);
    let written = write_lab_recording(&cfg, &a.out, format, &|done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })
    .with_context(|| format!("writing {}", a.out.display()))?;
    bar.finish_and_clear();
    Ok(written)
}

pub fn parse_format(s: &str) -> Result<OutputFormat, String> {
    OutputFormat::parse(s)
        .ok_or_else(|| format!("one of {}", OutputFormat::ALL.map(|f| f.name()).join(", ")))
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("WxH, found `{s}`"))?;
    Ok((
        w.parse().map_err(|_| format!("a width in `{s}`"))?,
        h.parse().map_err(|_| format!("a height in `{s}`"))?,
    ))
}

/// Writes a synthetic run (used by `synth` and `demo`).
pub fn synthesise(
    out: &Path,
    format: OutputFormat,
    seconds: f64,
    night: bool,
    rgb_size: (u32, u32),
    rgb_jpeg: bool,
    seed: Option<u64>,
) -> anyhow::Result<WrittenRun> {
    let mut cfg = SynthConfig::new(seconds, night, rgb_size);
    if let Some(seed) = seed {
        cfg.seed = seed;
    }
    let scenario = Scenario::new(&cfg).context("synthetic run configuration")?;
    let bar = progress::bar("synth", 0);
    let written = write_recording(
        &scenario,
        out,
        &RecordingOptions { format, rgb_jpeg },
        &|done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        },
    )
    .with_context(|| format!("writing {}", out.display()))?;
    bar.finish_and_clear();
    Ok(written)
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let format = format_for(&a.out, a.format)?;
    let w = match a.scene {
        Scene::Lab => synthesise_lab(&a, format)?,
        Scene::Drive => synthesise(
            &a.out,
            format,
            a.seconds.unwrap_or(DRIVE_SECONDS),
            a.night,
            a.rgb_size,
            a.rgb_jpeg,
            a.seed,
        )?,
    };
    println!(
        "wrote {} ({} messages, {:.1} MB of payload)",
        w.recording.display(),
        w.messages,
        w.bytes as f64 / 1e6
    );
    println!("truth {}", w.truth.display());
    Ok(exit::SUCCESS)
}
