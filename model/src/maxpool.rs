//! The ResNet stem's max pool (kernel 3, stride 2, padding 1) on channels-last images as one
//! operation with its own backward. candle's max_pool2d does not differentiate when
//! kernel != stride; building the pool from nine shifted strided views (pad, narrow, maximum)
//! did, but cost nine copies and maxima forward and, backward, a comparison, a select and a
//! gradient addition per view. Here the forward keeps, per output, the input index of its
//! maximum (the first in window order on ties), and the backward adds each output's gradient
//! onto that pixel, image by image in a fixed order (the same bytes for any thread count).

use crate::error::Result;
use candle_core::{bail, CpuStorage, CustomOp1, Layout, Shape, Tensor};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// The stem pool of one input shape; `argmax` filled by the forward, read by the backward.
struct MaxPoolOp {
    dims: (usize, usize, usize, usize),
    argmax: Arc<Mutex<Vec<u32>>>,
}

/// Output size of a 3/2/1 pool along a side of `n`.
fn out_len(n: usize) -> usize {
    (n - 1) / 2 + 1
}

/// The contiguous float32 input of a pool of `dims` (B, H, W, C), H and W at least 1.
fn input<'a>(
    s: &'a CpuStorage,
    l: &Layout,
    dims: (usize, usize, usize, usize),
) -> candle_core::Result<&'a [f32]> {
    let (b, h, w, c) = dims;
    let CpuStorage::F32(v) = s else {
        bail!("max pool: float32 input expected")
    };
    let Some((start, end)) = l.contiguous_offsets() else {
        bail!("max pool: contiguous input expected")
    };
    let x = &v[start..end];
    if x.len() != b * h * w * c || h == 0 || w == 0 {
        bail!("max pool: input {:?} does not fit {dims:?}", l.dims())
    }
    Ok(x)
}

impl CustomOp1 for MaxPoolOp {
    fn name(&self) -> &'static str {
        "max-pool-3-2-1"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let (b, h, w, c) = self.dims;
        let x = input(s, l, self.dims)?;
        if x.len() > u32::MAX as usize {
            bail!(
                "max pool: {} values, more than its indices can hold",
                x.len()
            )
        }
        let (ho, wo) = (out_len(h), out_len(w));
        let per_image = ho * wo * c;
        let mut y = vec![0f32; b * per_image];
        let mut idx = vec![0u32; b * per_image];
        // One chunk per output row of one image: disjoint writes.
        y.par_chunks_mut(wo * c)
            .zip(idx.par_chunks_mut(wo * c))
            .enumerate()
            .for_each(|(row, (yr, ir))| {
                let (bi, oy) = (row / ho, row % ho);
                let rows = (2 * oy).saturating_sub(1)..(2 * oy + 2).min(h);
                for ox in 0..wo {
                    let cols = (2 * ox).saturating_sub(1)..(2 * ox + 2).min(w);
                    let (yo, io) = (&mut yr[ox * c..][..c], &mut ir[ox * c..][..c]);
                    let mut first = true;
                    for iy in rows.clone() {
                        for ix in cols.clone() {
                            let at = ((bi * h + iy) * w + ix) * c;
                            let px = &x[at..at + c];
                            for (ch, ((m, i), v)) in
                                yo.iter_mut().zip(io.iter_mut()).zip(px).enumerate()
                            {
                                // Strictly greater: the first maximum in window order wins.
                                if first || *v > *m {
                                    *m = *v;
                                    *i = (at + ch) as u32;
                                }
                            }
                            first = false;
                        }
                    }
                }
            });
        if let Ok(mut g) = self.argmax.lock() {
            *g = idx;
        }
        Ok((CpuStorage::F32(y), Shape::from((b, ho, wo, c))))
    }

    fn bwd(
        &self,
        arg: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<Option<Tensor>> {
        let (b, h, w, c) = self.dims;
        let g = grad.contiguous()?.flatten_all()?.to_vec1::<f32>()?;
        let Ok(idx) = self.argmax.lock() else {
            bail!("max pool: the forward's indices are unreadable")
        };
        if idx.len() != g.len() {
            bail!("max pool: {} gradients for {} outputs", g.len(), idx.len())
        }
        let (per_in, per_out) = (h * w * c, g.len() / b.max(1));
        let mut dx = vec![0f32; b * per_in];
        dx.par_chunks_mut(per_in.max(1))
            .enumerate()
            .for_each(|(bi, d)| {
                let base = bi * per_in;
                let range = bi * per_out..(bi + 1) * per_out;
                for (i, gv) in idx[range.clone()].iter().zip(&g[range]) {
                    d[*i as usize - base] += *gv;
                }
            });
        Ok(Some(Tensor::from_vec(dx, arg.shape(), arg.device())?))
    }
}

/// Channels-last [B, H, W, C] -> [B, floor((H - 1) / 2) + 1, floor((W - 1) / 2) + 1, C].
pub fn max_pool_3_2_1(x: &Tensor) -> Result<Tensor> {
    let dims = x.dims4()?;
    let op = MaxPoolOp {
        dims,
        argmax: Arc::new(Mutex::new(Vec::new())),
    };
    Ok(x.contiguous()?.apply_op1(op)?)
}

/// The pool for inference: no indices kept, no backward; each output pixel's channels the
/// maximum over its window in one vectorisable pass (the first pixel copied, then each other
/// taken where strictly greater, as the training forward chooses).
struct MaxPoolEval {
    dims: (usize, usize, usize, usize),
}

impl CustomOp1 for MaxPoolEval {
    fn name(&self) -> &'static str {
        "max-pool-3-2-1-eval"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let (b, h, w, c) = self.dims;
        let x = input(s, l, self.dims)?;
        let (ho, wo) = (out_len(h), out_len(w));
        let mut y = vec![0f32; b * ho * wo * c];
        y.par_chunks_mut((wo * c).max(1))
            .enumerate()
            .for_each(|(row, yr)| {
                let (bi, oy) = (row / ho, row % ho);
                let rows = (2 * oy).saturating_sub(1)..(2 * oy + 2).min(h);
                for (ox, yo) in yr.chunks_exact_mut(c).enumerate() {
                    let cols = (2 * ox).saturating_sub(1)..(2 * ox + 2).min(w);
                    let mut first = true;
                    for iy in rows.clone() {
                        let line = &x[(bi * h + iy) * w * c..][..w * c];
                        for ix in cols.clone() {
                            let px = &line[ix * c..][..c];
                            if first {
                                yo.copy_from_slice(px);
                                first = false;
                            } else {
                                for (m, v) in yo.iter_mut().zip(px) {
                                    *m = if *v > *m { *v } else { *m };
                                }
                            }
                        }
                    }
                }
            });
        Ok((CpuStorage::F32(y), Shape::from((b, ho, wo, c))))
    }
}

/// [`max_pool_3_2_1`] for inference (no gradient; the same values).
pub fn max_pool_3_2_1_eval(x: &Tensor) -> Result<Tensor> {
    let op = MaxPoolEval { dims: x.dims4()? };
    Ok(x.contiguous()?.apply_op1_no_bwd(&op)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};

    /// The formulation this op replaced: the maximum of the nine shifted strided views of the
    /// edge-padded input (a border copy never changes a maximum).
    fn nine_views(x: &Tensor) -> Tensor {
        let every_second = |x: &Tensor, dim: usize, start: usize, n: usize| {
            let v = x.narrow(dim, start, 2 * n).unwrap();
            let mut dims = v.dims().to_vec();
            dims[dim] = n;
            dims.insert(dim + 1, 2);
            v.reshape(dims)
                .unwrap()
                .narrow(dim + 1, 0, 1)
                .unwrap()
                .squeeze(dim + 1)
                .unwrap()
        };
        let (_, h, w, _) = x.dims4().unwrap();
        let (ho, wo) = (out_len(h), out_len(w));
        let xp = x
            .pad_with_same(1, 1, 2)
            .unwrap()
            .pad_with_same(2, 1, 2)
            .unwrap();
        let mut out: Option<Tensor> = None;
        for dy in 0..3 {
            let rows = every_second(&xp, 1, dy, ho);
            for dx in 0..3 {
                let v = every_second(&rows, 2, dx, wo);
                out = Some(match out {
                    None => v,
                    Some(o) => o.maximum(&v).unwrap(),
                });
            }
        }
        out.unwrap()
    }

    fn values(t: &Tensor) -> Vec<f32> {
        t.flatten_all().unwrap().to_vec1().unwrap()
    }

    #[test]
    fn equals_the_nine_view_formulation_exactly_and_so_does_its_gradient() {
        // Odd and even sides; distinct values (no ties, where the two may pick differently).
        for (b, h, w, c) in [(2, 7, 6, 3), (1, 8, 9, 5), (3, 2, 1, 2)] {
            let n = b * h * w * c;
            let v: Vec<f32> = (0..n)
                .map(|i| ((i * 7919) % n) as f32 * 0.37 - 3.0)
                .collect();
            let x = Var::from_tensor(&Tensor::from_vec(v, (b, h, w, c), &Device::Cpu).unwrap())
                .unwrap();
            let ours = max_pool_3_2_1(x.as_tensor()).unwrap();
            let old = nine_views(x.as_tensor());
            assert_eq!(ours.dims(), old.dims());
            assert_eq!(values(&ours), values(&old));
            let eval = max_pool_3_2_1_eval(x.as_tensor()).unwrap();
            assert_eq!(values(&eval), values(&old));
            // A weighted sum, so each output's gradient differs.
            let k: Vec<f32> = (0..ours.elem_count()).map(|i| 1.0 + i as f32).collect();
            let k = Tensor::from_vec(k, ours.shape(), &Device::Cpu).unwrap();
            let g_ours = (ours * &k).unwrap().sum_all().unwrap().backward().unwrap();
            let g_old = (old * &k).unwrap().sum_all().unwrap().backward().unwrap();
            assert_eq!(
                values(g_ours.get(x.as_tensor()).unwrap()),
                values(g_old.get(x.as_tensor()).unwrap())
            );
        }
    }
}
