//! Progress of a release build: one display for every run and step. Work is counted in files
//! (written by the stages, then hashed, then archived).

use irispath_converters::convert::{Progress, Target};

/// What a release build reports while it works.
pub trait BuildProgress: Sync {
    /// A step begins (`converting 2 runs`, `hashing`, `archiving`).
    fn step(&self, what: &str);
    /// `n` more files of work are planned.
    fn planned(&self, n: u64);
    /// `n` more files are done.
    fn advance(&self, n: u64);
}

/// Reports nothing.
pub struct Quiet;

impl BuildProgress for Quiet {
    fn step(&self, _: &str) {}
    fn planned(&self, _: u64) {}
    fn advance(&self, _: u64) {}
}

/// The converters' per-target progress folded into the release's one display.
pub(crate) struct Files<'a>(pub &'a dyn BuildProgress);

impl Progress for Files<'_> {
    fn planned(&self, _: Target, total: u64) {
        self.0.planned(total);
    }
    fn advance(&self, _: Target, n: u64) {
        self.0.advance(n);
    }
    fn finished(&self, _: Target) {}
}
