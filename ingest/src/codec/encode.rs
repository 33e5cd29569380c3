//! Serialising a [`Value`] tree against a compiled schema (ROS1, or little-endian XCDR1 CDR),
//! for the writers.

use super::value::Value;
use super::Encoding;
use crate::msgdef::{Arity, CompiledField, Elem, Prim, Schema};

/// A value that does not fit its definition.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("field {path}: expected {what}")]
pub struct EncodeError {
    pub path: String,
    pub what: String,
}

struct Sink<'o> {
    out: &'o mut Vec<u8>,
    /// Start of the CDR body (after the encapsulation header); None for ROS1.
    cdr_origin: Option<usize>,
}

impl Sink<'_> {
    fn align(&mut self, a: usize) {
        if let Some(origin) = self.cdr_origin {
            let a = a.min(8);
            while !(self.out.len() - origin).is_multiple_of(a) {
                self.out.push(0);
            }
        }
    }
    fn put(&mut self, bytes: &[u8], align: usize) {
        self.align(align);
        self.out.extend_from_slice(bytes);
    }
    fn u32(&mut self, v: u32) {
        self.put(&v.to_le_bytes(), 4);
    }
}

/// Serialises `value` (a struct of the schema's root type).
pub fn encode(
    schema: &Schema,
    value: &Value<'_>,
    encoding: Encoding,
) -> Result<Vec<u8>, EncodeError> {
    let mut out = Vec::new();
    encode_into(schema, value, encoding, &mut out)?;
    Ok(out)
}

/// Serialises `value`, appending to `out`.
pub fn encode_into(
    schema: &Schema,
    value: &Value<'_>,
    encoding: Encoding,
    out: &mut Vec<u8>,
) -> Result<(), EncodeError> {
    let cdr_origin = match encoding {
        Encoding::Ros1 => None,
        Encoding::Cdr => {
            out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
            Some(out.len())
        }
    };
    let mut sink = Sink { out, cdr_origin };
    put_struct(schema, 0, value, &mut sink).map_err(|(path, what)| EncodeError { path, what })
}

type Fail = (String, String);

fn fail(what: impl Into<String>) -> Fail {
    (String::new(), what.into())
}

fn within(segment: &str, (path, what): Fail) -> Fail {
    let path = if path.is_empty() {
        segment.to_string()
    } else if path.starts_with('[') {
        format!("{segment}{path}")
    } else {
        format!("{segment}.{path}")
    };
    (path, what)
}

fn put_struct(
    schema: &Schema,
    ty: usize,
    value: &Value<'_>,
    sink: &mut Sink<'_>,
) -> Result<(), Fail> {
    let t = &schema.types[ty];
    let fields = match value {
        Value::Struct(f) => f,
        other => return Err(fail(format!("a {} struct, found {other:?}", t.name))),
    };
    if fields.len() != t.fields.len() {
        return Err(fail(format!(
            "{} fields for {}, found {}",
            t.fields.len(),
            t.name,
            fields.len()
        )));
    }
    for (f, v) in t.fields.iter().zip(fields) {
        put_field(schema, f, v, sink).map_err(|e| within(&f.name, e))?;
    }
    Ok(())
}

fn put_field(
    schema: &Schema,
    f: &CompiledField,
    v: &Value<'_>,
    sink: &mut Sink<'_>,
) -> Result<(), Fail> {
    if f.arity == Arity::Single {
        return put_one(schema, f.elem, v, sink);
    }
    let count = match v {
        Value::Array(items) => items.len(),
        Value::Prims(p) => p.count,
        other => return Err(fail(format!("an array, found {other:?}"))),
    };
    match f.arity {
        Arity::Fixed(n) if count != n as usize => {
            return Err(fail(format!("exactly {n} elements, found {count}")))
        }
        Arity::Bounded(n) if count > n as usize => {
            return Err(fail(format!("at most {n} elements, found {count}")))
        }
        Arity::Dynamic | Arity::Bounded(_) => {
            let n = u32::try_from(count).map_err(|_| fail("an array shorter than 2^32"))?;
            sink.u32(n);
        }
        _ => {}
    }
    match v {
        Value::Prims(p) => {
            let Elem::Prim(want) = f.elem else {
                return Err(fail("an array of structs or strings, found primitives"));
            };
            if p.prim != want || p.big_endian {
                return Err(fail(format!(
                    "little-endian {} elements, found {:?}",
                    want.name(),
                    p.prim
                )));
            }
            if count > 0 {
                sink.put(&p.bytes, want.align());
            }
            Ok(())
        }
        Value::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                put_one(schema, f.elem, item, sink).map_err(|e| within(&format!("[{k}]"), e))?;
            }
            Ok(())
        }
        _ => Err(fail("an array")),
    }
}

fn put_one(schema: &Schema, elem: Elem, v: &Value<'_>, sink: &mut Sink<'_>) -> Result<(), Fail> {
    match elem {
        Elem::Struct(i) => put_struct(schema, i, v, sink),
        Elem::String(bound) => {
            let s = v
                .as_str()
                .ok_or_else(|| fail(format!("a string, found {v:?}")))?;
            if let Some(b) = bound {
                if s.len() > b as usize {
                    return Err(fail(format!(
                        "a string of at most {b} bytes, found {}",
                        s.len()
                    )));
                }
            }
            match sink.cdr_origin {
                None => {
                    sink.u32(len32(s.len())?);
                    sink.out.extend_from_slice(s.as_bytes());
                }
                Some(_) => {
                    sink.u32(len32(s.len() + 1)?);
                    sink.out.extend_from_slice(s.as_bytes());
                    sink.out.push(0);
                }
            }
            Ok(())
        }
        Elem::WString(_) => {
            let s = v
                .as_str()
                .ok_or_else(|| fail(format!("a string, found {v:?}")))?;
            let units: Vec<u16> = s.encode_utf16().collect();
            sink.u32(len32(units.len())?);
            for u in units {
                sink.out.extend_from_slice(&u.to_le_bytes());
            }
            Ok(())
        }
        Elem::Prim(p) => put_prim(p, v, sink),
    }
}

fn len32(n: usize) -> Result<u32, Fail> {
    u32::try_from(n).map_err(|_| fail("a length below 2^32"))
}

fn put_prim(p: Prim, v: &Value<'_>, sink: &mut Sink<'_>) -> Result<(), Fail> {
    let mismatch = || fail(format!("a {} value, found {v:?}", p.name()));
    match (p, v) {
        (Prim::Bool, Value::Bool(b)) => sink.put(&[u8::from(*b)], 1),
        (Prim::I8, Value::I8(x)) => sink.put(&x.to_le_bytes(), 1),
        (Prim::U8, Value::U8(x)) => sink.put(&[*x], 1),
        (Prim::I16, Value::I16(x)) => sink.put(&x.to_le_bytes(), 2),
        (Prim::U16, Value::U16(x)) => sink.put(&x.to_le_bytes(), 2),
        (Prim::I32, Value::I32(x)) => sink.put(&x.to_le_bytes(), 4),
        (Prim::U32, Value::U32(x)) => sink.put(&x.to_le_bytes(), 4),
        (Prim::I64, Value::I64(x)) => sink.put(&x.to_le_bytes(), 8),
        (Prim::U64, Value::U64(x)) => sink.put(&x.to_le_bytes(), 8),
        (Prim::F32, Value::F32(x)) => sink.put(&x.to_le_bytes(), 4),
        (Prim::F64, Value::F64(x)) => sink.put(&x.to_le_bytes(), 8),
        (Prim::Time, Value::Time { sec, nsec }) => {
            sink.put(&sec.to_le_bytes(), 4);
            sink.put(&nsec.to_le_bytes(), 4);
        }
        (Prim::Duration, Value::Duration { sec, nsec }) => {
            sink.put(&sec.to_le_bytes(), 4);
            sink.put(&nsec.to_le_bytes(), 4);
        }
        _ => return Err(mismatch()),
    }
    Ok(())
}
