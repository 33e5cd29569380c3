//! `irispath release build RELEASE.toml -o DIST`: the runs of a release built into one BagIt
//! bag (or one per part) with a Croissant card and deterministic archives.

use crate::exit;
use indicatif::ProgressBar;
use irispath_release::{build, BuildOptions, BuildProgress, ReleaseError};
use std::path::PathBuf;

#[derive(clap::Subcommand)]
pub enum Action {
    /// Build every run of RELEASE.toml and merge them into a BagIt bag with a Croissant card, pax archives and SHA256SUMS.
    Build(BuildArgs),
}

#[derive(clap::Args)]
pub struct BuildArgs {
    /// The release manifest (release.toml).
    pub manifest: PathBuf,
    /// Output folder: DIST/<name>-<version>/, its archive and DIST/SHA256SUMS.
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// One bar for the whole build: files written, hashed and archived.
struct Bar(ProgressBar);

impl BuildProgress for Bar {
    fn step(&self, what: &str) {
        self.0.set_message(what.to_string());
    }
    fn planned(&self, n: u64) {
        self.0.inc_length(n);
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
}

pub fn run(action: Action) -> anyhow::Result<u8> {
    let Action::Build(a) = action;
    let bar = crate::progress::bar("release", 0);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix:>10} [{bar:40}] {pos}/{len} files {elapsed} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    let opts = BuildOptions {
        manifest: a.manifest.clone(),
        out: a.out.clone(),
    };
    let result = build(&opts, &Bar(bar.clone()));
    bar.finish_and_clear();
    let summary = match result {
        Ok(s) => s,
        Err(ReleaseError::Refused { path, problems }) => {
            if a.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(
                        &serde_json::json!({"manifest": path, "refused": true, "problems": problems})
                    )?
                );
            } else {
                println!("{}: refused, {} problem(s)", path.display(), problems.len());
                for p in &problems {
                    println!("  {p}");
                }
            }
            return Ok(exit::VERIFY_FAILED);
        }
        Err(e) => return Err(e.into()),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        for p in &summary.parts {
            println!(
                "{}: {} payload files, {} bytes; {} ({} bytes)",
                p.bag.display(),
                p.files,
                p.bytes,
                p.archive.display(),
                p.archive_bytes
            );
        }
        println!("{}", summary.sha256sums.display());
    }
    Ok(exit::SUCCESS)
}
