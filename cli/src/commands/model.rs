//! `irispath model export MODEL -o model.onnx`: a trained model as ONNX for ONNX Runtime or
//! TensorRT.

use crate::exit;
use std::path::PathBuf;

#[derive(clap::Subcommand)]
pub enum Action {
    /// Write the model as an ONNX graph (inputs rgb, ir, speed; output cost; dynamic batch).
    Export {
        /// The model folder (irispath train).
        model: PathBuf,
        /// The ONNX file to write.
        #[arg(short = 'o', long)]
        out: PathBuf,
    },
}

pub fn run(a: Action) -> anyhow::Result<u8> {
    match a {
        Action::Export { model, out } => {
            let size = irispath_model::onnx::export_folder(&model, &out)?;
            println!("{}: {size} bytes", out.display());
        }
    }
    Ok(exit::SUCCESS)
}
