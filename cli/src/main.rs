//! The `irispath` command line: parses arguments, calls the libraries, reports progress.
//! Exit codes: 0 success, 1 failure, 2 bad arguments, 3 finished but data was lost
//! (`--salvage`), 4 verification found problems.

mod commands;
mod exit;
mod progress;
mod text;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "irispath",
    version,
    about = "Raw robot recordings to published, verifiable datasets"
)]
struct Cli {
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Report topics, types, counts, times, rates and roles of one recording (several paths are one run).
    Inspect(commands::inspect::Args),
    /// Print decoded messages of a topic, one JSON object a line.
    Cat(commands::cat::Args),
    /// Write a deterministic synthetic Copernicus run and its ground truth.
    Synth(commands::synth::Args),
    /// Validate a run manifest, or report on a run.
    #[command(subcommand)]
    Run(commands::run::Action),
    /// Time-synchronise a run: offsets, frames kept and dropped, gaps.
    Sync(commands::sync::Args),
    /// Vehicle poses from an odometry source at every stamp of a role.
    Poses(commands::poses::Args),
    /// Convert a run to KITTI raw, KITTI odometry and nuScenes in one pass.
    Convert(commands::convert::Args),
    /// Calibrated RGB-IR pairs: IR as recorded, its 8-bit rendering, RGB warped into the IR camera.
    Pairs(commands::pairs::Args),
    /// The IMU-based traversability cost of the terrain under the robot, tied to image patches (Parquet).
    Labels(commands::labels::Args),
    /// Train the RGB-IR fusion model on pairs and labels.
    Train(commands::train::Args),
    /// Baseline costmaps: the trained model's cost on the image grid of every pair, and a bird's-eye grid.
    Costmap(commands::costmap::Args),
    /// Trained models: export to ONNX.
    #[command(subcommand)]
    Model(commands::model::Action),
    /// Build a dataset release: many runs into one BagIt bag with a Croissant card and archives.
    #[command(subcommand)]
    Release(commands::release::Action),
    /// Check a KITTI raw, KITTI odometry or nuScenes folder against what its readers rely on.
    Validate(commands::validate::Args),
    /// Rig calibrations: convert between yaml, kitti, kalibr, ros and urdf; show one.
    #[command(subcommand)]
    Calib(commands::calib::Action),
    /// Targetless camera-LiDAR calibration of a still rig (LiDAR as the RGB-IR bridge).
    Calibrate(commands::calibrate::Args),
    /// Synthesise a run and push it through every stage that exists.
    Demo(commands::demo::Args),
}

fn main() -> ExitCode {
    irispath_model::threads::quiet_candle_pool();
    die_quietly_on_a_closed_pipe();
    keep_freed_memory();
    let cli = Cli::parse();
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("IRISPATH_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    if let Some(n) = cli.threads {
        // candle's CPU kernels size their pools from rayon's variable.
        std::env::set_var("RAYON_NUM_THREADS", n.max(1).to_string());
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build_global()
        {
            eprintln!("error: --threads: {e}");
            return ExitCode::from(exit::USAGE);
        }
    }
    let result = match cli.command {
        Command::Inspect(a) => commands::inspect::run(a),
        Command::Cat(a) => commands::cat::run(a),
        Command::Synth(a) => commands::synth::run(a),
        Command::Demo(a) => commands::demo::run(a),
        Command::Calib(a) => commands::calib::run(a),
        Command::Calibrate(a) => commands::calibrate::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::Convert(a) => commands::convert::run(a),
        Command::Release(a) => commands::release::run(a),
        Command::Validate(a) => commands::validate::run(a),
        Command::Labels(a) => commands::labels::run(a),
        Command::Pairs(a) => commands::pairs::run(a),
        Command::Train(a) => commands::train::run(a),
        Command::Costmap(a) => commands::costmap::run(a),
        Command::Model(a) => commands::model::run(a),
        Command::Sync(a) => commands::sync::run(a),
        Command::Poses(a) => commands::poses::run(a),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {}", exit::describe(&e));
            ExitCode::from(exit::FAILURE)
        }
    }
}

/// glibc's malloc hands large blocks back to the system when they are freed (each above a
/// threshold that it raises as it goes, and the top of its heaps above another), so the next
/// block of that size is fresh pages again, zeroed by the kernel on first touch. The model's
/// activations are freed and made again by every batch, and on the VMs this was measured on
/// (where the host backs each fresh page on first touch too) `costmap` on 312 patches took
/// 138-146 k page faults and 0.56-0.61 s of system time, 99-112 k and 0.45-0.47 s with the
/// freed memory kept (wall 1.67-1.77 s against 1.58-1.72 s, alternately). A batch process
/// lives for one command: keep what it freed until it ends (its peak stays what it was).
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's parameters; called before any thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}

/// `irispath ... | head` closes the pipe early: end like other Unix tools (killed by SIGPIPE,
/// nothing on stderr) instead of panicking in `println!` on the EPIPE that Rust's ignored
/// SIGPIPE turns every later write into.
fn die_quietly_on_a_closed_pipe() {
    #[cfg(unix)]
    // SAFETY: called first in main, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
