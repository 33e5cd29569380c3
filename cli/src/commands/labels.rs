//! `irispath labels RUN -o OUT/labels.parquet`: the IMU-based traversability cost of the
//! terrain under the robot, tied to image patches.

use super::run::open;
use crate::exit;
use irispath_converters::labels::psd::{Detrend, Integration, Window};
use irispath_converters::labels::{write_labels, LabelOptions};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The run manifest (run.toml).
    pub manifest: PathBuf,
    /// The Parquet table to write (images go to images/ beside it).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Label window, seconds.
    #[arg(long, default_value_t = 1.0)]
    pub window_s: f64,
    /// Step between windows, seconds.
    #[arg(long, default_value_t = 0.5)]
    pub hop_s: f64,
    /// Welch segment length, samples.
    #[arg(long, default_value_t = 128)]
    pub nperseg: usize,
    /// Welch segment overlap, samples.
    #[arg(long, default_value_t = 64)]
    pub noverlap: usize,
    /// Taper (scipy window name: hann, hamming, blackman, boxcar, bartlett, flattop, tukey).
    #[arg(long, default_value = "hann")]
    pub window: String,
    /// constant | linear | none
    #[arg(long, default_value = "constant")]
    pub detrend: String,
    #[arg(long, default_value_t = 1.0)]
    pub band_lo_hz: f64,
    #[arg(long, default_value_t = 100.0)]
    pub band_hi_hz: f64,
    /// trapezoid | rectangle
    #[arg(long, default_value = "trapezoid")]
    pub integration: String,
    /// The constant added to the speed (the paper's +10).
    #[arg(long, default_value_t = 10.0)]
    pub cost_offset: f64,
    /// Side of the footprint square around base_link, metres.
    #[arg(long, default_value_t = 0.6)]
    pub footprint_m: f64,
    /// Ground plane height in the vehicle frame, metres (default: the manifest's [ground] z_m, else 0).
    #[arg(long)]
    pub ground_z_m: Option<f64>,
    /// IR patches from every IR frame (default: only from frames with an RGB partner, the
    /// frames `pairs` writes and the fusion model trains on).
    #[arg(long)]
    pub all_ir_frames: bool,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Label options from the arguments.
pub fn options(a: &Args, manifest_ground_z: f64) -> anyhow::Result<LabelOptions> {
    Ok(LabelOptions {
        window_s: a.window_s,
        hop_s: a.hop_s,
        nperseg: a.nperseg,
        noverlap: a.noverlap,
        window: Window::parse(&a.window)?,
        detrend: match a.detrend.as_str() {
            "constant" => Detrend::Constant,
            "linear" => Detrend::Linear,
            "none" => Detrend::None,
            other => anyhow::bail!("--detrend: constant, linear or none, found `{other}`"),
        },
        band_lo_hz: a.band_lo_hz,
        band_hi_hz: a.band_hi_hz,
        integration: match a.integration.as_str() {
            "trapezoid" => Integration::Trapezoid,
            "rectangle" => Integration::Rectangle,
            other => anyhow::bail!("--integration: trapezoid or rectangle, found `{other}`"),
        },
        cost_offset: a.cost_offset,
        footprint_m: a.footprint_m,
        ground_z_m: a.ground_z_m.unwrap_or(manifest_ground_z),
        paired_ir: !a.all_ir_frames,
        ..LabelOptions::default()
    })
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let run = open(&a.manifest)?;
    let opts = options(&a, run.manifest.ground_z_m)?;
    let (rows, summary) = write_labels(
        &run,
        &a.output,
        &opts,
        &crate::progress::Single::new("labels"),
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", crate::text::label_summary(&summary, &rows));
    }
    Ok(exit::SUCCESS)
}
