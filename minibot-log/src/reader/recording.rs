//! A recording, read: channels, metadata, attachments, the ticks as columns, and what was lost.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::collect::Collector;
use super::damage::DataLoss;
use super::scan::scan_source;
use super::source::{FileSource, Source};
use super::{ReadError, ReadOptions};
use crate::{
    FrameTransforms, JOINT_COUNT, LOG_FORMAT_VERSION, LegJoints, LoopDiagnostics, META_CALIBRATION,
    META_RECORDER, META_RUN_END, MetadataError, MetadataMap, RecorderRecord, TOPIC_JOINTS,
};

/// One channel as stored in the file, with how many messages were read on it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub schema_name: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub message_count: u64,
    /// First and last log time, ns.
    pub log_time_range_nanos: Option<(u64, u64)>,
}

/// An attachment, kept whole (`recover` writes it back).
#[derive(Debug, Clone, PartialEq)]
pub struct Attachment {
    pub name: String,
    pub media_type: String,
    pub log_time_nanos: u64,
    pub create_time_nanos: u64,
    pub data: Vec<u8>,
}

/// The ticks of `/leg/joints` that passed the reader's checks, as columns in file order.
///
/// 76 bytes per tick with [`ReadOptions::analysis`] (tick and log time 8 each, three sample
/// times and three counts 8 each, three duties 4 each); 96 with the plot fields (three angles 4
/// each, lateness 8).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ticks {
    pub tick: Vec<u64>,
    /// The message's log time (CLOCK_MONOTONIC), ns.
    pub log_time_nanos: Vec<i64>,
    /// Per joint: when its counts were sampled (log time + offset), ns; the hold of `duty` starts
    /// there.
    pub sample_time_nanos: [Vec<i64>; JOINT_COUNT],
    /// Per joint: the duty written at this tick, as the file's `float` holds it (exact: a
    /// multiple of 2⁻¹⁶, so `f64::from` gives the duty the recorder applied).
    pub duty: [Vec<f32>; JOINT_COUNT],
    /// Per joint: encoder counts, `encoder_inverted` applied.
    pub counts: [Vec<i64>; JOINT_COUNT],
    /// Per joint: the logged angle (float, for plots); empty unless [`ReadOptions::plot_fields`].
    pub q_rad: [Vec<f32>; JOINT_COUNT],
    /// Wake-up lateness, µs; empty unless [`ReadOptions::plot_fields`].
    pub lateness_micros: Vec<i64>,
    /// What the recorder's protection did ([`LegJoints::limit_flags`]); empty unless
    /// [`ReadOptions::plot_fields`].
    pub limit_flags: Vec<u32>,
}

impl Ticks {
    pub fn len(&self) -> usize {
        self.log_time_nanos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.log_time_nanos.is_empty()
    }

    /// Tick `i` as the message it was read from (needs [`ReadOptions::plot_fields`]).
    pub fn message(&self, i: usize) -> LegJoints {
        let log_time = self.log_time_nanos[i];
        LegJoints {
            tick: self.tick[i],
            duty: (0..JOINT_COUNT).map(|j| self.duty[j][i]).collect(),
            counts: (0..JOINT_COUNT).map(|j| self.counts[j][i]).collect(),
            sample_offset_nanos: (0..JOINT_COUNT)
                .map(|j| self.sample_time_nanos[j][i] - log_time)
                .collect(),
            q_rad: (0..JOINT_COUNT)
                .map(|j| self.q_rad[j].get(i).copied().unwrap_or(f32::NAN))
                .collect(),
            lateness_micros: self.lateness_micros.get(i).copied().unwrap_or_default(),
            limit_flags: self.limit_flags.get(i).copied().unwrap_or_default(),
        }
    }
}

/// A recording, read.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    pub path: PathBuf,
    pub file_bytes: u64,
    /// The ticks kept, unless they were handed over in blocks ([`Recording::open_in_blocks`]).
    pub ticks: Ticks,
    /// How many ticks were kept (handed over in blocks or not).
    pub tick_count: usize,
    /// The first and last kept tick's log time, ns.
    pub tick_log_time_range_nanos: Option<(i64, i64)>,
    /// `/leg/loop`, with log times; empty unless [`ReadOptions::loop_diagnostics`].
    pub loop_diagnostics: Vec<(u64, LoopDiagnostics)>,
    /// `/tf`, with log times; empty unless [`ReadOptions::transforms`].
    pub transforms: Vec<(u64, FrameTransforms)>,
    pub channels: Vec<ChannelInfo>,
    pub metadata: BTreeMap<String, MetadataMap>,
    pub attachments: Vec<Attachment>,
    /// The file ends with a footer and the magic bytes.
    pub has_footer: bool,
    pub loss: DataLoss,
}

impl Recording {
    /// Reads `path` with everything kept. Fails only when nothing usable is there; damage past
    /// good data is described in [`Recording::loss`].
    pub fn open(path: &Path) -> Result<Recording, ReadError> {
        Self::open_with(path, ReadOptions::default())
    }

    /// Reads `path` front to back, one record in memory at a time.
    pub fn open_with(path: &Path, options: ReadOptions) -> Result<Recording, ReadError> {
        let mut source = FileSource::open(path).map_err(|source| ReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::read(path, &mut source, options)
    }

    /// As [`Recording::open_with`], handing the ticks to `on_block` in blocks of `block_ticks`
    /// (the last one shorter) as they are read, with the recording as read so far: the reader
    /// then never holds more than one block of ticks. The recording returned has the rest
    /// (`ticks` empty; `tick_count` counts them all).
    pub fn open_in_blocks(
        path: &Path,
        options: ReadOptions,
        block_ticks: usize,
        on_block: &mut dyn FnMut(&Recording, Ticks),
    ) -> Result<Recording, ReadError> {
        let mut source = FileSource::open(path).map_err(|source| ReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::read_with(
            path,
            &mut source,
            options,
            Some((block_ticks.max(1), on_block)),
        )
    }

    /// As [`Recording::open_in_blocks`], from a file's bytes.
    pub fn from_bytes_in_blocks(
        path: &Path,
        bytes: &[u8],
        options: ReadOptions,
        block_ticks: usize,
        on_block: &mut dyn FnMut(&Recording, Ticks),
    ) -> Result<Recording, ReadError> {
        Self::read_with(
            path,
            &mut { bytes },
            options,
            Some((block_ticks.max(1), on_block)),
        )
    }

    /// Reads a file's bytes; `path` names it in errors.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Recording, ReadError> {
        Self::from_bytes_with(path, bytes, ReadOptions::default())
    }

    pub fn from_bytes_with(
        path: &Path,
        bytes: &[u8],
        options: ReadOptions,
    ) -> Result<Recording, ReadError> {
        Self::read(path, &mut { bytes }, options)
    }

    fn read(
        path: &Path,
        source: &mut (impl Source + Send),
        options: ReadOptions,
    ) -> Result<Recording, ReadError> {
        Self::read_with(path, source, options, None)
    }

    fn read_with(
        path: &Path,
        source: &mut (impl Source + Send),
        options: ReadOptions,
        blocks: Option<super::collect::BlockSink<'_>>,
    ) -> Result<Recording, ReadError> {
        let mut rec = Recording {
            path: path.to_owned(),
            file_bytes: source.len(),
            ..Default::default()
        };
        let mut collector = Collector::new(&mut rec, options, blocks);
        let scan = scan_source(path, source, &mut |r| collector.record(r))?;
        collector.hand_over();
        rec.has_footer = scan.has_footer;
        // The scan's findings first (file order), then the collector's (conflicts, bad messages).
        let found = std::mem::take(&mut rec.loss.damage);
        rec.loss.damage = scan.damage;
        rec.loss.damage.extend(found);
        Ok(rec)
    }

    /// Whether the recorder finished the file: a footer, and the `run_end` record it writes last.
    pub fn closed_cleanly(&self) -> bool {
        self.has_footer && self.metadata.contains_key(META_RUN_END)
    }

    /// A metadata value, if present.
    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record)?.get(key).map(String::as_str)
    }

    /// A metadata record, or an error naming the file and the record.
    pub fn record(&self, name: &str) -> Result<&MetadataMap, ReadError> {
        crate::record_or_missing(&self.metadata, name).map_err(|source| self.metadata_error(source))
    }

    /// A metadata error, with this file's path.
    pub fn metadata_error(&self, source: MetadataError) -> ReadError {
        ReadError::Metadata {
            path: self.path.clone(),
            source,
        }
    }

    /// The attachment called `name`.
    pub fn attachment(&self, name: &str) -> Option<&Attachment> {
        self.attachments.iter().find(|a| a.name == name)
    }

    /// Every tick as the message it was read from, with its log time (needs
    /// [`ReadOptions::plot_fields`]; tests compare whole messages).
    pub fn joint_messages(&self) -> Vec<(u64, LegJoints)> {
        (0..self.ticks.len())
            .map(|i| (self.ticks.log_time_nanos[i] as u64, self.ticks.message(i)))
            .collect()
    }

    /// Checks that the file is one the analysis can use: the joints channel with our schema, our
    /// log format version, a calibration record and at least one tick.
    pub fn require_joints(&self) -> Result<(), ReadError> {
        let expected = <LegJoints as foxglove::Encode>::get_schema()
            .map(|s| s.name.to_string())
            .unwrap_or_default();
        let Some(ch) = self.channels.iter().find(|c| c.topic == TOPIC_JOINTS) else {
            return Err(ReadError::MissingChannel {
                path: self.path.clone(),
                topic: TOPIC_JOINTS.to_owned(),
                expected: format!("{expected} (protobuf)"),
                found: self
                    .channels
                    .iter()
                    .map(|c| c.topic.clone())
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        if ch.schema_name != expected
            || ch.schema_encoding != "protobuf"
            || ch.message_encoding != "protobuf"
        {
            return Err(ReadError::UnknownSchema {
                path: self.path.clone(),
                topic: ch.topic.clone(),
                expected: format!("{expected} (protobuf)"),
                found: format!(
                    "{} ({} schema, {} messages)",
                    ch.schema_name, ch.schema_encoding, ch.message_encoding
                ),
            });
        }
        // Before the ticks: a file of another version decodes to garbage or not at all.
        let recorder = self.record(META_RECORDER)?;
        let version =
            RecorderRecord::format_version(recorder).map_err(|e| self.metadata_error(e))?;
        if version != LOG_FORMAT_VERSION {
            return Err(ReadError::FormatVersion {
                path: self.path.clone(),
                found: version,
                expected: LOG_FORMAT_VERSION,
            });
        }
        if self.tick_count == 0 {
            return Err(ReadError::NoTicks {
                path: self.path.clone(),
            });
        }
        self.record(META_CALIBRATION)?;
        Ok(())
    }
}
