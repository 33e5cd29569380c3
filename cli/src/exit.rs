//! Exit codes of the binary.

/// Everything went as asked.
pub const SUCCESS: u8 = 0;
/// An error stopped the command.
pub const FAILURE: u8 = 1;
/// Bad arguments (clap uses it too).
pub const USAGE: u8 = 2;
/// Finished, but damaged data was skipped (`--salvage`).
pub const DATA_LOST: u8 = 3;
/// Finished, and verification found problems.
pub const VERIFY_FAILED: u8 = 4;
