//! The time-ordered stream over every file: units are loaded only when the earliest pending
//! record could come from them (k-way merge keyed by record time), so memory holds the units
//! whose time ranges overlap, not the recording.

use super::{Connection, Loss, Recording};
use crate::container::{Payload, RecordRef, SharedBytes};
use crate::error::{Place, Result};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

/// One message of the recording.
#[derive(Clone, Debug)]
pub struct Message<'r> {
    /// Index into [`Recording::connections`].
    pub conn_index: usize,
    pub connection: &'r Connection,
    pub log_time_ns: u64,
    pub data: Payload,
    /// Where its record is (for errors).
    pub place: Place,
}

struct Loaded {
    file: usize,
    unit: usize,
    bytes: SharedBytes,
    records: Vec<(usize, RecordRef)>,
    next: usize,
}

/// Iterator over messages in record-time order (ties: file order, then unit, then record).
pub struct Messages<'r> {
    rec: &'r Recording,
    filter: Option<HashSet<usize>>,
    /// Units not yet loaded, latest start first (popped from the end).
    pending: Vec<(u64, usize, usize)>,
    slots: Vec<Option<Loaded>>,
    heap: BinaryHeap<Reverse<(u64, usize, usize, usize)>>,
    losses: Vec<Loss>,
    failed: bool,
}

impl<'r> Messages<'r> {
    pub(super) fn new(rec: &'r Recording, only: Option<&[usize]>) -> Messages<'r> {
        let filter: Option<HashSet<usize>> = only.map(|o| o.iter().copied().collect());
        let mut pending = Vec::new();
        for (fi, f) in rec.files.iter().enumerate() {
            for (ui, u) in f.units().iter().enumerate() {
                if let Some(filter) = &filter {
                    let known = !u.connections.is_empty();
                    let wanted = u.connections.iter().any(|&(id, _)| {
                        rec.connection_index(fi, id)
                            .is_some_and(|c| filter.contains(&c))
                    });
                    if known && !wanted {
                        continue;
                    }
                }
                pending.push((u.start_ns, fi, ui));
            }
        }
        pending.sort_by(|a, b| b.cmp(a));
        Messages {
            rec,
            filter,
            pending,
            slots: Vec::new(),
            heap: BinaryHeap::new(),
            losses: Vec::new(),
            failed: false,
        }
    }

    /// Units skipped by salvage so far.
    pub fn losses(&self) -> &[Loss] {
        &self.losses
    }

    fn load(&mut self, file: usize, unit: usize) -> Result<()> {
        let f = &self.rec.files[file];
        let data = match f.load_unit(unit) {
            Ok(d) => d,
            Err(e) if self.rec.salvage => {
                self.losses.push(Loss {
                    path: f.path().to_path_buf(),
                    place: Place::Byte(f.units()[unit].offset),
                    what: e.to_string(),
                    records: f.units()[unit].count,
                });
                return Ok(());
            }
            Err(e) => return Err(e),
        };
        let mut records: Vec<(usize, RecordRef)> = data
            .records
            .into_iter()
            .filter_map(|r| {
                let ci = self.rec.connection_index(file, r.conn)?;
                match &self.filter {
                    Some(f) if !f.contains(&ci) => None,
                    _ => Some((ci, r)),
                }
            })
            .collect();
        records.sort_by_key(|(_, r)| r.log_time_ns);
        if records.is_empty() {
            return Ok(());
        }
        let slot = self
            .slots
            .iter()
            .position(Option::is_none)
            .unwrap_or_else(|| {
                self.slots.push(None);
                self.slots.len() - 1
            });
        self.heap
            .push(Reverse((records[0].1.log_time_ns, file, unit, slot)));
        self.slots[slot] = Some(Loaded {
            file,
            unit,
            bytes: data.bytes,
            records,
            next: 0,
        });
        Ok(())
    }
}

impl<'r> Iterator for Messages<'r> {
    type Item = Result<Message<'r>>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        loop {
            let head = self.heap.peek().map(|Reverse((t, ..))| *t);
            let load_next = match (self.pending.last(), head) {
                (Some(&(start, ..)), Some(t)) => start <= t,
                (Some(_), None) => true,
                (None, _) => false,
            };
            if load_next {
                if let Some((_, file, unit)) = self.pending.pop() {
                    if let Err(e) = self.load(file, unit) {
                        self.failed = true;
                        return Some(Err(e));
                    }
                }
                continue;
            }
            let Reverse((_, _, _, slot)) = self.heap.pop()?;
            let loaded = self.slots[slot].as_mut()?;
            let (ci, r) = loaded.records[loaded.next];
            loaded.next += 1;
            let file = loaded.file;
            let unit = loaded.unit;
            let payload = Payload {
                bytes: loaded.bytes.clone(),
                start: r.start,
                len: r.len,
            };
            if let Some((_, nr)) = loaded.records.get(loaded.next) {
                self.heap.push(Reverse((nr.log_time_ns, file, unit, slot)));
            } else {
                self.slots[slot] = None;
            }
            let place = self.rec.files[file].place_of(unit, r.place);
            return Some(Ok(Message {
                conn_index: ci,
                connection: &self.rec.connections[ci],
                log_time_ns: r.log_time_ns,
                data: payload,
                place,
            }));
        }
    }
}
