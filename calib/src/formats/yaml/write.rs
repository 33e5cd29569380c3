//! Writing the calibration YAML: a fixed layout, numbers in their shortest exact form.

use std::fmt::Write as _;

use super::{FORMAT_VERSION, MODEL_EQUIDISTANT, MODEL_NONE, MODEL_PLUMB_BOB};
use crate::{Calibration, CameraModel, Distortion};

/// Plain scalars YAML (1.1 or 1.2) would read as something other than a string.
const RESERVED_WORDS: &[&str] = &[
    "true", "false", "yes", "no", "on", "off", "y", "n", "null", "nan", "inf", "infinity",
];

/// Writes `cal` in the YAML format of the crate README. Deterministic: transforms in edge
/// order, cameras by frame name, every number in the shortest form that reads back exactly,
/// rotations always as quaternions (x y z w).
pub fn write_yaml(cal: &Calibration) -> String {
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_all(&mut out, cal);
    out
}

fn write_all(out: &mut String, cal: &Calibration) -> std::fmt::Result {
    writeln!(out, "# irispath rig calibration; format: calib/README.md")?;
    writeln!(out, "version: {FORMAT_VERSION}")?;
    writeln!(out, "rig: {}", scalar(&cal.source))?;
    if cal.graph.edges().is_empty() {
        writeln!(out, "transforms: []")?;
    } else {
        writeln!(out, "transforms:")?;
    }
    for edge in cal.graph.edges() {
        let t = edge.child_in_parent.translation.vector;
        let q = edge.child_in_parent.rotation.coords; // x y z w
        writeln!(out, "  - parent: {}", scalar(&edge.parent))?;
        writeln!(out, "    child: {}", scalar(&edge.child))?;
        writeln!(out, "    translation: {}", list(t.iter().copied()))?;
        writeln!(out, "    rotation: {}", list(q.iter().copied()))?;
        let first_with_child = cal
            .graph
            .edges()
            .iter()
            .position(|e| e.child == edge.child)
            .is_some_and(|i| std::ptr::eq(&cal.graph.edges()[i], edge));
        if let (Some(p), true) = (cal.provenance.get(&edge.child), first_with_child) {
            writeln!(out, "    provenance:")?;
            writeln!(out, "      method: {}", scalar(&p.method))?;
            writeln!(out, "      date: {}", scalar(&p.date))?;
            writeln!(
                out,
                "      sigma_translation_m: {}",
                list(p.sigma_translation_m)
            )?;
            writeln!(
                out,
                "      sigma_rotation_deg: {}",
                list(p.sigma_rotation_deg)
            )?;
        }
    }
    if cal.cameras.is_empty() {
        writeln!(out, "cameras: {{}}")?;
    } else {
        writeln!(out, "cameras:")?;
    }
    for (frame, camera) in &cal.cameras {
        writeln!(out, "  {}:", scalar(frame))?;
        write_camera(out, camera)?;
    }
    Ok(())
}

fn write_camera(out: &mut String, camera: &CameraModel) -> std::fmt::Result {
    let model = match camera.distortion {
        Distortion::None => MODEL_NONE,
        Distortion::PlumbBob { .. } => MODEL_PLUMB_BOB,
        Distortion::Equidistant { .. } => MODEL_EQUIDISTANT,
    };
    writeln!(out, "    width: {}", camera.width)?;
    writeln!(out, "    height: {}", camera.height)?;
    writeln!(out, "    model: {model}")?;
    writeln!(out, "    K: {}", list(camera.k_row_major()))?;
    writeln!(out, "    D: {}", list(camera.distortion.coefficients()))
}

/// A flow list `[a, b, c]`.
fn list(values: impl IntoIterator<Item = f64>) -> String {
    let items: Vec<String> = values.into_iter().map(number).collect();
    format!("[{}]", items.join(", "))
}

/// A float in the shortest form that parses back to the same bits (`1.0`, `0.45`, `1e-20`).
pub(crate) fn number(v: f64) -> String {
    if v.is_nan() {
        ".nan".to_owned()
    } else if v.is_infinite() {
        if v > 0.0 { ".inf" } else { "-.inf" }.to_owned()
    } else {
        format!("{v:?}")
    }
}

/// A string as a YAML scalar: plain where that is unambiguous, else double-quoted.
pub(crate) fn scalar(s: &str) -> String {
    let plain_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '-');
    let starts_well = s
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || c == '/');
    let reserved = RESERVED_WORDS.iter().any(|w| w.eq_ignore_ascii_case(s));
    if starts_well && !reserved && s.chars().all(plain_char) {
        return s.to_owned();
    }
    let mut quoted = String::with_capacity(s.len() + 2);
    quoted.push('"');
    for c in s.chars() {
        match c {
            '"' => quoted.push_str("\\\""),
            '\\' => quoted.push_str("\\\\"),
            c if c.is_control() || matches!(c, '\u{2028}' | '\u{2029}' | '\u{feff}') => {
                // Writing to a String cannot fail.
                let _ = write!(quoted, "\\u{:04x}", u32::from(c));
            }
            c => quoted.push(c),
        }
    }
    quoted.push('"');
    quoted
}
