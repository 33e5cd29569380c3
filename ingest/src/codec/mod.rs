//! Definition-driven (de)serialisation: ROS1 serialisation and CDR (XCDR1 and XCDR2 plain,
//! both endiannesses), into a zero-copy [`Value`] tree, and back for writers; JSON rendering of
//! decoded messages.

mod cursor;
mod decode;
mod encode;
mod json;
mod value;

pub use cursor::{Cursor, Wire};
pub use decode::{decode, decode_packed_element, DecodeError};
pub use encode::{encode, EncodeError};
pub use json::{message_json, value_json};
pub use value::{PackedSlice, PrimSlice, Value};

/// How a message payload is serialised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// ROS1 serialisation (little-endian, packed, u32 lengths).
    Ros1,
    /// CDR with its 4-byte encapsulation header.
    Cdr,
}
