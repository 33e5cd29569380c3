//! The model's parameters: created in construction order from one seeded generator (candle's
//! CPU generator cannot be seeded), or taken from a weights file; kept by name, sorted.

use crate::error::{ModelError, Result};
use candle_core::{DType, Device, Tensor, Var};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

/// How a new parameter is filled.
#[derive(Clone, Copy, Debug)]
pub enum Init {
    /// Every element the same value.
    Const(f32),
    /// Normal with mean 0 and this standard deviation (torchvision's kaiming_normal_ for convs).
    Normal(f32),
    /// Uniform in (-bound, bound) (PyTorch's default for Linear).
    Uniform(f32),
}

/// Tensors a model takes instead of initialising them, with the file they came from.
pub struct Source {
    pub path: PathBuf,
    pub tensors: HashMap<String, Tensor>,
}

/// Every parameter and buffer of a model, by its PyTorch name.
pub struct Params {
    vars: BTreeMap<String, Var>,
    trainable: BTreeMap<String, bool>,
    source: Option<Source>,
    rng: ChaCha8Rng,
    device: Device,
}

/// A standard normal sample (Box-Muller), so the draws do not depend on a crate's algorithm.
pub fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

impl Params {
    /// Fresh parameters drawn from `seed`.
    pub fn seeded(seed: u64) -> Params {
        Params {
            vars: BTreeMap::new(),
            trainable: BTreeMap::new(),
            source: None,
            rng: ChaCha8Rng::seed_from_u64(seed),
            device: Device::Cpu,
        }
    }

    /// Parameters taken from `source` where it has them (drawn from `seed` otherwise).
    pub fn with_source(seed: u64, source: Source) -> Params {
        let mut p = Params::seeded(seed);
        p.source = Some(source);
        p
    }

    /// The generator (for draws that are not parameters, such as the Fourier matrix).
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.rng
    }

    /// A trainable parameter.
    pub fn get(&mut self, name: &str, shape: &[usize], init: Init) -> Result<Tensor> {
        self.make(name, shape, init, true)
    }

    /// A buffer (running statistics, the Fourier matrix): saved, never optimised.
    pub fn buffer(&mut self, name: &str, shape: &[usize], init: Init) -> Result<Tensor> {
        self.make(name, shape, init, false)
    }

    fn make(&mut self, name: &str, shape: &[usize], init: Init, trainable: bool) -> Result<Tensor> {
        if self.vars.contains_key(name) {
            return Err(ModelError::Options(format!(
                "parameter `{name}` made twice"
            )));
        }
        let n: usize = shape.iter().product();
        let given = self
            .source
            .as_ref()
            .and_then(|s| s.tensors.get(name).map(|t| (s, t)));
        let drawn: Vec<f32> = if given.is_some() {
            // A value from a file: the generator moves on as if it had drawn this one, so later
            // parameters do not shift, without the draws (23 million normal ones, about a
            // second, for a model's two ResNet-18 encoders). Every draw is f64s, two words each.
            let words = match init {
                Init::Const(_) => 0,
                Init::Normal(_) => 4,
                Init::Uniform(_) => 2,
            };
            let at = self.rng.get_word_pos();
            self.rng.set_word_pos(at + words * n as u128);
            Vec::new()
        } else {
            match init {
                Init::Const(c) => vec![c; n],
                Init::Normal(std) => (0..n)
                    .map(|_| (standard_normal(&mut self.rng) * std as f64) as f32)
                    .collect(),
                Init::Uniform(b) => (0..n)
                    .map(|_| ((self.rng.random::<f64>() * 2.0 - 1.0) * b as f64) as f32)
                    .collect(),
            }
        };
        let value = match given {
            Some((s, t)) => {
                if t.dims() != shape {
                    return Err(ModelError::Weights {
                        path: s.path.clone(),
                        name: name.to_string(),
                        expected: format!("shape {shape:?}"),
                        found: format!("shape {:?}", t.dims()),
                    });
                }
                t.to_dtype(DType::F32)?
            }
            None => Tensor::from_vec(drawn, shape, &self.device)?,
        };
        // A variable of its own storage (`from_tensor` copies the value once).
        let var = Var::from_tensor(&value.contiguous()?)?;
        let t = var.as_tensor().clone();
        self.vars.insert(name.to_string(), var);
        self.trainable.insert(name.to_string(), trainable);
        Ok(t)
    }

    /// The trainable parameters, sorted by name.
    pub fn trainable(&self) -> Vec<Var> {
        self.vars
            .iter()
            .filter(|(k, _)| self.trainable.get(*k).copied().unwrap_or(false))
            .map(|(_, v)| v.clone())
            .collect()
    }

    /// Every tensor by name, sorted.
    pub fn named(&self) -> &BTreeMap<String, Var> {
        &self.vars
    }

    /// The names a source had that the model did not take (a sign of a wrong file).
    pub fn unused_source_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .source
            .as_ref()
            .map(|s| {
                s.tensors
                    .keys()
                    .filter(|k| !self.vars.contains_key(*k))
                    .cloned()
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    }

    /// The model's names the source did not have.
    pub fn missing_from_source(&self) -> Vec<String> {
        match &self.source {
            Some(s) => self
                .vars
                .keys()
                .filter(|k| !s.tensors.contains_key(*k))
                .cloned()
                .collect(),
            None => Vec::new(),
        }
    }

    /// A copy of every value (the best epoch's weights).
    pub fn snapshot(&self) -> Result<BTreeMap<String, Tensor>> {
        self.vars
            .iter()
            .map(|(k, v)| Ok((k.clone(), v.as_tensor().copy()?)))
            .collect()
    }

    /// Puts back a snapshot.
    pub fn restore(&self, snap: &BTreeMap<String, Tensor>) -> Result<()> {
        for (k, v) in &self.vars {
            if let Some(t) = snap.get(k) {
                v.set(t)?;
            }
        }
        crate::version::bump();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn make_all(p: &mut Params) -> Vec<Vec<f32>> {
        let specs = [
            ("a", Init::Normal(0.5)),
            ("b", Init::Uniform(0.1)),
            ("c", Init::Const(2.0)),
            ("d", Init::Normal(1.0)),
            ("e", Init::Uniform(3.0)),
        ];
        specs
            .iter()
            .map(|(name, init)| {
                let t = p.get(name, &[3, 7], *init).expect("parameter");
                t.flatten_all().unwrap().to_vec1::<f32>().unwrap()
            })
            .collect()
    }

    #[test]
    fn values_from_a_file_leave_the_later_draws_as_they_were() {
        let drawn = make_all(&mut Params::seeded(11));
        // A file with a, b and c (other values): d and e are drawn as without the file.
        let file = |v: f32| Tensor::full(v, (3, 7), &Device::Cpu).unwrap();
        let tensors = HashMap::from([
            ("a".to_string(), file(9.0)),
            ("b".to_string(), file(8.0)),
            ("c".to_string(), file(7.0)),
        ]);
        let source = Source {
            path: PathBuf::from("w.safetensors"),
            tensors,
        };
        let mixed = make_all(&mut Params::with_source(11, source));
        assert_eq!(mixed[0], vec![9.0; 21]);
        assert_eq!(mixed[1], vec![8.0; 21]);
        assert_eq!(mixed[2], vec![7.0; 21]);
        assert_eq!(mixed[3], drawn[3]);
        assert_eq!(mixed[4], drawn[4]);
        assert_ne!(drawn[3], drawn[4]);
    }
}
