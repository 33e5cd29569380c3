//! A URDF fragment: one `<link>` per frame and one fixed `<joint>` per transform, with
//! `<origin xyz="x y z" rpy="roll pitch yaw"/>` (radians, R = Rz(yaw) Ry(pitch) Rx(roll)).
//! URDF carries no camera models; it needs a tree (each frame the child of one joint).

use std::collections::BTreeSet;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::yaml::write::number;
use crate::{CalibError, Calibration};

const URDF: &str = "URDF";

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Writes the links and fixed joints of `cal` inside `<robot name="{source}">`. Fails where
/// a frame is the child of two transforms (URDF is a tree).
pub fn write_urdf(cal: &Calibration) -> Result<String, CalibError> {
    let mut children = BTreeSet::new();
    for e in cal.graph.edges() {
        if !children.insert(e.child.as_str()) {
            return Err(CalibError::Export {
                format: URDF,
                reason: format!(
                    "frame `{}` is the child of two transforms; URDF needs a tree",
                    e.child
                ),
            });
        }
    }
    let name = if cal.source.is_empty() {
        "rig"
    } else {
        &cal.source
    };
    let mut out = format!(
        "<?xml version=\"1.0\"?>\n<!-- irispath calibration as URDF links and fixed joints (calib/README.md) -->\n<robot name=\"{}\">\n",
        escape(name)
    );
    for f in cal.graph.frames() {
        out += &format!("  <link name=\"{}\"/>\n", escape(&f));
    }
    for e in cal.graph.edges() {
        let t = e.child_in_parent.translation.vector;
        let (r, p, y) = e.child_in_parent.rotation.euler_angles();
        out += &format!(
            "  <joint name=\"{}\" type=\"fixed\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\n  </joint>\n",
            escape(&format!("{}_to_{}", e.parent, e.child)),
            escape(&e.parent),
            escape(&e.child),
            number(t.x), number(t.y), number(t.z),
            number(r), number(p), number(y)
        );
    }
    out += "</robot>\n";
    Ok(out)
}

/// One element's tag: name, attributes and the byte offset where it starts.
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
    at: usize,
    closing: bool,
}

fn line_of(text: &str, at: usize) -> usize {
    text[..at].matches('\n').count() + 1
}

fn err(text: &str, at: usize, key: &str, message: impl Into<String>) -> CalibError {
    CalibError::Format {
        format: URDF,
        line: Some(line_of(text, at)),
        key: key.to_owned(),
        message: message.into(),
    }
}

/// The tags of `text`, comments, declarations and text skipped.
fn tags(text: &str) -> Result<Vec<Tag>, CalibError> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(off) = text[i..].find('<') {
        let at = i + off;
        let rest = &text[at..];
        if rest.starts_with("<!--") {
            let end = rest
                .find("-->")
                .ok_or_else(|| err(text, at, "<!--", "an unterminated comment"))?;
            i = at + end + 3;
            continue;
        }
        let end = rest
            .find('>')
            .ok_or_else(|| err(text, at, "<", "an unterminated tag"))?;
        let inner = &rest[1..end];
        i = at + end + 1;
        if inner.starts_with('?') || inner.starts_with('!') {
            continue;
        }
        let closing = inner.starts_with('/');
        let inner = inner.trim_start_matches('/').trim_end_matches('/');
        let mut parts = inner.splitn(2, char::is_whitespace);
        let name = parts.next().unwrap_or("").to_owned();
        let mut attrs = Vec::new();
        let mut a = parts.next().unwrap_or("").trim();
        while !a.is_empty() {
            let eq = a.find('=').ok_or_else(|| {
                err(
                    text,
                    at,
                    &name,
                    format!("an attribute without a value: `{a}`"),
                )
            })?;
            let key = a[..eq].trim().to_owned();
            let v = a[eq + 1..].trim_start();
            let q = v
                .chars()
                .next()
                .filter(|c| *c == '"' || *c == '\'')
                .ok_or_else(|| {
                    err(
                        text,
                        at,
                        &name,
                        format!("attribute `{key}`: expected a quoted value"),
                    )
                })?;
            let close = v[1..].find(q).ok_or_else(|| {
                err(
                    text,
                    at,
                    &name,
                    format!("attribute `{key}`: unterminated value"),
                )
            })?;
            attrs.push((key, unescape(&v[1..1 + close])));
            a = v[close + 2..].trim_start();
        }
        out.push(Tag {
            name,
            attrs,
            at,
            closing,
        });
    }
    Ok(out)
}

impl Tag {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

fn three(text: &str, tag: &Tag, key: &str) -> Result<[f64; 3], CalibError> {
    let Some(v) = tag.attr(key) else {
        return Ok([0.0; 3]);
    };
    let n: Vec<f64> = v
        .split_whitespace()
        .map(|s| s.parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| {
            err(
                text,
                tag.at,
                &format!("origin {key}"),
                format!("expected 3 numbers, found `{v}`"),
            )
        })?;
    if n.len() != 3 {
        return Err(err(
            text,
            tag.at,
            &format!("origin {key}"),
            format!("expected 3 numbers, found {}", n.len()),
        ));
    }
    Ok([n[0], n[1], n[2]])
}

/// Reads the fixed joints of a URDF (links without joints carry nothing and are skipped).
pub fn read_urdf(text: &str) -> Result<Calibration, CalibError> {
    let tags = tags(text)?;
    let robot = tags
        .iter()
        .find(|t| t.name == "robot" && !t.closing)
        .ok_or_else(|| err(text, 0, "robot", "expected a <robot> element"))?;
    let mut cal = Calibration::new(robot.attr("name").unwrap_or("URDF"));
    let mut i = 0;
    while i < tags.len() {
        let t = &tags[i];
        i += 1;
        if t.name != "joint" || t.closing {
            continue;
        }
        let joint = t.attr("name").unwrap_or("");
        let key = format!("joint `{joint}`");
        match t.attr("type") {
            Some("fixed") => {}
            other => {
                return Err(err(
                    text,
                    t.at,
                    &key,
                    format!(
                    "expected type=\"fixed\" (a calibration has no moving joints), found {other:?}"
                ),
                ))
            }
        }
        let (mut parent, mut child, mut origin) = (None, None, None);
        while i < tags.len() && !(tags[i].name == "joint" && tags[i].closing) {
            let c = &tags[i];
            match c.name.as_str() {
                "parent" => parent = c.attr("link"),
                "child" => child = c.attr("link"),
                "origin" => origin = Some(c),
                _ => {}
            }
            i += 1;
        }
        let parent =
            parent.ok_or_else(|| err(text, t.at, &key, "missing <parent link=\"...\"/>"))?;
        let child = child.ok_or_else(|| err(text, t.at, &key, "missing <child link=\"...\"/>"))?;
        let (xyz, rpy) = match origin {
            Some(o) => (three(text, o, "xyz")?, three(text, o, "rpy")?),
            None => ([0.0; 3], [0.0; 3]),
        };
        let pose = Isometry3::from_parts(
            Translation3::new(xyz[0], xyz[1], xyz[2]),
            UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        );
        if cal.graph.edges().iter().any(|e| e.child == child) {
            return Err(err(
                text,
                t.at,
                &key,
                format!("link `{child}` is the child of two joints"),
            ));
        }
        cal.graph
            .try_insert(parent, child, pose)
            .map_err(|e| err(text, t.at, &key, e.to_string()))?;
    }
    Ok(cal)
}
