//! `--init`: torchvision ResNet-18 weights a user brings (a safetensors file of
//! `resnet18().state_dict()`, keys `conv1.weight`, `layer1.0.bn1.running_mean`, ...) as the
//! starting point of both encoders; the IR encoder's conv1 is the mean over the three RGB input
//! channels. `fc.*` and `num_batches_tracked` are not used.

use crate::checkpoint::read_safetensors;
use crate::config::Variant;
use crate::error::{ModelError, Result};
use crate::params::Source;
use std::collections::HashMap;
use std::path::Path;

/// The encoders' starting weights from a torchvision file.
pub fn torchvision_source(path: &Path, variant: Variant) -> Result<Source> {
    let file = read_safetensors(path)?;
    if !file.tensors.contains_key("conv1.weight")
        || !file.tensors.contains_key("layer4.1.bn2.weight")
    {
        return Err(ModelError::Format {
            path: path.to_path_buf(),
            what: "torchvision ResNet-18 weights (keys conv1.weight ... layer4.1.bn2.weight)"
                .into(),
        });
    }
    let mut tensors = HashMap::new();
    for (k, t) in &file.tensors {
        if k.starts_with("fc.") || k.ends_with("num_batches_tracked") {
            continue;
        }
        if variant.uses_rgb() {
            tensors.insert(format!("rgb.{k}"), t.clone());
        }
        if variant.uses_ir() {
            let v = if k == "conv1.weight" {
                t.mean_keepdim(1)?
            } else {
                t.clone()
            };
            tensors.insert(format!("ir.{k}"), v);
        }
    }
    Ok(Source {
        path: path.to_path_buf(),
        tensors,
    })
}
