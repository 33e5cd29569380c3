//! `model export`: a trained model as an ONNX graph (opset 13) for ONNX Runtime or TensorRT.
//! Inputs `rgb` float32 [N, 3, i, i] (0..255, NaN where the warped RGB has no source),
//! `ir` float32 [N, 1, i, i] (raw counts), `speed` float32 [N, 1] (m/s); output `cost` [N, 1];
//! N dynamic. The normalisation is inside the graph; initializers keep the weights' names.

pub mod proto;

use crate::config::ModelConfig;
use crate::error::{ModelError, Result};
use proto::{node, tensor, value_info, Attr, Dim, Msg};
use std::collections::BTreeMap;

/// The opset the graph is written for.
pub const OPSET: i64 = 13;
/// The ONNX IR version written (ONNX 1.8 and later read it).
pub const IR_VERSION: i64 = 7;

struct Graph<'a> {
    weights: &'a BTreeMap<String, Vec<f32>>,
    shapes: &'a BTreeMap<String, Vec<usize>>,
    nodes: Vec<Msg>,
    inits: Vec<Msg>,
    next: usize,
}

impl Graph<'_> {
    fn weight(&mut self, name: &str) -> Result<String> {
        let (Some(v), Some(s)) = (self.weights.get(name), self.shapes.get(name)) else {
            return Err(ModelError::Options(format!(
                "the model has no tensor `{name}` to export"
            )));
        };
        self.inits.push(tensor(name, s, v));
        Ok(name.to_string())
    }

    fn constant(&mut self, name: &str, dims: &[usize], values: &[f32]) -> String {
        self.inits.push(tensor(name, dims, values));
        name.to_string()
    }

    fn op(&mut self, op: &str, inputs: &[&str], attrs: &[(&str, Attr)]) -> String {
        self.next += 1;
        let out = format!("{}_{}", op.to_lowercase(), self.next);
        self.nodes.push(node(op, &out, inputs, &[&out], attrs));
        out
    }

    fn conv(&mut self, x: &str, name: &str, k: i64, stride: i64, pad: i64) -> Result<String> {
        let w = self.weight(&format!("{name}.weight"))?;
        Ok(self.op(
            "Conv",
            &[x, &w],
            &[
                ("kernel_shape", Attr::Ints(vec![k, k])),
                ("strides", Attr::Ints(vec![stride, stride])),
                ("pads", Attr::Ints(vec![pad, pad, pad, pad])),
            ],
        ))
    }

    fn batch_norm(&mut self, x: &str, name: &str) -> Result<String> {
        let ins: Vec<String> = ["weight", "bias", "running_mean", "running_var"]
            .iter()
            .map(|k| self.weight(&format!("{name}.{k}")))
            .collect::<Result<_>>()?;
        Ok(self.op(
            "BatchNormalization",
            &[x, &ins[0], &ins[1], &ins[2], &ins[3]],
            &[("epsilon", Attr::Float(crate::batchnorm::EPS as f32))],
        ))
    }

    fn block(&mut self, x: &str, name: &str, stride: i64) -> Result<String> {
        let y = self.conv(x, &format!("{name}.conv1"), 3, stride, 1)?;
        let y = self.batch_norm(&y, &format!("{name}.bn1"))?;
        let y = self.op("Relu", &[&y], &[]);
        let y = self.conv(&y, &format!("{name}.conv2"), 3, 1, 1)?;
        let y = self.batch_norm(&y, &format!("{name}.bn2"))?;
        let skip = if self
            .shapes
            .contains_key(&format!("{name}.downsample.0.weight"))
        {
            let s = self.conv(x, &format!("{name}.downsample.0"), 1, stride, 0)?;
            self.batch_norm(&s, &format!("{name}.downsample.1"))?
        } else {
            x.to_string()
        };
        let y = self.op("Add", &[&y, &skip], &[]);
        Ok(self.op("Relu", &[&y], &[]))
    }

    fn resnet(&mut self, x: &str, name: &str) -> Result<String> {
        let y = self.conv(x, &format!("{name}.conv1"), 7, 2, 3)?;
        let y = self.batch_norm(&y, &format!("{name}.bn1"))?;
        let y = self.op("Relu", &[&y], &[]);
        let mut y = self.op(
            "MaxPool",
            &[&y],
            &[
                ("kernel_shape", Attr::Ints(vec![3, 3])),
                ("strides", Attr::Ints(vec![2, 2])),
                ("pads", Attr::Ints(vec![1, 1, 1, 1])),
            ],
        );
        for layer in 1..=4 {
            let stride = if layer == 1 { 1 } else { 2 };
            y = self.block(&y, &format!("{name}.layer{layer}.0"), stride)?;
            y = self.block(&y, &format!("{name}.layer{layer}.1"), 1)?;
        }
        let y = self.op("GlobalAveragePool", &[&y], &[]);
        Ok(self.op("Flatten", &[&y], &[("axis", Attr::Int(1))]))
    }

    fn mlp(&mut self, x: &str, name: &str, relu_last: bool) -> Result<String> {
        let layers = (0..)
            .take_while(|i| {
                self.shapes
                    .contains_key(&format!("{name}.{}.weight", 2 * i))
            })
            .count();
        let mut y = x.to_string();
        for i in 0..layers {
            let w = self.weight(&format!("{name}.{}.weight", 2 * i))?;
            let b = self.weight(&format!("{name}.{}.bias", 2 * i))?;
            y = self.op("Gemm", &[&y, &w, &b], &[("transB", Attr::Int(1))]);
            if i + 1 < layers || relu_last {
                y = self.op("Relu", &[&y], &[]);
            }
        }
        Ok(y)
    }

    /// (x - mean) / std with NaN (no source) taking the mean first.
    fn normalise(
        &mut self,
        x: &str,
        name: &str,
        mean: &[f32],
        std: &[f32],
        nan_is_mean: bool,
    ) -> String {
        let dims = [1, mean.len(), 1, 1];
        let m = self.constant(&format!("{name}_mean"), &dims, mean);
        let s = self.constant(&format!("{name}_std"), &dims, std);
        let x = if nan_is_mean {
            let nan = self.op("IsNaN", &[x], &[]);
            self.op("Where", &[&nan, &m, x], &[])
        } else {
            x.to_string()
        };
        let y = self.op("Sub", &[&x, &m], &[]);
        self.op("Div", &[&y, &s], &[])
    }
}

/// The ONNX model bytes of a model: its configuration and every tensor by name.
pub fn export(
    config: &ModelConfig,
    tensors: &BTreeMap<String, (Vec<usize>, Vec<f32>)>,
) -> Result<Vec<u8>> {
    let weights: BTreeMap<String, Vec<f32>> = tensors
        .iter()
        .map(|(k, (_, v))| (k.clone(), v.clone()))
        .collect();
    let shapes: BTreeMap<String, Vec<usize>> = tensors
        .iter()
        .map(|(k, (s, _))| (k.clone(), s.clone()))
        .collect();
    let mut g = Graph {
        weights: &weights,
        shapes: &shapes,
        nodes: Vec::new(),
        inits: Vec::new(),
        next: 0,
    };
    let n = &config.normalisation;
    let mut parts = Vec::new();
    if config.variant.uses_rgb() {
        let x = g.normalise("rgb", "rgb", &n.rgb_mean, &n.rgb_std, true);
        let y = g.resnet(&x, "rgb")?;
        parts.push(g.mlp(&y, "rgb_mlp", true)?);
    }
    if config.variant.uses_ir() {
        let ir = if config.ir_centred {
            let mean = g.op(
                "ReduceMean",
                &["ir"],
                &[("axes", Attr::Ints(vec![2, 3])), ("keepdims", Attr::Int(1))],
            );
            g.op("Sub", &["ir", &mean], &[])
        } else {
            "ir".to_string()
        };
        let x = g.normalise(&ir, "ir", &[n.ir_mean], &[n.ir_std], false);
        let y = g.resnet(&x, "ir")?;
        parts.push(g.mlp(&y, "ir_mlp", true)?);
    }
    let scale = g.constant("speed_scale", &[1], &[n.speed_scale]);
    let v = g.op("Div", &["speed", &scale], &[]);
    let features = if config.fourier {
        let b = g.constant("fourier_b", &[1, config.fourier_b.len()], &config.fourier_b);
        let vb = g.op("MatMul", &[&v, &b], &[]);
        let two_pi = g.constant("two_pi", &[1], &[2.0 * std::f32::consts::PI]);
        let a = g.op("Mul", &[&vb, &two_pi], &[]);
        let s = g.op("Sin", &[&a], &[]);
        let c = g.op("Cos", &[&a], &[]);
        g.op("Concat", &[&s, &c], &[("axis", Attr::Int(1))])
    } else {
        v
    };
    parts.push(g.mlp(&features, "speed_mlp", true)?);
    let refs: Vec<&str> = parts.iter().map(String::as_str).collect();
    let joined = g.op("Concat", &refs, &[("axis", Attr::Int(1))]);
    let y = g.mlp(&joined, "fusion", false)?;
    let std = g.constant("cost_std", &[1], &[n.cost_std]);
    let mean = g.constant("cost_mean", &[1], &[n.cost_mean]);
    let y = g.op("Mul", &[&y, &std], &[]);
    let y = g.op("Add", &[&y, &mean], &[]);
    g.nodes
        .push(node("Identity", "cost", &[&y], &["cost"], &[]));

    let i = config.patch_px;
    let mut graph = Msg::default();
    for nd in &g.nodes {
        graph.msg(1, nd);
    }
    graph.string(2, "irispath_fusion");
    for t in &g.inits {
        graph.msg(5, t);
    }
    let batch = Dim::Named("N");
    graph.msg(
        11,
        &value_info("rgb", &[batch, Dim::Fixed(3), Dim::Fixed(i), Dim::Fixed(i)]),
    );
    graph.msg(
        11,
        &value_info(
            "ir",
            &[Dim::Named("N"), Dim::Fixed(1), Dim::Fixed(i), Dim::Fixed(i)],
        ),
    );
    graph.msg(11, &value_info("speed", &[Dim::Named("N"), Dim::Fixed(1)]));
    graph.msg(12, &value_info("cost", &[Dim::Named("N"), Dim::Fixed(1)]));
    let mut opset = Msg::default();
    opset.string(1, "").int(2, OPSET);
    let mut model = Msg::default();
    model
        .int(1, IR_VERSION)
        .string(2, "irispath")
        .string(3, env!("CARGO_PKG_VERSION"))
        .msg(7, &graph)
        .msg(8, &opset);
    let mut doc = Msg::default();
    doc.string(1, "irispath_model_config")
        .string(2, &serde_json::to_string(config).unwrap_or_default());
    model.msg(14, &doc);
    Ok(model.0)
}

/// Writes the ONNX graph of the model folder `dir` to `out`; returns its size in bytes.
pub fn export_folder(dir: &std::path::Path, out: &std::path::Path) -> Result<usize> {
    let loaded = crate::checkpoint::load(dir)?;
    let mut tensors = BTreeMap::new();
    for (k, v) in loaded.params.named() {
        let t = v.as_tensor();
        tensors.insert(
            k.clone(),
            (t.dims().to_vec(), t.flatten_all()?.to_vec1::<f32>()?),
        );
    }
    let bytes = export(&loaded.net.config, &tensors)?;
    crate::checkpoint::write_atomic(out, &bytes)?;
    Ok(bytes.len())
}
