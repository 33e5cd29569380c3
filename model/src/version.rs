//! The weights' version: a process-wide counter that every in-place change of a parameter or
//! buffer by this crate bumps (an AdamW step, a training forward's running statistics, a
//! restored snapshot). Caches derived from the weights, BatchNorm folded into the convolutions
//! for inference, keep the version they were made at and are remade when it moved. Code that
//! sets a model's `Var`s itself calls [`bump`] afterwards. One counter for every model in the
//! process: a change to one model only makes the others' caches be remade once, never stale.

use std::sync::atomic::{AtomicU64, Ordering};

static VERSION: AtomicU64 = AtomicU64::new(0);

/// The current version.
pub fn current() -> u64 {
    VERSION.load(Ordering::Acquire)
}

/// Marks the weights changed.
pub fn bump() {
    VERSION.fetch_add(1, Ordering::AcqRel);
}
