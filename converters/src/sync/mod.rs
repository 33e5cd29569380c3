//! Time synchronisation: frames on a reference sensor's stamps, each with the nearest sample
//! of every partner within a tolerance (never a farther one), and the statistics that show how
//! well the streams line up.

mod matcher;
mod report;
mod role_messages;
mod stamps;

pub use matcher::{synchronise, Frame, SyncOptions, Synced};
pub use report::{percentile, Gap, PartnerStats, StreamStats, SyncReport};
pub use role_messages::{role_messages, RoleMessages};
pub use stamps::{collect_streams, Sample, Stream, ABSURD_SKEW_NS};
