//! `irispath calibrate RUN.toml --pair ir:mid360 --pair rgb:mid360 [--pair rgb:ir]
//! [--segment S..E] -o CALIB.yaml [--report DIR] [--json]`: targetless camera-LiDAR
//! calibration of a still rig.

use super::run::open;
use crate::exit;
use crate::progress;
use anyhow::Context;
use irispath_calibrate::{
    calibrate, change, parse_segment, write_calibration_yaml, CalibrateOptions, PairSpec,
};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The run manifest (run.toml) of a recording with the rig standing still.
    pub manifest: PathBuf,
    /// CAMERA:LIDAR (rgb|ir : mid360|hap|velodyne), or rgb:ir for RGB from IR through the
    /// LiDAR; repeat for several.
    #[arg(long = "pair", required = true, value_parser = parse_pair)]
    pub pairs: Vec<PairSpec>,
    /// The still segment, seconds from the first camera frame (default: found from the
    /// frames).
    #[arg(long, value_parser = parse_segment_arg)]
    pub segment: Option<(f64, f64)>,
    /// The calibration YAML to write (usable as `[calibration] source = "yaml"`).
    #[arg(short = 'o', long)]
    pub out: PathBuf,
    /// Folder for `<camera>_<lidar>_overlay.png` (and `rgb_ir_overlay.png` with rgb:ir).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// One JSON document instead of text.
    #[arg(long)]
    pub json: bool,
}

fn parse_pair(s: &str) -> Result<PairSpec, String> {
    PairSpec::parse(s).map_err(|e| e.to_string())
}

fn parse_segment_arg(s: &str) -> Result<(f64, f64), String> {
    parse_segment(s).map_err(|e| e.to_string())
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let run = open(&a.manifest)?;
    let opts = CalibrateOptions {
        pairs: a.pairs.clone(),
        segment: a.segment,
        report: a.report.clone(),
    };
    let bar = progress::bar("calibrate", 0);
    let outcome = calibrate(&run, &opts, &|done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })
    .with_context(|| format!("calibrating {}", a.manifest.display()))?;
    bar.finish_and_clear();
    write_calibration_yaml(&outcome, &a.out)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&outcome.json())?);
        return Ok(exit::SUCCESS);
    }
    println!(
        "still segment {:.2} s, calibration written to {}",
        (outcome.segment.end_ns - outcome.segment.start_ns) as f64 * 1e-9,
        a.out.display()
    );
    for p in &outcome.pairs {
        let c = change(&p.guess, &p.estimate);
        let (st, sr) = (p.sigma_t_m(), p.sigma_r_deg());
        println!(
            "{}:{}  residual {:.2} px over {} edge points; moved {:.2} cm / {:.3} deg from the guess; \
             sigma t [{:.2} {:.2} {:.2}] cm, r [{:.3} {:.3} {:.3}] deg",
            p.camera.name(),
            p.lidar.name(),
            p.residual_px,
            p.correspondences,
            c.t_m * 100.0,
            c.r_deg,
            st[0] * 100.0,
            st[1] * 100.0,
            st[2] * 100.0,
            sr[0],
            sr[1],
            sr[2]
        );
    }
    if let Some(t) = outcome.rgb_from_ir {
        let v = t.translation.vector;
        println!(
            "rgb from ir: t [{:.3} {:.3} {:.3}] m, rotation {:.2} deg",
            v.x,
            v.y,
            v.z,
            t.rotation.angle().to_degrees()
        );
    }
    if let Some(dir) = &a.report {
        println!("overlays in {}", dir.display());
    }
    Ok(exit::SUCCESS)
}
