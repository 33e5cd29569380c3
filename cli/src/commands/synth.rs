//! `irispath synth`: a deterministic synthetic Copernicus run and its ground truth.

use crate::exit;
use crate::progress;
use anyhow::Context;
use irispath_ingest::writer::OutputFormat;
use irispath_synth::recording::{write_recording, RecordingOptions, WrittenRun};
use irispath_synth::{Scenario, SynthConfig};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Output: a .bag or .mcap file, or a folder for ROS2 bags.
    pub out: PathBuf,
    /// ros1 | ros1-bz2 | ros1-lz4 | ros2-db3 | ros2-mcap | mcap
    #[arg(long, value_parser = parse_format)]
    pub format: OutputFormat,
    /// Length of the run in seconds.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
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
    let w = synthesise(
        &a.out, a.format, a.seconds, a.night, a.rgb_size, a.rgb_jpeg, a.seed,
    )?;
    println!(
        "wrote {} ({} messages, {:.1} MB of payload)",
        w.recording.display(),
        w.messages,
        w.bytes as f64 / 1e6
    );
    println!("truth {}", w.truth.display());
    Ok(exit::SUCCESS)
}
