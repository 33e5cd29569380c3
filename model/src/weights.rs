//! A safetensors file read in one pass: the header parsed and checked against the file's
//! length, then each tensor's bytes read in bounded chunks that are hashed (the file's SHA-256,
//! which the costmap table records) on one core while the other decodes them. Float32 tensors
//! are decoded straight into the storage of a candle variable, so the model's parameters take
//! them without another copy (reading the 90 MB of a fusion model into one buffer, parsing it
//! with candle and copying every tensor into a variable were three passes and 90 MB of page
//! faults each).

use crate::error::{ModelError, Result};
use crate::params::Source;
use candle_core::{DType, Device, Tensor, Var};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// The largest header accepted (the safetensors library's own limit).
pub const MAX_HEADER_BYTES: u64 = 100_000_000;
/// Bytes read, hashed and decoded at a time.
const CHUNK_BYTES: usize = 1 << 20;

/// One tensor's entry in the header.
struct Entry {
    name: String,
    dtype: DType,
    shape: Vec<usize>,
    start: u64,
    end: u64,
}

fn bad(path: &Path, what: String) -> ModelError {
    ModelError::Format {
        path: path.to_path_buf(),
        what,
    }
}

fn dtype_of(name: &str) -> Option<DType> {
    Some(match name {
        "F32" => DType::F32,
        "F64" => DType::F64,
        "F16" => DType::F16,
        "BF16" => DType::BF16,
        // A torchvision state holds `num_batches_tracked` as I64.
        "I64" => DType::I64,
        "I32" => DType::I32,
        "I16" => DType::I16,
        "U32" => DType::U32,
        "U8" => DType::U8,
        _ => return None,
    })
}

/// The dtypes [`dtype_of`] reads, for errors.
const DTYPES: &str = "F32, F64, F16, BF16, I64, I32, I16, U32 or U8";

/// The header's tensors, sorted by offset, checked to tile the data section of `data_len`
/// bytes exactly (as the format requires).
fn entries(path: &Path, header: &[u8], data_len: u64) -> Result<Vec<Entry>> {
    let doc: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(header)
        .map_err(|e| bad(path, format!("a safetensors header (a JSON object): {e}")))?;
    let mut out = Vec::with_capacity(doc.len());
    for (name, v) in doc {
        if name == "__metadata__" {
            continue;
        }
        let field = |key: &str| {
            v.get(key).ok_or_else(|| {
                bad(
                    path,
                    format!("tensor `{name}` in the safetensors header: a `{key}` field"),
                )
            })
        };
        let dtype_name = field("dtype")?.as_str().unwrap_or("");
        let dtype = dtype_of(dtype_name).ok_or_else(|| {
            bad(
                path,
                format!("tensor `{name}`: dtype {DTYPES}, found {dtype_name:?}"),
            )
        })?;
        let numbers = |key: &str| -> Result<Vec<u64>> {
            field(key)?
                .as_array()
                .and_then(|a| a.iter().map(|x| x.as_u64()).collect::<Option<Vec<_>>>())
                .ok_or_else(|| {
                    bad(
                        path,
                        format!("tensor `{name}`: `{key}` a list of non-negative integers"),
                    )
                })
        };
        let shape = numbers("shape")?;
        let offsets = numbers("data_offsets")?;
        let [start, end] = offsets[..] else {
            return Err(bad(
                path,
                format!("tensor `{name}`: two data_offsets, found {}", offsets.len()),
            ));
        };
        let bytes = shape
            .iter()
            .try_fold(dtype.size_in_bytes() as u64, |n, d| n.checked_mul(*d));
        if start > end || end > data_len || bytes != Some(end - start) {
            return Err(bad(
                path,
                format!(
                    "tensor `{name}`: data_offsets [{start}, {end}] holding {dtype_name} of shape \
                     {shape:?} inside {data_len} bytes of data"
                ),
            ));
        }
        let shape = shape.iter().map(|d| *d as usize).collect();
        out.push(Entry {
            name,
            dtype,
            shape,
            start,
            end,
        });
    }
    out.sort_by_key(|e| (e.start, e.end));
    let mut at = 0;
    for e in &out {
        if e.start != at {
            return Err(bad(
                path,
                format!(
                    "tensors that tile the data section: tensor `{}` starts at byte {} of the \
                     data, after byte {at}",
                    e.name, e.start
                ),
            ));
        }
        at = e.end;
    }
    if at != data_len {
        return Err(bad(
            path,
            format!("tensors that tile the data section: {at} of {data_len} bytes held"),
        ));
    }
    Ok(out)
}

/// Float32 values of little-endian bytes (whole values: `bytes` is a multiple of 4 long).
fn decode_f32(bytes: &[u8], into: &mut Vec<f32>) {
    into.extend(
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
    );
}

/// Every tensor of the safetensors file at `path` and the file's SHA-256 (hex).
pub fn read_weights(path: &Path) -> Result<(Source, String)> {
    let io = |e| ModelError::io(path, e);
    let mut file = std::fs::File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let short = || bad(path, format!("a safetensors file, found {file_len} bytes"));
    let mut len = [0u8; 8];
    file.read_exact(&mut len).map_err(|_| short())?;
    let header_len = u64::from_le_bytes(len);
    let rest = file_len.saturating_sub(8);
    if header_len > MAX_HEADER_BYTES || header_len > rest {
        return Err(bad(
            path,
            format!(
                "a safetensors header of at most {} bytes, found a length of {header_len}",
                MAX_HEADER_BYTES.min(rest)
            ),
        ));
    }
    let mut header = vec![0u8; header_len as usize];
    file.read_exact(&mut header).map_err(io)?;
    let mut hasher = Sha256::new();
    hasher.update(len);
    hasher.update(&header);
    let list = entries(path, &header, rest - header_len)?;
    let mut buf = vec![0u8; CHUNK_BYTES];
    let mut tensors = HashMap::with_capacity(list.len());
    let device = Device::Cpu;
    for e in list {
        let size = e.dtype.size_in_bytes();
        // Whole values per chunk.
        let step = CHUNK_BYTES / size * size;
        let mut left = (e.end - e.start) as usize;
        let mut f32s = Vec::new();
        let mut raw = Vec::new();
        if e.dtype == DType::F32 {
            f32s.reserve_exact(left / 4);
        } else {
            raw.reserve_exact(left);
        }
        while left > 0 {
            let chunk = &mut buf[..left.min(step)];
            file.read_exact(chunk).map_err(io)?;
            let chunk = &*chunk;
            rayon::join(
                || hasher.update(chunk),
                || {
                    if e.dtype == DType::F32 {
                        decode_f32(chunk, &mut f32s)
                    } else {
                        raw.extend_from_slice(chunk)
                    }
                },
            );
            left -= chunk.len();
        }
        let t = if e.dtype == DType::F32 {
            // A variable's own storage: the parameters take it as it is.
            Var::from_vec(f32s, e.shape, &device)?.as_tensor().clone()
        } else {
            Tensor::from_raw_buffer(&raw, e.dtype, &e.shape, &device)?
        };
        tensors.insert(e.name, t);
    }
    let hash = crate::checkpoint::hex(&hasher.finalize());
    Ok((
        Source {
            path: path.to_path_buf(),
            tensors,
        },
        hash,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::{safetensors_bytes, sha256_hex};
    use std::collections::BTreeMap;

    fn write(dir: &Path, bytes: &[u8]) -> std::path::PathBuf {
        let p = dir.join("w.safetensors");
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn message(r: Result<(Source, String)>) -> String {
        match r {
            Ok(_) => panic!("a damaged file was read"),
            Err(e) => e.to_string(),
        }
    }

    /// A file of this header and `data` bytes.
    fn file(header: &str, data: usize) -> Vec<u8> {
        let mut b = (header.len() as u64).to_le_bytes().to_vec();
        b.extend_from_slice(header.as_bytes());
        b.extend(std::iter::repeat_n(0u8, data));
        b
    }

    #[test]
    fn reads_what_the_writer_wrote_and_hashes_the_whole_file() {
        let dir = tempfile::tempdir().unwrap();
        let dev = Device::Cpu;
        // More than one chunk for the big tensor; a scalar-shaped one; F64 converted by candle.
        let big: Vec<f32> = (0..(CHUNK_BYTES / 4 * 2 + 37))
            .map(|i| i as f32 * 0.25 - 7.0)
            .collect();
        let tensors = BTreeMap::from([
            (
                "a.weight".to_string(),
                Tensor::from_vec(big.clone(), (big.len(),), &dev).unwrap(),
            ),
            (
                "b".to_string(),
                Tensor::from_vec(vec![1.5f32, -2.0, 3.0, 4.0, 5.0, 6.0], (2, 3), &dev).unwrap(),
            ),
        ]);
        let bytes = safetensors_bytes(&tensors).unwrap();
        let p = write(dir.path(), &bytes);
        let (src, hash) = read_weights(&p).unwrap();
        assert_eq!(hash, sha256_hex(&bytes));
        let a = &src.tensors["a.weight"];
        assert!(a.is_variable());
        assert_eq!(a.to_vec1::<f32>().unwrap(), big);
        assert_eq!(src.tensors["b"].dims(), &[2, 3]);
        assert_eq!(
            src.tensors["b"].to_vec2::<f32>().unwrap(),
            vec![vec![1.5, -2.0, 3.0], vec![4.0, 5.0, 6.0]]
        );
        // A float64 tensor comes as float64 (the parameters convert it), an int64 one (a
        // torchvision `num_batches_tracked`) as int64.
        let h = r#"{"n":{"dtype":"I64","shape":[],"data_offsets":[16,24]},"x":{"dtype":"F64","shape":[2],"data_offsets":[0,16]}}"#;
        let mut b = file(h, 0);
        b.extend_from_slice(&2.5f64.to_le_bytes());
        b.extend_from_slice(&(-1.0f64).to_le_bytes());
        b.extend_from_slice(&7i64.to_le_bytes());
        let (src, _) = read_weights(&write(dir.path(), &b)).unwrap();
        assert_eq!(src.tensors["x"].to_vec1::<f64>().unwrap(), vec![2.5, -1.0]);
        assert_eq!(src.tensors["n"].to_scalar::<i64>().unwrap(), 7);
    }

    #[test]
    fn damaged_files_name_what_was_expected() {
        let dir = tempfile::tempdir().unwrap();
        let cases: [(Vec<u8>, &str); 8] = [
            (vec![1, 2, 3], "a safetensors file, found 3 bytes"),
            (
                u64::MAX.to_le_bytes().to_vec(),
                "a safetensors header of at most 0 bytes, found a length of 18446744073709551615",
            ),
            (file("[1,2]", 0), "a safetensors header (a JSON object)"),
            (
                file(
                    r#"{"x":{"dtype":"BOOL","shape":[1],"data_offsets":[0,1]}}"#,
                    1,
                ),
                "tensor `x`: dtype F32, F64, F16, BF16, I64, I32, I16, U32 or U8, found \"BOOL\"",
            ),
            (
                file(
                    r#"{"x":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}}"#,
                    8,
                ),
                "tensor `x`: data_offsets [0, 8] holding F32 of shape [3] inside 8 bytes",
            ),
            (
                file(
                    r#"{"x":{"dtype":"F32","shape":[4],"data_offsets":[0,16]}}"#,
                    8,
                ),
                "tensor `x`: data_offsets [0, 16] holding F32 of shape [4] inside 8 bytes",
            ),
            (
                file(
                    r#"{"x":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}}"#,
                    8,
                ),
                "tensors that tile the data section: tensor `x` starts at byte 4",
            ),
            (
                file(r#"{"x":{"dtype":"F32","shape":[1]}}"#, 4),
                "tensor `x` in the safetensors header: a `data_offsets` field",
            ),
        ];
        for (bytes, want) in cases {
            let got = message(read_weights(&write(dir.path(), &bytes)));
            assert!(got.contains(want), "{got:?} should say {want:?}");
            assert!(got.contains("w.safetensors"), "{got:?} names the file");
        }
    }
}
