//! `irispath demo`: synthesises a run and pushes it through every stage that exists (for now:
//! ingest with full verification, in every recording format).

use crate::commands::synth::{parse_size, synthesise};
use crate::exit;
use crate::text;
use anyhow::Context;
use irispath_ingest::inspect::inspect;
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::{OpenOptions, Recording};
use std::path::PathBuf;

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

pub fn run(a: Args) -> anyhow::Result<u8> {
    if a.out.exists() {
        std::fs::remove_dir_all(&a.out).with_context(|| format!("clearing {}", a.out.display()))?;
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut failed = false;
    for format in OutputFormat::ALL {
        let name = match format {
            OutputFormat::Ros1 | OutputFormat::Ros1Bz2 | OutputFormat::Ros1Lz4 => {
                format!("run-{}.bag", format.name())
            }
            OutputFormat::Mcap => "run.mcap".to_string(),
            _ => format!("run-{}", format.name()),
        };
        let path = a.out.join(name);
        let night = format == OutputFormat::Ros2Mcap;
        let written = synthesise(&path, format, a.seconds, night, a.rgb_size, false, None)?;
        let rec = Recording::open(&[written.recording.clone()], &OpenOptions::default())?;
        let report = inspect(&rec, true)?;
        println!(
            "== {} ({}{})",
            written.recording.display(),
            format.name(),
            if night { ", night" } else { "" }
        );
        if format == OutputFormat::Ros1 {
            print!("{}", text::inspect_report(&report));
        } else {
            println!(
                "{} messages on {} topics, {} decode errors",
                report.message_count,
                report.topics.len(),
                report.decode_errors()
            );
        }
        if report.problems() > 0 || report.message_count as usize != written.messages {
            failed = true;
            eprintln!("verification failed for {}", written.recording.display());
        }
    }
    Ok(if failed {
        exit::VERIFY_FAILED
    } else {
        exit::SUCCESS
    })
}
