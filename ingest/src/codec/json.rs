//! Decoded messages as JSON: field names from the definition, `uint8[]` as base64, other
//! arrays as JSON arrays, times as `{"sec", "nanosec"}`, non-finite floats as null.

use super::value::{PrimSlice, Value};
use crate::msgdef::{Elem, Prim, Schema};
use base64::Engine as _;
use serde::ser::{Error as _, SerializeMap, SerializeSeq, Serializer};
use serde::Serialize;

/// A value in its type context, serialisable with serde.
struct Json<'s, 'v, 'a> {
    schema: &'s Schema,
    elem: Elem,
    value: &'v Value<'a>,
}

impl Serialize for Json<'_, '_, '_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.value {
            Value::Bool(v) => s.serialize_bool(*v),
            Value::I8(v) => s.serialize_i8(*v),
            Value::U8(v) => s.serialize_u8(*v),
            Value::I16(v) => s.serialize_i16(*v),
            Value::U16(v) => s.serialize_u16(*v),
            Value::I32(v) => s.serialize_i32(*v),
            Value::U32(v) => s.serialize_u32(*v),
            Value::I64(v) => s.serialize_i64(*v),
            Value::U64(v) => s.serialize_u64(*v),
            Value::F32(v) => s.serialize_f32(*v),
            Value::F64(v) => s.serialize_f64(*v),
            Value::Time { sec, nsec } => {
                let mut m = s.serialize_map(Some(2))?;
                m.serialize_entry("sec", sec)?;
                m.serialize_entry("nanosec", nsec)?;
                m.end()
            }
            Value::Duration { sec, nsec } => {
                let mut m = s.serialize_map(Some(2))?;
                m.serialize_entry("sec", sec)?;
                m.serialize_entry("nanosec", nsec)?;
                m.end()
            }
            Value::String(v) => s.serialize_str(v),
            Value::Struct(fields) => {
                let Elem::Struct(ty) = self.elem else {
                    return Err(S::Error::custom("a struct value outside a struct field"));
                };
                let t = &self.schema.types[ty];
                let mut m = s.serialize_map(Some(fields.len()))?;
                for (f, v) in t.fields.iter().zip(fields) {
                    m.serialize_entry(
                        &f.name,
                        &Json {
                            schema: self.schema,
                            elem: f.elem,
                            value: v,
                        },
                    )?;
                }
                m.end()
            }
            Value::Array(items) => {
                let mut q = s.serialize_seq(Some(items.len()))?;
                for v in items {
                    q.serialize_element(&Json {
                        schema: self.schema,
                        elem: self.elem,
                        value: v,
                    })?;
                }
                q.end()
            }
            Value::Prims(p) => serialize_prims(p, s),
            Value::Packed(p) => {
                let mut q = s.serialize_seq(Some(p.count))?;
                for i in 0..p.count {
                    let v = p.get(self.schema, i).map_err(S::Error::custom)?;
                    q.serialize_element(&Json {
                        schema: self.schema,
                        elem: Elem::Struct(p.ty),
                        value: &v,
                    })?;
                }
                q.end()
            }
        }
    }
}

fn serialize_prims<S: Serializer>(p: &PrimSlice<'_>, s: S) -> Result<S::Ok, S::Error> {
    if p.prim == Prim::U8 {
        return s.serialize_str(&base64::engine::general_purpose::STANDARD.encode(&p.bytes));
    }
    let mut q = s.serialize_seq(Some(p.count))?;
    for i in 0..p.count {
        let v = p
            .get(i)
            .ok_or_else(|| S::Error::custom("array element out of range"))?;
        q.serialize_element(&Json {
            schema: &EMPTY,
            elem: Elem::Prim(p.prim),
            value: &v,
        })?;
    }
    q.end()
}

static EMPTY: Schema = Schema {
    dialect: crate::msgdef::Dialect::Ros2,
    types: Vec::new(),
};

/// One message as a JSON object: its fields, then `log_time_ns` (the record time).
pub fn message_json(
    schema: &Schema,
    value: &Value<'_>,
    log_time_ns: u64,
) -> Result<String, serde_json::Error> {
    struct Line<'s, 'v, 'a> {
        inner: Json<'s, 'v, 'a>,
        log_time_ns: u64,
    }
    impl Serialize for Line<'_, '_, '_> {
        fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
            let (Value::Struct(fields), Elem::Struct(ty)) = (self.inner.value, self.inner.elem)
            else {
                return Err(S::Error::custom("a message struct"));
            };
            let t = &self.inner.schema.types[ty];
            let mut m = s.serialize_map(Some(fields.len() + 1))?;
            for (f, v) in t.fields.iter().zip(fields) {
                m.serialize_entry(
                    &f.name,
                    &Json {
                        schema: self.inner.schema,
                        elem: f.elem,
                        value: v,
                    },
                )?;
            }
            m.serialize_entry("log_time_ns", &self.log_time_ns)?;
            m.end()
        }
    }
    serde_json::to_string(&Line {
        inner: Json {
            schema,
            elem: Elem::Struct(0),
            value,
        },
        log_time_ns,
    })
}

/// Any value of the schema's root type as a JSON value.
pub fn value_json(
    schema: &Schema,
    value: &Value<'_>,
) -> Result<serde_json::Value, serde_json::Error> {
    serde_json::to_value(Json {
        schema,
        elem: Elem::Struct(0),
        value,
    })
}
