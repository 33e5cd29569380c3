//! The few protobuf messages of onnx.proto an exported model needs, encoded by hand (field
//! numbers from onnx.proto; repeated scalars unpacked, as proto2 writes them).

/// Protobuf wire encoding of one message.
#[derive(Default)]
pub struct Msg(pub Vec<u8>);

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

impl Msg {
    fn key(&mut self, field: u32, wire: u8) {
        varint(&mut self.0, (u64::from(field) << 3) | u64::from(wire));
    }
    /// An int32/int64/enum field.
    pub fn int(&mut self, field: u32, v: i64) -> &mut Self {
        self.key(field, 0);
        varint(&mut self.0, v as u64);
        self
    }
    /// A float field.
    pub fn float(&mut self, field: u32, v: f32) -> &mut Self {
        self.key(field, 5);
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A bytes field.
    pub fn bytes(&mut self, field: u32, v: &[u8]) -> &mut Self {
        self.key(field, 2);
        varint(&mut self.0, v.len() as u64);
        self.0.extend_from_slice(v);
        self
    }
    /// A string field.
    pub fn string(&mut self, field: u32, v: &str) -> &mut Self {
        self.bytes(field, v.as_bytes())
    }
    /// An embedded message.
    pub fn msg(&mut self, field: u32, m: &Msg) -> &mut Self {
        self.bytes(field, &m.0)
    }
}

/// AttributeProto.AttributeType values.
const ATTR_FLOAT: i64 = 1;
const ATTR_INT: i64 = 2;
const ATTR_INTS: i64 = 7;
/// TensorProto.DataType FLOAT.
pub const FLOAT: i64 = 1;

/// An attribute of a node.
pub enum Attr {
    Float(f32),
    Int(i64),
    Ints(Vec<i64>),
}

/// AttributeProto.
pub fn attribute(name: &str, a: &Attr) -> Msg {
    let mut m = Msg::default();
    m.string(1, name);
    match a {
        Attr::Float(f) => {
            m.float(2, *f).int(20, ATTR_FLOAT);
        }
        Attr::Int(i) => {
            m.int(3, *i).int(20, ATTR_INT);
        }
        Attr::Ints(v) => {
            for i in v {
                m.int(8, *i);
            }
            m.int(20, ATTR_INTS);
        }
    }
    m
}

/// NodeProto.
pub fn node(
    op: &str,
    name: &str,
    inputs: &[&str],
    outputs: &[&str],
    attrs: &[(&str, Attr)],
) -> Msg {
    let mut m = Msg::default();
    for i in inputs {
        m.string(1, i);
    }
    for o in outputs {
        m.string(2, o);
    }
    m.string(3, name).string(4, op);
    for (n, a) in attrs {
        m.msg(5, &attribute(n, a));
    }
    m
}

/// TensorProto of float32 values (raw little-endian data).
pub fn tensor(name: &str, dims: &[usize], values: &[f32]) -> Msg {
    let mut m = Msg::default();
    for d in dims {
        m.int(1, *d as i64);
    }
    m.int(2, FLOAT).string(8, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    m.bytes(9, &raw);
    m
}

/// A dimension: fixed, or named (dynamic).
pub enum Dim {
    Fixed(usize),
    Named(&'static str),
}

/// ValueInfoProto of a float32 tensor.
pub fn value_info(name: &str, dims: &[Dim]) -> Msg {
    let mut shape = Msg::default();
    for d in dims {
        let mut dim = Msg::default();
        match d {
            Dim::Fixed(n) => dim.int(1, *n as i64),
            Dim::Named(s) => dim.string(2, s),
        };
        shape.msg(1, &dim);
    }
    let mut tensor_type = Msg::default();
    tensor_type.int(1, FLOAT).msg(2, &shape);
    let mut ty = Msg::default();
    ty.msg(1, &tensor_type);
    let mut m = Msg::default();
    m.string(1, name).msg(2, &ty);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varints_and_keys_follow_the_wire_format() {
        let mut m = Msg::default();
        m.int(1, 300);
        assert_eq!(m.0, vec![0x08, 0xac, 0x02]);
        let mut m = Msg::default();
        m.string(4, "Relu");
        assert_eq!(m.0, b"\x22\x04Relu".to_vec());
        let mut m = Msg::default();
        m.float(2, 1.0);
        assert_eq!(m.0, vec![0x15, 0, 0, 0x80, 0x3f]);
    }
}
