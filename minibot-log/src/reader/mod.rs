//! The one reader of recordings: record by record, without trusting any declared length, so a
//! file cut off by a crash is read up to its last complete chunk and a damaged chunk is skipped
//! with the rest kept. Everything lost is a typed [`Damage`] in [`Recording::loss`].
//!
//! It reads every valid MCAP a user's tools produce, not only ours: zstd, lz4 and uncompressed
//! chunks, files without chunks, files re-written by the `mcap` CLI or the Python writer (records
//! repeated in the summary are recognised as repeats).

mod chunk;
#[cfg(test)]
mod chunk_tests;
mod collect;
mod damage;
mod error;
mod joints_wire;
#[cfg(test)]
mod joints_wire_tests;
mod recording;
mod records;
mod scan;
mod source;
#[cfg(test)]
mod tests;

pub use damage::{ChunkFault, Damage, DataLoss, MessageFault};
pub use error::ReadError;
pub use recording::{Attachment, ChannelInfo, Recording, Ticks};
pub use scan::{Scan, scan_records};

/// What the reader keeps besides the analysis columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    /// Decode and keep `/tf` (a tenth of the messages; the analysis does not need them).
    pub transforms: bool,
    /// Keep each tick's logged angle and lateness (for plots and tests; the analysis derives
    /// angles from the counts).
    pub plot_fields: bool,
    /// Keep `/leg/loop` (10 Hz: ~8 MB an hour in memory; the analysis does not need them;
    /// they are decoded either way, so a bad one is counted).
    pub loop_diagnostics: bool,
}

impl Default for ReadOptions {
    /// Everything.
    fn default() -> Self {
        ReadOptions {
            transforms: true,
            plot_fields: true,
            loop_diagnostics: true,
        }
    }
}

impl ReadOptions {
    /// What the analysis needs: ticks (times, duty, counts), metadata, attachments.
    pub fn analysis() -> ReadOptions {
        ReadOptions {
            transforms: false,
            plot_fields: false,
            loop_diagnostics: false,
        }
    }
}
