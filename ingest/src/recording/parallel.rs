//! Reading every unit of a recording in parallel (rayon), for the passes that need no time
//! order: inspect, verify, statistics. Each unit is decompressed and visited on one thread.

use super::{Loss, Recording};
use crate::container::RecordRef;
use crate::error::{IngestError, Place, Result};
use rayon::prelude::*;

/// One record handed to a parallel visitor.
pub struct UnitVisit<'a> {
    /// Index into [`Recording::connections`] (None: the record names no declared connection).
    pub conn_index: Option<usize>,
    pub record: RecordRef,
    pub data: &'a [u8],
    pub place: Place,
}

impl Recording {
    /// Visits every record of every unit, in parallel across units. `init` makes a per-unit
    /// accumulator, `visit` feeds it, `merge` combines them (in unit order, so results are
    /// deterministic). With salvage, damaged units become losses instead of errors.
    pub fn par_visit<T, I, V, M>(&self, init: I, visit: V, merge: M) -> Result<(T, Vec<Loss>)>
    where
        T: Send,
        I: Fn() -> T + Sync + Send,
        V: Fn(&mut T, UnitVisit<'_>) + Sync + Send,
        M: Fn(T, T) -> T + Sync + Send,
    {
        let jobs: Vec<(usize, usize)> = self
            .files
            .iter()
            .enumerate()
            .flat_map(|(fi, f)| (0..f.units().len()).map(move |ui| (fi, ui)))
            .collect();
        type Part<T> = std::result::Result<(T, Vec<Loss>), IngestError>;
        let parts: Vec<Part<T>> = jobs
            .par_iter()
            .map(|&(fi, ui)| {
                let f = &self.files[fi];
                let mut acc = init();
                match f.load_unit(ui) {
                    Ok(data) => {
                        for r in &data.records {
                            let conn_index = self.connection_index(fi, r.conn);
                            visit(
                                &mut acc,
                                UnitVisit {
                                    conn_index,
                                    record: *r,
                                    data: &data.bytes[r.start..r.start + r.len],
                                    place: f.place_of(ui, r.place),
                                },
                            );
                        }
                        Ok((acc, Vec::new()))
                    }
                    Err(e) if self.salvage => Ok((
                        acc,
                        vec![Loss {
                            path: f.path().to_path_buf(),
                            place: Place::Byte(f.units()[ui].offset),
                            what: e.to_string(),
                            records: f.units()[ui].count,
                        }],
                    )),
                    Err(e) => Err(e),
                }
            })
            .collect();
        let mut total = init();
        let mut losses = Vec::new();
        for p in parts {
            let (acc, lost) = p?;
            total = merge(total, acc);
            losses.extend(lost);
        }
        Ok((total, losses))
    }
}
