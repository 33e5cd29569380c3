//! The one pass over the recordings: the wanted messages are collected in batches (bounded
//! bytes), each batch decoded, encoded and written in parallel.

use super::plan::{FileKind, Output, Plan};
use super::{ConvertError, Progress, Target};
use crate::encode::{
    cloud_points, decode_compressed, decode_image, jpeg, kitti_bin, nuscenes_pcd_bin, png,
    CloudSource,
};
use crate::output::write_atomic;
use crate::run::Run;
use crate::sync::role_messages;
use irispath_ingest::codec::decode;
use irispath_ingest::codec::Encoding;
use irispath_ingest::container::Payload;
use irispath_ingest::msgdef::Schema;
use irispath_ingest::views::{
    CompressedImageView, ImageView, LivoxCustomView, MessageView, PointCloud2View,
};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

/// A batch is processed once it holds this many payload bytes.
const BATCH_BYTES: usize = 128 << 20;

struct Job<'p> {
    schema: Arc<Schema>,
    encoding: Encoding,
    data: Payload,
    outputs: &'p [Output],
    what: String,
}

/// The bytes of one file of kind `kind` from a decoded message of type `short`.
fn encode_file(
    short: &str,
    kind: FileKind,
    schema: &Schema,
    value: &irispath_ingest::codec::Value<'_>,
) -> Result<Vec<u8>, String> {
    let s = |e: &dyn std::fmt::Display| e.to_string();
    match (short, kind) {
        ("Image", FileKind::Png | FileKind::Jpeg) => {
            let img = decode_image(&ImageView::from_value(schema, value).map_err(|e| s(&e))?)
                .map_err(|e| s(&e))?;
            if kind == FileKind::Png {
                png(&img)
            } else {
                jpeg(&img)
            }
            .map_err(|e| s(&e))
        }
        ("CompressedImage", FileKind::Png | FileKind::Jpeg) => {
            let v = CompressedImageView::from_value(schema, value).map_err(|e| s(&e))?;
            // A JPEG message is written as it is; anything else is decoded and re-encoded.
            if kind == FileKind::Jpeg && v.data.starts_with(&[0xff, 0xd8]) {
                return Ok(v.data.to_vec());
            }
            let img = decode_compressed(&v).map_err(|e| s(&e))?;
            if kind == FileKind::Png {
                png(&img)
            } else {
                jpeg(&img)
            }
            .map_err(|e| s(&e))
        }
        ("PointCloud2", FileKind::KittiBin | FileKind::PcdBin) => {
            let v = PointCloud2View::from_value(schema, value).map_err(|e| s(&e))?;
            let pts = cloud_points(CloudSource::PointCloud2(&v)).map_err(|e| s(&e))?;
            Ok(if kind == FileKind::PcdBin {
                nuscenes_pcd_bin(&pts)
            } else {
                kitti_bin(&pts)
            })
        }
        ("CustomMsg", FileKind::KittiBin | FileKind::PcdBin) => {
            let v = LivoxCustomView::from_value(schema, value).map_err(|e| s(&e))?;
            let pts = cloud_points(CloudSource::Livox(&v)).map_err(|e| s(&e))?;
            Ok(if kind == FileKind::PcdBin {
                nuscenes_pcd_bin(&pts)
            } else {
                kitti_bin(&pts)
            })
        }
        (other, kind) => Err(format!("a {other} message cannot be written as {kind:?}")),
    }
}

/// The bytes of one message for each file (by index) it is wanted in.
type Encoded = Vec<(usize, Arc<Vec<u8>>)>;

/// Encodes one message into every file it is wanted in (each kind once).
fn encode_job(job: &Job<'_>) -> Result<Encoded, ConvertError> {
    let bad = |e: String| ConvertError::Data(format!("{}: {e}", job.what));
    let value = decode(&job.schema, &job.data, job.encoding).map_err(|e| bad(e.to_string()))?;
    let short = job.schema.root_name().short().to_string();
    let mut cache: HashMap<FileKind, Arc<Vec<u8>>> = HashMap::new();
    let mut out = Vec::with_capacity(job.outputs.len());
    for (i, o) in job.outputs.iter().enumerate() {
        let bytes = match cache.get(&o.kind) {
            Some(b) => b.clone(),
            None => {
                let b = Arc::new(encode_file(&short, o.kind, &job.schema, &value).map_err(bad)?);
                cache.insert(o.kind, b.clone());
                b
            }
        };
        out.push((i, bytes));
    }
    Ok(out)
}

fn flush(
    batch: &mut Vec<Job<'_>>,
    progress: &dyn Progress,
    written: &mut BTreeMap<Target, u64>,
) -> Result<(), ConvertError> {
    let results: Vec<Result<BTreeMap<Target, u64>, ConvertError>> = batch
        .par_iter()
        .map(|job| {
            let files = encode_job(job)?;
            let mut n = BTreeMap::new();
            for (i, bytes) in files {
                let o = &job.outputs[i];
                write_atomic(&o.path, &bytes)?;
                *n.entry(o.target).or_insert(0) += 1;
                progress.advance(o.target, 1);
            }
            Ok(n)
        })
        .collect();
    for r in results {
        for (t, n) in r? {
            *written.entry(t).or_insert(0) += n;
        }
    }
    batch.clear();
    Ok(())
}

/// Streams the wanted messages and writes their files; returns the files written per target.
pub(crate) fn run(
    run: &Run,
    plan: &Plan,
    progress: &dyn Progress,
) -> Result<BTreeMap<Target, u64>, ConvertError> {
    let mut batch: Vec<Job<'_>> = Vec::new();
    let mut bytes = 0usize;
    let mut written = BTreeMap::new();
    for item in role_messages(run, &plan.roles())? {
        let (role, ordinal, m) = item?;
        let Some(outputs) = plan.wants.get(&(role, ordinal)) else {
            continue;
        };
        let schema = ConvertError::schema_of(&m)?;
        bytes += m.data.len();
        batch.push(Job {
            schema,
            encoding: m.connection.info.encoding,
            data: m.data,
            outputs,
            what: format!("{} at {}", m.connection.info.topic, m.place),
        });
        if bytes >= BATCH_BYTES {
            flush(&mut batch, progress, &mut written)?;
            bytes = 0;
        }
    }
    flush(&mut batch, progress, &mut written)?;
    Ok(written)
}
