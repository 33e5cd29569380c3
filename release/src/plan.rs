//! Shards of a release: its runs assigned to N shards balanced by the bytes of their
//! recordings (largest first, each to the lightest shard so far, ties to the lower index), so
//! that the same release and N always give the same plan. Reads only the run manifests and the
//! sizes of the recordings, never their contents.

use crate::error::ReleaseError;
use crate::manifest::ReleaseManifest;
use crate::resolve::{relative_name, resolve_runs, ReleaseRun};
use irispath_converters::run::RunManifest;
use irispath_converters::Problem;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The most shards a plan may have (an array job larger than this is a typo).
pub const MAX_SHARDS: usize = 100_000;

/// One run as the plan sees it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedRun {
    /// Position in the release (0-based; numbers the KITTI drive and sequence).
    pub index: usize,
    pub id: String,
    /// The run.toml relative to release.toml.
    pub run_toml: String,
    /// Bytes of its recordings.
    pub bytes: u64,
}

/// The runs of one shard, in release order.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 0-based (`--shard K/N`, Slurm's `SLURM_ARRAY_TASK_ID`).
    pub index: usize,
    pub bytes: u64,
    pub runs: Vec<PlannedRun>,
}

/// Every run of the release, assigned.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Plan {
    pub shards: Vec<Shard>,
}

/// A release manifest with its runs resolved and planned.
pub struct PlannedRelease {
    pub manifest: ReleaseManifest,
    /// Every run, in release order.
    pub runs: Vec<ReleaseRun>,
    /// The same runs with their ids and sizes.
    pub planned: Vec<PlannedRun>,
    pub plan: Plan,
}

/// Assigns `runs` to `n` shards (n >= 1): largest first to the lightest shard.
pub fn assign(runs: &[PlannedRun], n: usize) -> Plan {
    let mut shards: Vec<Shard> = (0..n)
        .map(|index| Shard {
            index,
            bytes: 0,
            runs: Vec::new(),
        })
        .collect();
    let mut order: Vec<&PlannedRun> = runs.iter().collect();
    order.sort_by(|a, b| b.bytes.cmp(&a.bytes).then(a.index.cmp(&b.index)));
    for r in order {
        let lightest = shards
            .iter_mut()
            .min_by(|a, b| a.bytes.cmp(&b.bytes).then(a.index.cmp(&b.index)));
        if let Some(s) = lightest {
            s.bytes = s.bytes.saturating_add(r.bytes);
            s.runs.push(r.clone());
        }
    }
    for s in &mut shards {
        s.runs.sort_by_key(|r| r.index);
    }
    Plan { shards }
}

fn size_of(path: &Path) -> Result<u64, ReleaseError> {
    let meta = std::fs::metadata(path).map_err(ReleaseError::io(path))?;
    if !meta.is_dir() {
        return Ok(meta.len());
    }
    let mut total = 0u64;
    for e in std::fs::read_dir(path).map_err(ReleaseError::io(path))? {
        let e = e.map_err(ReleaseError::io(path))?;
        total = total.saturating_add(size_of(&e.path())?);
    }
    Ok(total)
}

fn refused(path: &Path, mut problems: Vec<Problem>) -> ReleaseError {
    problems.sort();
    ReleaseError::Refused {
        path: path.to_path_buf(),
        problems,
    }
}

/// Loads `manifest` and plans its runs into `n` shards; every manifest problem of every run at
/// once, keyed like a full build's.
pub fn plan(manifest: &Path, n: usize) -> Result<PlannedRelease, ReleaseError> {
    let m = ReleaseManifest::load(manifest).map_err(|p| refused(manifest, p))?;
    if n == 0 || n > MAX_SHARDS {
        return Err(refused(
            manifest,
            vec![Problem::new(
                "--shards",
                format!("a number of shards from 1 to {MAX_SHARDS}, found {n}"),
            )],
        ));
    }
    let runs = resolve_runs(&m).map_err(|p| refused(&m.path, p))?;
    let base = m.base();
    let mut problems = Vec::new();
    let mut planned = Vec::new();
    for r in &runs {
        let name = relative_name(&base, &r.manifest);
        match RunManifest::load(&r.manifest) {
            Err(p) => problems.extend(
                p.into_iter()
                    .map(|p| Problem::new(format!("{} ({name}) {}", r.key, p.key), p.message)),
            ),
            Ok(rm) => {
                let mut bytes = 0u64;
                for rec in &rm.recordings {
                    bytes = bytes.saturating_add(size_of(rec)?);
                }
                if let Some(other) = planned.iter().find(|p: &&PlannedRun| p.id == rm.id) {
                    problems.push(Problem::new(
                        r.key.as_str(),
                        format!(
                            "run ids unique in the release, `{}` ({name}) is also the id of {} ({})",
                            rm.id, other.run_toml, runs[other.index].key
                        ),
                    ));
                }
                planned.push(PlannedRun {
                    index: r.index,
                    id: rm.id,
                    run_toml: name,
                    bytes,
                });
            }
        }
    }
    if !problems.is_empty() {
        return Err(refused(&m.path, problems));
    }
    let plan = assign(&planned, n);
    Ok(PlannedRelease {
        manifest: m,
        runs,
        planned,
        plan,
    })
}

/// Parses `K/N` (0 <= K < N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("a shard as K/N (for example 0/4), found `{s}`"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("a shard index K in K/N, found `{k}`"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("a shard count N in K/N, found `{n}`"))?;
    if n == 0 || n > MAX_SHARDS {
        return Err(format!("a shard count from 1 to {MAX_SHARDS}, found {n}"));
    }
    if k >= n {
        return Err(format!(
            "a shard index from 0 to {} in K/{n}, found {k}",
            n - 1
        ));
    }
    Ok((k, n))
}

/// The run.toml paths of a shard (what `release build --shard` opens).
pub fn shard_runs(p: &PlannedRelease, k: usize) -> Vec<ReleaseRun> {
    p.plan.shards[k]
        .runs
        .iter()
        .map(|r| p.runs[r.index].clone())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(index: usize, bytes: u64) -> PlannedRun {
        PlannedRun {
            index,
            id: format!("r{index}"),
            run_toml: format!("runs/r{index}.toml"),
            bytes,
        }
    }

    #[test]
    fn largest_first_to_the_lightest_shard() {
        let runs = [run(0, 10), run(1, 70), run(2, 30), run(3, 30), run(4, 20)];
        let p = assign(&runs, 2);
        let ids = |s: &Shard| s.runs.iter().map(|r| r.index).collect::<Vec<_>>();
        // 70 -> s0; 30 (run 2) -> s1; 30 (run 3) -> s1 (30 < 70); 20 -> s1 (60 < 70);
        // 10 -> s0 (70 < 80).
        assert_eq!(ids(&p.shards[0]), [0, 1]);
        assert_eq!(ids(&p.shards[1]), [2, 3, 4]);
        assert_eq!((p.shards[0].bytes, p.shards[1].bytes), (80, 80));
    }

    #[test]
    fn more_shards_than_runs_gives_empty_shards() {
        let p = assign(&[run(0, 5), run(1, 5)], 4);
        assert_eq!(p.shards.len(), 4);
        assert_eq!(p.shards[0].runs.len(), 1);
        assert_eq!(p.shards[1].runs.len(), 1);
        assert!(p.shards[2].runs.is_empty() && p.shards[3].runs.is_empty());
    }

    #[test]
    fn every_run_lands_once_whatever_the_sizes() {
        let runs: Vec<PlannedRun> = (0..23).map(|i| run(i, (i as u64 * 7919) % 101)).collect();
        for n in 1..9 {
            let p = assign(&runs, n);
            let mut seen: Vec<usize> = p
                .shards
                .iter()
                .flat_map(|s| s.runs.iter().map(|r| r.index))
                .collect();
            seen.sort();
            assert_eq!(seen, (0..23).collect::<Vec<_>>());
            assert_eq!(p, assign(&runs, n), "deterministic");
        }
    }

    #[test]
    fn shards_parse_as_k_of_n() {
        assert_eq!(parse_shard("2/3"), Ok((2, 3)));
        assert!(parse_shard("3/3").unwrap_err().contains("from 0 to 2"));
        assert!(parse_shard("0/0").unwrap_err().contains("from 1"));
        assert!(parse_shard("x").unwrap_err().contains("K/N"));
    }
}
