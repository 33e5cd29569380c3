//! Pseudo-labels.

pub mod psd;
