//! `inspect`: per topic and per file statistics of a recording, read in parallel across units;
//! with `verify`, every message is also decoded against its definition.

use crate::codec::decode;
use crate::error::Result;
use crate::recording::{Loss, Recording, UnitVisit};
use crate::role::SensorRole;
use serde::Serialize;
use std::collections::BTreeMap;

/// How many decode errors of a topic are kept as text.
const ERRORS_KEPT: usize = 3;

/// What `inspect` reports.
#[derive(Clone, Debug, Serialize)]
pub struct InspectReport {
    pub topics: Vec<TopicReport>,
    pub files: Vec<FileReport>,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub duration_s: f64,
    pub message_count: u64,
    pub verified: bool,
    /// Damage skipped with salvage.
    pub lost: Vec<Loss>,
    pub lost_records: u64,
}

/// One topic.
#[derive(Clone, Debug, Serialize)]
pub struct TopicReport {
    pub topic: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub count: u64,
    pub first_ns: Option<u64>,
    pub last_ns: Option<u64>,
    pub bytes: u64,
    pub rate_hz: f64,
    pub role: Option<SensorRole>,
    pub encoding: String,
    pub connections: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub decode_errors: Option<u64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<String>,
}

/// One file.
#[derive(Clone, Debug, Serialize)]
pub struct FileReport {
    pub path: String,
    pub format: String,
    pub compression: String,
    pub bytes: u64,
    pub message_count: u64,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub duration_s: f64,
    pub notes: Vec<String>,
    /// Whole-file checks of `--verify` that failed (data/summary CRCs, database integrity).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub integrity_errors: Vec<String>,
}

#[derive(Clone, Default)]
struct Stats {
    count: u64,
    first: Option<u64>,
    last: Option<u64>,
    bytes: u64,
    errors: u64,
    samples: Vec<String>,
}

impl Stats {
    fn add(&mut self, t: u64, len: usize) {
        self.count += 1;
        self.first = Some(self.first.map_or(t, |f| f.min(t)));
        self.last = Some(self.last.map_or(t, |l| l.max(t)));
        self.bytes += len as u64;
    }

    fn merge(mut self, o: Stats) -> Stats {
        self.count += o.count;
        self.first = match (self.first, o.first) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.last = match (self.last, o.last) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        self.bytes += o.bytes;
        self.errors += o.errors;
        for s in o.samples {
            if self.samples.len() < ERRORS_KEPT {
                self.samples.push(s);
            }
        }
        self
    }
}

fn rate(count: u64, first: Option<u64>, last: Option<u64>) -> f64 {
    match (first, last) {
        (Some(f), Some(l)) if count > 1 && l > f => (count - 1) as f64 / ((l - f) as f64 * 1e-9),
        _ => 0.0,
    }
}

fn seconds(first: Option<u64>, last: Option<u64>) -> f64 {
    match (first, last) {
        (Some(f), Some(l)) if l > f => (l - f) as f64 * 1e-9,
        _ => 0.0,
    }
}

/// Gathers the report; `verify` decodes every message.
pub fn inspect(rec: &Recording, verify: bool) -> Result<InspectReport> {
    let n = rec.connections().len();
    // Per connection, plus one slot for records of undeclared connections.
    let (stats, losses) = rec.par_visit(
        || vec![Stats::default(); n + 1],
        |acc: &mut Vec<Stats>, v: UnitVisit<'_>| {
            let slot = v.conn_index.unwrap_or(n);
            let s = &mut acc[slot];
            s.add(v.record.log_time_ns, v.data.len());
            if !verify {
                return;
            }
            let Some(ci) = v.conn_index else {
                s.errors += 1;
                if s.samples.len() < ERRORS_KEPT {
                    s.samples.push(format!(
                        "{}: a record of connection {} that the file never declares",
                        v.place, v.record.conn
                    ));
                }
                return;
            };
            let c = &rec.connections()[ci];
            let problem = if let Some(u) = c.info.extra.get("unsupported") {
                Some(format!("not decoded: {u}"))
            } else {
                match &c.schema {
                    Err(e) => Some(e.clone()),
                    Ok(schema) => decode(schema, v.data, c.info.encoding)
                        .err()
                        .map(|e| format!("{}: {e}", v.place)),
                }
            };
            if let Some(p) = problem {
                s.errors += 1;
                if s.samples.len() < ERRORS_KEPT {
                    s.samples.push(p);
                }
            }
        },
        |a: Vec<Stats>, b: Vec<Stats>| a.into_iter().zip(b).map(|(x, y)| x.merge(y)).collect(),
    )?;
    let mut lost = rec.open_losses().to_vec();
    lost.extend(losses);

    let mut topics: BTreeMap<String, (Stats, Vec<usize>)> = BTreeMap::new();
    for (ci, c) in rec.connections().iter().enumerate() {
        let e = topics.entry(c.info.topic.clone()).or_default();
        e.0 = std::mem::take(&mut e.0).merge(stats[ci].clone());
        e.1.push(ci);
    }
    let mut topic_reports = Vec::new();
    for (topic, (s, conns)) in topics {
        let c = &rec.connections()[conns[0]].info;
        topic_reports.push(TopicReport {
            role: SensorRole::guess(&topic, &c.type_name),
            topic,
            type_name: c.type_name.to_string(),
            count: s.count,
            first_ns: s.first,
            last_ns: s.last,
            bytes: s.bytes,
            rate_hz: rate(s.count, s.first, s.last),
            encoding: match c.encoding {
                crate::codec::Encoding::Ros1 => "ros1".into(),
                crate::codec::Encoding::Cdr => "cdr".into(),
            },
            connections: conns.len(),
            decode_errors: verify.then_some(s.errors),
            errors: s.samples,
        });
    }
    let orphans = &stats[n];
    if orphans.count > 0 {
        topic_reports.push(TopicReport {
            topic: "(undeclared connection)".into(),
            type_name: String::new(),
            count: orphans.count,
            first_ns: orphans.first,
            last_ns: orphans.last,
            bytes: orphans.bytes,
            rate_hz: 0.0,
            role: None,
            encoding: String::new(),
            connections: 0,
            decode_errors: verify.then_some(orphans.errors),
            errors: orphans.samples.clone(),
        });
    }
    let mut files = Vec::new();
    for (fi, f) in rec.files().iter().enumerate() {
        let mut s = Stats::default();
        for (ci, c) in rec.connections().iter().enumerate() {
            if c.file == fi {
                s = s.merge(stats[ci].clone());
            }
        }
        let sum = f.summary();
        files.push(FileReport {
            path: sum.path,
            format: sum.format,
            compression: sum.compression,
            bytes: sum.bytes,
            message_count: s.count,
            start_ns: s.first,
            end_ns: s.last,
            duration_s: seconds(s.first, s.last),
            notes: sum.notes,
            integrity_errors: if verify {
                f.verify_integrity()
            } else {
                Vec::new()
            },
        });
    }
    let start_ns = topic_reports.iter().filter_map(|t| t.first_ns).min();
    let end_ns = topic_reports.iter().filter_map(|t| t.last_ns).max();
    let lost_records = lost.iter().filter_map(|l| l.records).sum();
    Ok(InspectReport {
        message_count: topic_reports.iter().map(|t| t.count).sum(),
        topics: topic_reports,
        files,
        start_ns,
        end_ns,
        duration_s: seconds(start_ns, end_ns),
        verified: verify,
        lost,
        lost_records,
    })
}

impl InspectReport {
    /// Total decode errors (0 when not verified).
    pub fn decode_errors(&self) -> u64 {
        self.topics.iter().filter_map(|t| t.decode_errors).sum()
    }

    /// Everything verification found: decode errors plus failed whole-file checks.
    pub fn problems(&self) -> u64 {
        self.decode_errors()
            + self
                .files
                .iter()
                .map(|f| f.integrity_errors.len() as u64)
                .sum::<u64>()
    }
}
