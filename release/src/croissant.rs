//! `croissant.json`: the dataset card in Croissant 1.1 (MLCommons): the required dataset fields,
//! a FileObject with its SHA-256 for each file it describes directly (release.json, every Parquet
//! table, every run.json, the costmaps' model files), FileSets for the image and grid folders,
//! and RecordSets for the labels, pairs and costmaps tables (a field per Parquet column, typed
//! and described from schemas/) and the run metadata.

use crate::bagit::Hashed;
use crate::manifest::{Layout, ReleaseManifest};
use serde_json::{json, Map, Value};

/// The labels table's columns (schemas/labels.schema.json).
const LABELS_SCHEMA: &str = include_str!("../../schemas/labels.schema.json");
/// The pairs table's columns (schemas/pairs.schema.json).
const PAIRS_SCHEMA: &str = include_str!("../../schemas/pairs.schema.json");
/// The costmaps table's columns (schemas/costmaps.schema.json).
const COSTMAPS_SCHEMA: &str = include_str!("../../schemas/costmaps.schema.json");
/// The run metadata (schemas/run-metadata.schema.json).
const METADATA_SCHEMA: &str = include_str!("../../schemas/run-metadata.schema.json");

/// The Croissant version written.
pub const CONFORMS_TO: &str = "http://mlcommons.org/croissant/1.1";

fn context() -> Value {
    json!({
        "@language": "en",
        "@vocab": "https://schema.org/",
        "arrayShape": "cr:arrayShape",
        "citeAs": "cr:citeAs",
        "column": "cr:column",
        "conformsTo": "dct:conformsTo",
        "containedIn": "cr:containedIn",
        "cr": "http://mlcommons.org/croissant/",
        "rai": "http://mlcommons.org/croissant/RAI/",
        "data": {"@id": "cr:data", "@type": "@json"},
        "dataType": {"@id": "cr:dataType", "@type": "@vocab"},
        "dct": "http://purl.org/dc/terms/",
        "equivalentProperty": "cr:equivalentProperty",
        "examples": {"@id": "cr:examples", "@type": "@json"},
        "extract": "cr:extract",
        "field": "cr:field",
        "fileProperty": "cr:fileProperty",
        "fileObject": "cr:fileObject",
        "fileSet": "cr:fileSet",
        "format": "cr:format",
        "includes": "cr:includes",
        "isArray": "cr:isArray",
        "isLiveDataset": "cr:isLiveDataset",
        "jsonPath": "cr:jsonPath",
        "key": "cr:key",
        "md5": "cr:md5",
        "parentField": "cr:parentField",
        "path": "cr:path",
        "recordSet": "cr:recordSet",
        "references": "cr:references",
        "regex": "cr:regex",
        "repeated": "cr:repeated",
        "replace": "cr:replace",
        "samplingRate": "cr:samplingRate",
        "sc": "https://schema.org/",
        "separator": "cr:separator",
        "source": "cr:source",
        "subField": "cr:subField",
        "transform": "cr:transform"
    })
}

/// A table column: name, Croissant dataType, whether it is an array, description.
type Column = (String, &'static str, bool, Option<String>);

/// (column, dataType, isArray, description) of every column a JSON Schema of a table lists, in
/// its `required` order (the Parquet column order).
fn columns(schema_text: &str) -> Vec<Column> {
    let Ok(schema) = serde_json::from_str::<Value>(schema_text) else {
        return Vec::new();
    };
    let names: Vec<String> = schema["required"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    names
        .into_iter()
        .map(|n| {
            let p = &schema["properties"][&n];
            let types: Vec<&str> = match &p["type"] {
                Value::String(s) => vec![s.as_str()],
                Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
                _ => Vec::new(),
            };
            let array = types.contains(&"array");
            let item = if array {
                p["items"]["type"].as_str().unwrap_or("string")
            } else {
                types
                    .iter()
                    .copied()
                    .find(|t| *t != "null")
                    .unwrap_or("string")
            };
            let data_type = match item {
                "integer" => "sc:Integer",
                "number" => "sc:Float",
                "boolean" => "sc:Boolean",
                _ => "sc:Text",
            };
            let description = p["description"].as_str().map(String::from);
            (n, data_type, array, description)
        })
        .collect()
}

/// A field of a RecordSet (`source` None: the RecordSet's inline data).
fn field(record_set: &str, column: &Column, source: Option<&Value>) -> Value {
    let (name, data_type, array, description) = column;
    let mut f = Map::new();
    f.insert("@type".into(), json!("cr:Field"));
    f.insert("@id".into(), json!(format!("{record_set}/{name}")));
    f.insert("name".into(), json!(name));
    if let Some(d) = description {
        f.insert("description".into(), json!(d));
    }
    f.insert("dataType".into(), json!(data_type));
    if *array {
        f.insert("isArray".into(), json!(true));
        f.insert("arrayShape".into(), json!("-1"));
    }
    if let Some(source) = source {
        let mut s = source.clone();
        s["extract"] = json!({ "column": name });
        f.insert("source".into(), s);
    }
    Value::Object(f)
}

/// The fields of a table's RecordSet, each extracted from its column of `source`.
fn fields(record_set: &str, source: Value, cols: &[Column]) -> Vec<Value> {
    cols.iter()
        .map(|c| field(record_set, c, Some(&source)))
        .collect()
}

fn license_url(spdx: &str) -> String {
    if spdx
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+'))
    {
        format!("https://spdx.org/licenses/{spdx}.html")
    } else {
        spdx.to_string()
    }
}

fn file_object(id: &str, format: &str, sha256: &str) -> Value {
    json!({
        "@type": "cr:FileObject",
        "@id": id,
        "name": id,
        "contentUrl": id,
        "encodingFormat": format,
        "sha256": sha256,
    })
}

/// The FileSets of each layout: (layout, @id, description, encodingFormat, includes).
type FileSetRow = (
    Layout,
    &'static str,
    &'static str,
    &'static str,
    &'static [&'static str],
);

const FILE_SETS: [FileSetRow; 16] = [
    (
        Layout::KittiRaw,
        "kitti-raw-image_00",
        "KITTI raw image_00: IR, 16-bit PNG, raw counts",
        "image/png",
        &["data/kitti-raw/*/*/image_00/data/*.png"],
    ),
    (
        Layout::KittiRaw,
        "kitti-raw-image_02",
        "KITTI raw image_02: RGB, 8-bit PNG",
        "image/png",
        &["data/kitti-raw/*/*/image_02/data/*.png"],
    ),
    (
        Layout::KittiOdometry,
        "kitti-odometry-image_0",
        "KITTI odometry image_0: IR, 16-bit PNG",
        "image/png",
        &["data/kitti-odometry/sequences/*/image_0/*.png"],
    ),
    (
        Layout::KittiOdometry,
        "kitti-odometry-image_2",
        "KITTI odometry image_2: RGB, 8-bit PNG",
        "image/png",
        &["data/kitti-odometry/sequences/*/image_2/*.png"],
    ),
    (
        Layout::Nuscenes,
        "nuscenes-cam_front",
        "nuScenes CAM_FRONT (RGB, JPEG), key frames and sweeps",
        "image/jpeg",
        &[
            "data/nuscenes/samples/CAM_FRONT/*.jpg",
            "data/nuscenes/sweeps/CAM_FRONT/*.jpg",
        ],
    ),
    (
        Layout::Nuscenes,
        "nuscenes-cam_front_thermal",
        "nuScenes CAM_FRONT_THERMAL (IR, 16-bit PNG), key frames and sweeps",
        "image/png",
        &[
            "data/nuscenes/samples/CAM_FRONT_THERMAL/*.png",
            "data/nuscenes/sweeps/CAM_FRONT_THERMAL/*.png",
        ],
    ),
    (
        Layout::Pairs,
        "pairs-tables",
        "The pairs tables, one Hive partition per run",
        "application/x-parquet",
        &["data/pairs/*/part-0.parquet"],
    ),
    (
        Layout::Pairs,
        "pairs-ir",
        "Pairs: the IR image as recorded (16-bit PNG)",
        "image/png",
        &["data/pairs/*/ir/*.png"],
    ),
    (
        Layout::Pairs,
        "pairs-ir8",
        "Pairs: the 8-bit IR rendering (PNG)",
        "image/png",
        &["data/pairs/*/ir8/*.png"],
    ),
    (
        Layout::Pairs,
        "pairs-rgb",
        "Pairs: RGB warped into the IR camera (RGBA PNG)",
        "image/png",
        &["data/pairs/*/rgb/*.png"],
    ),
    (
        Layout::Labels,
        "labels-tables",
        "The labels tables, one Hive partition per run",
        "application/x-parquet",
        &["data/labels/*/part-0.parquet"],
    ),
    (
        Layout::Labels,
        "labels-images",
        "The camera frames the labels' patches are in (PNG)",
        "image/png",
        &["data/labels/*/images/*/*.png"],
    ),
    (
        Layout::Costmaps,
        "costmaps-tables",
        "The costmaps' index tables, one Hive partition per run",
        "application/x-parquet",
        &["data/costmaps/run_id=*/part-0.parquet"],
    ),
    (
        Layout::Costmaps,
        "costmaps-grids",
        "Costmaps: the cost of every patch of a pair, float32 rows x cols (NumPy .npy)",
        "application/x-npy",
        &["data/costmaps/run_id=*/*.npy"],
    ),
    (
        Layout::Costmaps,
        "costmaps-bev",
        "Costmaps: the bird's-eye grid ahead of the vehicle, float32 100 x 100 (NumPy .npy)",
        "application/x-npy",
        &["data/costmaps/run_id=*/bev/*.npy"],
    ),
    (
        Layout::Costmaps,
        "costmaps-images",
        "Costmaps as 16-bit PNG (<stamp>.png) and as viridis over the 8-bit IR (<stamp>_overlay.png)",
        "image/png",
        &["data/costmaps/run_id=*/*.png"],
    ),
];

/// The encoding of a file of the costmaps' model folder, by its name.
fn model_file_format(name: &str) -> &'static str {
    if name.ends_with(".json") {
        "application/json"
    } else if name.ends_with(".png") {
        "image/png"
    } else {
        "application/octet-stream"
    }
}

fn file_set(id: &str, description: &str, format: &str, includes: &[&str]) -> Value {
    json!({
        "@type": "cr:FileSet",
        "@id": id,
        "name": id,
        "description": description,
        "encodingFormat": format,
        "includes": includes,
    })
}

/// The Croissant document of a bag: `payload` its hashed files, `release_json_sha256` the hash
/// of its release.json, `layouts` the layouts in it, `runs` the metadata of its runs
/// (`run_id` and the fields of run-metadata.schema.json).
pub fn croissant(
    m: &ReleaseManifest,
    bag: &str,
    layouts: &[Layout],
    payload: &[Hashed],
    release_json_sha256: &str,
    runs: &[Value],
) -> Value {
    let mut distribution = vec![file_object(
        "release.json",
        "application/json",
        release_json_sha256,
    )];
    for h in payload {
        let n = &h.name;
        let format = if n.ends_with(".parquet") {
            "application/x-parquet"
        } else if n.starts_with("data/runs/") && n.ends_with("/run.json") {
            "application/json"
        } else if let Some(file) = n.strip_prefix("data/costmaps/model/") {
            model_file_format(file)
        } else {
            continue;
        };
        distribution.push(file_object(n, format, &h.digests.sha256));
    }
    let has = |l: Layout| layouts.contains(&l);
    // A FileSet that matches no file of the bag (the labels' images of a run whose windows no
    // camera saw) is left out: Croissant readers and `validate release` refuse an empty one.
    let separator = glob::MatchOptions {
        require_literal_separator: true,
        ..glob::MatchOptions::new()
    };
    let matches_some = |includes: &[&str]| {
        includes.iter().any(|pattern| {
            glob::Pattern::new(pattern)
                .is_ok_and(|p| payload.iter().any(|h| p.matches_with(&h.name, separator)))
        })
    };
    let mut file_sets: Vec<&str> = Vec::new();
    for (layout, id, description, format, includes) in FILE_SETS {
        if has(layout) && matches_some(includes) {
            distribution.push(file_set(id, description, format, includes));
            file_sets.push(id);
        }
    }
    let tables = [
        (Layout::Labels, "labels", "labels-tables", LABELS_SCHEMA, "One row per (label window, camera): the IMU-based traversability cost of the terrain under the robot and the image patch where a camera saw it (columns in schemas/labels.schema.json)."),
        (Layout::Pairs, "pairs", "pairs-tables", PAIRS_SCHEMA, "One row per RGB-IR pair (columns in schemas/pairs.schema.json)."),
        (Layout::Costmaps, "costmaps", "costmaps-tables", COSTMAPS_SCHEMA, "One row per costmap: the baseline cost of every patch of an RGB-IR pair by the model in data/costmaps/model/ (columns in schemas/costmaps.schema.json)."),
    ];
    let mut record_sets: Vec<Value> = tables
        .into_iter()
        .filter(|t| has(t.0) && file_sets.contains(&t.2))
        .map(|(_, id, file_set, schema, description)| {
            json!({
                "@type": "cr:RecordSet",
                "@id": id,
                "name": id,
                "description": description,
                "field": fields(id, json!({"fileSet": {"@id": file_set}}), &columns(schema)),
            })
        })
        .collect();
    let mut meta_cols: Vec<Column> = vec![(
        "run_id".to_string(),
        "sc:Text",
        false,
        Some("The run identifier.".to_string()),
    )];
    meta_cols.extend(columns(METADATA_SCHEMA));
    let run_fields: Vec<Value> = meta_cols.iter().map(|c| field("runs", c, None)).collect();
    let run_rows: Vec<Value> = runs
        .iter()
        .map(|r| {
            let mut row = Map::new();
            for (name, _, _, _) in &meta_cols {
                row.insert(
                    format!("runs/{name}"),
                    r.get(name).cloned().unwrap_or(Value::Null),
                );
            }
            Value::Object(row)
        })
        .collect();
    record_sets.push(json!({
        "@type": "cr:RecordSet",
        "@id": "runs",
        "name": "runs",
        "description": "One record per run: its metadata (the full metadata, calibration, sync and odometry reports are in data/runs/<run_id>/run.json).",
        "key": {"@id": "runs/run_id"},
        "field": run_fields,
        "data": run_rows,
    }));
    let creators: Vec<Value> = m
        .creators
        .iter()
        .map(|c| {
            let mut p = Map::new();
            p.insert("@type".into(), json!("sc:Person"));
            p.insert("name".into(), json!(c.name));
            if let Some(a) = &c.affiliation {
                p.insert(
                    "affiliation".into(),
                    json!({"@type": "sc:Organization", "name": a}),
                );
            }
            if let Some(e) = &c.email {
                p.insert("email".into(), json!(e));
            }
            if let Some(u) = &c.url {
                p.insert("url".into(), json!(u));
            }
            Value::Object(p)
        })
        .collect();
    let mut doc = Map::new();
    doc.insert("@context".into(), context());
    doc.insert("@type".into(), json!("sc:Dataset"));
    doc.insert("conformsTo".into(), json!(CONFORMS_TO));
    doc.insert("name".into(), json!(bag));
    doc.insert("description".into(), json!(m.description));
    doc.insert("license".into(), json!(license_url(&m.license)));
    doc.insert("url".into(), json!(m.url));
    doc.insert("version".into(), json!(m.version));
    doc.insert("datePublished".into(), json!(m.date_published.to_string()));
    doc.insert("creator".into(), json!(creators));
    if let Some(c) = &m.citation {
        doc.insert("citeAs".into(), json!(c));
    }
    if !m.keywords.is_empty() {
        doc.insert("keywords".into(), json!(m.keywords));
    }
    doc.insert("distribution".into(), json!(distribution));
    doc.insert("recordSet".into(), json!(record_sets));
    Value::Object(doc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_follow_the_table_schemas() {
        let c = columns(LABELS_SCHEMA);
        assert_eq!(c.len(), 19);
        assert_eq!(c[0].0, "run_id");
        assert_eq!(c[1].1, "sc:Integer");
        assert_eq!(c[4].1, "sc:Float");
        assert_eq!(columns(COSTMAPS_SCHEMA).len(), 20);
        let p = columns(PAIRS_SCHEMA);
        let warp = p.iter().find(|c| c.0 == "warp").expect("warp");
        assert!(warp.2, "warp is an array column");
        assert_eq!(
            license_url("CC-BY-4.0"),
            "https://spdx.org/licenses/CC-BY-4.0.html"
        );
    }
}
