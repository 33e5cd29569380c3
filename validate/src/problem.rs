//! One problem found in a layout, and the capped collection of them a validation gathers.

use std::collections::BTreeMap;
use std::fmt;

use rayon::prelude::*;
use serde::Serialize;

/// The most problems a report lists for one kind of check; the rest are counted in a final
/// "… and N more" problem, so a broken 100k-frame dataset gives a readable report.
pub const MAX_PROBLEMS_PER_CHECK: usize = 1000;

/// Path used for problems about the validated root itself.
pub(crate) const ROOT_PATH: &str = ".";

/// One thing in a layout that differs from what its readers rely on.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct Problem {
    /// File or folder, relative to the validated root (e.g.
    /// "2024_03_14/2024_03_14_drive_0001_sync/velodyne_points/data/0000000003.bin"), or the
    /// table file for nuScenes ("v1.0-trainval/sample_data.json"); "." is the root itself.
    pub path: String,
    /// The record inside it when there is one: line number ("line 4"), key ("K_02"), record
    /// token ("token 1f3a..."), field ("sample_data[17].next"), point ("point 12").
    pub record: Option<String>,
    /// What the readers expect.
    pub expected: String,
    /// What is there instead.
    pub found: String,
}

impl Problem {
    /// A problem at `path` (and `record` inside it).
    pub fn new(
        path: impl Into<String>,
        record: Option<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        Problem {
            path: path.into(),
            record,
            expected: expected.into(),
            found: found.into(),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.path)?;
        if let Some(record) = &self.record {
            write!(f, " [{record}]")?;
        }
        write!(f, ": expected {}, found {}", self.expected, self.found)
    }
}

/// `Some(text)`: shorthand for a problem's record.
pub(crate) fn rec(text: impl Into<String>) -> Option<String> {
    Some(text.into())
}

/// The record naming a 1-based line of a text file.
pub(crate) fn line(number: usize) -> Option<String> {
    Some(format!("line {number}"))
}

/// What one validation (or one part of it, run in parallel) found and counted.
#[derive(Debug, Default)]
pub(crate) struct Findings {
    kept: Vec<(&'static str, Problem)>,
    per_check: BTreeMap<&'static str, u64>,
    /// Files opened or measured.
    pub files_checked: u64,
    /// Lines, frames and table records looked at.
    pub records_checked: u64,
}

impl Findings {
    /// Records a problem of kind `check`.
    pub fn add(
        &mut self,
        check: &'static str,
        path: &str,
        record: Option<String>,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) {
        self.push(check, Problem::new(path, record, expected, found));
    }

    /// Records `problem` of kind `check`, keeping it only while that check is under the cap.
    pub fn push(&mut self, check: &'static str, problem: Problem) {
        let count = self.per_check.entry(check).or_insert(0);
        *count += 1;
        if *count <= MAX_PROBLEMS_PER_CHECK as u64 {
            self.kept.push((check, problem));
        }
    }

    /// Runs `check` on every item in parallel, each into findings of its own, and takes them
    /// over in item order, so the report does not depend on scheduling.
    pub fn check_each<T: Sync>(&mut self, items: &[T], check: impl Fn(&T, &mut Findings) + Sync) {
        let parts: Vec<Findings> = items
            .par_iter()
            .map(|item| {
                let mut part = Findings::default();
                check(item, &mut part);
                part
            })
            .collect();
        for part in parts {
            self.absorb(part);
        }
    }

    /// Takes over what `other` found, in order, as if it had been found here.
    pub fn absorb(&mut self, other: Findings) {
        let cap = MAX_PROBLEMS_PER_CHECK as u64;
        for (check, problem) in other.kept {
            self.push(check, problem);
        }
        for (check, count) in other.per_check {
            let dropped = count.saturating_sub(cap);
            if dropped > 0 {
                *self.per_check.entry(check).or_insert(0) += dropped;
            }
        }
        self.files_checked += other.files_checked;
        self.records_checked += other.records_checked;
    }

    /// The problems, sorted and deduplicated, each over-cap check closed by "… and N more".
    pub fn into_problems(self) -> Vec<Problem> {
        let cap = MAX_PROBLEMS_PER_CHECK as u64;
        let mut problems: Vec<Problem> = self.kept.into_iter().map(|(_, p)| p).collect();
        for (check, count) in self.per_check {
            if count > cap {
                problems.push(Problem::new(
                    ROOT_PATH,
                    rec(format!("check: {check}")),
                    format!("at most {cap} problems listed per check"),
                    format!("… and {} more", count - cap),
                ));
            }
        }
        problems.sort();
        problems.dedup();
        problems
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_each_check_and_counts_the_rest() {
        let mut findings = Findings::default();
        for i in 0..(MAX_PROBLEMS_PER_CHECK + 5) {
            findings.add("a", &format!("f{i:05}"), None, "x", "y");
        }
        findings.add("b", "z", None, "x", "y");
        let problems = findings.into_problems();
        assert_eq!(problems.len(), MAX_PROBLEMS_PER_CHECK + 2);
        assert!(problems.iter().any(|p| p.found == "… and 5 more"));
    }

    #[test]
    fn absorb_keeps_overflow_counts() {
        let mut part = Findings::default();
        for i in 0..(MAX_PROBLEMS_PER_CHECK + 3) {
            part.add("a", &format!("f{i:05}"), None, "x", "y");
        }
        let mut all = Findings::default();
        all.absorb(part);
        let problems = all.into_problems();
        assert!(problems.iter().any(|p| p.found == "… and 3 more"));
    }
}
