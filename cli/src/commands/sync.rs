//! `irispath sync RUN`: per partner the offsets (p50, p99, max), frames kept and dropped, and
//! gaps in each stream.

use super::run::open;
use crate::exit;
use crate::text;
use irispath_converters::assemble::synchronise_run;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The run manifest (run.toml).
    pub manifest: PathBuf,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let run = open(&a.manifest)?;
    let synced = synchronise_run(&run)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&synced.report)?);
    } else {
        print!("{}", text::sync_report(&synced.report));
    }
    Ok(exit::SUCCESS)
}
