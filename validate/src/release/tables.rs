//! What a release holds beside the layouts: the Hive-partitioned Parquet tables
//! (`data/labels/run_id=<id>/part-0.parquet`, `data/pairs/run_id=<id>/...`,
//! `data/costmaps/run_id=<id>/...` with the costmaps' own checks in [`super::costmaps`]) and each
//! run's `data/runs/<id>/run.json`, checked against `release.json`'s runs.
//!
//! Each table is summarised as it passes (its columns, rows and `run_id` values; a run.json's
//! `run_id`) and its bytes dropped, so memory holds one table at a time, not all of them.

use std::collections::{BTreeMap, BTreeSet};

use arrow_array::{Array, LargeStringArray, StringArray, StringViewArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ProjectionMask;
use serde_json::Value;

use super::bagit::Bag;
use super::costmaps::{self, CostmapColumns};
use super::report::{check, Problems};

/// The tag file listing the runs.
pub const RELEASE_JSON: &str = "release.json";
/// The run metadata folder.
const RUNS: &str = "data/runs/";
/// The Hive-partitioned table folders: (layout name, folder, the table file in each partition).
const PARTITIONED: [(&str, &str, &str); 3] = [
    ("labels", "data/labels/", "part-0.parquet"),
    ("pairs", "data/pairs/", "part-0.parquet"),
    ("costmaps", costmaps::FOLDER, "part-0.parquet"),
];
/// The partition column.
const RUN_ID: &str = "run_id";
/// The most distinct `run_id` values kept of one table (one is expected).
const MAX_RUN_IDS: usize = 16;

/// What is kept of a Parquet table.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ParquetSummary {
    /// Its top-level column names.
    pub columns: Vec<String>,
    /// Its rows.
    pub rows: u64,
    /// The distinct values of its `run_id` column (at most [`MAX_RUN_IDS`]); None without one,
    /// Err when they cannot be read.
    pub run_ids: Option<Result<BTreeSet<String>, String>>,
    /// A costmaps table's model hashes and file names (None for other tables, and where a
    /// column is missing).
    pub costmaps: Option<Result<CostmapColumns, String>>,
}

/// What is kept of a file that is summarised.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Summary {
    /// A Parquet file, or why it cannot be read.
    Parquet(Result<ParquetSummary, String>),
    /// A run.json: its `run_id` (None when it has none), or why it is not a JSON object.
    RunJson(Result<Option<String>, String>),
}

/// The summaries of a bag's tables, by path relative to the bag.
pub type Summaries = BTreeMap<String, Summary>;

/// Whether the file at `rel` (relative to the bag) is summarised: every Parquet file of the
/// payload, and run.json files.
pub fn summarised(rel: &str) -> bool {
    rel.starts_with("data/") && (rel.ends_with(".parquet") || rel.ends_with("/run.json"))
}

/// The summary of `bytes`, the file at `rel`.
pub fn summarise(rel: &str, bytes: &[u8]) -> Summary {
    if rel.ends_with(".parquet") {
        Summary::Parquet(parquet_summary(bytes).map(|mut summary| {
            if costmaps::is_table(rel) {
                summary.costmaps = costmaps::read_columns(bytes).transpose();
            }
            summary
        }))
    } else {
        Summary::RunJson(match serde_json::from_slice::<Value>(bytes) {
            Ok(Value::Object(doc)) => Ok(doc.get(RUN_ID).and_then(Value::as_str).map(String::from)),
            Ok(_) => Err("not a JSON object".into()),
            Err(e) => Err(format!("not JSON: {e}")),
        })
    }
}

fn parquet_summary(bytes: &[u8]) -> Result<ParquetSummary, String> {
    let builder = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::copy_from_slice(bytes))
        .map_err(|e| e.to_string())?;
    let schema = builder.parquet_schema();
    let columns: Vec<String> = schema
        .root_schema()
        .get_fields()
        .iter()
        .map(|f| f.name().to_string())
        .collect();
    let rows = u64::try_from(builder.metadata().file_metadata().num_rows()).unwrap_or(0);
    let Some(index) = columns.iter().position(|c| c == RUN_ID) else {
        return Ok(ParquetSummary {
            columns,
            rows,
            run_ids: None,
            costmaps: None,
        });
    };
    let mask = ProjectionMask::roots(schema, [index]);
    let run_ids = builder
        .with_projection(mask)
        .build()
        .map_err(|e| e.to_string())
        .and_then(|reader| {
            let mut values = BTreeSet::new();
            for batch in reader {
                let batch = batch.map_err(|e| e.to_string())?;
                let column = batch.column(0);
                let mut add = |v: Option<&str>| {
                    if values.len() < MAX_RUN_IDS {
                        values.insert(v.map_or_else(|| "null".to_string(), |v| format!("{v:?}")));
                    }
                };
                if let Some(a) = column.as_any().downcast_ref::<StringArray>() {
                    a.iter().for_each(&mut add);
                } else if let Some(a) = column.as_any().downcast_ref::<LargeStringArray>() {
                    a.iter().for_each(&mut add);
                } else if let Some(a) = column.as_any().downcast_ref::<StringViewArray>() {
                    a.iter().for_each(&mut add);
                } else {
                    return Err(format!(
                        "the run_id column is of type {}, expected a string",
                        column.data_type()
                    ));
                }
            }
            Ok(values)
        });
    Ok(ParquetSummary {
        columns,
        rows,
        run_ids: Some(run_ids),
        costmaps: None,
    })
}

/// The run ids release.json lists (`runs` as a list of `{"id": ..}` or an object keyed by id),
/// and the layouts it says the part holds; None where it says nothing.
struct ReleaseRuns {
    runs: Option<Vec<String>>,
    layouts: Option<Vec<String>>,
}

fn release_runs(bag: &Bag, p: &mut Problems) -> ReleaseRuns {
    let none = ReleaseRuns {
        runs: None,
        layouts: None,
    };
    let Some(bytes) = bag.tags.get(RELEASE_JSON) else {
        return none;
    };
    let doc: Value = match serde_json::from_slice(bytes) {
        Ok(doc) => doc,
        Err(e) => {
            p.add(check::TABLES, RELEASE_JSON, format!("not JSON: {e}"));
            return none;
        }
    };
    let runs = match doc.get("runs") {
        Some(Value::Array(items)) => {
            let mut ids = Vec::new();
            for (i, item) in items.iter().enumerate() {
                match item.get("id").and_then(Value::as_str) {
                    Some(id) => ids.push(id.to_string()),
                    None => p.add(
                        check::TABLES,
                        RELEASE_JSON,
                        format!("runs[{i}]: expected an object with a string \"id\", found {item}"),
                    ),
                }
            }
            Some(ids)
        }
        Some(Value::Object(map)) => Some(map.keys().cloned().collect()),
        Some(other) => {
            p.add(
                check::TABLES,
                RELEASE_JSON,
                format!("runs: expected a list of runs, found {other}"),
            );
            None
        }
        None => None,
    };
    let layouts = doc.get("layouts").and_then(Value::as_array).map(|l| {
        l.iter()
            .filter_map(Value::as_str)
            .map(String::from)
            .collect()
    });
    ReleaseRuns { runs, layouts }
}

/// Checks the partitioned tables and the run.json files of `bag` against release.json;
/// `summaries` are the tables' summaries (empty with `fast`, which checks the names only).
pub fn check_tables(bag: &Bag, summaries: &Summaries, fast: bool, p: &mut Problems) {
    let ReleaseRuns { runs, layouts } = release_runs(bag, p);
    let known: Option<BTreeSet<&str>> = runs
        .as_ref()
        .map(|r| r.iter().map(String::as_str).collect());
    for (layout, folder, table) in PARTITIONED {
        // The costmaps' model folder is the layout's, not a partition.
        let files: Vec<&String> = bag
            .files
            .keys()
            .filter(|f| f.starts_with(folder) && !f.starts_with(costmaps::MODEL))
            .collect();
        let held = match &layouts {
            Some(l) => l.iter().any(|l| l == layout),
            None => !files.is_empty(),
        };
        if held {
            for id in runs.iter().flatten() {
                let want = format!("{folder}{RUN_ID}={id}/{table}");
                if !bag.files.contains_key(&want) {
                    p.add(
                        check::TABLES,
                        &want,
                        format!("run {id:?} of release.json has no {layout} partition (expected this file)"),
                    );
                }
            }
        }
        for file in files {
            let rest = &file[folder.len()..];
            let (partition, inner) = rest.split_once('/').unwrap_or((rest, ""));
            let Some(value) = partition
                .strip_prefix(RUN_ID)
                .and_then(|v| v.strip_prefix('='))
                .filter(|v| !v.is_empty() && !inner.is_empty())
            else {
                p.add(
                    check::TABLES,
                    file,
                    format!("outside a Hive partition: expected {folder}{RUN_ID}=<id>/..."),
                );
                continue;
            };
            if known.as_ref().is_some_and(|k| !k.contains(value)) {
                p.add(
                    check::TABLES,
                    file,
                    format!("in the partition of run {value:?}, which release.json does not list"),
                );
            }
            if fast || !file.ends_with(".parquet") {
                continue;
            }
            match summaries.get(file.as_str()) {
                Some(Summary::Parquet(Ok(summary))) => match &summary.run_ids {
                    None => p.add(
                        check::TABLES,
                        file,
                        format!("no {RUN_ID} column (columns: {}); the partition column is kept as a column too", summary.columns.join(", ")),
                    ),
                    Some(Err(why)) => p.add(check::TABLES, file, format!("{RUN_ID} column unreadable: {why}")),
                    Some(Ok(values)) => {
                        let expected = format!("{value:?}");
                        if values.iter().any(|v| *v != expected) {
                            let found: Vec<&str> = values.iter().map(String::as_str).collect();
                            p.add(
                                check::TABLES,
                                file,
                                format!("{RUN_ID} column holds {}, expected {expected} (the partition's value) in every row", found.join(", ")),
                            );
                        }
                    }
                },
                Some(Summary::Parquet(Err(why))) => {
                    p.add(check::TABLES, file, format!("not a readable Parquet file: {why}"))
                }
                _ => p.add(check::TABLES, file, "could not be read (too large or unreadable)"),
            }
        }
    }
    let costmaps_held = layouts.as_ref().map(|l| l.iter().any(|l| l == "costmaps"));
    costmaps::check_costmaps(bag, summaries, costmaps_held, fast, p);
    let run_files: Vec<&String> = bag.files.keys().filter(|f| f.starts_with(RUNS)).collect();
    for id in runs.iter().flatten() {
        let want = format!("{RUNS}{id}/run.json");
        if !bag.files.contains_key(&want) {
            p.add(
                check::TABLES,
                &want,
                format!("run {id:?} of release.json has no run.json (expected this file)"),
            );
        }
    }
    for file in run_files {
        let rest = &file[RUNS.len()..];
        let Some(id) = rest
            .strip_suffix("/run.json")
            .filter(|id| !id.contains('/'))
        else {
            p.add(
                check::TABLES,
                file,
                format!("expected only {RUNS}<run id>/run.json files here"),
            );
            continue;
        };
        if known.as_ref().is_some_and(|k| !k.contains(id)) {
            p.add(
                check::TABLES,
                file,
                format!("run.json of run {id:?}, which release.json does not list"),
            );
        }
        if fast {
            continue;
        }
        match summaries.get(file.as_str()) {
            Some(Summary::RunJson(Ok(Some(found)))) if found == id => {}
            Some(Summary::RunJson(Ok(Some(found)))) => p.add(
                check::TABLES,
                file,
                format!("run_id {found:?}, expected {id:?} (its folder's name)"),
            ),
            Some(Summary::RunJson(Ok(None))) => p.add(
                check::TABLES,
                file,
                format!("no string run_id, expected {id:?} (its folder's name)"),
            ),
            Some(Summary::RunJson(Err(why))) => p.add(check::TABLES, file, why.clone()),
            _ => p.add(
                check::TABLES,
                file,
                "could not be read (too large or unreadable)",
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_json_summaries() {
        assert_eq!(
            summarise("data/runs/a/run.json", br#"{"run_id": "a"}"#),
            Summary::RunJson(Ok(Some("a".into())))
        );
        assert!(matches!(
            summarise("data/runs/a/run.json", b"[1]"),
            Summary::RunJson(Err(_))
        ));
        assert!(matches!(
            summarise("data/labels/run_id=a/part-0.parquet", b"PAR1 not really"),
            Summary::Parquet(Err(_))
        ));
        assert!(summarised("data/labels/run_id=a/part-0.parquet"));
        assert!(summarised("data/runs/a/run.json"));
        assert!(!summarised("release.json"));
        assert!(!summarised("data/nuscenes/v1.0-trainval/scene.json"));
    }
}
