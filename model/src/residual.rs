//! A BasicBlock's end, relu(main + skip), as one operation with its own backward. As candle
//! ops it was an addition and a ReLU forward and, backward, a comparison, a cast, a product and
//! three gradient additions (each after a zero-filled tensor) over the whole activation; here
//! it is one pass each way, and the one gradient, zero where the output was clamped, goes to
//! both inputs.

use crate::error::Result;
use candle_core::{bail, CpuStorage, CustomOp2, Layout, Shape, Tensor};
use rayon::prelude::*;

/// Elements per parallel work item.
const CHUNK: usize = 1 << 14;

struct AddRelu;

fn f32s<'a>(s: &'a CpuStorage, l: &Layout) -> candle_core::Result<&'a [f32]> {
    let CpuStorage::F32(v) = s else {
        bail!("add-relu: float32 input expected")
    };
    let Some((a, b)) = l.contiguous_offsets() else {
        bail!("add-relu: contiguous input expected")
    };
    Ok(&v[a..b])
}

impl CustomOp2 for AddRelu {
    fn name(&self) -> &'static str {
        "add-relu"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        if l1.dims() != l2.dims() {
            bail!("add-relu: shapes {:?} and {:?}", l1.dims(), l2.dims())
        }
        let (a, b) = (f32s(s1, l1)?, f32s(s2, l2)?);
        let mut y = vec![0f32; a.len()];
        y.par_chunks_mut(CHUNK)
            .zip(a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)))
            .for_each(|(y, (a, b))| {
                for ((y, a), b) in y.iter_mut().zip(a).zip(b) {
                    *y = (a + b).max(0.0);
                }
            });
        Ok((CpuStorage::F32(y), l1.shape().clone()))
    }

    fn bwd(
        &self,
        a: &Tensor,
        _b: &Tensor,
        res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let g = grad.contiguous()?.flatten_all()?.to_vec1::<f32>()?;
        let y = res.flatten_all()?.to_vec1::<f32>()?;
        if g.len() != y.len() {
            bail!("add-relu: {} gradients for {} outputs", g.len(), y.len())
        }
        let mut d = vec![0f32; g.len()];
        d.par_chunks_mut(CHUNK)
            .zip(g.par_chunks(CHUNK).zip(y.par_chunks(CHUNK)))
            .for_each(|(d, (g, y))| {
                for ((d, g), y) in d.iter_mut().zip(g).zip(y) {
                    *d = if *y > 0.0 { *g } else { 0.0 };
                }
            });
        let d = Tensor::from_vec(d, a.shape(), a.device())?;
        Ok((Some(d.clone()), Some(d)))
    }
}

/// relu(main + skip) of two tensors of one shape.
pub fn add_relu(main: &Tensor, skip: &Tensor) -> Result<Tensor> {
    Ok(main.contiguous()?.apply_op2(&skip.contiguous()?, AddRelu)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    fn values(t: &Tensor) -> Vec<f32> {
        t.flatten_all().unwrap().to_vec1().unwrap()
    }

    #[test]
    fn equals_candles_add_then_relu_and_their_gradients() {
        let dev = Device::Cpu;
        let n = 3 * 5 * 4 * 7;
        let av: Vec<f32> = (0..n)
            .map(|i| ((i * 31) % 17) as f32 * 0.25 - 2.1)
            .collect();
        let bv: Vec<f32> = (0..n)
            .map(|i| ((i * 13) % 11) as f32 * 0.3 - 1.43)
            .collect();
        let a = Var::from_tensor(&Tensor::from_vec(av, (3, 5, 4, 7), &dev).unwrap()).unwrap();
        let b = Var::from_tensor(&Tensor::from_vec(bv, (3, 5, 4, 7), &dev).unwrap()).unwrap();
        let k: Vec<f32> = (0..n).map(|i| 1.0 + (i % 9) as f32).collect();
        let k = Tensor::from_vec(k, (3, 5, 4, 7), &dev).unwrap();
        let ours = add_relu(a.as_tensor(), b.as_tensor()).unwrap();
        let old = (a.as_tensor() + b.as_tensor()).unwrap().relu().unwrap();
        assert_eq!(values(&ours), values(&old));
        let go = (ours * &k).unwrap().sum_all().unwrap().backward().unwrap();
        let gc = (old * &k).unwrap().sum_all().unwrap().backward().unwrap();
        for v in [&a, &b] {
            let (x, y) = (
                go.get(v.as_tensor()).unwrap(),
                gc.get(v.as_tensor()).unwrap(),
            );
            // candle's ReLU passes the gradient at exactly 0 (the inputs hold no such sum).
            assert_eq!(values(x), values(y));
        }
    }
}
