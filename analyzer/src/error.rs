//! Why a recording cannot be analysed. Every variant names the file; those about a channel or a
//! record name it too, with what was expected.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },

    #[error("{} is not an MCAP file ({length} bytes; it does not start with the MCAP magic bytes)", path.display())]
    NotMcap { path: PathBuf, length: u64 },

    #[error("{}: record #{record} is not valid MCAP: {source}", path.display())]
    Mcap {
        path: PathBuf,
        record: u64,
        source: mcap::McapError,
    },

    #[error("{}: record #{record} at byte {offset} is not valid MCAP: {why}", path.display())]
    BadRecord {
        path: PathBuf,
        record: u64,
        offset: u64,
        why: String,
    },

    #[error("{} has no channel `{topic}`; expected one with schema {expected} (channels found: {found})", path.display())]
    MissingChannel {
        path: PathBuf,
        topic: String,
        expected: String,
        found: String,
    },

    #[error("{}: channel `{topic}` has schema {found}; expected {expected}", path.display())]
    UnknownSchema {
        path: PathBuf,
        topic: String,
        expected: String,
        found: String,
    },

    #[error("{} has no readable tick on the joints channel", path.display())]
    NoTicks { path: PathBuf },

    #[error(
        "{} was written in log format version {found} (metadata `recorder` key `log_format_version`); \
         this analyzer reads version {expected}: re-record it, or read it with the analyzer of its \
         recorder's release",
        path.display()
    )]
    FormatVersion {
        path: PathBuf,
        found: String,
        expected: u32,
    },

    #[error("{} has no `{record}` metadata record; the analysis needs it", path.display())]
    MissingMetadata { path: PathBuf, record: String },
}
