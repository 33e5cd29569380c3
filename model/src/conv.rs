//! A bias-free 2-D convolution (ResNet's) on channels-last images as one operation: unfold and
//! one matrix multiply over the whole batch, whose product [B * Ho * Wo, Cout] is already the
//! channels-last output (a 1x1 convolution of stride 1 needs no unfold at all). Its backward is
//! its own: the patch matrix and its gradient never enter candle's graph, where every node's
//! gradient costs a zero-filled tensor and an addition, and the weight's gradient comes out in
//! torchvision's layout without the transposes of a matmul node.

use crate::error::Result;
use crate::params::{Init, Params};
use crate::unfold::{im2col, Col2Im, Im2Col, Unfold};
use candle_core::backend::BackendStorage;
use candle_core::{bail, CpuStorage, CustomOp2, Layout, Shape, Tensor};

/// The convolution of one input and weight shape.
struct ConvOp {
    g: Unfold,
    cout: usize,
    /// Whether the backward computes the input's gradient (not for the stem, whose input is data).
    input_grad: bool,
}

impl ConvOp {
    /// No patch matrix: the input's rows are its patches.
    fn pointwise(&self) -> bool {
        self.g.kernel == 1 && self.g.stride == 1 && self.g.padding == 0
    }
    fn rows(&self) -> usize {
        self.g.batch * self.g.out_height() * self.g.out_width()
    }
}

impl CustomOp2 for ConvOp {
    fn name(&self) -> &'static str {
        "conv2d-channels-last"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let g = self.g;
        g.check()?;
        if l1.dims() != [g.batch, g.height, g.width, g.channels] {
            bail!("conv: input {:?}, expected {g:?}", l1.dims())
        }
        let (m, k, n) = (self.rows(), g.patch_len(), self.cout);
        if l2.dims().iter().product::<usize>() != n * k || !l2.is_contiguous() {
            bail!(
                "conv: contiguous weight of {n} x {k} expected, found {:?}",
                l2.dims()
            )
        }
        // The weight [out, k] read as its transpose [k, out].
        let w_t = Layout::new(Shape::from((k, n)), vec![1, k], l2.start_offset());
        let y = if self.pointwise() {
            let CpuStorage::F32(_) = s1 else {
                bail!("conv: float32 input expected")
            };
            let Some((start, _)) = l1.contiguous_offsets() else {
                bail!("conv: contiguous input expected")
            };
            s1.matmul(
                s2,
                (1, m, n, k),
                &Layout::contiguous_with_offset((m, k), start),
                &w_t,
            )?
        } else {
            let CpuStorage::F32(v) = s1 else {
                bail!("conv: float32 input expected")
            };
            let Some((start, end)) = l1.contiguous_offsets() else {
                bail!("conv: contiguous input expected")
            };
            let cols = CpuStorage::F32(im2col(&g, &v[start..end]));
            cols.matmul(s2, (1, m, n, k), &Layout::contiguous((m, k)), &w_t)?
        };
        Ok((y, Shape::from((g.batch, g.out_height(), g.out_width(), n))))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let g = self.g;
        let (m, k, n) = (self.rows(), g.patch_len(), self.cout);
        let dy = grad.contiguous()?.reshape((m, n))?;
        let x = x.detach();
        let cols = if self.pointwise() {
            x.reshape((m, k))?
        } else {
            x.apply_op1_no_bwd(&Im2Col(g))?
        };
        // dW [out, k] = dY^T cols.
        let dw = dy.t()?.matmul(&cols)?.reshape(w.shape())?;
        let dx = if self.input_grad {
            // d cols [m, k] = dY W, summed back onto the pixels.
            let dcols = dy.matmul(&w.detach().reshape((n, k))?)?;
            Some(if self.pointwise() {
                dcols.reshape(x.shape())?
            } else {
                dcols.apply_op1_no_bwd(&Col2Im(g))?
            })
        } else {
            None
        };
        Ok((dx, Some(dw)))
    }
}

/// `weight` [out, in, k, k], torchvision's `*.weight`.
pub struct Conv2d {
    pub weight: Tensor,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
    /// Whether training needs the input's gradient (false for a stem on data: none computed).
    pub input_grad: bool,
}

impl Conv2d {
    /// A convolution named `name` (its weight `name.weight`), torchvision's initialisation
    /// (kaiming normal, fan out, ReLU gain).
    pub fn new(
        p: &mut Params,
        name: &str,
        cin: usize,
        cout: usize,
        kernel: usize,
        stride: usize,
        padding: usize,
    ) -> Result<Conv2d> {
        let std = (2.0 / (cout * kernel * kernel) as f32).sqrt();
        let weight = p.get(
            &format!("{name}.weight"),
            &[cout, cin, kernel, kernel],
            Init::Normal(std),
        )?;
        Ok(Conv2d {
            weight,
            kernel,
            stride,
            padding,
            input_grad: true,
        })
    }

    /// This convolution without the input's gradient (a stem whose input is data).
    pub fn on_data(self) -> Conv2d {
        Conv2d {
            input_grad: false,
            ..self
        }
    }

    /// Channels-last [B, H, W, C] -> [B, Ho, Wo, out].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let (batch, height, width, channels) = x.dims4()?;
        let op = ConvOp {
            g: Unfold {
                batch,
                channels,
                height,
                width,
                kernel: self.kernel,
                stride: self.stride,
                padding: self.padding,
            },
            cout: self.weight.dim(0)?,
            input_grad: self.input_grad,
        };
        Ok(x.contiguous()?.apply_op2(&self.weight, op)?)
    }
}
