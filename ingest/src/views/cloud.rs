//! Point clouds: `sensor_msgs/PointCloud2` and Livox `CustomMsg`, both zero-copy.

use super::{header, Header, MessageView, StructRef, ViewError};
use crate::codec::{Value, Wire};
use crate::msgdef::Schema;

/// One `sensor_msgs/PointField`.
#[derive(Clone, Debug, PartialEq)]
pub struct PointFieldView {
    pub name: String,
    pub offset: u32,
    pub datatype: u8,
    pub count: u32,
}

impl PointFieldView {
    /// Bytes of one element of the datatype (PointField constants 1..8).
    pub fn size(&self) -> Option<u32> {
        Some(match self.datatype {
            1 | 2 => 1,
            3 | 4 => 2,
            5..=7 => 4,
            8 => 8,
            _ => return None,
        })
    }
}

/// `sensor_msgs/PointCloud2`: the point bytes borrow the payload.
#[derive(Clone, Debug)]
pub struct PointCloud2View<'a> {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub fields: Vec<PointFieldView>,
    pub is_bigendian: bool,
    pub point_step: u32,
    pub row_step: u32,
    pub data: &'a [u8],
    pub is_dense: bool,
}

impl<'a> MessageView<'a> for PointCloud2View<'a> {
    const TYPE: &'static str = "sensor_msgs/PointCloud2";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let (items, _) = s.items(&["fields"])?;
        let fields = items
            .iter()
            .map(|f| {
                Ok(PointFieldView {
                    name: f.string(&["name"])?,
                    offset: f.u32(&["offset"])?,
                    datatype: u8::try_from(f.int(&["datatype"])?).unwrap_or(0),
                    count: f.u32(&["count"])?,
                })
            })
            .collect::<Result<Vec<_>, ViewError>>()?;
        let v = PointCloud2View {
            header: header(&s)?,
            height: s.u32(&["height"])?,
            width: s.u32(&["width"])?,
            fields,
            is_bigendian: s.bool(&["is_bigendian"])?,
            point_step: s.u32(&["point_step"])?,
            row_step: s.u32(&["row_step"])?,
            data: s.bytes(&["data"])?,
            is_dense: s.bool(&["is_dense"])?,
        };
        let bad = |what: String| ViewError::Field {
            type_name: Self::TYPE.into(),
            field: "data".into(),
            what,
        };
        let need = u64::from(v.row_step) * u64::from(v.height);
        if (v.data.len() as u64) < need
            || u64::from(v.point_step) * u64::from(v.width) > u64::from(v.row_step)
        {
            return Err(bad(format!("row_step x height = {need} bytes with point_step x width <= row_step, found {} bytes", v.data.len())));
        }
        for f in &v.fields {
            let size = f.size().ok_or_else(|| {
                bad(format!(
                    "a known datatype for field {}, found {}",
                    f.name, f.datatype
                ))
            })?;
            if f.offset + size * f.count.max(1) > v.point_step {
                return Err(bad(format!(
                    "field {} inside point_step {}",
                    f.name, v.point_step
                )));
            }
        }
        Ok(v)
    }
}

impl PointCloud2View<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Whether it has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The named field.
    pub fn field(&self, name: &str) -> Option<&PointFieldView> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// Field `name` of every point, widened to f64 (None when the field is missing).
    pub fn read_f64(&self, name: &str) -> Option<Vec<f64>> {
        let f = self.field(name)?;
        let size = f.size()? as usize;
        let mut out = Vec::with_capacity(self.len());
        for row in 0..self.height as usize {
            for col in 0..self.width as usize {
                let at = row * self.row_step as usize
                    + col * self.point_step as usize
                    + f.offset as usize;
                let b = self.data.get(at..at + size)?;
                out.push(read_scalar(f.datatype, b, self.is_bigendian)?);
            }
        }
        Some(out)
    }
}

fn read_scalar(datatype: u8, b: &[u8], big: bool) -> Option<f64> {
    macro_rules! num {
        ($t:ty) => {{
            let arr = b.try_into().ok()?;
            (if big {
                <$t>::from_be_bytes(arr)
            } else {
                <$t>::from_le_bytes(arr)
            }) as f64
        }};
    }
    Some(match datatype {
        1 => b[0] as i8 as f64,
        2 => b[0] as f64,
        3 => num!(i16),
        4 => num!(u16),
        5 => num!(i32),
        6 => num!(u32),
        7 => num!(f32),
        8 => num!(f64),
        _ => return None,
    })
}

/// One `livox_ros_driver2/CustomPoint`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LivoxPoint {
    /// Nanoseconds since the scan's timebase.
    pub offset_time: u32,
    /// Metres, sensor frame.
    pub x: f32,
    /// Metres, sensor frame.
    pub y: f32,
    /// Metres, sensor frame.
    pub z: f32,
    /// 0..255.
    pub reflectivity: u8,
    /// Livox tag (0: normal return).
    pub tag: u8,
    /// Laser line.
    pub line: u8,
}

/// The points of a CustomMsg: still packed in the payload, or decoded when the wire layout
/// is not the fixed one.
#[derive(Clone, Debug)]
enum LivoxPoints<'a> {
    Packed {
        bytes: &'a [u8],
        stride: usize,
        count: usize,
        big_endian: bool,
    },
    Decoded(Vec<LivoxPoint>),
}

/// `livox_ros_driver(2)/CustomMsg`: points read straight from the payload.
#[derive(Clone, Debug)]
pub struct LivoxCustomView<'a> {
    pub header: Header,
    pub timebase_ns: u64,
    pub point_num: u32,
    pub lidar_id: u8,
    points: LivoxPoints<'a>,
}

const LIVOX_POINT_SHAPE: [(&str, &str); 7] = [
    ("offset_time", "uint32"),
    ("x", "float32"),
    ("y", "float32"),
    ("z", "float32"),
    ("reflectivity", "uint8"),
    ("tag", "uint8"),
    ("line", "uint8"),
];

impl<'a> MessageView<'a> for LivoxCustomView<'a> {
    const TYPE: &'static str = "livox_ros_driver2/CustomMsg";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let (pv, elem) = s.get(&["points"])?;
        let bad = |what: &str| ViewError::Field {
            type_name: Self::TYPE.into(),
            field: "points".into(),
            what: what.into(),
        };
        let crate::msgdef::Elem::Struct(ty) = elem else {
            return Err(bad("an array of CustomPoint"));
        };
        let t = &schema.types[ty];
        let shape_ok = t.fields.len() == 7
            && t.fields.iter().zip(LIVOX_POINT_SHAPE).all(|(f, (n, p))| {
                f.name == n && matches!(f.elem, crate::msgdef::Elem::Prim(q) if q.name() == p)
            });
        if !shape_ok {
            return Err(bad(
                "CustomPoint {offset_time, x, y, z, reflectivity, tag, line}",
            ));
        }
        let points = match pv {
            Value::Packed(p) => LivoxPoints::Packed {
                bytes: p.bytes,
                stride: p.stride,
                count: p.count,
                big_endian: matches!(
                    p.wire,
                    Wire::Cdr {
                        big_endian: true,
                        ..
                    }
                ),
            },
            Value::Array(_) => {
                let refs = s.items(&["points"])?.0;
                LivoxPoints::Decoded(
                    refs.iter()
                        .map(|r| {
                            Ok(LivoxPoint {
                                offset_time: r.u32(&["offset_time"])?,
                                x: r.f64(&["x"])? as f32,
                                y: r.f64(&["y"])? as f32,
                                z: r.f64(&["z"])? as f32,
                                reflectivity: r.int(&["reflectivity"])? as u8,
                                tag: r.int(&["tag"])? as u8,
                                line: r.int(&["line"])? as u8,
                            })
                        })
                        .collect::<Result<Vec<_>, ViewError>>()?,
                )
            }
            _ => return Err(bad("an array of CustomPoint")),
        };
        Ok(LivoxCustomView {
            header: header(&s)?,
            timebase_ns: u64::try_from(s.int(&["timebase"])?).unwrap_or(0),
            point_num: s.u32(&["point_num"])?,
            lidar_id: s.int(&["lidar_id"])? as u8,
            points,
        })
    }
}

impl LivoxCustomView<'_> {
    /// Number of points.
    pub fn len(&self) -> usize {
        match &self.points {
            LivoxPoints::Packed { count, .. } => *count,
            LivoxPoints::Decoded(v) => v.len(),
        }
    }

    /// Whether it has no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `i`.
    pub fn point(&self, i: usize) -> Option<LivoxPoint> {
        match &self.points {
            LivoxPoints::Decoded(v) => v.get(i).copied(),
            LivoxPoints::Packed {
                bytes,
                stride,
                count,
                big_endian,
            } => {
                if i >= *count {
                    return None;
                }
                let b = bytes.get(i * stride..i * stride + 19)?;
                let u32_at = |o: usize| {
                    let a = [b[o], b[o + 1], b[o + 2], b[o + 3]];
                    if *big_endian {
                        u32::from_be_bytes(a)
                    } else {
                        u32::from_le_bytes(a)
                    }
                };
                Some(LivoxPoint {
                    offset_time: u32_at(0),
                    x: f32::from_bits(u32_at(4)),
                    y: f32::from_bits(u32_at(8)),
                    z: f32::from_bits(u32_at(12)),
                    reflectivity: b[16],
                    tag: b[17],
                    line: b[18],
                })
            }
        }
    }

    /// Every point.
    pub fn points(&self) -> impl Iterator<Item = LivoxPoint> + '_ {
        (0..self.len()).filter_map(|i| self.point(i))
    }
}
