//! What each part of a recording costs on disk, per tick: the recording re-encoded with the
//! recorder's writer settings and its own chunk boundaries (from the summary's chunk indexes),
//! once as it is (which must give the file's size back, the check that the method is sound) and
//! once per variant — without one `/leg/joints` field, sequence numbers counted (as before they
//! were 0), `/tf` at twice the rate (the old 50 Hz), half or none, no `/leg/loop`, no message
//! indexes, other zstd levels, chunks of two or four flush intervals, and the fields another
//! engineer will add (a per-joint "soft limit acted" bitmask on `/leg/joints`,
//! `out_of_order_events` per joint on `/leg/loop`). A field's cost is the size as recorded minus
//! the size without it.
//!
//! Then the writer's CPU per zstd level: the file's messages written again through
//! `minibot_log::create_writer` with its chunk boundaries, the writing thread's CPU time (median
//! of 5) per second of recording — what the recorder's writer thread spends on MCAP and zstd.
//!
//! Bytes per tick count everything that grows with the recording: chunks (records, compressed),
//! message indexes (16 B per message, uncompressed) and the summary's chunk index per chunk;
//! "fixed" is the rest (header, schemas, channels, metadata, attachments, statistics).
//!
//!     cargo bench -p recorder --bench bytes_per_tick -- RUN.mcap      (scripts/bytes-per-tick.sh)

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Cursor;

use mcap::records::{MessageHeader, Metadata};
use minibot_log::{
    LegJoints, MCAP_PROFILE, META_RUN_END, Recording, TOPIC_JOINTS, TOPIC_LOOP, TOPIC_TF,
};
use prost::Message as _;
use recorder::Config;

#[path = "bytes_per_tick/writer_cpu.rs"]
mod writer_cpu;
use writer_cpu::writer_cpu;

/// The recorder's zstd level (its config's default): what "as recorded" is re-encoded with.
fn recorder_level() -> u32 {
    Config::default().zstd_level
}

/// How one re-encoding differs from the file.
#[derive(Clone)]
struct Variant {
    name: &'static str,
    level: u32,
    indexes: bool,
    /// Original chunks per written chunk.
    merge_chunks: usize,
    sequence: Sequence,
    /// Edits each `/leg/joints` message (decoded with prost, encoded again).
    joints: Option<fn(&mut LegJoints)>,
    /// Extra bytes (unknown fields) after tick `k`'s message.
    joints_extra: Option<fn(u64) -> Vec<u8>>,
    loop_extra: Option<&'static [u8]>,
    /// Keeps the n-th `/tf` message.
    keep_tf: fn(u64) -> bool,
    /// Adds a `/tf` message (from its `q_rad`) after the joints message of these ticks.
    add_tf: Option<fn(u64) -> bool>,
    keep_loop: bool,
}

impl Variant {
    fn new(name: &'static str) -> Variant {
        Variant {
            name,
            level: recorder_level(),
            indexes: true,
            merge_chunks: 1,
            sequence: Sequence::AsRecorded,
            joints: None,
            joints_extra: None,
            loop_extra: None,
            keep_tf: |_| true,
            add_tf: None,
            keep_loop: true,
        }
    }
}

/// What a re-encoding writes in each message's `sequence`.
#[derive(Clone, Copy, PartialEq)]
enum Sequence {
    AsRecorded,
    /// One counter over all messages, from 0 (the recorder before it wrote 0).
    Counter,
    /// Counted per channel, from 0.
    PerChannel,
}

/// Bytes of a file by kind of top-level record.
#[derive(Debug, Default, Clone, Copy)]
struct Breakdown {
    chunks: u64,
    message_indexes: u64,
    chunk_indexes: u64,
    fixed: u64,
}

impl Breakdown {
    fn of(bytes: &[u8]) -> Breakdown {
        let mut b = Breakdown {
            fixed: 16, // the two magics
            ..Breakdown::default()
        };
        let mut at = 8;
        while at + 9 <= bytes.len() - 8 {
            let len = 9 + u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap());
            match bytes[at] {
                0x06 => b.chunks += len,
                0x07 => b.message_indexes += len,
                0x08 => b.chunk_indexes += len,
                _ => b.fixed += len,
            }
            at += len as usize;
        }
        b
    }
    fn growing(&self) -> u64 {
        self.chunks + self.message_indexes + self.chunk_indexes
    }
}

fn encode(v: &Variant, original: &[u8], rec: &Recording) -> Vec<u8> {
    let summary = mcap::Summary::read(original).unwrap().expect("a summary");
    let mut sink = Cursor::new(Vec::new());
    // minibot_log::create_writer's settings, with the message indexes a variant.
    let mut w = mcap::WriteOptions::new()
        .profile(MCAP_PROFILE)
        .library("bytes_per_tick")
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(v.level)
        .compression_threads(0)
        .chunk_size(None)
        .emit_message_indexes(v.indexes)
        .create(&mut sink)
        .unwrap();
    let mut ids = BTreeMap::new();
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    for ch in channels {
        let schema = ch.schema.as_ref().unwrap();
        let sid = w
            .add_schema(&schema.name, &schema.encoding, &schema.data)
            .unwrap();
        let cid = w
            .add_channel(sid, &ch.topic, &ch.message_encoding, &ch.metadata)
            .unwrap();
        ids.insert(ch.id, (cid, ch.topic.clone()));
    }
    for (name, map) in rec.metadata.iter().filter(|(n, _)| *n != META_RUN_END) {
        w.write_metadata(&Metadata {
            name: name.clone(),
            metadata: map.clone(),
        })
        .unwrap();
    }
    for a in &rec.attachments {
        w.attach(&mcap::Attachment {
            log_time: a.log_time_nanos,
            create_time: a.create_time_nanos,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: Cow::Borrowed(&a.data),
        })
        .unwrap();
    }
    let mut tf_seen = 0u64;
    let mut per_channel: BTreeMap<u16, u32> = BTreeMap::new();
    let mut counter = 0u32;
    let leg = Config::default().nominal_leg();
    let tf_channel = ids
        .iter()
        .find(|(_, (_, t))| t == TOPIC_TF)
        .map(|(_, (c, _))| *c);
    let mut extra_tf: Option<(u64, Vec<u8>)> = None;
    let cpr: [f64; 3] = std::array::from_fn(|j| {
        rec.metadata["calibration"][&format!("joint{j}.counts_per_rad")]
            .parse()
            .unwrap()
    });
    let mut buf = Vec::new();
    for (i, index) in summary.chunk_indexes.iter().enumerate() {
        for message in summary.stream_chunk(original, index).unwrap() {
            let m = message.unwrap();
            let (cid, topic) = &ids[&m.channel.id];
            let data: &[u8] = match topic.as_str() {
                TOPIC_JOINTS => {
                    let mut msg = LegJoints::decode(&m.data[..]).unwrap();
                    buf.clear();
                    if let Some(edit) = v.joints {
                        edit(&mut msg);
                    }
                    msg.encode(&mut buf).unwrap();
                    if let Some(extra) = v.joints_extra {
                        buf.extend(extra(msg.tick));
                    }
                    if let Some(add) = v.add_tf
                        && add(msg.tick)
                    {
                        // The recorder's angles: counts over the calibration (q_rad is a float).
                        let q: [f64; 3] = std::array::from_fn(|j| msg.counts[j] as f64 / cpr[j]);
                        let tf = minibot_log::leg_transforms(&leg, m.log_time, &q);
                        let mut data = Vec::new();
                        foxglove::Encode::encode(&tf, &mut data).unwrap();
                        extra_tf = Some((m.log_time, data));
                    }
                    &buf
                }
                TOPIC_TF => {
                    tf_seen += 1;
                    if !(v.keep_tf)(tf_seen - 1) {
                        continue;
                    }
                    &m.data
                }
                TOPIC_LOOP if !v.keep_loop => continue,
                TOPIC_LOOP => {
                    buf.clear();
                    buf.extend_from_slice(&m.data);
                    buf.extend(v.loop_extra.unwrap_or_default());
                    &buf
                }
                _ => &m.data,
            };
            let header = MessageHeader {
                channel_id: *cid,
                sequence: match v.sequence {
                    Sequence::AsRecorded => m.sequence,
                    Sequence::Counter => {
                        counter += 1;
                        counter - 1
                    }
                    Sequence::PerChannel => {
                        let n = per_channel.entry(*cid).or_default();
                        *n += 1;
                        *n - 1
                    }
                },
                log_time: m.log_time,
                publish_time: m.publish_time,
            };
            w.write_to_known_channel(&header, data).unwrap();
            if let Some((log_time, tf)) = extra_tf.take() {
                let header = MessageHeader {
                    channel_id: tf_channel.expect("a /tf channel"),
                    log_time,
                    publish_time: log_time,
                    ..header
                };
                w.write_to_known_channel(&header, &tf).unwrap();
            }
        }
        if (i + 1) % v.merge_chunks == 0 {
            w.flush().unwrap();
        }
    }
    if let Some(end) = rec.metadata.get(META_RUN_END) {
        w.write_metadata(&Metadata {
            name: META_RUN_END.into(),
            metadata: end.clone(),
        })
        .unwrap();
    }
    w.finish().unwrap();
    drop(w);
    sink.into_inner()
}

fn main() {
    let path = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .expect("usage: bytes_per_tick RUN.mcap");
    let original = std::fs::read(&path).unwrap();
    let rec = Recording::open(path.as_ref()).unwrap();
    let ticks = rec.ticks.len() as f64;
    let count = |topic| {
        rec.channels
            .iter()
            .find(|c| c.topic == topic)
            .map_or(0, |c| c.message_count)
    };
    let file = Breakdown::of(&original);
    println!(
        "{path}: {} ticks, {} /tf, {} /leg/loop, {} chunks",
        ticks,
        count(TOPIC_TF),
        count(TOPIC_LOOP),
        mcap::Summary::read(&original)
            .unwrap()
            .map_or(0, |s| s.chunk_indexes.len())
    );
    let per = |b: u64| b as f64 / ticks;
    println!(
        "the file: {} B = chunks {:.2} + message indexes {:.2} + chunk indexes {:.2} = {:.2} B/tick, \
         fixed {} B",
        original.len(),
        per(file.chunks),
        per(file.message_indexes),
        per(file.chunk_indexes),
        per(file.growing()),
        file.fixed
    );

    let mut variants = vec![Variant::new("as recorded (re-encoded)")];
    let field = |name, edit: fn(&mut LegJoints)| Variant {
        joints: Some(edit),
        ..Variant::new(name)
    };
    variants.push(field("without tick", |m| m.tick = 0));
    variants.push(field("without duty", |m| m.duty.clear()));
    variants.push(field("without counts", |m| m.counts.clear()));
    variants.push(field("without sample_offset_nanos", |m| {
        m.sample_offset_nanos.clear()
    }));
    // The edge-time offsets at a coarser precision (what a format change would write): whole
    // microseconds (the encoders' edges are kernel timestamps, ns; the loop's jitter is µs), and
    // 100 ns.
    variants.push(field("sample offsets in µs", |m| {
        m.sample_offset_nanos.iter_mut().for_each(|o| *o /= 1000)
    }));
    variants.push(field("sample offsets in 100 ns", |m| {
        m.sample_offset_nanos.iter_mut().for_each(|o| *o /= 100)
    }));
    variants.push(field("without q_rad", |m| m.q_rad.clear()));
    variants.push(field("without lateness_micros", |m| m.lateness_micros = 0));
    variants.push(Variant {
        sequence: Sequence::Counter,
        ..Variant::new("message sequence counted (as before)")
    });
    variants.push(Variant {
        sequence: Sequence::PerChannel,
        ..Variant::new("message sequence counted per channel")
    });
    variants.push(Variant {
        // The ticks halfway between two of the recorded 25 Hz ones.
        add_tf: Some(|k| k % 20 == 10),
        ..Variant::new("/tf at twice the rate (50 Hz, as before)")
    });
    variants.push(Variant {
        keep_tf: |n| n % 2 == 0,
        ..Variant::new("/tf at half rate")
    });
    variants.push(Variant {
        keep_tf: |_| false,
        ..Variant::new("without /tf")
    });
    variants.push(Variant {
        keep_loop: false,
        ..Variant::new("without /leg/loop")
    });
    variants.push(Variant {
        indexes: false,
        ..Variant::new("without message indexes")
    });
    for (name, level) in [
        ("zstd level 1", 1),
        ("zstd level 3 (zstd's default, as before)", 3),
        ("zstd level 9", 9),
        ("zstd level 15", 15),
        ("zstd level 16", 16),
        ("zstd level 18", 18),
        ("zstd level 19", 19),
        ("zstd level 22", 22),
    ] {
        variants.push(Variant {
            level,
            ..Variant::new(name)
        });
    }
    variants.push(Variant {
        level: 3,
        sequence: Sequence::Counter,
        add_tf: Some(|k| k % 20 == 10),
        ..Variant::new("all three as before (zstd 3, sequence counted, /tf 50 Hz)")
    });
    variants.push(Variant {
        merge_chunks: 2,
        ..Variant::new("chunks of 2 flush intervals")
    });
    variants.push(Variant {
        merge_chunks: 4,
        ..Variant::new("chunks of 4 flush intervals")
    });
    variants.push(Variant {
        // Field 7, varint: a bitmask of the joints whose soft limit acted, on 1 tick in 100.
        joints_extra: Some(|k| {
            if k % 100 == 0 {
                vec![7 << 3, 1 + (k / 100 % 7) as u8]
            } else {
                Vec::new()
            }
        }),
        ..Variant::new("+ soft-limit bitmask, set on 1 % of ticks")
    });
    variants.push(Variant {
        joints_extra: Some(|_| vec![7 << 3, 0]),
        ..Variant::new("+ soft-limit bitmask written as 0 every tick")
    });
    variants.push(Variant {
        // Field 9, packed uint64 per joint: [0, 0, 0].
        loop_extra: Some(&[9 << 3 | 2, 3, 0, 0, 0]),
        ..Variant::new("+ out_of_order_events [0,0,0] on /leg/loop")
    });

    let base = Breakdown::of(&encode(&variants[0], &original, &rec));
    println!(
        "re-encoded as recorded: {:.3} B/tick growing ({:+} B against the file: the method's error)",
        per(base.growing()),
        base.growing() as i64 - file.growing() as i64
    );
    println!(
        "\n| variant | B/tick | chunks | msg idx | chunk idx | fixed B | vs as recorded |\n|---|---|---|---|---|---|---|"
    );
    for v in &variants {
        let b = Breakdown::of(&encode(v, &original, &rec));
        println!(
            "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {:+.2} |",
            v.name,
            per(b.growing()),
            per(b.chunks),
            per(b.message_indexes),
            per(b.chunk_indexes),
            b.fixed,
            per(b.growing()) - per(base.growing())
        );
    }
    writer_cpu(&original, &rec);
}
