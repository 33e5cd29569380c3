//! Why a file could not be read; its text becomes a problem's `found`.

use std::io;

/// A file or folder that could not be read as a check needs it.
#[derive(Debug, thiserror::Error)]
pub(crate) enum ReadError {
    /// Nothing at that path.
    #[error("missing")]
    Missing,
    /// A folder where a file belongs.
    #[error("a folder, not a file")]
    IsDir,
    /// Something other than a folder where a folder belongs.
    #[error("not a folder")]
    NotDir,
    /// The operating system refused.
    #[error("unreadable: {0}")]
    Io(io::Error),
    /// Larger than the check reads.
    #[error("{size} bytes, over the {limit}-byte limit of this check")]
    TooLarge {
        /// The file's size.
        size: u64,
        /// The most the check reads.
        limit: u64,
    },
    /// Inside an archive: a file whose bytes were not kept while the archive streamed past.
    #[error(
        "not kept in memory while the archive streamed (only tables, text and Parquet files are)"
    )]
    NotKept,
    /// Text that is not UTF-8.
    #[error("not UTF-8 text")]
    NotUtf8,
}

impl From<io::Error> for ReadError {
    fn from(error: io::Error) -> Self {
        match error.kind() {
            io::ErrorKind::NotFound => ReadError::Missing,
            _ => ReadError::Io(error),
        }
    }
}
