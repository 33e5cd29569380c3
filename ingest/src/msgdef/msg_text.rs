//! Parser for `.msg` text: ROS1 message definitions (with their `MSG:` dependency sections, as
//! ROS1 connection headers and `ros1msg` MCAP schemas carry them) and ROS2 `.msg` text (as
//! `ros2msg` MCAP schemas and rosbag2 message-definition tables carry them).

use super::types::{Arity, BaseType, ConstantDef, Dialect, FieldDef, MsgDef, TypeName};
use super::DefinitionError;

/// Parses a definition text with its dependency sections. The first section defines `main`;
/// each later section starts after a line of `=` with `MSG: pkg/Name`.
pub fn parse_msg_sections(
    main: &TypeName,
    text: &str,
    dialect: Dialect,
) -> Result<Vec<MsgDef>, DefinitionError> {
    let mut defs = Vec::new();
    let mut current = main.clone();
    let mut body = String::new();
    let mut body_start = 1usize;
    let mut lines = text.lines().enumerate().peekable();
    while let Some((index, line)) = lines.next() {
        let trimmed = line.trim();
        if trimmed.len() >= 3 && trimmed.chars().all(|c| c == '=') {
            defs.push(parse_msg(&current, &body, dialect, body_start)?);
            body.clear();
            // The next non-empty line names the section's type.
            let mut header = None;
            for (hindex, hline) in lines.by_ref() {
                if !hline.trim().is_empty() {
                    header = Some((hindex, hline.trim()));
                    break;
                }
            }
            let (hindex, hline) = header.ok_or_else(|| DefinitionError {
                type_name: main.to_string(),
                line: index + 1,
                what: "a `MSG: pkg/Name` line after the separator".into(),
            })?;
            let name = hline
                .strip_prefix("MSG:")
                .and_then(TypeName::parse)
                .ok_or_else(|| DefinitionError {
                    type_name: main.to_string(),
                    line: hindex + 1,
                    what: format!("a `MSG: pkg/Name` line, found `{hline}`"),
                })?;
            current = name;
            body_start = hindex + 2;
            continue;
        }
        body.push_str(line);
        body.push('\n');
    }
    defs.push(parse_msg(&current, &body, dialect, body_start)?);
    Ok(defs)
}

/// Parses one message body (no sections). `first_line` numbers its first line in messages.
pub fn parse_msg(
    name: &TypeName,
    text: &str,
    dialect: Dialect,
    first_line: usize,
) -> Result<MsgDef, DefinitionError> {
    let mut def = MsgDef {
        name: name.clone(),
        fields: Vec::new(),
        constants: Vec::new(),
    };
    for (index, raw) in text.lines().enumerate() {
        let line_no = first_line + index;
        let err = |what: String| DefinitionError {
            type_name: name.to_string(),
            line: line_no,
            what,
        };
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (type_word, rest) = split_word(line);
        let rest = rest.trim_start();
        if rest.is_empty() {
            return Err(err(format!("a field name after the type `{type_word}`")));
        }
        let (base, arity) = parse_type(type_word, name, dialect).map_err(err)?;
        // Constant: `TYPE NAME=value` (value runs to the end of the line for strings).
        if let Some(eq) = constant_split(rest) {
            let cname = rest[..eq].trim();
            let value_raw = &rest[eq + 1..];
            let value = if matches!(base, BaseType::String(_) | BaseType::WString(_)) {
                value_raw.trim().to_string()
            } else {
                strip_comment(value_raw).trim().to_string()
            };
            if !is_identifier(cname) {
                return Err(err(format!("a constant name, found `{cname}`")));
            }
            def.constants.push(ConstantDef {
                name: cname.to_string(),
                base,
                value,
            });
            continue;
        }
        let rest = strip_comment(rest).trim();
        let (field_name, default) = split_word(rest);
        if !is_identifier(field_name) {
            return Err(err(format!("a field name, found `{field_name}`")));
        }
        let default = default.trim();
        def.fields.push(FieldDef {
            name: field_name.to_string(),
            base,
            arity,
            default: (!default.is_empty()).then(|| default.to_string()),
        });
    }
    if dialect == Dialect::Ros2 && def.fields.is_empty() {
        // rosidl gives every empty message one placeholder byte, and CDR carries it.
        def.fields.push(FieldDef {
            name: "structure_needs_at_least_one_member".into(),
            base: BaseType::UInt8,
            arity: Arity::Single,
            default: None,
        });
    }
    Ok(def)
}

fn split_word(s: &str) -> (&str, &str) {
    match s.find(char::is_whitespace) {
        Some(i) => (&s[..i], &s[i..]),
        None => (s, ""),
    }
}

fn strip_comment(s: &str) -> &str {
    match s.find('#') {
        Some(i) => &s[..i],
        None => s,
    }
}

/// Position of the `=` of a constant, when the text before it is a bare name (a default value
/// such as `"a=b"` after a field name is not a constant).
fn constant_split(rest: &str) -> Option<usize> {
    let eq = rest.find('=')?;
    let before = rest[..eq].trim();
    (is_identifier(before) && !before.contains(char::is_whitespace)).then_some(eq)
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Parses a type word such as `float64[9]`, `string<=10[<=3]`, `Header`, `geometry_msgs/Point[]`.
fn parse_type(word: &str, owner: &TypeName, dialect: Dialect) -> Result<(BaseType, Arity), String> {
    let (elem, arity) = match word.find('[') {
        Some(open) => {
            let close = word
                .rfind(']')
                .filter(|&c| c > open && c == word.len() - 1)
                .ok_or_else(|| format!("a closing `]` in `{word}`"))?;
            let inner = word[open + 1..close].trim();
            let arity = if inner.is_empty() {
                Arity::Dynamic
            } else if let Some(bound) = inner.strip_prefix("<=") {
                Arity::Bounded(parse_count(bound, word)?)
            } else {
                Arity::Fixed(parse_count(inner, word)?)
            };
            (&word[..open], arity)
        }
        None => (word, Arity::Single),
    };
    let base = parse_base(elem, owner, dialect)?;
    Ok((base, arity))
}

fn parse_count(s: &str, word: &str) -> Result<u32, String> {
    s.trim()
        .parse::<u32>()
        .map_err(|_| format!("an array size in `{word}`"))
}

fn parse_base(elem: &str, owner: &TypeName, dialect: Dialect) -> Result<BaseType, String> {
    if let Some((kind, bound)) = elem.split_once("<=") {
        let bound = bound
            .parse::<u32>()
            .map_err(|_| format!("a string bound in `{elem}`"))?;
        return match kind {
            "string" => Ok(BaseType::String(Some(bound))),
            "wstring" => Ok(BaseType::WString(Some(bound))),
            _ => Err(format!("`<=` only after string or wstring, found `{elem}`")),
        };
    }
    if let Some(prim) = BaseType::primitive(elem, dialect) {
        return Ok(prim);
    }
    match (elem, dialect) {
        ("time", Dialect::Ros2) => {
            return Ok(BaseType::Complex(TypeName::new(
                "builtin_interfaces",
                "Time",
            )))
        }
        ("duration", Dialect::Ros2) => {
            return Ok(BaseType::Complex(TypeName::new(
                "builtin_interfaces",
                "Duration",
            )))
        }
        // A bare `Header` always means std_msgs' (genmsg and rosidl agree).
        ("Header", _) => return Ok(BaseType::Complex(TypeName::new("std_msgs", "Header"))),
        _ => {}
    }
    if elem.contains('/') {
        return TypeName::parse(elem)
            .map(BaseType::Complex)
            .ok_or_else(|| format!("a type name, found `{elem}`"));
    }
    if is_identifier(elem) {
        return Ok(BaseType::Complex(TypeName::new(owner.package(), elem)));
    }
    Err(format!("a type, found `{elem}`"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> TypeName {
        TypeName::parse(s).expect("valid name")
    }

    #[test]
    fn ros1_sections_with_constants_and_header() {
        let text = "Header header\nuint32 height # rows\nPointField[] fields\nuint8[] data\n\
                    ================================================================================\n\
                    MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n\
                    ================================================================================\n\
                    MSG: sensor_msgs/PointField\nuint8 FLOAT32 = 7\nstring name\nuint32 offset\n";
        let defs = parse_msg_sections(&name("sensor_msgs/PointCloud2"), text, Dialect::Ros1)
            .expect("parses");
        assert_eq!(defs.len(), 3);
        assert_eq!(
            defs[0].fields[0].base,
            BaseType::Complex(name("std_msgs/Header"))
        );
        assert_eq!(
            defs[0].fields[2].base,
            BaseType::Complex(name("sensor_msgs/PointField"))
        );
        assert_eq!(defs[0].fields[2].arity, Arity::Dynamic);
        assert_eq!(defs[1].fields[1].base, BaseType::Time);
        assert_eq!(defs[2].constants[0].name, "FLOAT32");
        assert_eq!(defs[2].constants[0].value, "7");
    }

    #[test]
    fn ros2_bounds_defaults_and_empty() {
        let text =
            "string<=10 name \"hi\"\nint32[<=5] values [1, 2]\nfloat64[9] k\nstring S='a#b'\n";
        let def = parse_msg(&name("pkg/msg/T"), text, Dialect::Ros2, 1).expect("parses");
        assert_eq!(def.fields[0].base, BaseType::String(Some(10)));
        assert_eq!(def.fields[0].default.as_deref(), Some("\"hi\""));
        assert_eq!(def.fields[1].arity, Arity::Bounded(5));
        assert_eq!(def.fields[2].arity, Arity::Fixed(9));
        assert_eq!(def.constants[0].value, "'a#b'");
        let empty = parse_msg(&name("std_msgs/msg/Empty"), "# nothing\n", Dialect::Ros2, 1)
            .expect("parses");
        assert_eq!(empty.fields.len(), 1);
    }

    #[test]
    fn errors_name_the_line() {
        let err = parse_msg(
            &name("p/msg/T"),
            "int32 a\nfloat64[x] b\n",
            Dialect::Ros2,
            1,
        )
        .expect_err("bad size");
        assert_eq!(err.line, 2);
        assert!(err.what.contains("array size"), "{}", err.what);
        let err = parse_msg(&name("p/msg/T"), "int32\n", Dialect::Ros2, 1).expect_err("no name");
        assert!(err.what.contains("field name"), "{}", err.what);
    }
}
