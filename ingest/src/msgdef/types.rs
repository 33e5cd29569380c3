//! The data model of a ROS message definition, shared by the ROS1 `.msg`, ROS2 `.msg` and
//! ROS2 `.idl` parsers.

use std::fmt;

/// Which ROS generation a definition belongs to. It decides how bare names resolve (`Header`,
/// `time`), what `byte` means and whether an empty message carries a placeholder byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dialect {
    /// ROS1 (`time` and `duration` are primitives, `byte` is int8, `Header` has `seq`).
    Ros1,
    /// ROS2 (`builtin_interfaces/msg/Time`, `byte` is an octet).
    Ros2,
}

/// A fully qualified type name, always held the ROS2 way: `package/msg/Name` (or `srv`,
/// `action` for those interface kinds).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct TypeName(String);

impl TypeName {
    /// Parses `pkg/Name`, `pkg/msg/Name` or `pkg::msg::Name` into the ROS2 spelling.
    pub fn parse(text: &str) -> Option<TypeName> {
        let text = text.trim();
        let parts: Vec<&str> = if text.contains("::") {
            text.split("::").collect()
        } else {
            text.split('/').collect()
        };
        let valid =
            |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        match parts.as_slice() {
            [pkg, name] if valid(pkg) && valid(name) => Some(TypeName(format!("{pkg}/msg/{name}"))),
            [pkg, kind, name] if valid(pkg) && valid(kind) && valid(name) => {
                Some(TypeName(format!("{pkg}/{kind}/{name}")))
            }
            _ => None,
        }
    }

    /// Builds a name from its package and short name (interface kind `msg`).
    pub fn new(package: &str, name: &str) -> TypeName {
        TypeName(format!("{package}/msg/{name}"))
    }

    /// The ROS2 spelling, `pkg/msg/Name`.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// The package part.
    pub fn package(&self) -> &str {
        self.0.split('/').next().unwrap_or("")
    }

    /// The short name, last part.
    pub fn short(&self) -> &str {
        self.0.rsplit('/').next().unwrap_or("")
    }

    /// The ROS1 spelling, `pkg/Name` (interface kind dropped when it is `msg`).
    pub fn ros1(&self) -> String {
        let mut parts = self.0.split('/');
        match (parts.next(), parts.next(), parts.next()) {
            (Some(p), Some("msg"), Some(n)) => format!("{p}/{n}"),
            _ => self.0.clone(),
        }
    }
}

impl fmt::Display for TypeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// The element type of a field, before resolution of nested names.
#[derive(Clone, Debug, PartialEq)]
pub enum BaseType {
    Bool,
    /// ROS1 `byte` (int8) / ROS2 `byte` (octet, uint8).
    Byte,
    /// `char` (uint8 in both generations).
    Char,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64,
    /// `string` or `string<=N`.
    String(Option<u32>),
    /// `wstring` or `wstring<=N`.
    WString(Option<u32>),
    /// ROS1 primitive `time`.
    Time,
    /// ROS1 primitive `duration`.
    Duration,
    /// A nested message.
    Complex(TypeName),
}

impl BaseType {
    /// The primitive named `word`, if it is one (`time`/`duration` only in ROS1).
    pub fn primitive(word: &str, dialect: Dialect) -> Option<BaseType> {
        Some(match word {
            "bool" | "boolean" => BaseType::Bool,
            "byte" | "octet" => BaseType::Byte,
            "char" => BaseType::Char,
            "int8" => BaseType::Int8,
            "uint8" => BaseType::UInt8,
            "int16" => BaseType::Int16,
            "uint16" => BaseType::UInt16,
            "int32" => BaseType::Int32,
            "uint32" => BaseType::UInt32,
            "int64" => BaseType::Int64,
            "uint64" => BaseType::UInt64,
            "float32" => BaseType::Float32,
            "float64" => BaseType::Float64,
            "string" => BaseType::String(None),
            "wstring" => BaseType::WString(None),
            "time" if dialect == Dialect::Ros1 => BaseType::Time,
            "duration" if dialect == Dialect::Ros1 => BaseType::Duration,
            _ => return None,
        })
    }

    /// The spelling in a `.msg` file of the given dialect.
    pub fn msg_spelling(&self, dialect: Dialect) -> String {
        match self {
            BaseType::Bool => "bool".into(),
            BaseType::Byte => "byte".into(),
            BaseType::Char => "char".into(),
            BaseType::Int8 => "int8".into(),
            BaseType::UInt8 => "uint8".into(),
            BaseType::Int16 => "int16".into(),
            BaseType::UInt16 => "uint16".into(),
            BaseType::Int32 => "int32".into(),
            BaseType::UInt32 => "uint32".into(),
            BaseType::Int64 => "int64".into(),
            BaseType::UInt64 => "uint64".into(),
            BaseType::Float32 => "float32".into(),
            BaseType::Float64 => "float64".into(),
            BaseType::String(None) => "string".into(),
            BaseType::String(Some(n)) => format!("string<={n}"),
            BaseType::WString(None) => "wstring".into(),
            BaseType::WString(Some(n)) => format!("wstring<={n}"),
            BaseType::Time => "time".into(),
            BaseType::Duration => "duration".into(),
            BaseType::Complex(name) => match dialect {
                Dialect::Ros1 => name.ros1(),
                Dialect::Ros2 => {
                    let mut p = name.as_str().split('/');
                    match (p.next(), p.next(), p.next()) {
                        (Some(pkg), Some(_), Some(n)) => format!("{pkg}/{n}"),
                        _ => name.to_string(),
                    }
                }
            },
        }
    }
}

/// How many elements a field holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arity {
    /// One value.
    Single,
    /// `T[N]`: exactly N, no length on the wire.
    Fixed(u32),
    /// `T[]`: a length prefix, any count.
    Dynamic,
    /// `T[<=N]`: a length prefix, at most N.
    Bounded(u32),
}

/// One field of a message.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldDef {
    pub name: String,
    pub base: BaseType,
    pub arity: Arity,
    /// ROS2 default value as written, if any.
    pub default: Option<String>,
}

/// A constant declared in a message (`uint8 FLOAT32=7`).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstantDef {
    pub name: String,
    pub base: BaseType,
    pub value: String,
}

/// One message type: its name, fields in wire order, and constants.
#[derive(Clone, Debug, PartialEq)]
pub struct MsgDef {
    pub name: TypeName,
    pub fields: Vec<FieldDef>,
    pub constants: Vec<ConstantDef>,
}
