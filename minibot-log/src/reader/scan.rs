//! Walking every record of an MCAP file front to back, chunks opened and their CRC checked, for
//! any file an MCAP writer produces (chunked or not, any of the three compressions). No summary is
//! needed, so a file cut off by a crash is read up to the cut.

use std::path::Path;
use std::sync::mpsc::{self, Receiver, SyncSender};

use mcap::records::Record;

use super::ReadError;
use super::chunk::{ChunkOpener, for_each_in_chunk};
use super::damage::Damage;
use super::records::{RecordFault, parse_record};
use super::source::Source;

/// What a scan of the records found besides the records themselves.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scan {
    pub has_footer: bool,
    /// What could not be read, in file order (the visitor adds its own findings elsewhere).
    pub damage: Vec<Damage>,
}

impl Scan {
    /// Where the file was cut off, if it was.
    pub fn cut_off_at_byte(&self) -> Option<u64> {
        self.damage.iter().find_map(|d| match d {
            Damage::CutOff { at_byte } => Some(*at_byte),
            _ => None,
        })
    }
}

/// Walks every record of an MCAP file, chunks opened and their CRC checked. A record cut off by
/// the end of the file ends the walk (reported, not an error, once anything was read); a damaged
/// chunk is skipped. Fails on a file that is not MCAP at all.
pub fn scan_records(
    path: &Path,
    bytes: &[u8],
    visit: &mut dyn FnMut(Record<'_>) -> Result<(), ReadError>,
) -> Result<Scan, ReadError> {
    scan_source(path, &mut { bytes }, visit)
}

/// [`scan_records`] over any [`Source`]: the bytes in memory, or a file read record by record.
///
/// Two threads: this one visits the records in file order while a second one reads ahead,
/// splits the records and opens the chunks (zstd and the CRC), handing them over in batches, at
/// most [`BATCHES_AHEAD`] in front. Nothing else runs while a file is read, so the second core
/// was idle.
pub(crate) fn scan_source(
    path: &Path,
    source: &mut (impl Source + Send),
    visit: &mut dyn FnMut(Record<'_>) -> Result<(), ReadError>,
) -> Result<Scan, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_owned(),
        source,
    };
    let file_len = source.len();
    if file_len < 8 || source.bytes(0, 8).map_err(io)? != mcap::MAGIC {
        return Err(ReadError::NotMcap {
            path: path.to_owned(),
            length: file_len,
        });
    }
    std::thread::scope(|scope| {
        let (batches, arrived) = mpsc::sync_channel(BATCHES_AHEAD);
        let (spares, spare) = mpsc::channel();
        let reader = scope.spawn(move || {
            let mut batch = Batch::new(batches);
            let end = split_records(path, source, &mut |item| batch.push(item), &spare);
            // What was read before an error is visited before the error is seen.
            batch.send();
            end
        });
        let mut scan = Scan::default();
        // Ends when the reader is done (its sender dropped); leaving early (a visitor's error)
        // drops the receiver, and the reader stops at its next send.
        for item in arrived.into_iter().flatten() {
            match item {
                Item::Record(record) => visit(record)?,
                Item::Chunk {
                    inner,
                    record,
                    offset,
                } => {
                    if let Err(reason) = for_each_in_chunk(&inner, visit)? {
                        scan.damage.push(Damage::ChunkContent {
                            record,
                            offset,
                            reason,
                        });
                    }
                    // The reader may be gone already: then the buffer is simply freed.
                    let _ = spares.send(inner);
                }
                Item::Damage(damage) => scan.damage.push(damage),
                Item::Footer => scan.has_footer = true,
            }
        }
        let end = reader.join().expect("the record splitter does not panic")?;
        // A file that stops cleanly between records but has no footer was cut off there too
        // (kill -9 or a power cut right after a flush): what the writer held after it is lost.
        if end.cut_at.is_some() || !scan.has_footer {
            scan.damage.push(Damage::CutOff {
                at_byte: end.cut_at.unwrap_or(end.offset),
            });
        }
        Ok(scan)
    })
}

/// Batches the reader may hold ready before the visitor takes them.
const BATCHES_AHEAD: usize = 2;
/// A batch is sent once it holds this many opened bytes or items: one hand-over per ~16 of the
/// recorder's 0.25 s chunks. (One per item, chunk or index record, cost more in thread wake-ups
/// than the second thread saved: the read of an hour took 5 s instead of 2.3.)
const BATCH_BYTES: usize = 1 << 20;
const BATCH_ITEMS: usize = 256;

/// Items gathered for one hand-over.
struct Batch {
    to: SyncSender<Vec<Item>>,
    items: Vec<Item>,
    bytes: usize,
    /// The visitor has stopped (the receiver is gone).
    closed: bool,
}

impl Batch {
    fn new(to: SyncSender<Vec<Item>>) -> Self {
        Batch {
            to,
            items: Vec::new(),
            bytes: 0,
            closed: false,
        }
    }

    /// Adds an item; `false` once the visitor has stopped.
    fn push(&mut self, item: Item) -> bool {
        if let Item::Chunk { inner, .. } = &item {
            self.bytes += inner.len();
        }
        self.items.push(item);
        if self.bytes >= BATCH_BYTES || self.items.len() >= BATCH_ITEMS {
            self.send();
        }
        !self.closed
    }

    fn send(&mut self) {
        if !self.items.is_empty() && !self.closed {
            self.closed = self.to.send(std::mem::take(&mut self.items)).is_err();
        }
        self.bytes = 0;
    }
}

/// What the record splitter hands the visiting thread, in file order.
enum Item {
    /// A top-level record other than a chunk, footer or data end.
    Record(Record<'static>),
    /// A chunk's content, opened and its CRC checked; the buffer goes back to the splitter.
    Chunk {
        inner: Vec<u8>,
        record: u64,
        offset: u64,
    },
    Damage(Damage),
    Footer,
}

/// Where the splitter stopped.
struct End {
    /// The record the file was cut off at, if it was.
    cut_at: Option<u64>,
    /// The end of the last record read.
    offset: u64,
}

/// Splits the records after the magic and opens the chunks, handing each to `send`. Stops at
/// the file's end, at a cut, or when `send` says the visitor has stopped.
fn split_records(
    path: &Path,
    source: &mut impl Source,
    send: &mut dyn FnMut(Item) -> bool,
    spares: &Receiver<Vec<u8>>,
) -> Result<End, ReadError> {
    let io = |source| ReadError::Io {
        path: path.to_owned(),
        source,
    };
    let file_len = source.len();
    let mut cut_at: Option<u64> = None;
    let mut chunks = ChunkOpener::default();
    // Top-level records are opcode (1 byte), length (8 bytes LE), body; split them here so every
    // offset is known and no declared length is trusted before it is checked against the file.
    let mut offset = 8u64;
    let mut index = 0u64;
    while offset < file_len {
        let left = file_len - offset;
        if left == 8 && source.bytes(offset, 8).map_err(io)? == mcap::MAGIC {
            break;
        }
        if left < 9 {
            cut_at = Some(offset);
            break;
        }
        let head = source.bytes(offset, 9).map_err(io)?;
        let op = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
        if len > left - 9 {
            // Cut off (a crash) or a corrupt length: either way nothing after it can be trusted.
            cut_at = Some(offset);
            break;
        }
        let body = source.bytes(offset + 9, len as usize).map_err(io)?;
        let record = match parse_record(op, body) {
            Ok(r) => r,
            Err(RecordFault::Mcap(source)) if index == 0 => {
                return Err(ReadError::Mcap {
                    path: path.to_owned(),
                    record: index,
                    source,
                });
            }
            Err(RecordFault::Length(why)) if index == 0 => {
                return Err(ReadError::BadRecord {
                    path: path.to_owned(),
                    record: index,
                    offset,
                    why,
                });
            }
            Err(e) => {
                let damage = Damage::BadRecord {
                    record: index,
                    offset,
                    opcode: op,
                    reason: e.to_string(),
                };
                if !send(Item::Damage(damage)) {
                    break;
                }
                offset += 9 + len;
                index += 1;
                continue;
            }
        };
        let item = match record {
            Record::Chunk { header, data } => match chunks.open(&header, &data) {
                Ok(opened) => {
                    let mut inner = spares.try_recv().unwrap_or_default();
                    inner.clear();
                    inner.extend_from_slice(opened);
                    Some(Item::Chunk {
                        inner,
                        record: index,
                        offset,
                    })
                }
                Err(fault) => Some(Item::Damage(Damage::BadChunk {
                    record: index,
                    offset,
                    start_nanos: header.message_start_time,
                    end_nanos: header.message_end_time,
                    fault,
                })),
            },
            Record::Footer(_) => Some(Item::Footer),
            Record::DataEnd(_) => None,
            other => Some(Item::Record(other.into_owned())),
        };
        if let Some(item) = item
            && !send(item)
        {
            break;
        }
        offset += 9 + len;
        index += 1;
    }
    Ok(End { cut_at, offset })
}
