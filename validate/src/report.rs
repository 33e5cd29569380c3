//! The outcome of one validation.

use std::fmt;

use serde::Serialize;

use crate::problem::{Findings, Problem};

/// What a validator checked and every problem it found.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The layout validated: "kitti-raw", "kitti-odometry" or "nuscenes".
    pub layout: String,
    /// The folder validated, as given.
    pub root: String,
    /// Files opened or measured.
    pub files_checked: u64,
    /// Lines, frames and table records looked at.
    pub records_checked: u64,
    /// Every problem, sorted and deduplicated.
    pub problems: Vec<Problem>,
}

impl Report {
    /// Whether the layout has no problem.
    pub fn ok(&self) -> bool {
        self.problems.is_empty()
    }

    pub(crate) fn from_findings(layout: &str, root: String, findings: Findings) -> Self {
        let files_checked = findings.files_checked;
        let records_checked = findings.records_checked;
        Report {
            layout: layout.to_string(),
            root,
            files_checked,
            records_checked,
            problems: findings.into_problems(),
        }
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} {}: {} files, {} records checked, {} problems",
            self.layout,
            self.root,
            self.files_checked,
            self.records_checked,
            self.problems.len()
        )?;
        for problem in &self.problems {
            writeln!(f, "  {problem}")?;
        }
        Ok(())
    }
}
