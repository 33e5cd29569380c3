//! A model folder: `model.safetensors` (keys sorted, written by this module so the bytes depend
//! on nothing but the values) and `config.json`. Every file is written under a temporary name
//! and renamed when complete.

use crate::config::{ModelConfig, CONFIG_FORMAT};
use crate::error::{ModelError, Result};
use crate::network::FusionNet;
use crate::params::{Params, Source};
use crate::weights::read_weights;
use candle_core::{DType, Tensor};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The weights file in a model folder.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// The configuration in a model folder.
pub const CONFIG_FILE: &str = "config.json";

/// Writes `bytes` to `path` through `path.partial`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| ModelError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ModelError::io(path, e))
}

/// A safetensors file of float32 tensors: header keys sorted, data in key order.
pub fn safetensors_bytes(tensors: &BTreeMap<String, Tensor>) -> Result<Vec<u8>> {
    let mut header = serde_json::Map::new();
    let mut data: Vec<u8> = Vec::new();
    for (name, t) in tensors {
        let values = t.to_dtype(DType::F32)?.flatten_all()?.to_vec1::<f32>()?;
        let start = data.len();
        for v in values {
            data.extend_from_slice(&v.to_le_bytes());
        }
        header.insert(
            name.clone(),
            serde_json::json!({"dtype": "F32", "shape": t.dims(), "data_offsets": [start, data.len()]}),
        );
    }
    // serde_json's Map keeps keys sorted (no preserve_order feature in this workspace).
    let mut h = serde_json::to_vec(&serde_json::Value::Object(header))
        .map_err(|e| ModelError::Options(format!("safetensors header: {e}")))?;
    while h.len() % 8 != 0 {
        h.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + h.len() + data.len());
    out.extend_from_slice(&(h.len() as u64).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&data);
    Ok(out)
}

/// Reads every tensor of a safetensors file.
pub fn read_safetensors(path: &Path) -> Result<Source> {
    read_weights(path).map(|(source, _)| source)
}

/// SHA-256 (hex) of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Lower-case hex of a digest.
pub(crate) fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes the weights and the configuration into `dir`; returns the weights' SHA-256.
pub fn save(dir: &Path, config: &ModelConfig, params: &Params) -> Result<String> {
    std::fs::create_dir_all(dir).map_err(|e| ModelError::io(dir, e))?;
    let tensors: BTreeMap<String, Tensor> = params
        .named()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
        .collect();
    let bytes = safetensors_bytes(&tensors)?;
    write_atomic(&dir.join(WEIGHTS_FILE), &bytes)?;
    let json = serde_json::to_vec_pretty(config)
        .map_err(|e| ModelError::Options(format!("config.json: {e}")))?;
    write_atomic(&dir.join(CONFIG_FILE), &json)?;
    Ok(sha256_hex(&bytes))
}

/// A loaded model and the SHA-256 of its weights.
pub struct Loaded {
    pub net: FusionNet,
    pub params: Params,
    pub weights_sha256: String,
}

/// Loads the model in `dir`.
pub fn load(dir: &Path) -> Result<Loaded> {
    let cpath = dir.join(CONFIG_FILE);
    let text = std::fs::read(&cpath).map_err(|e| ModelError::io(&cpath, e))?;
    let config: ModelConfig = serde_json::from_slice(&text).map_err(|e| ModelError::Format {
        path: cpath.clone(),
        what: format!("a model configuration: {e}"),
    })?;
    if config.format != CONFIG_FORMAT {
        return Err(ModelError::Format {
            path: cpath,
            what: format!(
                "format `{CONFIG_FORMAT}` expected, found `{}`",
                config.format
            ),
        });
    }
    if config.fourier && config.fourier_b.len() != config.fourier_m {
        return Err(ModelError::Format {
            path: cpath,
            what: format!(
                "fourier_b of {} values expected, found {}",
                config.fourier_m,
                config.fourier_b.len()
            ),
        });
    }
    let wpath = dir.join(WEIGHTS_FILE);
    // One pass: hashed on one core while the other decodes (90 MB for the fusion model).
    let t0 = std::time::Instant::now();
    let (source, weights_sha256) = read_weights(&wpath)?;
    let t1 = std::time::Instant::now();
    let mut params = Params::with_source(config.seed, source);
    let net = FusionNet::new(&config, &mut params)?;
    tracing::trace!(
        read_s = (t1 - t0).as_secs_f64(),
        build_s = t1.elapsed().as_secs_f64(),
        "model read"
    );
    // Every tensor the network has must have come from the file.
    if let Some(missing) = params.missing_from_source().into_iter().next() {
        return Err(ModelError::Weights {
            path: wpath,
            name: missing,
            expected: "a tensor of the model".into(),
            found: "none".into(),
        });
    }
    Ok(Loaded {
        net,
        params,
        weights_sha256,
    })
}
