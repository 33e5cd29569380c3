//! The IRisPath fusion model on the CPU with candle: two ResNet-18 encoders (RGB, IR) with
//! torchvision key names, embedding MLPs, Fourier features of the speed, a fusion MLP; training
//! (AdamW, MSE, BatchNorm with running statistics) that gives the same bytes for the same seed,
//! data and thread count.

pub mod adamw;
pub mod batchnorm;
pub mod checkpoint;
pub mod config;
pub mod conv;
pub mod costmap;
pub mod dataset;
pub mod error;
pub mod fit;
pub mod fold;
pub mod init;
pub mod maxpool;
pub mod mlp;
pub mod network;
pub mod onnx;
pub mod params;
pub mod plot;
#[cfg(test)]
mod reference;
pub mod residual;
pub mod resnet;
pub mod sample;
pub mod threads;
pub mod tile_products;
pub mod train;
pub mod unfold;
pub mod version;
pub mod weights;
pub mod winograd;

pub use config::{ArchOptions, ModelConfig, Normalisation, Variant};
pub use error::{ModelError, Result};
pub use network::FusionNet;
pub use sample::Sample;
pub use train::{train, TrainOptions, Trained};
