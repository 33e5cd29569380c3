//! `irispath poses RUN --source S --at ROLE --format tum|kitti -o F`: base_link poses at every
//! stamp of a role.

use super::run::open;
use crate::exit;
use anyhow::Context;
use irispath_converters::assemble::poses_at;
use irispath_converters::odometry::{write_kitti, write_tum, OdometrySource};
use irispath_ingest::role::SensorRole;
use std::path::PathBuf;

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum PoseFormat {
    Tum,
    Kitti,
}

#[derive(clap::Args)]
pub struct Args {
    /// The run manifest (run.toml).
    pub manifest: PathBuf,
    /// fastlio2 | liosam | wheel | gnss | the name of an [[odometry.files]] entry.
    #[arg(long)]
    pub source: String,
    /// The role whose stamps the poses are given at (ir, rgb, velodyne ...).
    #[arg(long, value_parser = parse_role)]
    pub at: SensorRole,
    #[arg(long, value_enum)]
    pub format: PoseFormat,
    /// Output file (KITTI also writes <output>.times.txt).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
}

fn parse_role(s: &str) -> Result<SensorRole, String> {
    SensorRole::parse(s)
        .ok_or_else(|| format!("one of {}", SensorRole::ALL.map(|r| r.name()).join(", ")))
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let run = open(&a.manifest)?;
    let poses = poses_at(&run, &OdometrySource::parse(&a.source), a.at)?;
    let total = poses.len();
    let missing = poses.iter().filter(|p| p.1.is_err()).count();
    if let Some((_, Err(e))) = poses.iter().find(|p| p.1.is_err()) {
        eprintln!("{missing} of {total} stamps have no pose (first: {e}); they are left out");
    }
    let (stamps, iso): (Vec<i64>, Vec<_>) = poses
        .into_iter()
        .filter_map(|(t, p)| p.ok().map(|p| (t, p)))
        .unzip();
    match a.format {
        PoseFormat::Tum => std::fs::write(&a.output, write_tum(&stamps, &iso))
            .with_context(|| a.output.display().to_string())?,
        PoseFormat::Kitti => {
            let (p, t) = write_kitti(&stamps, &iso, stamps.first().copied().unwrap_or(0));
            std::fs::write(&a.output, p).with_context(|| a.output.display().to_string())?;
            let times = a.output.with_extension("times.txt");
            std::fs::write(&times, t).with_context(|| times.display().to_string())?;
        }
    }
    println!(
        "wrote {} poses of {} at {} stamps to {}",
        stamps.len(),
        a.source,
        a.at.name(),
        a.output.display()
    );
    Ok(if missing == 0 {
        exit::SUCCESS
    } else {
        exit::DATA_LOST
    })
}
