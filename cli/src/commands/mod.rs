//! One module per subcommand.

pub mod calib;
pub mod calibrate;
pub mod cat;
pub mod convert;
pub mod costmap;
pub mod demo;
pub mod inspect;
pub mod labels;
pub mod model;
pub mod pairs;
pub mod poses;
pub mod release;
pub mod run;
pub mod sync;
pub mod synth;
pub mod train;
pub mod validate;

use irispath_ingest::{OpenOptions, Recording};
use std::path::PathBuf;

/// Options every command that reads recordings takes.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ReadArgs {
    /// Recordings of one run: ROS1 .bag, ROS2 bag folders (or their metadata.yaml), .db3, .mcap.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Keep every intact chunk of damaged files and report what was lost (exit code 3).
    #[arg(long)]
    pub salvage: bool,
    /// More message definitions (`<pkg>/msg/<Name>.msg`), for files that carry none.
    #[arg(long = "msg-path")]
    pub msg_paths: Vec<PathBuf>,
}

impl ReadArgs {
    /// Opens the recording these arguments name.
    pub fn open(&self) -> anyhow::Result<Recording> {
        let opts = OpenOptions {
            salvage: self.salvage,
            msg_paths: self.msg_paths.clone(),
        };
        Ok(Recording::open(&self.paths, &opts)?)
    }
}
