//! Message definitions: parsing (`.msg` for ROS1 and ROS2, `.idl`), the bundled standard set,
//! resolution into a compiled [`Schema`] per connection, and rendering back to text with the
//! ROS1 MD5 sum for writers.

mod idl;
mod msg_text;
mod registry;
mod render;
mod schema;
mod types;

pub use idl::parse_idl_sections;
pub use msg_text::{parse_msg, parse_msg_sections};
pub use registry::{MsgPathError, Registry};
pub use render::{ros1_md5, ros1_message_definition, ros2_message_definition};
pub use schema::{CompiledField, CompiledType, Elem, Prim, Schema, SchemaError};
pub use types::{Arity, BaseType, ConstantDef, Dialect, FieldDef, MsgDef, TypeName};

/// A definition text that does not parse: which type, which line, what was expected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("definition of {type_name}, line {line}: expected {what}")]
pub struct DefinitionError {
    pub type_name: String,
    pub line: usize,
    pub what: String,
}

/// How a definition text is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefinitionFormat {
    /// `.msg` text with `MSG:` sections (ROS1 connection headers, `ros1msg`, `ros2msg`).
    Msg,
    /// OMG IDL with `IDL:` sections (`ros2idl`).
    Idl,
}

/// Parses a definition text carried by a file into its message definitions, main type first.
pub fn parse_definition(
    main: &TypeName,
    text: &str,
    format: DefinitionFormat,
    dialect: Dialect,
) -> Result<Vec<MsgDef>, DefinitionError> {
    match format {
        DefinitionFormat::Msg if is_service_text(main, text) => {
            service_event_defs(main, text, dialect)
        }
        DefinitionFormat::Msg => parse_msg_sections(main, text, dialect),
        DefinitionFormat::Idl => parse_idl_sections(main, text),
    }
}

/// rosbag2 stores a service's `.srv` text (request `---` response) as the definition of its
/// `pkg/srv/Name_Event` topics.
fn is_service_text(main: &TypeName, text: &str) -> bool {
    main.as_str().split('/').nth(1) == Some("srv") && text.lines().any(|l| l.trim() == "---")
}

/// Builds `Name_Request`, `Name_Response` and the `Name_Event` wrapper rosidl generates
/// (`service_msgs/ServiceEventInfo info`, at most one request, at most one response).
fn service_event_defs(
    main: &TypeName,
    text: &str,
    dialect: Dialect,
) -> Result<Vec<MsgDef>, DefinitionError> {
    let pkg = main.package();
    let short = main.short();
    let service = short
        .strip_suffix("_Event")
        .or_else(|| short.strip_suffix("_Request"))
        .or_else(|| short.strip_suffix("_Response"))
        .unwrap_or(short);
    let name = |suffix: &str| {
        TypeName::parse(&format!("{pkg}/srv/{service}{suffix}")).unwrap_or_else(|| main.clone())
    };
    // Only the first `---` splits a service (actions would have two).
    let mut parts = text.splitn(2, "\n---");
    let request_text = parts.next().unwrap_or_default();
    let response_text = parts
        .next()
        .map(|r| r.trim_start_matches(|c| c != '\n').trim_start_matches('\n'))
        .unwrap_or_default();
    let request = parse_msg(&name("_Request"), request_text, dialect, 1)?;
    let response_line = request_text.lines().count() + 2;
    let response = parse_msg(&name("_Response"), response_text, dialect, response_line)?;
    let field = |n: &str, t: TypeName, arity| FieldDef {
        name: n.into(),
        base: BaseType::Complex(t),
        arity,
        default: None,
    };
    let event = MsgDef {
        name: name("_Event"),
        fields: vec![
            field(
                "info",
                TypeName::new("service_msgs", "ServiceEventInfo"),
                Arity::Single,
            ),
            field("request", request.name.clone(), Arity::Bounded(1)),
            field("response", response.name.clone(), Arity::Bounded(1)),
        ],
        constants: Vec::new(),
    };
    let mut defs = vec![event, request, response];
    if let Some(pos) = defs.iter().position(|d| &d.name == main) {
        defs.swap(0, pos);
    }
    Ok(defs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_event_from_srv_text() {
        let main = TypeName::parse("test_msgs/srv/BasicTypes_Event").expect("name");
        let defs = parse_definition(
            &main,
            "bool a\nstring s\n---\nint32 b\n",
            DefinitionFormat::Msg,
            Dialect::Ros2,
        )
        .expect("parses");
        assert_eq!(defs[0].name, main);
        assert_eq!(defs[0].fields[1].arity, Arity::Bounded(1));
        assert_eq!(defs[1].name.as_str(), "test_msgs/srv/BasicTypes_Request");
        assert_eq!(defs[1].fields.len(), 2);
        assert_eq!(defs[2].fields[0].name, "b");
    }
}
