//! The payload of the release: every file the staged runs wrote, placed under `data/`, and how
//! it is cut into parts. KITTI raw and odometry keep their folders (drives and sequences are
//! already numbered by release order); pairs and labels become Hive partitions
//! (`pairs/run_id=<id>/part-0.parquet`, images beside); nuScenes files keep their names (they
//! carry the run id or a content token) and the tables of every run in a part are merged;
//! costmaps are Hive partitions too (`costmaps/run_id=<id>/part-0.parquet`, the grids and
//! images beside) with the model in `costmaps/model/`; `runs/<id>/run.json` holds each run's
//! metadata and reports.

use crate::costmaps::{COSTMAPS_DIR, MODEL_COPY_DIR, MODEL_FOLDER};
use crate::error::ReleaseError;
use crate::manifest::{Layout, ReleaseManifest, Split};
use crate::stage::{StagedRun, CONVERT_DIR, LABELS_DIR, PAIRS_DIR};
use irispath_converters::Problem;
use rayon::prelude::*;
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The costmaps' index as `costmap` names it (the partition's `part-0.parquet` in the payload).
const COSTMAPS_TABLE: &str = irispath_model::costmap::table::TABLE_FILE;

/// Where an entry's bytes come from.
#[derive(Clone, Debug)]
pub enum Source {
    /// A file a stage wrote.
    File(PathBuf),
    /// Bytes made by the release (run.json).
    Bytes(Arc<Vec<u8>>),
    /// A nuScenes table of one run: merged with the same table of the part's other runs.
    NuscenesTable(PathBuf),
}

/// One payload file of one run.
#[derive(Clone, Debug)]
pub struct Entry {
    /// Path under `data/`, `/`-separated.
    pub rel: String,
    pub source: Source,
    /// The run (release position).
    pub run: usize,
    /// The layout; None for `runs/` (run metadata, in every part).
    pub layout: Option<Layout>,
}

fn rel_files(root: &Path) -> Result<Vec<(String, PathBuf)>, ReleaseError> {
    fn walk(
        dir: &Path,
        prefix: &str,
        out: &mut Vec<(String, PathBuf)>,
    ) -> Result<(), ReleaseError> {
        let entries = std::fs::read_dir(dir).map_err(ReleaseError::io(dir))?;
        for e in entries {
            let e = e.map_err(ReleaseError::io(dir))?;
            let name = e
                .file_name()
                .into_string()
                .map_err(|n| ReleaseError::Data {
                    path: dir.join(&n),
                    message: "a UTF-8 file name".into(),
                })?;
            let rel = if prefix.is_empty() {
                name
            } else {
                format!("{prefix}/{name}")
            };
            let p = e.path();
            if e.file_type().map_err(ReleaseError::io(&p))?.is_dir() {
                walk(&p, &rel, out)?;
            } else {
                out.push((rel, p));
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    if root.is_dir() {
        walk(root, "", &mut out)?;
    }
    out.sort();
    Ok(out)
}

/// Every payload entry of every staged run.
pub fn collect(runs: &[StagedRun], m: &ReleaseManifest) -> Result<Vec<Entry>, ReleaseError> {
    let mut out = Vec::new();
    for s in runs {
        let k = s.run.index;
        let mut push = |rel: String, source: Source, layout: Option<Layout>| {
            out.push(Entry {
                rel,
                source,
                run: k,
                layout,
            })
        };
        for layout in [Layout::KittiRaw, Layout::KittiOdometry, Layout::Nuscenes] {
            if !m.includes(layout) {
                continue;
            }
            for (rel, p) in rel_files(&s.dir.join(CONVERT_DIR).join(layout.name()))? {
                // The tables of the version folder (`v1.0-trainval/sample.json`).
                let table = layout == Layout::Nuscenes
                    && rel.matches('/').count() == 1
                    && rel.starts_with("v1.0-")
                    && rel.ends_with(".json");
                let source = if table {
                    Source::NuscenesTable(p)
                } else {
                    Source::File(p)
                };
                push(format!("{}/{rel}", layout.name()), source, Some(layout));
            }
        }
        for (layout, dir, table) in [
            (Layout::Pairs, PAIRS_DIR, "pairs.parquet"),
            (Layout::Labels, LABELS_DIR, "part-0.parquet"),
        ] {
            if !m.includes(layout) {
                continue;
            }
            for (rel, p) in rel_files(&s.dir.join(dir))? {
                let rel = if rel == table {
                    "part-0.parquet".to_string()
                } else {
                    rel
                };
                push(
                    format!("{}/run_id={}/{rel}", layout.name(), s.id),
                    Source::File(p),
                    Some(layout),
                );
            }
        }
        if m.includes(Layout::Costmaps) {
            for (rel, p) in rel_files(&s.dir.join(COSTMAPS_DIR))? {
                let rel = if rel == COSTMAPS_TABLE {
                    "part-0.parquet".to_string()
                } else {
                    rel
                };
                push(
                    format!("costmaps/run_id={}/{rel}", s.id),
                    Source::File(p),
                    Some(Layout::Costmaps),
                );
            }
            // Every run stages the same model: one folder of the payload (copies checked equal).
            for (rel, p) in rel_files(&s.dir.join(MODEL_COPY_DIR))? {
                push(
                    format!("costmaps/{MODEL_FOLDER}/{rel}"),
                    Source::File(p),
                    Some(Layout::Costmaps),
                );
            }
        }
        push(
            format!("runs/{}/run.json", s.id),
            Source::Bytes(Arc::new(s.run_json.clone())),
            None,
        );
    }
    Ok(out)
}

fn read(p: &Path) -> Result<Vec<u8>, ReleaseError> {
    std::fs::read(p).map_err(ReleaseError::io(p))
}

/// Files two runs both write (the KITTI raw calibration of a date folder) must be equal: the
/// problems naming both runs where they are not.
pub fn shared_file_conflicts(
    entries: &[Entry],
    runs: &[StagedRun],
) -> Result<Vec<Problem>, ReleaseError> {
    let mut by_rel: BTreeMap<&str, Vec<&Entry>> = BTreeMap::new();
    for e in entries {
        if !matches!(e.source, Source::NuscenesTable(_)) {
            by_rel.entry(e.rel.as_str()).or_default().push(e);
        }
    }
    let id = |k: usize| {
        runs.iter()
            .find(|r| r.run.index == k)
            .map(|r| r.id.as_str())
            .unwrap_or("?")
    };
    let mut problems = Vec::new();
    for (rel, group) in by_rel.into_iter().filter(|(_, g)| g.len() > 1) {
        let first = bytes_of(group[0])?;
        for e in &group[1..] {
            if bytes_of(e)? != first {
                let what = if rel.starts_with("kitti-raw/") {
                    "runs of one date share one KITTI calibration"
                } else if rel.starts_with("costmaps/model/") {
                    "the costmaps of every run are of one model"
                } else {
                    "one file per path"
                };
                problems.push(Problem::new(
                    format!("data/{rel}"),
                    format!(
                        "{what}: runs `{}` and `{}` differ",
                        id(group[0].run),
                        id(e.run)
                    ),
                ));
            }
        }
    }
    Ok(problems)
}

fn bytes_of(e: &Entry) -> Result<Vec<u8>, ReleaseError> {
    match &e.source {
        Source::File(p) | Source::NuscenesTable(p) => read(p),
        Source::Bytes(b) => Ok(b.to_vec()),
    }
}

/// One bag of the release.
#[derive(Clone, Debug)]
pub struct Part {
    /// The bag (and archive) name.
    pub name: String,
    /// The run id or layout of a split part.
    pub label: Option<String>,
    /// 1-based position and count (Bag-Count "K of N").
    pub index: usize,
    pub count: usize,
    /// The runs in it (release positions).
    pub runs: Vec<usize>,
    /// The layouts in it.
    pub layouts: Vec<Layout>,
    /// Its entries (indices into the release's entries).
    pub entries: Vec<usize>,
}

/// The parts of the release, in order.
pub fn parts(m: &ReleaseManifest, runs: &[StagedRun], entries: &[Entry]) -> Vec<Part> {
    let bag = m.bag_name();
    let all_runs: Vec<usize> = runs.iter().map(|r| r.run.index).collect();
    let select = |f: &dyn Fn(&Entry) -> bool| -> Vec<usize> {
        entries
            .iter()
            .enumerate()
            .filter(|(_, e)| f(e))
            .map(|(i, _)| i)
            .collect()
    };
    let mut out: Vec<Part> = match m.split {
        Split::None => vec![Part {
            name: bag,
            label: None,
            index: 1,
            count: 1,
            runs: all_runs,
            layouts: m.layouts.clone(),
            entries: select(&|_| true),
        }],
        Split::Run => runs
            .iter()
            .map(|r| Part {
                name: format!("{bag}-{}", r.id),
                label: Some(r.id.clone()),
                index: 0,
                count: 0,
                runs: vec![r.run.index],
                layouts: m.layouts.clone(),
                entries: select(&|e| e.run == r.run.index),
            })
            .collect(),
        Split::Layout => m
            .layouts
            .iter()
            .map(|l| Part {
                name: format!("{bag}-{}", l.name()),
                label: Some(l.name().to_string()),
                index: 0,
                count: 0,
                runs: all_runs.clone(),
                layouts: vec![*l],
                entries: select(&|e| e.layout.is_none() || e.layout == Some(*l)),
            })
            .collect(),
    };
    let n = out.len();
    for (i, p) in out.iter_mut().enumerate() {
        p.index = i + 1;
        p.count = n;
    }
    out
}

/// Merges nuScenes tables (JSON arrays of records): records in part order, a token seen again
/// must be the same record (the sensors every run shares) and is kept once.
pub fn merge_tables(paths: &[&Path]) -> Result<Vec<u8>, ReleaseError> {
    let mut merged: Vec<Value> = Vec::new();
    let mut seen: HashMap<String, usize> = HashMap::new();
    for p in paths {
        let text = read(p)?;
        let records: Vec<Value> =
            serde_json::from_slice(&text).map_err(|e| ReleaseError::Data {
                path: p.to_path_buf(),
                message: format!("a nuScenes table (a JSON array of records): {e}"),
            })?;
        for r in records {
            let token = r
                .get("token")
                .and_then(Value::as_str)
                .ok_or_else(|| ReleaseError::Data {
                    path: p.to_path_buf(),
                    message: "every record with a string `token`".into(),
                })?
                .to_string();
            match seen.get(&token) {
                Some(&i) if merged[i] == r => {}
                Some(_) => {
                    return Err(ReleaseError::Data {
                        path: p.to_path_buf(),
                        message: format!("token {token} names two different records"),
                    })
                }
                None => {
                    seen.insert(token, merged.len());
                    merged.push(r);
                }
            }
        }
    }
    serde_json::to_vec_pretty(&merged).map_err(|e| ReleaseError::Data {
        path: paths.first().map(|p| p.to_path_buf()).unwrap_or_default(),
        message: e.to_string(),
    })
}

/// A payload file of a bag: its path in the bag (`data/...`) and on disk.
#[derive(Clone, Debug)]
pub struct PayloadFile {
    pub name: String,
    pub path: PathBuf,
}

/// How staged files reach the bag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// Moved (copied when another part needs them too): the staging folder is the build's own.
    Move,
    /// Hard-linked (copied across file systems): the staged files are the parts of a sharded
    /// build, which a failed merge must leave intact for the next one.
    Keep,
}

/// Writes the part's payload under `bag_dir/data/`: staged files are placed as `placement`
/// says, made bytes written, nuScenes tables merged. Returns the payload files, sorted by name
/// bytes.
pub fn materialize(
    part: &Part,
    entries: &[Entry],
    uses: &HashMap<PathBuf, usize>,
    bag_dir: &Path,
    placement: Placement,
) -> Result<Vec<PayloadFile>, ReleaseError> {
    let mut by_rel: BTreeMap<&str, Vec<&Entry>> = BTreeMap::new();
    for &i in &part.entries {
        by_rel
            .entry(entries[i].rel.as_str())
            .or_default()
            .push(&entries[i]);
    }
    let jobs: Vec<(&str, Vec<&Entry>)> = by_rel.into_iter().collect();
    jobs.par_iter()
        .map(|(rel, group)| {
            let dest = bag_dir.join("data").join(rel);
            if let Some(parent) = dest.parent() {
                std::fs::create_dir_all(parent).map_err(ReleaseError::io(parent))?;
            }
            match &group[0].source {
                Source::NuscenesTable(_) => {
                    let paths: Vec<&Path> = group
                        .iter()
                        .filter_map(|e| match &e.source {
                            Source::NuscenesTable(p) => Some(p.as_path()),
                            _ => None,
                        })
                        .collect();
                    let bytes = merge_tables(&paths)?;
                    std::fs::write(&dest, bytes).map_err(ReleaseError::io(&dest))?;
                }
                Source::Bytes(b) => {
                    std::fs::write(&dest, b.as_slice()).map_err(ReleaseError::io(&dest))?
                }
                Source::File(p) => {
                    if placement == Placement::Keep {
                        if std::fs::hard_link(p, &dest).is_err() {
                            std::fs::copy(p, &dest).map_err(ReleaseError::io(p))?;
                        }
                    } else if uses.get(p).copied().unwrap_or(0) <= 1 {
                        std::fs::rename(p, &dest).map_err(ReleaseError::io(p))?;
                    } else {
                        std::fs::copy(p, &dest).map_err(ReleaseError::io(p))?;
                    }
                }
            }
            Ok(PayloadFile {
                name: format!("data/{rel}"),
                path: dest,
            })
        })
        .collect()
}

/// How many parts use each staged file (a file used once is moved, else copied).
pub fn file_uses(parts: &[Part], entries: &[Entry]) -> HashMap<PathBuf, usize> {
    let mut uses: HashMap<PathBuf, usize> = HashMap::new();
    for p in parts {
        let mut firsts: BTreeMap<&str, &Entry> = BTreeMap::new();
        for &i in &p.entries {
            firsts.entry(entries[i].rel.as_str()).or_insert(&entries[i]);
        }
        for e in firsts.values() {
            if let Source::File(f) = &e.source {
                *uses.entry(f.clone()).or_default() += 1;
            }
        }
    }
    uses
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_merge_by_token_in_order() {
        let d = tempfile::tempdir().expect("tmp");
        let a = d.path().join("a.json");
        let b = d.path().join("b.json");
        std::fs::write(
            &a,
            r#"[{"token": "s1", "channel": "CAM_FRONT"}, {"token": "x", "v": 1}]"#,
        )
        .expect("w");
        std::fs::write(
            &b,
            r#"[{"token": "s1", "channel": "CAM_FRONT"}, {"token": "y", "v": 2}]"#,
        )
        .expect("w");
        let merged: Vec<Value> =
            serde_json::from_slice(&merge_tables(&[&a, &b]).expect("merge")).expect("json");
        let tokens: Vec<&str> = merged
            .iter()
            .map(|r| r["token"].as_str().unwrap_or(""))
            .collect();
        assert_eq!(tokens, ["s1", "x", "y"]);
        std::fs::write(&b, r#"[{"token": "x", "v": 3}]"#).expect("w");
        let e = merge_tables(&[&a, &b]).expect_err("conflict");
        assert!(e.to_string().contains("token x"), "{e}");
    }
}
