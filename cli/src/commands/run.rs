//! `irispath run check RUN` and `irispath run report RUN`.

use crate::exit;
use crate::text;
use irispath_converters::assemble::{odometry_report, synchronise_run};
use irispath_converters::run::{check, load_calibration};
use irispath_converters::Run;
use irispath_ingest::OpenOptions;
use std::path::PathBuf;

#[derive(clap::Subcommand)]
pub enum Action {
    /// Validate the manifest, the metadata and that every role the run needs has data; report every problem at once.
    Check(Target),
    /// The sync summary and the odometry sources compared with the primary one.
    Report(Target),
}

#[derive(clap::Args)]
pub struct Target {
    /// The run manifest (run.toml).
    pub manifest: PathBuf,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn open(manifest: &std::path::Path) -> anyhow::Result<Run> {
    Ok(Run::open(manifest, &OpenOptions::default())?)
}

pub fn run(action: Action) -> anyhow::Result<u8> {
    match action {
        Action::Check(t) => {
            let run = match Run::open(&t.manifest, &OpenOptions::default()) {
                Ok(r) => r,
                Err(irispath_converters::RunError::Manifest { path, problems }) => {
                    if t.json {
                        println!(
                            "{}",
                            serde_json::to_string_pretty(
                                &serde_json::json!({"manifest": path, "problems": problems})
                            )?
                        );
                    } else {
                        println!("{path}: {} problem(s)", problems.len());
                        for p in &problems {
                            println!("  {p}");
                        }
                    }
                    return Ok(exit::VERIFY_FAILED);
                }
                Err(e) => return Err(e.into()),
            };
            let problems = check(&run);
            if t.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(
                        &serde_json::json!({"manifest": t.manifest, "roles": run.roles, "notes": run.notes, "problems": problems})
                    )?
                );
            } else {
                print!("{}", text::roles(&run));
                if problems.is_empty() {
                    println!("{}: ok", t.manifest.display());
                } else {
                    println!("{}: {} problem(s)", t.manifest.display(), problems.len());
                    for p in &problems {
                        println!("  {p}");
                    }
                }
            }
            Ok(if problems.is_empty() {
                exit::SUCCESS
            } else {
                exit::VERIFY_FAILED
            })
        }
        Action::Report(t) => {
            let run = open(&t.manifest)?;
            let cal = load_calibration(&run)?;
            let synced = synchronise_run(&run)?;
            let (odometry, _, _) = odometry_report(&run, &cal, &synced)?;
            if t.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(
                        &serde_json::json!({"run": run.id(), "sync": synced.report, "odometry": odometry})
                    )?
                );
            } else {
                print!("{}", text::sync_report(&synced.report));
                print!("{}", text::odometry_report(&odometry));
            }
            Ok(exit::SUCCESS)
        }
    }
}
