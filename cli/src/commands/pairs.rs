//! `irispath pairs RUN -o OUT`: calibrated RGB-IR pairs and `OUT/pairs.parquet`.

use super::run::open;
use crate::exit;
use irispath_converters::pairs::{
    write_pairs, PairsOptions, WarpModel, HIGH_PERCENTILE, LOW_PERCENTILE,
};
use std::path::PathBuf;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Warp {
    /// The ground-plane homography (exact for points on the ground).
    Ground,
    /// A plane at --depth-m in front of the IR camera.
    Depth,
    /// Per-pixel depth from the VLP-32C.
    Lidar,
}

#[derive(clap::Args)]
pub struct Args {
    /// The run manifest (run.toml).
    pub manifest: PathBuf,
    /// Output folder (ir/, ir8/, rgb/, pairs.parquet).
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value = "ground")]
    pub warp: Warp,
    /// Depth of the plane for --warp depth, metres.
    #[arg(long, default_value_t = 5.0)]
    pub depth_m: f64,
    /// Ground height in the vehicle frame for --warp ground (default: the manifest's [ground] z_m).
    #[arg(long)]
    pub ground_z_m: Option<f64>,
    /// Largest hole (pixels) filled in the LiDAR depth image.
    #[arg(long, default_value_t = 4)]
    pub max_hole_px: u32,
    /// Percentiles the 8-bit IR rendering clips to.
    #[arg(long, default_value_t = LOW_PERCENTILE)]
    pub ir8_low: f64,
    #[arg(long, default_value_t = HIGH_PERCENTILE)]
    pub ir8_high: f64,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let run = open(&a.manifest)?;
    let warp = match a.warp {
        Warp::Ground => WarpModel::Ground {
            z_m: a.ground_z_m.unwrap_or(run.manifest.ground_z_m),
        },
        Warp::Depth => WarpModel::Depth { depth_m: a.depth_m },
        Warp::Lidar => WarpModel::Lidar {
            max_hole_px: a.max_hole_px,
        },
    };
    let opts = PairsOptions {
        out: a.out.clone(),
        warp,
        ir8_low_percentile: a.ir8_low,
        ir8_high_percentile: a.ir8_high,
    };
    let (_, summary) = write_pairs(&run, &opts, &crate::progress::Single::new("pairs"))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} pairs ({}), {} IR frames without a partner, {:.1}% of IR pixels with an RGB source",
            summary.table.display(),
            summary.pairs,
            warp.name(),
            summary.left_out,
            summary.mean_coverage * 100.0
        );
    }
    Ok(exit::SUCCESS)
}
