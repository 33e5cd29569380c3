//! `irispath calib`: convert a calibration between formats, show one.

use anyhow::Context;
use irispath_calib::formats::convert::{detect, read, save, write};
use irispath_calib::{reference, Calibration, Distortion, Format};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `IN` / `FILE` names when it is this word and no such path exists.
const REFERENCE_WORD: &str = "reference";

#[derive(clap::Subcommand)]
pub enum Action {
    /// Convert a calibration: yaml (ours), kitti (folder), kalibr (camchain.yaml), ros
    /// (folder: camera_info YAMLs + static_transforms.yaml), urdf. What the output format
    /// cannot carry is said on stderr.
    Convert(ConvertArgs),
    /// Print the frame tree (translation, roll pitch yaw) and the cameras of a calibration
    /// (default: the bundled reference).
    Show(ShowArgs),
}

fn parse_format(s: &str) -> Result<Format, String> {
    Format::from_name(s).ok_or_else(|| {
        format!(
            "unknown format `{s}`; expected {}",
            Format::ALL.map(Format::name).join(", ")
        )
    })
}

#[derive(clap::Args)]
pub struct ConvertArgs {
    /// The input: a file, or a folder for KITTI and ROS (`reference`: the bundled one).
    pub input: PathBuf,
    /// The output: a file, or a folder for kitti and ros.
    #[arg(short, long)]
    pub out: PathBuf,
    /// Output format: yaml, kitti, kalibr, ros, urdf.
    #[arg(long, value_parser = parse_format)]
    pub to: Format,
    /// Input format (default: detected from what the input holds).
    #[arg(long, value_parser = parse_format)]
    pub from: Option<Format>,
}

#[derive(clap::Args)]
pub struct ShowArgs {
    /// A calibration in any format (default: the bundled reference).
    pub file: Option<PathBuf>,
    /// Input format (default: detected).
    #[arg(long, value_parser = parse_format)]
    pub from: Option<Format>,
}

fn load(input: &Path, from: Option<Format>) -> anyhow::Result<Calibration> {
    if input == Path::new(REFERENCE_WORD) && !input.exists() {
        return Ok(reference()?);
    }
    let format = match from {
        Some(f) => f,
        None => detect(input)?,
    };
    Ok(read(input, format)?)
}

pub fn run(action: Action) -> anyhow::Result<u8> {
    match action {
        Action::Convert(a) => {
            let cal = load(&a.input, a.from)?;
            let written = write(&cal, a.to)
                .with_context(|| format!("converting {} to {}", a.input.display(), a.to.name()))?;
            for note in &written.lost {
                eprintln!("note: {note}");
            }
            save(&written, &a.out)?;
            println!(
                "{} -> {} ({}, {} frames, {} cameras)",
                a.input.display(),
                a.out.display(),
                a.to.name(),
                cal.graph.frames().len(),
                cal.cameras.len()
            );
            Ok(crate::exit::SUCCESS)
        }
        Action::Show(a) => {
            let cal = match &a.file {
                Some(f) => load(f, a.from)?,
                None => reference()?,
            };
            print!("{}", show(&cal));
            Ok(crate::exit::SUCCESS)
        }
    }
}

fn n(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// The frame tree, each transform as translation (m) and roll pitch yaw (deg) with its
/// provenance, then the cameras.
pub fn show(cal: &Calibration) -> String {
    let mut out = String::new();
    let edges = cal.graph.edges();
    let _ = writeln!(
        out,
        "calibration: {} ({} frames, {} transforms, {} cameras)",
        cal.source,
        cal.graph.frames().len(),
        edges.len(),
        cal.cameras.len()
    );
    let mut children: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    let child_set: BTreeSet<&str> = edges.iter().map(|e| e.child.as_str()).collect();
    for (i, e) in edges.iter().enumerate() {
        children.entry(e.parent.as_str()).or_default().push(i);
    }
    let mut seen = BTreeSet::new();
    let frames = cal.graph.frames();
    let roots: Vec<&str> = frames
        .iter()
        .map(String::as_str)
        .filter(|f| !child_set.contains(f))
        .collect();
    for root in roots {
        let _ = writeln!(out, "{root}");
        walk(cal, &children, root, 1, &mut seen, &mut out);
    }
    // Edges of cycles (a graph that is no tree) not reached from a root.
    for (i, e) in edges.iter().enumerate() {
        if !seen.contains(&i) {
            let _ = writeln!(out, "{} (in a cycle)", e.parent);
            walk(cal, &children, &e.parent, 1, &mut seen, &mut out);
        }
    }
    if !cal.cameras.is_empty() {
        let _ = writeln!(out, "cameras:");
    }
    for (frame, c) in &cal.cameras {
        let (model, d) = match c.distortion {
            Distortion::None => ("none", vec![]),
            Distortion::PlumbBob { .. } => ("plumb_bob", c.distortion.coefficients()),
            Distortion::Equidistant { .. } => ("equidistant", c.distortion.coefficients()),
        };
        let d: Vec<String> = d.into_iter().map(n).collect();
        let _ = writeln!(
            out,
            "  {frame}: {}x{} {model} fx {} fy {} cx {} cy {}{}{}",
            c.width,
            c.height,
            n(c.fx),
            n(c.fy),
            n(c.cx),
            n(c.cy),
            if c.skew != 0.0 {
                format!(" skew {}", n(c.skew))
            } else {
                String::new()
            },
            if d.is_empty() {
                String::new()
            } else {
                format!(" D [{}]", d.join(" "))
            }
        );
    }
    out
}

fn walk(
    cal: &Calibration,
    children: &BTreeMap<&str, Vec<usize>>,
    frame: &str,
    depth: usize,
    seen: &mut BTreeSet<usize>,
    out: &mut String,
) {
    for &i in children.get(frame).into_iter().flatten() {
        if !seen.insert(i) {
            continue;
        }
        let e = &cal.graph.edges()[i];
        let t = e.child_in_parent.translation.vector;
        let (r, p, y) = e.child_in_parent.rotation.euler_angles();
        let indent = "  ".repeat(depth);
        let _ = writeln!(
            out,
            "{indent}{}: xyz [{} {} {}] m, rpy [{} {} {}] deg",
            e.child,
            n(t.x),
            n(t.y),
            n(t.z),
            n(r.to_degrees()),
            n(p.to_degrees()),
            n(y.to_degrees())
        );
        if let Some(pr) = cal.provenance.get(&e.child) {
            let _ = writeln!(
                out,
                "{indent}  ({}, {}; sigma xyz [{}] m, rpy [{}] deg)",
                pr.method,
                pr.date,
                pr.sigma_translation_m.map(n).join(" "),
                pr.sigma_rotation_deg.map(n).join(" ")
            );
        }
        walk(cal, children, &e.child, depth + 1, seen, out);
    }
}
