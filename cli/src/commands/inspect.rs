//! `irispath inspect`.

use super::ReadArgs;
use crate::exit;
use crate::text;
use irispath_ingest::inspect::inspect;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub read: ReadArgs,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Read every record, check every CRC and decompression, decode every message.
    #[arg(long)]
    pub verify: bool,
}

pub fn run(args: Args) -> anyhow::Result<u8> {
    let rec = args.read.open()?;
    let report = inspect(&rec, args.verify)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", text::inspect_report(&report));
    }
    Ok(if report.problems() > 0 {
        exit::VERIFY_FAILED
    } else if !report.lost.is_empty() {
        exit::DATA_LOST
    } else {
        exit::SUCCESS
    })
}
