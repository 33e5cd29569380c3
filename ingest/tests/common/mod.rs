//! Helpers shared by the ingest tests.

use irispath_ingest::msgdef::{Dialect, Registry, Schema, TypeName};

/// The bundled definition of `name`, compiled for dialect `d`.
pub fn schema(name: &str, d: Dialect) -> Schema {
    Schema::compile(
        &TypeName::parse(name).expect("name"),
        &[],
        &Registry::bundled(),
        d,
    )
    .expect("compiles")
}

/// A `std_msgs/String` message.
#[allow(dead_code)] // not every test binary writes messages
pub fn string_msg(i: usize) -> irispath_ingest::codec::Value<'static> {
    use irispath_ingest::codec::Value;
    Value::Struct(vec![Value::String(std::borrow::Cow::Owned(format!(
        "message number {i} with some padding text"
    )))])
}

/// A `sensor_msgs/Image` message of `width` x `height` rgb8 pixels, in dialect `d`.
#[allow(dead_code)] // not every test binary writes messages
pub fn image_msg(
    i: u32,
    d: Dialect,
    width: u32,
    height: u32,
) -> irispath_ingest::codec::Value<'static> {
    use irispath_ingest::codec::{PrimSlice, Value};
    let header = match d {
        Dialect::Ros1 => Value::Struct(vec![
            Value::U32(i),
            Value::Time {
                sec: 100 + i,
                nsec: 0,
            },
            Value::String("cam".into()),
        ]),
        Dialect::Ros2 => Value::Struct(vec![
            Value::Struct(vec![Value::I32(100 + i as i32), Value::U32(0)]),
            Value::String("cam".into()),
        ]),
    };
    let pixels: Vec<u8> = (0..width * height * 3)
        .map(|p| ((p * 7 + i) % 251) as u8)
        .collect();
    Value::Struct(vec![
        header,
        Value::U32(height),
        Value::U32(width),
        Value::String("rgb8".into()),
        Value::U8(0),
        Value::U32(width * 3),
        Value::Prims(PrimSlice::from_u8_vec(pixels)),
    ])
}
