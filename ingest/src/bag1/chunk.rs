//! Walking the records inside a ROS1 chunk's (decompressed) data.

use super::header::{parse_record, time_ns};
use super::op;
use crate::container::RecordRef;

/// What a chunk holds besides messages.
pub struct ConnectionRecord {
    pub conn: u32,
    pub fields: Vec<(String, String)>,
}

/// Records of one chunk: messages (ranges into `data`) and the connections declared in it.
pub struct ChunkContents {
    pub messages: Vec<RecordRef>,
    pub connections: Vec<ConnectionRecord>,
}

/// Walks `data` record by record. On damage, returns what was read before it, and the error.
pub fn walk(data: &[u8]) -> (ChunkContents, Option<(usize, String, Option<u32>)>) {
    let mut contents = ChunkContents {
        messages: Vec::new(),
        connections: Vec::new(),
    };
    let mut at = 0usize;
    while at < data.len() {
        let rec = match parse_record(data, at) {
            Ok(r) => r,
            Err((o, w)) => return (contents, Some((o, w, None))),
        };
        match rec.fields.op() {
            Some(op::MESSAGE_DATA) => {
                let conn = match rec.fields.u32("conn") {
                    Ok(c) => c,
                    Err(w) => return (contents, Some((at, w, None))),
                };
                let time = match rec.fields.get("time").and_then(time_ns) {
                    Some(t) => t,
                    None => return (contents, Some((at, "an 8-byte `time` field in a message record".into(), Some(conn)))),
                };
                let start = rec.end - rec.data.len();
                contents.messages.push(RecordRef { conn, log_time_ns: time, start, len: rec.data.len(), place: at as u64 });
            }
            Some(op::CONNECTION) => {
                let conn = match rec.fields.u32("conn") {
                    Ok(c) => c,
                    Err(w) => return (contents, Some((at, w, None))),
                };
                let fields = match super::header::parse_fields(rec.data) {
                    Ok(f) => f.all_text().collect(),
                    Err((o, w)) => return (contents, Some((rec.end - rec.data.len() + o, w, Some(conn)))),
                };
                contents.connections.push(ConnectionRecord { conn, fields });
            }
            Some(other) => {
                return (contents, Some((at, format!("a message (op 0x02) or connection (op 0x07) record in a chunk, found op {other:#04x}"), None)))
            }
            None => return (contents, Some((at, "an `op` field in the record header".into(), None))),
        }
        at = rec.end;
    }
    (contents, None)
}
