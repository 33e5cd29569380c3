//! `irispath convert RUN --to kitti-raw|kitti-odometry|nuscenes [--to ...] -o OUT`.

use super::run::open;
use crate::exit;
use indicatif::{MultiProgress, ProgressBar};
use irispath_converters::convert::{convert, ConvertOptions, Progress, Target};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The run manifest (run.toml).
    pub manifest: PathBuf,
    /// kitti-raw | kitti-odometry | nuscenes (repeat for several, one pass over the recordings).
    #[arg(long = "to", required = true, value_parser = parse_target)]
    pub targets: Vec<Target>,
    /// Output root: each target goes to OUT/<target>/.
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    /// KITTI raw drive number.
    #[arg(long, default_value_t = 1)]
    pub drive: u32,
    /// KITTI odometry sequence number.
    #[arg(long, default_value_t = 0)]
    pub sequence: u32,
    /// nuScenes version folder.
    #[arg(long, default_value = "v1.0-trainval")]
    pub nuscenes_version: String,
    /// Split nuScenes scenes every this many seconds (default: one scene per run).
    #[arg(long)]
    pub scene_seconds: Option<f64>,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_target(s: &str) -> Result<Target, String> {
    Target::parse(s).ok_or_else(|| "kitti-raw, kitti-odometry or nuscenes".into())
}

struct Bars {
    bars: BTreeMap<Target, ProgressBar>,
}

impl Progress for Bars {
    fn planned(&self, target: Target, total: u64) {
        if let Some(b) = self.bars.get(&target) {
            b.set_length(total);
        }
    }
    fn advance(&self, target: Target, n: u64) {
        if let Some(b) = self.bars.get(&target) {
            b.inc(n);
        }
    }
    fn finished(&self, target: Target) {
        if let Some(b) = self.bars.get(&target) {
            b.finish_and_clear();
        }
    }
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let run = open(&a.manifest)?;
    let multi = MultiProgress::new();
    let bars = Bars {
        bars: a
            .targets
            .iter()
            .map(|t| (*t, multi.add(crate::progress::bar(t.name(), 0))))
            .collect(),
    };
    let mut opts = ConvertOptions::new(a.out.clone(), a.targets.clone());
    opts.drive = a.drive;
    opts.sequence = a.sequence;
    opts.nuscenes_version = a.nuscenes_version.clone();
    opts.scene_seconds = a.scene_seconds;
    let summary = convert(&run, &opts, &bars)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", crate::text::convert_summary(&summary));
    }
    Ok(exit::SUCCESS)
}
