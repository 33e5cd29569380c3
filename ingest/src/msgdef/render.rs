//! Definitions back to text, for writers: the ROS1 `message_definition` and `md5sum` of a
//! connection header, and the ROS2 `.msg` text of `ros2msg` schemas and rosbag2
//! message-definition tables.

use super::schema::{Elem, Schema};
use super::types::{Arity, Dialect};
use md5::{Digest, Md5};

fn arity_suffix(arity: Arity) -> String {
    match arity {
        Arity::Single => String::new(),
        Arity::Fixed(n) => format!("[{n}]"),
        Arity::Dynamic => "[]".into(),
        Arity::Bounded(n) => format!("[<={n}]"),
    }
}

fn elem_spelling(schema: &Schema, elem: Elem, dialect: Dialect) -> String {
    match elem {
        Elem::Prim(p) => p.name().to_string(),
        Elem::String(None) => "string".into(),
        Elem::String(Some(n)) => format!("string<={n}"),
        Elem::WString(None) => "wstring".into(),
        Elem::WString(Some(n)) => format!("wstring<={n}"),
        Elem::Struct(i) => {
            let name = &schema.types[i].name;
            match dialect {
                Dialect::Ros1 => name.ros1(),
                Dialect::Ros2 => format!("{}/{}", name.package(), name.short()),
            }
        }
    }
}

fn body(schema: &Schema, index: usize, dialect: Dialect) -> String {
    let t = &schema.types[index];
    let mut out = String::new();
    for c in &t.constants {
        out.push_str(&format!(
            "{} {}={}\n",
            c.base.msg_spelling(dialect),
            c.name,
            c.value
        ));
    }
    for f in &t.fields {
        if dialect == Dialect::Ros2
            && f.name == "structure_needs_at_least_one_member"
            && t.fields.len() == 1
        {
            continue;
        }
        out.push_str(&format!(
            "{}{} {}\n",
            elem_spelling(schema, f.elem, dialect),
            arity_suffix(f.arity),
            f.name
        ));
    }
    out
}

/// Nested types in depth-first order of first use, as genmsg lists them.
fn dependency_order(schema: &Schema) -> Vec<usize> {
    fn visit(schema: &Schema, i: usize, seen: &mut Vec<usize>) {
        for f in &schema.types[i].fields {
            if let Elem::Struct(j) = f.elem {
                if !seen.contains(&j) {
                    seen.push(j);
                    visit(schema, j, seen);
                }
            }
        }
    }
    let mut seen = Vec::new();
    visit(schema, 0, &mut seen);
    seen
}

fn full_text(schema: &Schema, dialect: Dialect) -> String {
    let mut out = body(schema, 0, dialect);
    for i in dependency_order(schema) {
        let name = &schema.types[i].name;
        out.push_str(&"=".repeat(80));
        out.push('\n');
        let shown = match dialect {
            Dialect::Ros1 => name.ros1(),
            Dialect::Ros2 => format!("{}/{}", name.package(), name.short()),
        };
        out.push_str(&format!("MSG: {shown}\n"));
        out.push_str(&body(schema, i, dialect));
    }
    out
}

/// The `message_definition` of a ROS1 connection header (main text, then every dependency).
pub fn ros1_message_definition(schema: &Schema) -> String {
    full_text(schema, Dialect::Ros1)
}

/// The `ros2msg` text (main text, then every dependency after `MSG:` lines).
pub fn ros2_message_definition(schema: &Schema) -> String {
    full_text(schema, Dialect::Ros2)
}

/// The ROS1 MD5 sum of the schema's root type (genmsg's algorithm: constants, then fields
/// with nested types replaced by their own sums).
pub fn ros1_md5(schema: &Schema) -> String {
    let mut memo = vec![None; schema.types.len()];
    md5_of(schema, 0, &mut memo)
}

fn md5_of(schema: &Schema, index: usize, memo: &mut Vec<Option<String>>) -> String {
    if let Some(m) = &memo[index] {
        return m.clone();
    }
    let t = &schema.types[index];
    let mut lines = Vec::new();
    for c in &t.constants {
        lines.push(format!(
            "{} {}={}",
            c.base.msg_spelling(Dialect::Ros1),
            c.name,
            c.value
        ));
    }
    for f in &t.fields {
        match f.elem {
            Elem::Struct(j) => lines.push(format!("{} {}", md5_of(schema, j, memo), f.name)),
            e => lines.push(format!(
                "{}{} {}",
                elem_spelling(schema, e, Dialect::Ros1),
                arity_suffix(f.arity),
                f.name
            )),
        }
    }
    let digest = Md5::digest(lines.join("\n").as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    memo[index] = Some(hex.clone());
    hex
}

#[cfg(test)]
mod tests {
    use super::super::{Registry, TypeName};
    use super::*;

    fn ros1(name: &str) -> Schema {
        let reg = Registry::bundled();
        Schema::compile(
            &TypeName::parse(name).expect("name"),
            &[],
            &reg,
            Dialect::Ros1,
        )
        .expect("compiles")
    }

    #[test]
    fn md5_sums_match_ros1() {
        // Published sums of the ROS1 (Noetic) standard messages.
        assert_eq!(
            ros1_md5(&ros1("std_msgs/Header")),
            "2176decaecbce78abc3b96ef049fabed"
        );
        assert_eq!(
            ros1_md5(&ros1("sensor_msgs/Image")),
            "060021388200f6f0f447d0fcd9c64743"
        );
        assert_eq!(
            ros1_md5(&ros1("sensor_msgs/PointCloud2")),
            "1158d486dd51d683ce2f1be655c3c181"
        );
        assert_eq!(
            ros1_md5(&ros1("sensor_msgs/Imu")),
            "6a62c6daae103f4ff57a132d6f95cec2"
        );
        assert_eq!(
            ros1_md5(&ros1("nav_msgs/Odometry")),
            "cd5e73d190d741a2f92e81eda573aca7"
        );
        assert_eq!(
            ros1_md5(&ros1("tf2_msgs/TFMessage")),
            "94810edda583a504dfda3829e70d7eec"
        );
        assert_eq!(
            ros1_md5(&ros1("sensor_msgs/NavSatFix")),
            "2d3a8cd499b9b4a0249fb98fd05cfa48"
        );
    }

    #[test]
    fn full_text_lists_dependencies_once() {
        let text = ros1_message_definition(&ros1("nav_msgs/Odometry"));
        assert_eq!(text.matches("MSG: geometry_msgs/Pose\n").count(), 1);
        assert_eq!(text.matches("MSG: std_msgs/Header\n").count(), 1);
        assert!(
            text.starts_with("std_msgs/Header header\nstring child_frame_id\n"),
            "{text}"
        );
    }
}
