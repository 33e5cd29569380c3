//! What a trained model is: its variant, sizes, Fourier matrix and normalisation
//! (`config.json` beside `model.safetensors`).

use crate::error::{ModelError, Result};
use crate::params::standard_normal;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The format written in config.json.
pub const CONFIG_FORMAT: &str = "irispath-model/1";

/// Which encoders the model has.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// RGB and IR encoders (the paper's model).
    Fusion,
    /// RGB only (a baseline).
    Rgb,
    /// IR only (a baseline).
    Ir,
}

impl Variant {
    /// The name on the command line and in config.json.
    pub fn name(&self) -> &'static str {
        match self {
            Variant::Fusion => "fusion",
            Variant::Rgb => "rgb",
            Variant::Ir => "ir",
        }
    }
    /// Whether the model reads the warped RGB.
    pub fn uses_rgb(&self) -> bool {
        matches!(self, Variant::Fusion | Variant::Rgb)
    }
    /// Whether the model reads the IR.
    pub fn uses_ir(&self) -> bool {
        matches!(self, Variant::Fusion | Variant::Ir)
    }
}

/// Inputs and target are normalised inside the model with these (computed on the training
/// split): rgb (0..255) and ir (raw counts) as (x - mean) / std, the speed as v / speed_scale,
/// and the cost predicted as mean + std * output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalisation {
    pub rgb_mean: [f32; 3],
    pub rgb_std: [f32; 3],
    pub ir_mean: f32,
    pub ir_std: f32,
    pub speed_scale: f32,
    pub cost_mean: f32,
    pub cost_std: f32,
}

impl Default for Normalisation {
    fn default() -> Self {
        Normalisation {
            rgb_mean: [127.5; 3],
            rgb_std: [64.0; 3],
            ir_mean: 0.0,
            ir_std: 1.0,
            speed_scale: 1.0,
            cost_mean: 0.0,
            cost_std: 1.0,
        }
    }
}

/// The architecture and constants of one model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    pub format: String,
    pub variant: Variant,
    /// Side of the square patches, IR pixels.
    pub patch_px: usize,
    pub rgb_channels: usize,
    pub ir_channels: usize,
    /// Channels of each encoder's stem (64: the published ResNet-18; its stages have 1, 2, 4
    /// and 8 times as many). Models written before the option have 64.
    #[serde(default = "resnet18_width")]
    pub encoder_width: usize,
    /// Whether the speed goes through Fourier features (else the scaled speed itself).
    pub fourier: bool,
    pub fourier_m: usize,
    pub fourier_sigma: f64,
    /// B of gamma(v) = [sin(2 pi B v), cos(2 pi B v)], v = speed / speed_scale; drawn from
    /// N(0, sigma^2) with the seed.
    pub fourier_b: Vec<f32>,
    /// Width of each image embedding (the encoder MLP: 512 -> 256 -> embedding).
    pub embedding: usize,
    /// Width of the speed embedding.
    pub speed_embedding: usize,
    /// Hidden width of the fusion MLP (concatenation -> hidden -> 1).
    pub fusion_hidden: usize,
    pub normalisation: Normalisation,
    pub seed: u64,
    /// Whether each IR patch has its own mean taken off before the normalisation: the thermal
    /// image's absolute level (ambient temperature, time of day, the camera's drift) left out,
    /// its contrast kept. Models written before the option have false.
    #[serde(default)]
    pub ir_centred: bool,
}

/// The choices behind a new model.
#[derive(Clone, Debug)]
pub struct ArchOptions {
    pub variant: Variant,
    pub patch_px: usize,
    /// Channels of each encoder's stem (64: ResNet-18 as published).
    pub encoder_width: usize,
    pub fourier: bool,
    pub fourier_m: usize,
    pub fourier_sigma: f64,
    pub seed: u64,
    /// Each IR patch less its own mean (see [`ModelConfig::ir_centred`]).
    pub ir_centred: bool,
}

fn resnet18_width() -> usize {
    crate::resnet::RESNET18_WIDTH
}

impl Default for ArchOptions {
    fn default() -> Self {
        ArchOptions {
            variant: Variant::Fusion,
            patch_px: 64,
            encoder_width: crate::resnet::RESNET18_WIDTH,
            fourier: true,
            fourier_m: 16,
            fourier_sigma: 10.0,
            seed: 0,
            // Measured: the day and night ranking of the terrain classes (BENCHMARKS.md).
            ir_centred: true,
        }
    }
}

/// The smallest patch ResNet-18 takes (five halvings leave one pixel).
pub const MIN_PATCH_PX: usize = 32;
/// The narrowest encoder stem, channels.
pub const MIN_ENCODER_WIDTH: usize = 4;
/// The widest encoder stem, channels.
pub const MAX_ENCODER_WIDTH: usize = 256;

impl ModelConfig {
    /// A new model's configuration (the Fourier matrix drawn from the seed).
    pub fn new(o: &ArchOptions, normalisation: Normalisation) -> Result<ModelConfig> {
        if o.patch_px < MIN_PATCH_PX {
            return Err(ModelError::Options(format!(
                "patch of {} px: at least {MIN_PATCH_PX} px expected",
                o.patch_px
            )));
        }
        if !(MIN_ENCODER_WIDTH..=MAX_ENCODER_WIDTH).contains(&o.encoder_width) {
            return Err(ModelError::Options(format!(
                "an encoder width of {}: {MIN_ENCODER_WIDTH} to {MAX_ENCODER_WIDTH} channels expected",
                o.encoder_width
            )));
        }
        if o.fourier && o.fourier_m == 0 {
            return Err(ModelError::Options("Fourier features of size 0".into()));
        }
        // Its own stream, so the matrix does not depend on the parameters' draws.
        let mut rng = ChaCha8Rng::seed_from_u64(o.seed ^ 0x4652_4551_5545_4e43);
        let fourier_b = if o.fourier {
            (0..o.fourier_m)
                .map(|_| (standard_normal(&mut rng) * o.fourier_sigma) as f32)
                .collect()
        } else {
            Vec::new()
        };
        Ok(ModelConfig {
            format: CONFIG_FORMAT.into(),
            variant: o.variant,
            patch_px: o.patch_px,
            rgb_channels: 3,
            ir_channels: 1,
            encoder_width: o.encoder_width,
            fourier: o.fourier,
            fourier_m: if o.fourier { o.fourier_m } else { 0 },
            fourier_sigma: o.fourier_sigma,
            fourier_b,
            embedding: 128,
            speed_embedding: 64,
            fusion_hidden: 128,
            normalisation,
            seed: o.seed,
            ir_centred: o.ir_centred,
        })
    }

    /// Width of the speed's input features.
    pub fn speed_features(&self) -> usize {
        if self.fourier {
            2 * self.fourier_b.len()
        } else {
            1
        }
    }
}
