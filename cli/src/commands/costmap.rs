//! `irispath costmap DATA -o OUT --model MODEL`: the trained model's cost on the image-space
//! grid of every pair, its PNGs, the bird's-eye grid and `OUT/costmaps.parquet`; for a
//! release (its bag or `data/`), the same per run in `OUT/run_id=<id>/`.

use crate::exit;
use indicatif::ProgressBar;
use irispath_model::checkpoint::load;
use irispath_model::costmap::{
    write_costmaps, write_release_costmaps, CostmapOptions, CostmapProgress, CostmapSummary,
};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A data folder holding pairs/ (irispath pairs), a pairs folder, or a release's bag or
    /// data/ (its pairs partitions, each run's costmaps in OUT/run_id=<id>/).
    pub data: PathBuf,
    /// Output folder.
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    /// The model folder (irispath train).
    #[arg(long)]
    pub model: PathBuf,
    /// Side of the patches, IR pixels (default: the model's, 64 unless trained otherwise).
    #[arg(long)]
    pub patch_px: Option<usize>,
    /// Step between patches, IR pixels.
    #[arg(long, default_value_t = 32)]
    pub stride: usize,
    /// One speed (m/s) for every pair instead of each pair's.
    #[arg(long)]
    pub speed: Option<f64>,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

struct Bar(ProgressBar);

/// The summaries of a release's runs.
fn report_runs(runs: &[(String, CostmapSummary)], json: bool) -> anyhow::Result<u8> {
    if json {
        let doc: serde_json::Map<String, serde_json::Value> = runs
            .iter()
            .map(|(id, s)| Ok((id.clone(), serde_json::to_value(s)?)))
            .collect::<serde_json::Result<_>>()?;
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        for (id, s) in runs {
            println!(
                "run {id}: {}: {} costmaps of {} pairs ({} without a speed), {} patches, {} without a cost",
                s.table.display(),
                s.costmaps,
                s.pairs,
                s.without_speed,
                s.patches,
                s.nan_patches
            );
        }
    }
    Ok(exit::SUCCESS)
}

impl CostmapProgress for Bar {
    fn start(&self, pairs: usize) {
        self.0.set_length(pairs as u64);
    }
    fn pair_done(&self) {
        self.0.inc(1);
    }
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let model = load(&a.model)?;
    let opts = CostmapOptions {
        patch_px: a.patch_px,
        stride: a.stride,
        speed_mps: a.speed,
    };
    let bar = Bar(crate::progress::bar("costmap", 0));
    let table = irispath_model::costmap::pairs_dir(&a.data).join("pairs.parquet");
    if !table.is_file() {
        // A release: one output folder per run's partition.
        let runs = write_release_costmaps(&a.data, &a.out, &model, &opts, &bar)?;
        bar.0.finish_and_clear();
        if !runs.is_empty() {
            return report_runs(&runs, a.json);
        }
    }
    let summary = write_costmaps(&a.data, &a.out, &model, &opts, &bar)?;
    bar.0.finish_and_clear();
    if summary.without_speed > 0 {
        tracing::warn!(
            pairs = summary.without_speed,
            "pairs without a speed in pairs.parquet left out (give --speed to keep them)"
        );
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} costmaps of {} pairs ({} without a speed), {} patches, {} without a cost",
            summary.table.display(),
            summary.costmaps,
            summary.pairs,
            summary.without_speed,
            summary.patches,
            summary.nan_patches
        );
    }
    Ok(exit::SUCCESS)
}
