//! The one MCAP writer set-up of this format: the recorder's writer thread, `analyzer recover`,
//! `analyzer join` and `analyzer --mcap-out` all start their files here, so every file we write has
//! the same profile, compression and indexes.
//!
//! Message indexes are always on: Foxglove (and Lichtblick) open a local file with a summary
//! through `@mcap/core`'s `McapIndexedReader`, whose `readMessages()` refuses a chunk without them.
//! They cost 16 uncompressed bytes per message (docs/recorder.md has the figures).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use foxglove::Encode;

use crate::MCAP_PROFILE;

/// How a file is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterSetup {
    /// The `library` string of the MCAP header, e.g. `minibot-recorder 0.1.0`.
    pub library: String,
    /// zstd level; 0 = the library's default (3). The recorder writes at its config's
    /// `zstd_level` (19); each chunk is compressed once it is closed, its size known
    /// (`vendor/mcap/PATCHED.md`), so a high level costs no large context.
    pub compression_level: u32,
    /// Close a chunk once it holds this many bytes; `None`: only when the caller flushes (the
    /// recorder closes its chunks on a timer, so a crash loses at most one flush interval).
    pub chunk_size_bytes: Option<u64>,
}

impl WriterSetup {
    /// Size-based chunks as the `mcap` crate's default (for files written in one go).
    pub fn new(library: impl Into<String>) -> WriterSetup {
        WriterSetup {
            library: library.into(),
            compression_level: 0,
            chunk_size_bytes: Some(DEFAULT_CHUNK_SIZE_BYTES),
        }
    }
}

/// Chunk size for files written in one go (the `mcap` crate's default).
pub const DEFAULT_CHUNK_SIZE_BYTES: u64 = 768 * 1024;

/// Why a channel could not be declared.
#[derive(Debug, thiserror::Error)]
pub enum WriterSetupError {
    #[error("the message type for {topic} has no protobuf schema")]
    NoSchema { topic: String },
    #[error("declaring {topic}: {source}")]
    Mcap {
        topic: String,
        source: mcap::McapError,
    },
}

/// An MCAP writer on `sink` with this format's settings: zstd chunks (no worker threads: the
/// recorder leaves one core to its control loop), message indexes and a full summary.
pub fn create_writer<W: Write + Seek>(
    sink: W,
    setup: &WriterSetup,
) -> Result<mcap::Writer<W>, mcap::McapError> {
    mcap::WriteOptions::new()
        .profile(MCAP_PROFILE)
        .library(setup.library.clone())
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(setup.compression_level)
        .compression_threads(0)
        .chunk_size(setup.chunk_size_bytes)
        .emit_message_indexes(true)
        .create(sink)
}

/// Declares `topic` with `T`'s schema (a FileDescriptorSet) and message encoding; the channel id.
pub fn add_channel<T: Encode, W: Write + Seek>(
    writer: &mut mcap::Writer<W>,
    topic: &str,
) -> Result<u16, WriterSetupError> {
    let schema = T::get_schema().ok_or_else(|| WriterSetupError::NoSchema {
        topic: topic.to_owned(),
    })?;
    let mcap_err = |source| WriterSetupError::Mcap {
        topic: topic.to_owned(),
        source,
    };
    let schema_id = writer
        .add_schema(&schema.name, &schema.encoding, &schema.data)
        .map_err(mcap_err)?;
    writer
        .add_channel(
            schema_id,
            topic,
            &T::get_message_encoding(),
            &BTreeMap::new(),
        )
        .map_err(mcap_err)
}

/// Declares [`crate::TOPIC_ROBOT_DESCRIPTION`] (a ROS 2 `std_msgs/msg/String`, CDR) and writes
/// `urdf` on it at `log_time_nanos`.
pub fn write_robot_description<W: Write + Seek>(
    writer: &mut mcap::Writer<W>,
    urdf: &str,
    log_time_nanos: u64,
) -> Result<(), WriterSetupError> {
    let topic = crate::TOPIC_ROBOT_DESCRIPTION;
    let mcap_err = |source| WriterSetupError::Mcap {
        topic: topic.to_owned(),
        source,
    };
    let schema_id = writer
        .add_schema(
            crate::ROBOT_DESCRIPTION_SCHEMA_NAME,
            crate::ROBOT_DESCRIPTION_SCHEMA_ENCODING,
            crate::ROBOT_DESCRIPTION_SCHEMA.as_bytes(),
        )
        .map_err(mcap_err)?;
    let channel_id = writer
        .add_channel(
            schema_id,
            topic,
            crate::ROBOT_DESCRIPTION_MESSAGE_ENCODING,
            &BTreeMap::new(),
        )
        .map_err(mcap_err)?;
    writer
        .write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: 0,
                log_time: log_time_nanos,
                publish_time: log_time_nanos,
            },
            &crate::encode_robot_description(urdf),
        )
        .map_err(mcap_err)
}
