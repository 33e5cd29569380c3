//! The time line of each role: one sample per message, stamped by its header (record time
//! where the header stamp is zero or absurd, with a warning) or by record time.

use super::role_messages::role_messages;
use crate::run::manifest::StampSource;
use crate::run::{Run, RunError};
use irispath_ingest::codec::decode;
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::message_header;
use std::collections::BTreeMap;

/// A header stamp farther than this from the record time is treated as absurd.
pub const ABSURD_SKEW_NS: i64 = 3600 * 1_000_000_000;

/// One message of a stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Sample {
    /// Position of the message in its topic, in record-time order (0-based).
    pub ordinal: usize,
    /// Index of its connection in the recording.
    pub conn: usize,
    pub log_time_ns: u64,
    /// The time sync uses.
    pub stamp_ns: i64,
    /// Whether `stamp_ns` is the header stamp (false: record time).
    pub from_header: bool,
}

/// The samples of one role, sorted by stamp.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Stream {
    pub role: SensorRole,
    pub topic: String,
    pub samples: Vec<Sample>,
    /// Messages whose header stamp was zero or absurd (record time used instead).
    pub header_fallbacks: usize,
}

/// Reads the stamps of the given roles in one pass over the recording.
pub fn collect_streams(
    run: &Run,
    roles: &[SensorRole],
    source: StampSource,
) -> Result<BTreeMap<SensorRole, Stream>, RunError> {
    let mut streams: BTreeMap<SensorRole, Stream> = BTreeMap::new();
    for &role in roles {
        let topic = run.role(role)?.topic.clone();
        streams.insert(
            role,
            Stream {
                role,
                topic,
                samples: Vec::new(),
                header_fallbacks: 0,
            },
        );
    }
    for item in role_messages(run, roles)? {
        let (role, ordinal, m) = item?;
        let Some(stream) = streams.get_mut(&role) else {
            continue;
        };
        let log = i64::try_from(m.log_time_ns).unwrap_or(i64::MAX);
        let header = match (source, &m.connection.schema) {
            (StampSource::Header, Ok(schema)) => {
                decode(schema, &m.data, m.connection.info.encoding)
                    .ok()
                    .and_then(|v| message_header(schema, &v))
            }
            _ => None,
        };
        let (stamp_ns, from_header) = match header {
            Some(h) if h.stamp_ns > 0 && (h.stamp_ns - log).abs() <= ABSURD_SKEW_NS => {
                (h.stamp_ns, true)
            }
            Some(_) => {
                stream.header_fallbacks += 1;
                (log, false)
            }
            None => (log, false),
        };
        stream.samples.push(Sample {
            ordinal,
            conn: m.conn_index,
            log_time_ns: m.log_time_ns,
            stamp_ns,
            from_header,
        });
    }
    for s in streams.values_mut() {
        if s.header_fallbacks > 0 {
            tracing::warn!("{}: {} header stamps were zero or more than an hour from the record time; record times used for them", s.topic, s.header_fallbacks);
        }
        s.samples.sort_by_key(|x| (x.stamp_ns, x.ordinal));
    }
    Ok(streams)
}
