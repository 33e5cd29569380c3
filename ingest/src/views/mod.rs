//! Typed, zero-copy views of the sensor messages the pipeline uses, built on a decoded
//! [`Value`]: image bytes, cloud bytes and Livox points stay borrowed from the payload. Views
//! accept both ROS generations (`Header.seq`, primitive `time`, `D`/`d` spellings).

mod cloud;
mod image;
mod motion;

pub use cloud::{LivoxCustomView, LivoxPoint, PointCloud2View, PointFieldView};
pub use image::{CameraInfoView, CompressedImageView, ImageView};
pub use motion::{
    ImuView, NavSatFixView, OdometryView, TfMessageView, TransformView, TwistStampedView,
};

use crate::codec::{decode, Encoding, Value};
use crate::msgdef::{Elem, Schema};

/// A message that is not the type (or shape) a view expects.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ViewError {
    #[error("a {expected} message, found {found}")]
    WrongType {
        expected: &'static str,
        found: String,
    },
    #[error("field `{field}` of {type_name}: expected {what}")]
    Field {
        type_name: String,
        field: String,
        what: String,
    },
    #[error(transparent)]
    Decode(#[from] crate::codec::DecodeError),
}

/// A struct value with its type, for field access by name.
#[derive(Clone, Copy)]
pub(crate) struct StructRef<'s, 'v, 'a> {
    schema: &'s Schema,
    ty: usize,
    fields: &'v [Value<'a>],
}

impl<'s, 'v, 'a> StructRef<'s, 'v, 'a> {
    pub(crate) fn root(
        schema: &'s Schema,
        value: &'v Value<'a>,
        expected: &'static str,
    ) -> Result<Self, ViewError> {
        let found = schema.root_name();
        let short = format!("{}/{}", found.package(), found.short());
        if short != expected
            && !(expected.ends_with("/CustomMsg")
                && short.ends_with("/CustomMsg")
                && short.starts_with("livox_ros_driver"))
        {
            return Err(ViewError::WrongType {
                expected,
                found: found.to_string(),
            });
        }
        let fields = value.as_struct().ok_or_else(|| ViewError::WrongType {
            expected,
            found: "a non-struct value".into(),
        })?;
        Ok(StructRef {
            schema,
            ty: 0,
            fields,
        })
    }

    fn err(&self, field: &str, what: impl Into<String>) -> ViewError {
        ViewError::Field {
            type_name: self.schema.types[self.ty].name.to_string(),
            field: field.into(),
            what: what.into(),
        }
    }

    /// The value of the first field named one of `names`.
    pub(crate) fn get(&self, names: &[&str]) -> Result<(&'v Value<'a>, Elem), ViewError> {
        let t = &self.schema.types[self.ty];
        for n in names {
            if let Some(i) = t.fields.iter().position(|f| f.name == *n) {
                return Ok((&self.fields[i], t.fields[i].elem));
            }
        }
        Err(self.err(names[0], "the field to be present"))
    }

    pub(crate) fn child(&self, names: &[&str]) -> Result<StructRef<'s, 'v, 'a>, ViewError> {
        let (v, elem) = self.get(names)?;
        match (v, elem) {
            (Value::Struct(fields), Elem::Struct(ty)) => Ok(StructRef {
                schema: self.schema,
                ty,
                fields,
            }),
            _ => Err(self.err(names[0], "a nested message")),
        }
    }

    pub(crate) fn f64(&self, names: &[&str]) -> Result<f64, ViewError> {
        self.get(names)?
            .0
            .as_f64()
            .ok_or_else(|| self.err(names[0], "a number"))
    }

    pub(crate) fn u32(&self, names: &[&str]) -> Result<u32, ViewError> {
        let v = self
            .get(names)?
            .0
            .as_int()
            .ok_or_else(|| self.err(names[0], "an integer"))?;
        u32::try_from(v).map_err(|_| self.err(names[0], format!("a u32, found {v}")))
    }

    pub(crate) fn int(&self, names: &[&str]) -> Result<i128, ViewError> {
        self.get(names)?
            .0
            .as_int()
            .ok_or_else(|| self.err(names[0], "an integer"))
    }

    pub(crate) fn bool(&self, names: &[&str]) -> Result<bool, ViewError> {
        Ok(self.int(names)? != 0)
    }

    pub(crate) fn string(&self, names: &[&str]) -> Result<String, ViewError> {
        Ok(self
            .get(names)?
            .0
            .as_str()
            .ok_or_else(|| self.err(names[0], "a string"))?
            .to_string())
    }

    /// A uint8 array, borrowed from the payload.
    pub(crate) fn bytes(&self, names: &[&str]) -> Result<&'a [u8], ViewError> {
        self.get(names)?
            .0
            .payload_bytes()
            .ok_or_else(|| self.err(names[0], "a uint8 array borrowed from the payload"))
    }

    pub(crate) fn f64s<const N: usize>(&self, names: &[&str]) -> Result<[f64; N], ViewError> {
        let v = self.f64_vec(names)?;
        v.try_into()
            .map_err(|v: Vec<f64>| self.err(names[0], format!("{N} numbers, found {}", v.len())))
    }

    pub(crate) fn f64_vec(&self, names: &[&str]) -> Result<Vec<f64>, ViewError> {
        match self.get(names)?.0 {
            Value::Prims(p) => p.to_f64_vec().ok_or_else(|| self.err(names[0], "numbers")),
            Value::Array(items) => items
                .iter()
                .map(|v| v.as_f64().ok_or_else(|| self.err(names[0], "numbers")))
                .collect(),
            _ => Err(self.err(names[0], "an array of numbers")),
        }
    }

    pub(crate) fn vector3(&self, names: &[&str]) -> Result<[f64; 3], ViewError> {
        let c = self.child(names)?;
        Ok([c.f64(&["x"])?, c.f64(&["y"])?, c.f64(&["z"])?])
    }

    pub(crate) fn quaternion(&self, names: &[&str]) -> Result<[f64; 4], ViewError> {
        let c = self.child(names)?;
        Ok([
            c.f64(&["x"])?,
            c.f64(&["y"])?,
            c.f64(&["z"])?,
            c.f64(&["w"])?,
        ])
    }

    pub(crate) fn items(
        &self,
        names: &[&str],
    ) -> Result<(Vec<StructRef<'s, 'v, 'a>>, usize), ViewError> {
        let (v, elem) = self.get(names)?;
        let Elem::Struct(ty) = elem else {
            return Err(self.err(names[0], "an array of messages"));
        };
        match v {
            Value::Array(items) => {
                let refs = items
                    .iter()
                    .map(|it| match it {
                        Value::Struct(fields) => Ok(StructRef {
                            schema: self.schema,
                            ty,
                            fields,
                        }),
                        _ => Err(self.err(names[0], "messages")),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok((refs, ty))
            }
            _ => Err(self.err(names[0], "an array of messages")),
        }
    }
}

/// A `std_msgs/Header`.
#[derive(Clone, Debug, PartialEq)]
pub struct Header {
    /// ROS1 only.
    pub seq: Option<u32>,
    /// The stamp in nanoseconds since the epoch.
    pub stamp_ns: i64,
    pub frame_id: String,
}

pub(crate) fn stamp_ns(v: &Value<'_>) -> Option<i64> {
    match v {
        Value::Time { sec, nsec } => Some(i64::from(*sec) * 1_000_000_000 + i64::from(*nsec)),
        // A stamp of a custom type (two integers, say int64 sec): checked, as such a definition
        // can hold any 64-bit value.
        Value::Struct(f) if f.len() == 2 => i64::try_from(f[0].as_int()?)
            .ok()?
            .checked_mul(1_000_000_000)?
            .checked_add(i64::try_from(f[1].as_int()?).ok()?),
        _ => None,
    }
}

pub(crate) fn header(s: &StructRef<'_, '_, '_>) -> Result<Header, ViewError> {
    let h = s.child(&["header"])?;
    let seq = h
        .get(&["seq"])
        .ok()
        .and_then(|(v, _)| v.as_int())
        .and_then(|v| u32::try_from(v).ok());
    let (stamp, _) = h.get(&["stamp"])?;
    let stamp_ns = stamp_ns(stamp).ok_or_else(|| h.err("stamp", "a time"))?;
    Ok(Header {
        seq,
        stamp_ns,
        frame_id: h.string(&["frame_id"])?,
    })
}

/// The `header` field of any message that has one (sensor messages, odometry...), in
/// either ROS generation.
pub fn message_header(schema: &Schema, value: &Value<'_>) -> Option<Header> {
    let root = schema.root();
    let hi = root.fields.iter().position(|f| f.name == "header")?;
    let Elem::Struct(ht) = root.fields[hi].elem else {
        return None;
    };
    let fields = value.as_struct()?.get(hi)?.as_struct()?;
    let h = StructRef {
        schema,
        ty: ht,
        fields,
    };
    let seq = h
        .get(&["seq"])
        .ok()
        .and_then(|(v, _)| v.as_int())
        .and_then(|v| u32::try_from(v).ok());
    let stamp_ns = stamp_ns(h.get(&["stamp"]).ok()?.0)?;
    Some(Header {
        seq,
        stamp_ns,
        frame_id: h.string(&["frame_id"]).ok()?,
    })
}

/// A view that can be built from a decoded message.
pub trait MessageView<'a>: Sized {
    /// The type it reads, `pkg/Name`.
    const TYPE: &'static str;
    /// Builds the view over a decoded message.
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError>;
}

/// Decodes `data` and builds the view in one step.
pub fn view<'a, V: MessageView<'a>>(
    schema: &Schema,
    data: &'a [u8],
    encoding: Encoding,
) -> Result<V, ViewError> {
    let value = decode(schema, data, encoding)?;
    V::from_value(schema, &value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn custom_stamps_beyond_i64_nanoseconds_are_no_stamp() {
        let ok = Value::Struct(vec![Value::I32(5), Value::U32(7)]);
        assert_eq!(stamp_ns(&ok), Some(5_000_000_007));
        let far = Value::Struct(vec![Value::I64(i64::MAX / 1000), Value::U32(0)]);
        assert_eq!(stamp_ns(&far), None);
        let huge = Value::Struct(vec![Value::U64(u64::MAX), Value::U32(0)]);
        assert_eq!(stamp_ns(&huge), None);
    }
}
