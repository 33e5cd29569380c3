//! `irispath release build RELEASE.toml -o DIST`: the runs of a release built into one BagIt
//! bag (or one per part) with a Croissant card and deterministic archives; `release plan`,
//! `release build --shard K/N` and `release merge` build the same release as shards.

use crate::exit;
use irispath_release::{
    build, build_shard, merge, plan, BuildOptions, BuildProgress, ReleaseError,
};
use std::path::PathBuf;

#[derive(clap::Subcommand)]
pub enum Action {
    /// Build every run of RELEASE.toml and merge them into a BagIt bag with a Croissant card, pax archives and SHA256SUMS (or, with --shard K/N, one shard's runs into a part for `release merge`).
    Build(BuildArgs),
    /// Assign the runs of RELEASE.toml to N shards, balanced by the bytes of their recordings.
    Plan(PlanArgs),
    /// Merge the parts of every shard into the release `release build` writes, byte for byte.
    Merge(MergeArgs),
}

#[derive(clap::Args)]
pub struct PlanArgs {
    /// The release manifest (release.toml).
    pub manifest: PathBuf,
    /// Number of shards.
    #[arg(long)]
    pub shards: usize,
    /// `{"shards": [{"index", "bytes", "runs": [{"id", "run_toml", "bytes"}]}]}` instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The parts (folders written by `release build --shard K/N`), every shard once.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Output folder, as for `release build`.
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(clap::Args)]
pub struct BuildArgs {
    /// The release manifest (release.toml).
    pub manifest: PathBuf,
    /// Output folder: DIST/<name>-<version>/, its archive and DIST/SHA256SUMS (with --shard: the part).
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    /// Build only shard K of N (0-based, as `release plan --shards N` assigns) into the part OUT.
    #[arg(long, value_name = "K/N", value_parser = plan::parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// The costmaps layout's model folder (`irispath train`'s output), instead of `[costmaps]
    /// model` or a model trained on the release's own pairs and labels; a sharded build needs one.
    #[arg(long, value_name = "MODEL")]
    pub model: Option<PathBuf>,
    /// One JSON summary instead of text.
    #[arg(long)]
    pub json: bool,
}

/// One bar for the whole build: files written, hashed and archived.
struct Bar(indicatif::ProgressBar);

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

/// Runs `work` under one progress bar for the whole build.
fn with_bar<T>(work: impl FnOnce(&Bar) -> Result<T, ReleaseError>) -> Result<T, ReleaseError> {
    let bar = crate::progress::bar("release", 0);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix:>10} [{bar:40}] {pos}/{len} files {elapsed} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    let result = work(&Bar(bar.clone()));
    bar.finish_and_clear();
    result
}

/// The outcome of a release command: `done` prints a success; a refused build, plan or merge
/// prints its problems on stdout and exits 4 (like `run check`); other errors are errors.
fn finish<T>(
    result: Result<T, ReleaseError>,
    json: bool,
    done: impl FnOnce(T) -> anyhow::Result<()>,
) -> anyhow::Result<u8> {
    let e = match result {
        Ok(v) => return done(v).map(|()| exit::SUCCESS),
        Err(e) => e,
    };
    let (what, problems) = match &e {
        ReleaseError::Refused { path, problems } => (path.display().to_string(), problems),
        ReleaseError::Parts { problems } => ("the parts".to_string(), problems),
        _ => return Err(e.into()),
    };
    if json {
        let doc = match &e {
            ReleaseError::Refused { path, .. } => {
                serde_json::json!({"manifest": path, "refused": true, "problems": problems})
            }
            _ => serde_json::json!({"refused": true, "problems": problems}),
        };
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("{what}: refused, {} problem(s)", problems.len());
        for p in problems {
            println!("  {p}");
        }
    }
    Ok(exit::VERIFY_FAILED)
}

pub fn run(action: Action) -> anyhow::Result<u8> {
    match action {
        Action::Build(a) => {
            let opts = BuildOptions {
                model: a.model.clone(),
                ..BuildOptions::new(&a.manifest, &a.out)
            };
            match a.shard {
                Some((k, n)) => {
                    finish(with_bar(|bar| build_shard(&opts, k, n, bar)), a.json, |s| {
                        print_shard(&s, a.json)
                    })
                }
                None => finish(with_bar(|bar| build(&opts, bar)), a.json, |s| {
                    print_summary(&s, a.json)
                }),
            }
        }
        Action::Plan(a) => finish(plan::plan(&a.manifest, a.shards), a.json, |p| {
            print_plan(&p.plan, a.json)
        }),
        Action::Merge(a) => finish(with_bar(|bar| merge(&a.parts, &a.out, bar)), a.json, |s| {
            print_summary(&s, a.json)
        }),
    }
}

fn print_plan(plan: &plan::Plan, json: bool) -> anyhow::Result<()> {
    if json {
        let shards: Vec<serde_json::Value> = plan
            .shards
            .iter()
            .map(|s| {
                serde_json::json!({
                    "index": s.index,
                    "bytes": s.bytes,
                    "runs": s.runs.iter().map(|r| serde_json::json!({"id": r.id, "run_toml": r.run_toml, "bytes": r.bytes})).collect::<Vec<_>>(),
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "shards": shards }))?
        );
    } else {
        let n = plan.shards.len();
        for s in &plan.shards {
            println!(
                "shard {}/{n}: {} run(s), {} bytes",
                s.index,
                s.runs.len(),
                s.bytes
            );
            for r in &s.runs {
                println!("  {} {} ({} bytes)", r.id, r.run_toml, r.bytes);
            }
        }
    }
    Ok(())
}

fn print_shard(summary: &irispath_release::ShardSummary, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(summary)?);
    } else {
        let ids: Vec<&str> = summary.runs.iter().map(|(_, id)| id.as_str()).collect();
        println!(
            "{}: shard {}/{}, {} run(s){}{}, {} recording bytes",
            summary.part.display(),
            summary.shard,
            summary.shards,
            ids.len(),
            if ids.is_empty() { "" } else { ": " },
            ids.join(", "),
            summary.recording_bytes
        );
    }
    Ok(())
}

fn print_summary(summary: &irispath_release::BuildSummary, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(summary)?);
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
    Ok(())
}
