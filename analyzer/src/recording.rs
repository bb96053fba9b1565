//! A recorder file read into columns: what the analysis, `info` and `recover` work from.
//!
//! Reads record by record (no summary section needed), so a file cut off by a crash or power loss
//! is read up to its last complete chunk, and a chunk that is damaged (CRC mismatch, bad
//! compression) is skipped with the rest kept. Everything lost is described in [`DataLoss`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::{ChunkHeader, Record};
use prost::Message as _;
use recorder::log_format::{
    KEY_LOG_FORMAT_VERSION, LOG_FORMAT_VERSION, LegJoints, META_CALIBRATION, META_RECORDER,
    META_RUN_END, TOPIC_JOINTS,
};

use crate::error::ReadError;

/// The number of joints of one leg.
pub const JOINTS: usize = 3;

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

/// An attachment, kept whole (recover writes it back).
#[derive(Debug, Clone, PartialEq)]
pub struct Attachment {
    pub name: String,
    pub media_type: String,
    pub log_time_nanos: u64,
    pub create_time_nanos: u64,
    pub data: Vec<u8>,
}

/// What could not be read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DataLoss {
    /// The file stops inside a record (a crash or power cut): byte offset where reading stopped.
    pub truncated_at_byte: Option<u64>,
    /// Chunks skipped as damaged, with why.
    pub damaged_chunks: Vec<String>,
    /// Messages on the joints topic that did not decode, with why (first few).
    pub bad_messages: Vec<String>,
    /// How many joint messages were dropped as bad.
    pub bad_message_count: u64,
}

impl DataLoss {
    pub fn is_empty(&self) -> bool {
        self.truncated_at_byte.is_none()
            && self.damaged_chunks.is_empty()
            && self.bad_message_count == 0
    }
}

/// The per-tick columns of `/leg/joints`, in file order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ticks {
    pub log_time_nanos: Vec<i64>,
    /// Per joint: when its encoder was read (the hold of `duty` starts there).
    pub sample_time_nanos: [Vec<i64>; JOINTS],
    pub duty: [Vec<f64>; JOINTS],
    pub counts: [Vec<i64>; JOINTS],
}

impl Ticks {
    pub fn len(&self) -> usize {
        self.log_time_nanos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.log_time_nanos.is_empty()
    }
}

/// A recording, read.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    pub path: PathBuf,
    pub file_bytes: u64,
    pub ticks: Ticks,
    pub channels: Vec<ChannelInfo>,
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub attachments: Vec<Attachment>,
    /// The file ends with a footer and the magic bytes.
    pub has_footer: bool,
    pub loss: DataLoss,
}

impl Recording {
    /// Whether the recorder finished the file: a footer, and the `run_end` record it writes last.
    pub fn closed_cleanly(&self) -> bool {
        self.has_footer && self.metadata.contains_key(META_RUN_END)
    }

    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record)?.get(key).map(String::as_str)
    }

    /// Reads `path`. Fails only when nothing usable is there; damage past good data is reported
    /// in [`Recording::loss`].
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(path, &bytes)
    }

    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self, ReadError> {
        let mut rec = Recording {
            path: path.to_owned(),
            file_bytes: bytes.len() as u64,
            ..Default::default()
        };
        let mut visitor = Collector {
            rec: &mut rec,
            schemas: BTreeMap::new(),
            joints_channel: None,
        };
        let scan = scan_records(path, bytes, &mut |r| visitor.record(r))?;
        rec.has_footer = scan.has_footer;
        rec.loss.truncated_at_byte = scan.truncated_at_byte;
        rec.loss.damaged_chunks = scan.damaged_chunks;
        Ok(rec)
    }

    /// Checks that the file is one the analysis can use: the joints channel with the schema we
    /// know, and at least one tick.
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
        let version = self
            .meta(META_RECORDER, KEY_LOG_FORMAT_VERSION)
            .unwrap_or("1 (no version key)");
        if version != LOG_FORMAT_VERSION.to_string() {
            return Err(ReadError::FormatVersion {
                path: self.path.clone(),
                found: version.to_owned(),
                expected: LOG_FORMAT_VERSION,
            });
        }
        if self.ticks.is_empty() {
            return Err(ReadError::NoTicks {
                path: self.path.clone(),
            });
        }
        if !self.metadata.contains_key(META_CALIBRATION) {
            return Err(ReadError::MissingMetadata {
                path: self.path.clone(),
                record: META_CALIBRATION.to_owned(),
            });
        }
        Ok(())
    }
}

/// What a scan of the records found besides the records themselves.
pub struct Scan {
    pub has_footer: bool,
    pub truncated_at_byte: Option<u64>,
    pub damaged_chunks: Vec<String>,
}

/// Walks every record of an MCAP file, chunks opened and their CRC checked. A record cut off by
/// the end of the file ends the walk (reported, not an error, once anything was read); a damaged
/// chunk is skipped. Fails on a file that is not MCAP at all.
pub fn scan_records(
    path: &Path,
    bytes: &[u8],
    visit: &mut dyn FnMut(Record<'_>) -> Result<(), ReadError>,
) -> Result<Scan, ReadError> {
    if bytes.len() < 8 || &bytes[..8] != mcap::MAGIC {
        return Err(ReadError::NotMcap {
            path: path.to_owned(),
            length: bytes.len() as u64,
        });
    }
    let mut scan = Scan {
        has_footer: false,
        truncated_at_byte: None,
        damaged_chunks: Vec::new(),
    };
    // Top-level records are opcode (1 byte), length (8 bytes LE), body; split them here so every
    // offset is known and no declared length is trusted before it is checked against the file.
    let mut offset = 8usize;
    let mut index = 0u64;
    while offset < bytes.len() {
        let rest = &bytes[offset..];
        if rest.len() == 8 && rest == mcap::MAGIC {
            break;
        }
        if rest.len() < 9 {
            scan.truncated_at_byte = Some(offset as u64);
            break;
        }
        let op = rest[0];
        let len = u64::from_le_bytes(rest[1..9].try_into().expect("8 bytes"));
        if len > (rest.len() - 9) as u64 {
            // Cut off (a crash) or a corrupt length: either way nothing after it can be trusted.
            scan.truncated_at_byte = Some(offset as u64);
            break;
        }
        let body = &rest[9..9 + len as usize];
        let record = match parse_record(op, body) {
            Ok(r) => r,
            Err(source) if index == 0 => {
                return Err(ReadError::Mcap {
                    path: path.to_owned(),
                    record: index,
                    source,
                });
            }
            Err(e) => {
                scan.damaged_chunks.push(format!(
                    "record #{index} at byte {offset} (opcode {op:#04x}) does not parse: {e}"
                ));
                offset += 9 + len as usize;
                index += 1;
                continue;
            }
        };
        match record {
            Record::Chunk { header, data } => match open_chunk(&header, &data) {
                Ok(inner) => {
                    if let Err(e) = for_each_in_chunk(&inner, visit)? {
                        scan.damaged_chunks.push(format!("chunk record #{index} at byte {offset}: {e}; the records before it were kept"));
                    }
                }
                Err(why) => scan.damaged_chunks.push(format!(
                    "chunk record #{index} at byte {offset} (log time {}..{} ns): {why}",
                    header.message_start_time, header.message_end_time
                )),
            },
            Record::Footer(_) => scan.has_footer = true,
            Record::DataEnd(_) => {}
            other => visit(other)?,
        }
        offset += 9 + len as usize;
        index += 1;
    }
    Ok(scan)
}

/// `mcap::parse_record`, with the lengths inside an attachment checked first: the mcap crate slices
/// an attachment's body by its declared lengths and would panic on a short one.
fn parse_record(op: u8, body: &[u8]) -> mcap::McapResult<Record<'_>> {
    const ATTACHMENT: u8 = 0x09;
    if op == ATTACHMENT && !attachment_lengths_fit(body) {
        return Err(mcap::McapError::BadAttachmentLength {
            header: body.len() as u64,
            available: body.len() as u64,
        });
    }
    mcap::parse_record(op, body)
}

/// log_time u64, create_time u64, name (u32 len + bytes), media_type (u32 len + bytes),
/// data (u64 len + bytes), crc u32: do the declared lengths fit in `body`?
fn attachment_lengths_fit(body: &[u8]) -> bool {
    let mut at = 16usize;
    for _ in 0..2 {
        let Some(len) = body
            .get(at..at + 4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize)
        else {
            return false;
        };
        at = match at.checked_add(4 + len) {
            Some(next) if next <= body.len() => next,
            _ => return false,
        };
    }
    let Some(len) = body
        .get(at..at + 8)
        .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    else {
        return false;
    };
    (body.len() - at - 8) as u64 >= len.saturating_add(4)
}

/// Visits the records of an opened chunk. The outer `Result` is the visitor's; the inner one says
/// where the chunk's own content stopped making sense.
fn for_each_in_chunk(
    inner: &[u8],
    visit: &mut dyn FnMut(Record<'_>) -> Result<(), ReadError>,
) -> Result<Result<(), String>, ReadError> {
    let mut at = 0usize;
    while at < inner.len() {
        let rest = &inner[at..];
        if rest.len() < 9 {
            return Ok(Err(format!("{} stray bytes at its end", rest.len())));
        }
        let len = u64::from_le_bytes(rest[1..9].try_into().expect("8 bytes"));
        if len > (rest.len() - 9) as u64 {
            return Ok(Err(format!(
                "a record at offset {at} declares {len} bytes, more than the chunk holds"
            )));
        }
        match parse_record(rest[0], &rest[9..9 + len as usize]) {
            Ok(r) => visit(r)?,
            Err(e) => {
                return Ok(Err(format!(
                    "the record at offset {at} does not parse ({e})"
                )));
            }
        }
        at += 9 + len as usize;
    }
    Ok(Ok(()))
}

/// The uncompressed content of a chunk, its CRC checked. Sizes come from the file and are not
/// trusted: a declared length is checked against what is there before anything is allocated.
fn open_chunk(header: &ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
    const MAX_CHUNK_BYTES: u64 = 1 << 30;
    if header.uncompressed_size > MAX_CHUNK_BYTES {
        return Err(format!(
            "declares {} bytes uncompressed, more than the 1 GiB a recorder chunk can be",
            header.uncompressed_size
        ));
    }
    let inner = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => {
            // Never reserve on the declared size alone: it is compared with what is there after.
            let mut out = Vec::with_capacity(
                (header.uncompressed_size as usize)
                    .min(data.len().saturating_mul(8))
                    .min(64 << 20),
            );
            let mut decoder =
                zstd::stream::read::Decoder::new(data).map_err(|e| format!("zstd: {e}"))?;
            std::io::copy(
                &mut std::io::Read::take(&mut decoder, header.uncompressed_size + 1),
                &mut out,
            )
            .map_err(|e| format!("zstd: {e}"))?;
            out
        }
        "lz4" => {
            return Err(
                "lz4 compression is not supported by this analyzer (the recorder writes zstd)"
                    .into(),
            );
        }
        other => return Err(format!("unknown compression `{other}`")),
    };
    if inner.len() as u64 != header.uncompressed_size {
        return Err(format!(
            "holds {} bytes, its header says {}",
            inner.len(),
            header.uncompressed_size
        ));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(&inner);
        if crc != header.uncompressed_crc {
            return Err(format!(
                "CRC mismatch (stored {:08X}, computed {crc:08X})",
                header.uncompressed_crc
            ));
        }
    }
    Ok(inner)
}

/// Collects records into a [`Recording`].
struct Collector<'a> {
    rec: &'a mut Recording,
    schemas: BTreeMap<u16, (String, String)>,
    joints_channel: Option<u16>,
}

impl Collector<'_> {
    fn record(&mut self, record: Record<'_>) -> Result<(), ReadError> {
        match record {
            Record::Schema { header, .. } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(ch) => {
                if self.rec.channels.iter().any(|c| c.id == ch.id) {
                    return Ok(());
                }
                let (schema_name, schema_encoding) =
                    self.schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                if ch.topic == TOPIC_JOINTS {
                    self.joints_channel = Some(ch.id);
                }
                self.rec.channels.push(ChannelInfo {
                    id: ch.id,
                    topic: ch.topic,
                    schema_name,
                    schema_encoding,
                    message_encoding: ch.message_encoding,
                    message_count: 0,
                    log_time_range_nanos: None,
                });
            }
            Record::Message { header, data } => {
                let Some(ch) = self
                    .rec
                    .channels
                    .iter_mut()
                    .find(|c| c.id == header.channel_id)
                else {
                    self.rec.loss.bad_message_count += 1;
                    if self.rec.loss.bad_messages.len() < 5 {
                        self.rec.loss.bad_messages.push(format!(
                            "message {} on unknown channel id {}",
                            header.sequence, header.channel_id
                        ));
                    }
                    return Ok(());
                };
                ch.message_count += 1;
                let t = header.log_time;
                ch.log_time_range_nanos = Some(match ch.log_time_range_nanos {
                    Some((a, b)) => (a.min(t), b.max(t)),
                    None => (t, t),
                });
                if Some(header.channel_id) == self.joints_channel {
                    self.joint_message(header.sequence, t, &data);
                }
            }
            Record::Metadata(m) => {
                self.rec.metadata.insert(m.name, m.metadata);
            }
            Record::Attachment { header, data, .. } => self.rec.attachments.push(Attachment {
                name: header.name,
                media_type: header.media_type,
                log_time_nanos: header.log_time,
                create_time_nanos: header.create_time,
                data: data.into_owned(),
            }),
            _ => {}
        }
        Ok(())
    }

    /// Decodes one tick; a bad one is counted and skipped, the others kept.
    fn joint_message(&mut self, sequence: u32, log_time: u64, data: &[u8]) {
        let bad = |why: String, loss: &mut DataLoss| {
            loss.bad_message_count += 1;
            if loss.bad_messages.len() < 5 {
                loss.bad_messages.push(format!(
                    "{TOPIC_JOINTS} message {sequence} (log time {log_time} ns): {why}"
                ));
            }
        };
        let msg = match LegJoints::decode(data) {
            Ok(m) => m,
            Err(e) => {
                return bad(
                    format!("does not decode as {}: {e}", "LegJoints"),
                    &mut self.rec.loss,
                );
            }
        };
        let n = [
            msg.duty.len(),
            msg.counts.len(),
            msg.sample_offset_nanos.len(),
            msg.q_rad.len(),
        ];
        if n.iter().any(|&k| k != JOINTS) {
            return bad(
                format!(
                    "expected {JOINTS} values per field, got duty {}, counts {}, sample offsets {}, angles {}",
                    n[0], n[1], n[2], n[3]
                ),
                &mut self.rec.loss,
            );
        }
        if let Some(j) = (0..JOINTS).find(|&j| !msg.duty[j].is_finite()) {
            return bad(
                format!("joint{j} duty is {}, not a finite number", msg.duty[j]),
                &mut self.rec.loss,
            );
        }
        // Sample times must sit within ±10 s of the message's own log time (so one wild value
        // cannot poison every tick after it; this also keeps log_time + offset inside i64) and go
        // forward on every joint.
        const NEAR_NANOS: i64 = 10_000_000_000;
        if log_time > i64::MAX as u64 - NEAR_NANOS as u64 {
            return bad(
                format!("log time {log_time} ns is out of range"),
                &mut self.rec.loss,
            );
        }
        if let Some(j) =
            (0..JOINTS).find(|&j| msg.sample_offset_nanos[j].unsigned_abs() > NEAR_NANOS as u64)
        {
            return bad(
                format!(
                    "joint{j} sample offset {} ns is more than 10 s from the log time {log_time} ns",
                    msg.sample_offset_nanos[j]
                ),
                &mut self.rec.loss,
            );
        }
        let sample_time = |j: usize| log_time as i64 + msg.sample_offset_nanos[j];
        let ticks = &mut self.rec.ticks;
        if let Some(j) = (0..JOINTS).find(|&j| {
            ticks.sample_time_nanos[j]
                .last()
                .is_some_and(|&last| sample_time(j) <= last)
        }) {
            return bad(
                format!(
                    "joint{j} sample time {} ns does not come after the previous tick's {} ns",
                    sample_time(j),
                    ticks.sample_time_nanos[j]
                        .last()
                        .copied()
                        .unwrap_or_default()
                ),
                &mut self.rec.loss,
            );
        }
        ticks.log_time_nanos.push(log_time as i64);
        for j in 0..JOINTS {
            ticks.sample_time_nanos[j].push(sample_time(j));
            ticks.duty[j].push(f64::from(msg.duty[j]));
            ticks.counts[j].push(msg.counts[j]);
        }
    }
}

#[cfg(test)]
mod tests {
    //! The reader against files made here with the mcap writer: good, cut, damaged, not MCAP.
    use super::*;

    /// A small recording: `ticks` joint messages in chunks of `per_chunk`, a calibration record,
    /// an attachment; finished with a footer when `finish`.
    pub(crate) fn synthetic(ticks: usize, per_chunk: u64) -> Vec<u8> {
        synthetic_with_schema(ticks, per_chunk, None)
    }

    /// As [`synthetic`], with the joints channel's schema renamed to `schema_name` if given.
    fn synthetic_with_schema(ticks: usize, per_chunk: u64, schema_name: Option<&str>) -> Vec<u8> {
        let mut buf = std::io::Cursor::new(Vec::new());
        {
            let mut w = mcap::WriteOptions::new()
                .compression(Some(mcap::Compression::Zstd))
                .chunk_size(Some(per_chunk))
                .create(&mut buf)
                .unwrap();
            let schema = <LegJoints as foxglove::Encode>::get_schema().unwrap();
            let name = schema_name.map_or(schema.name.to_string(), str::to_owned);
            let sid = w.add_schema(&name, &schema.encoding, &schema.data).unwrap();
            let cid = w
                .add_channel(sid, TOPIC_JOINTS, "protobuf", &BTreeMap::new())
                .unwrap();
            let mut cal = BTreeMap::new();
            for j in 0..JOINTS {
                cal.insert(
                    recorder::log_format::joint_key(j, recorder::log_format::JF_COUNTS_PER_RAD),
                    "509.2958178940651".to_owned(),
                );
            }
            w.write_metadata(&mcap::records::Metadata {
                name: META_CALIBRATION.into(),
                metadata: cal,
            })
            .unwrap();
            w.write_metadata(&mcap::records::Metadata {
                name: META_RECORDER.into(),
                metadata: [(
                    KEY_LOG_FORMAT_VERSION.to_owned(),
                    LOG_FORMAT_VERSION.to_string(),
                )]
                .into(),
            })
            .unwrap();
            w.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: "config.toml".into(),
                media_type: "application/toml".into(),
                data: b"x = 1".as_slice().into(),
            })
            .unwrap();
            for k in 0..ticks as u64 {
                let t = 1_000_000_000 + k * 2_000_000;
                let msg = LegJoints {
                    tick: k,
                    duty: vec![0.1, 0.2, 0.3],
                    counts: vec![k as i64, -(k as i64), 7],
                    sample_offset_nanos: vec![0; 3],
                    q_rad: vec![0.0; 3],
                    lateness_micros: 0,
                };
                let header = mcap::records::MessageHeader {
                    channel_id: cid,
                    sequence: k as u32,
                    log_time: t,
                    publish_time: t,
                };
                w.write_to_known_channel(&header, &msg.encode_to_vec())
                    .unwrap();
            }
            w.finish().unwrap();
        }
        buf.into_inner()
    }

    fn read(bytes: &[u8]) -> Result<Recording, ReadError> {
        Recording::from_bytes(Path::new("test.mcap"), bytes)
    }

    #[test]
    fn a_complete_file_reads_whole() {
        let rec = read(&synthetic(500, 4096)).unwrap();
        assert!(rec.has_footer && rec.loss.is_empty());
        assert_eq!(rec.ticks.len(), 500);
        assert_eq!(rec.ticks.counts[1][499], -499);
        assert_eq!(rec.attachments[0].name, "config.toml");
        rec.require_joints().unwrap();
        assert_eq!(rec.channels[0].message_count, 500);
    }

    #[test]
    fn a_cut_file_keeps_every_complete_chunk_at_every_cut() {
        let bytes = synthetic(2000, 4096);
        let whole = read(&bytes).unwrap().ticks.len();
        let mut last = 0;
        // Cut everywhere through the data: never a panic, never more ticks than there are, and
        // the count never falls as the cut moves on.
        for cut in (9..bytes.len()).step_by(97) {
            let rec = read(&bytes[..cut]).unwrap_or_default();
            assert!(rec.ticks.len() <= whole);
            assert!(
                rec.ticks.len() >= last,
                "cut {cut}: {} < {last}",
                rec.ticks.len()
            );
            last = rec.ticks.len();
            if cut < bytes.len() - 200 {
                assert!(!rec.has_footer);
            }
        }
        assert!(last > 1900, "the last cuts keep nearly everything ({last})");
    }

    #[test]
    fn a_flipped_byte_inside_a_chunk_loses_that_chunk_only() {
        let mut bytes = synthetic(2000, 4096);
        let whole = read(&bytes).unwrap();
        // Flip a byte in the middle of the third chunk record (opcode 0x06).
        let mut at = 8;
        let mut chunks_seen = 0;
        loop {
            let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
            if bytes[at] == 0x06 {
                chunks_seen += 1;
                if chunks_seen == 3 {
                    bytes[at + 9 + len / 2] ^= 0x55;
                    break;
                }
            }
            at += 9 + len;
        }
        let rec = read(&bytes).unwrap();
        assert!(
            !rec.loss.damaged_chunks.is_empty() || rec.loss.bad_message_count > 0,
            "{:?}",
            rec.loss
        );
        assert!(rec.ticks.len() < whole.ticks.len() && rec.ticks.len() > whole.ticks.len() / 2);
    }

    #[test]
    fn a_huge_declared_length_is_not_allocated() {
        let mut bytes = synthetic(100, 4096);
        // The first record after the magic is the header; make its length absurd.
        bytes[9..17].copy_from_slice(&u64::MAX.to_le_bytes());
        let rec = read(&bytes).unwrap();
        assert_eq!(rec.loss.truncated_at_byte, Some(8));
        assert!(rec.ticks.is_empty());
        assert!(matches!(
            rec.require_joints(),
            Err(ReadError::MissingChannel { .. })
        ));
    }

    #[test]
    fn a_schema_it_does_not_know_is_one_clear_error() {
        let rec = read(&synthetic_with_schema(10, 4096, Some("other.Joints"))).unwrap();
        let err = rec.require_joints().unwrap_err().to_string();
        assert!(
            err.contains("test.mcap")
                && err.contains("/leg/joints")
                && err.contains("other.Joints")
                && err.contains("legjoints.LegJoints"),
            "{err}"
        );
    }

    #[test]
    fn a_file_of_another_log_format_version_is_refused_by_name() {
        let mut rec = read(&synthetic(10, 4096)).unwrap();
        rec.require_joints().unwrap();
        let recorder = rec.metadata.get_mut(META_RECORDER).unwrap();
        recorder.insert(KEY_LOG_FORMAT_VERSION.to_owned(), "3".to_owned());
        let err = rec.require_joints().unwrap_err().to_string();
        assert!(
            err.contains("test.mcap") && err.contains("version 3"),
            "{err}"
        );
        // Files from before the key existed are version 1.
        rec.metadata.get_mut(META_RECORDER).unwrap().clear();
        let err = rec.require_joints().unwrap_err().to_string();
        assert!(err.contains("version 1"), "{err}");
    }

    #[test]
    fn a_short_attachment_is_damage_not_a_panic() {
        // An attachment record whose declared data length runs past its body: the mcap crate
        // would slice out of bounds; the reader must report it and keep the rest.
        let mut bytes = synthetic(50, 4096);
        let mut at = 8;
        loop {
            let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
            if bytes[at] == 0x09 {
                // data length field: after log/create times and the two strings.
                let body = at + 9;
                let name_len =
                    u32::from_le_bytes(bytes[body + 16..body + 20].try_into().unwrap()) as usize;
                let media = body + 20 + name_len;
                let media_len =
                    u32::from_le_bytes(bytes[media..media + 4].try_into().unwrap()) as usize;
                let data_len_at = media + 4 + media_len;
                bytes[data_len_at..data_len_at + 8].copy_from_slice(&(len as u64).to_le_bytes());
                break;
            }
            at += 9 + len;
        }
        let rec = read(&bytes).unwrap();
        assert!(rec.attachments.is_empty());
        assert_eq!(rec.ticks.len(), 50);
        assert!(!rec.loss.damaged_chunks.is_empty(), "{:?}", rec.loss);
    }

    #[test]
    fn not_mcap_and_empty_are_errors_naming_the_file() {
        for bytes in [&b""[..], b"PAR1 not at all"] {
            let err = read(bytes).unwrap_err().to_string();
            assert!(
                err.contains("test.mcap") && err.contains("not an MCAP file"),
                "{err}"
            );
        }
        // Only the magic: readable, but nothing to analyse.
        let err = read(mcap::MAGIC)
            .unwrap()
            .require_joints()
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("test.mcap") && err.contains("/leg/joints"),
            "{err}"
        );
    }
}
