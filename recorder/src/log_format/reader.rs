//! Reads a recording back: every message on our topics, metadata records and
//! attachments. Scans the file record by record, so a file cut short by a
//! power loss or `kill -9` is read up to its last complete chunk.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::Record;
use prost::Message as _;

use super::{FrameTransforms, LegJoints, LoopDiagnostics, TOPIC_JOINTS, TOPIC_LOOP, TOPIC_TF};

#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("not a readable MCAP file: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error("message {sequence} on {topic} does not decode: {source}")]
    Decode {
        topic: String,
        sequence: u32,
        source: prost::DecodeError,
    },
    #[error("message on unknown channel id {0}")]
    UnknownChannel(u16),
}

/// Schema of one channel as stored in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct SchemaInfo {
    pub topic: String,
    pub schema_name: String,
    pub schema_encoding: String,
    pub message_encoding: String,
}

/// Everything in one recording, decoded.
#[derive(Debug, Default, Clone)]
pub struct LogReader {
    /// `(log_time_nanos, message)` per tick.
    pub joints: Vec<(u64, LegJoints)>,
    pub loop_diagnostics: Vec<(u64, LoopDiagnostics)>,
    pub transforms: Vec<(u64, FrameTransforms)>,
    /// Metadata records by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Attachments by name.
    pub attachments: BTreeMap<String, Vec<u8>>,
    pub channels: Vec<SchemaInfo>,
    /// The file ended without a footer (crash / power loss); read up to the break.
    pub truncated: bool,
}

impl LogReader {
    pub fn open(path: impl AsRef<Path>) -> Result<LogReader, ReadError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
            path: path.display().to_string(),
            source,
        })?;
        LogReader::from_bytes(&bytes)
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<LogReader, ReadError> {
        let mut out = LogReader::default();
        let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
        let mut topics: BTreeMap<u16, String> = BTreeMap::new();
        let mut saw_footer = false;
        let reader = mcap::read::LinearReader::new_with_options(
            bytes,
            mcap::read::Options::IgnoreEndMagic.into(),
        )?;
        for record in reader {
            let record = match record {
                Ok(r) => r,
                // A torn tail after the last complete chunk: keep what was read.
                Err(_) if !out.joints.is_empty() || !out.metadata.is_empty() => {
                    out.truncated = true;
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            match record {
                Record::Chunk { header, data } => {
                    for inner in mcap::read::ChunkReader::new(header, &data)? {
                        out.handle(inner?, &mut schemas, &mut topics)?;
                    }
                }
                Record::Footer(_) => saw_footer = true,
                other => out.handle(other, &mut schemas, &mut topics)?,
            }
        }
        out.truncated |= !saw_footer;
        Ok(out)
    }

    fn handle(
        &mut self,
        record: Record<'_>,
        schemas: &mut BTreeMap<u16, (String, String)>,
        topics: &mut BTreeMap<u16, String>,
    ) -> Result<(), ReadError> {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(ch) => {
                if !topics.contains_key(&ch.id) {
                    let (schema_name, schema_encoding) =
                        schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                    self.channels.push(SchemaInfo {
                        topic: ch.topic.clone(),
                        schema_name,
                        schema_encoding,
                        message_encoding: ch.message_encoding.clone(),
                    });
                }
                topics.insert(ch.id, ch.topic);
            }
            Record::Message { header, data } => {
                let topic = topics
                    .get(&header.channel_id)
                    .ok_or(ReadError::UnknownChannel(header.channel_id))?;
                let err = |source| ReadError::Decode {
                    topic: topic.clone(),
                    sequence: header.sequence,
                    source,
                };
                let t = header.log_time;
                match topic.as_str() {
                    TOPIC_JOINTS => self
                        .joints
                        .push((t, LegJoints::decode(&data[..]).map_err(err)?)),
                    TOPIC_LOOP => self
                        .loop_diagnostics
                        .push((t, LoopDiagnostics::decode(&data[..]).map_err(err)?)),
                    TOPIC_TF => self
                        .transforms
                        .push((t, FrameTransforms::decode(&data[..]).map_err(err)?)),
                    _ => {}
                }
            }
            Record::Metadata(m) => {
                self.metadata.insert(m.name, m.metadata);
            }
            Record::Attachment { header, data, .. } => {
                self.attachments.insert(header.name, data.into_owned());
            }
            _ => {}
        }
        Ok(())
    }

    /// A metadata value, if present.
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record)?.get(key).map(String::as_str)
    }

    /// A numeric metadata value, if present and a number.
    pub fn meta_f64(&self, record: &str, key: &str) -> Option<f64> {
        self.meta(record, key)?.parse().ok()
    }
}
