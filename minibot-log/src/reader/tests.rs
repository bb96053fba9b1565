//! The reader against files made here with the mcap writer: good, cut, damaged, not MCAP, and
//! written with every compression and without chunks.

use std::collections::BTreeMap;
use std::path::Path;

use prost::Message as _;

use super::records::check_lengths;
use super::*;
use crate::{
    JF_COUNTS_PER_RAD, JOINT_COUNT, KEY_LOG_FORMAT_VERSION, LOG_FORMAT_VERSION, LegJoints,
    META_CALIBRATION, META_RECORDER, TOPIC_JOINTS, joint_key,
};

/// A small recording: `ticks` joint messages in chunks of `per_chunk`, a calibration record,
/// an attachment; finished with a footer when `finish`.
pub(crate) fn synthetic(ticks: usize, per_chunk: u64) -> Vec<u8> {
    synthetic_with(ticks, per_chunk, None, Some(mcap::Compression::Zstd), true)
}

/// As [`synthetic`], with the joints channel's schema renamed to `schema_name` if given.
fn synthetic_with_schema(ticks: usize, per_chunk: u64, schema_name: Option<&str>) -> Vec<u8> {
    synthetic_with(
        ticks,
        per_chunk,
        schema_name,
        Some(mcap::Compression::Zstd),
        true,
    )
}

/// The synthetic recording with a choice of schema name, compression and chunking.
fn synthetic_with(
    ticks: usize,
    per_chunk: u64,
    schema_name: Option<&str>,
    compression: Option<mcap::Compression>,
    chunked: bool,
) -> Vec<u8> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(per_chunk))
            .use_chunks(chunked)
            .create(&mut buf)
            .unwrap();
        let schema = <LegJoints as foxglove::Encode>::get_schema().unwrap();
        let name = schema_name.map_or(schema.name.to_string(), str::to_owned);
        let sid = w.add_schema(&name, &schema.encoding, &schema.data).unwrap();
        let cid = w
            .add_channel(sid, TOPIC_JOINTS, "protobuf", &BTreeMap::new())
            .unwrap();
        let mut cal = BTreeMap::new();
        for j in 0..JOINT_COUNT {
            cal.insert(
                joint_key(j, JF_COUNTS_PER_RAD),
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
            let counts = [k as i64, -(k as i64), 7];
            write_tick(&mut w, cid, k, t, counts, [0; 3]);
        }
        w.finish().unwrap();
    }
    buf.into_inner()
}

/// Tick `k` at log time `t` with these counts and sample offsets, on channel `cid`.
fn write_tick<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    cid: u16,
    k: u64,
    t: u64,
    counts: [i64; JOINT_COUNT],
    sample_offsets_nanos: [i64; JOINT_COUNT],
) {
    let msg = LegJoints {
        tick: k,
        duty: vec![0.1, 0.2, 0.3],
        counts: counts.to_vec(),
        sample_offset_nanos: sample_offsets_nanos.to_vec(),
        q_rad: vec![0.0; 3],
        lateness_micros: 0,
        limit_flags: 0,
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
        rec.loss.damaged_records().count() > 0 || rec.loss.bad_message_count > 0,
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
    assert_eq!(rec.loss.cut_off_at_byte(), Some(8));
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
    recorder.insert(KEY_LOG_FORMAT_VERSION.to_owned(), "2".to_owned());
    let err = rec.require_joints().unwrap_err().to_string();
    assert!(
        err.contains("test.mcap") && err.contains("version 2"),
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
    assert!(rec.loss.damaged_records().count() > 0, "{:?}", rec.loss);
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

/// Byte offset of the first top-level record with opcode `op`.
fn find_record(bytes: &[u8], op: u8) -> usize {
    let mut at = 8;
    loop {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == op {
            return at;
        }
        at += 9 + len;
    }
}

#[test]
fn a_huge_string_length_inside_a_record_is_damage_not_an_allocation() {
    // Fuzzer finding (read_recording, oom-7c50f10c): a metadata record whose name declares
    // ~2.6 GB made the mcap parser reserve that much before noticing the record is short.
    let mut bytes = synthetic(50, 4096);
    let at = find_record(&bytes, 0x0C);
    bytes[at + 9..at + 13].copy_from_slice(&0x9AD4_0000u32.to_le_bytes());
    let rec = read(&bytes).unwrap();
    assert!(!rec.metadata.contains_key(META_CALIBRATION));
    assert_eq!(rec.ticks.len(), 50, "the rest is kept");
    let why = joined(rec.loss.damaged_records());
    assert!(
        why.contains("opcode 0x0c") && why.contains("a string") && why.contains("2597584896"),
        "{why}"
    );
    // The same inside the string map, and in the header (record #0: an error naming it).
    assert!(check_lengths(0x0C, &[0, 0, 0, 0, 12, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F]).is_err());
    let mut bytes = synthetic(5, 4096);
    bytes[17..21].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = read(&bytes).unwrap_err().to_string();
    assert!(
        err.contains("test.mcap") && err.contains("record #0") && err.contains("4294967295"),
        "{err}"
    );
}

#[test]
fn a_file_that_ends_between_records_without_a_footer_is_cut_off() {
    // kill -9 right after a flush: the file ends on a record boundary, no footer.
    let bytes = synthetic(500, 4096);
    let data_end = find_record(&bytes, 0x0F);
    let rec = read(&bytes[..data_end]).unwrap();
    assert!(!rec.has_footer);
    assert_eq!(rec.loss.cut_off_at_byte(), Some(data_end as u64));
    assert!(!rec.loss.is_empty());
    assert_eq!(rec.ticks.len(), 500);
}

#[test]
fn a_conflicting_duplicate_channel_id_is_reported() {
    // A second channel record with the joints channel's id but another topic, written into
    // the summary position: the first definition is kept and the conflict reported.
    let bytes = synthetic(20, 4096);
    let at = find_record(&bytes, 0x04);
    let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
    let mut channel = bytes[at..at + 9 + len].to_vec();
    // Body: id u16, schema id u16, topic (u32 len + bytes): same length, other name.
    let topic = 9 + 4 + 4;
    channel[topic..topic + TOPIC_JOINTS.len()].copy_from_slice(b"/leg/jointz");
    let data_end = find_record(&bytes, 0x0F);
    let mut damaged = bytes[..data_end].to_vec();
    damaged.extend_from_slice(&channel);
    damaged.extend_from_slice(&bytes[data_end..]);
    let rec = read(&damaged).unwrap();
    assert_eq!(rec.channels.len(), 1);
    assert_eq!(rec.ticks.len(), 20);
    let why = joined(rec.loss.damaged_records());
    assert!(
        why.contains("/leg/jointz") && why.contains("conflicts"),
        "{why}"
    );
    // The same record repeated unchanged (as MCAP summaries do) is no damage.
    let mut repeated = bytes[..data_end].to_vec();
    repeated.extend_from_slice(&bytes[at..at + 9 + len]);
    repeated.extend_from_slice(&bytes[data_end..]);
    assert_eq!(read(&repeated).unwrap().loss.damaged_records().count(), 0);
}

fn joined<'a>(damage: impl Iterator<Item = &'a Damage>) -> String {
    damage
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("; ")
}

#[test]
fn every_compression_and_an_unchunked_file_read_the_same_ticks() {
    // Files other tools write: lz4 chunks (the Python writer's default with `lz4` installed),
    // uncompressed chunks, and no chunks at all (messages at the top level).
    let want = read(&synthetic(300, 4096)).unwrap();
    for (what, bytes) in [
        (
            "lz4",
            synthetic_with(300, 4096, None, Some(mcap::Compression::Lz4), true),
        ),
        ("uncompressed", synthetic_with(300, 4096, None, None, true)),
        ("unchunked", synthetic_with(300, 4096, None, None, false)),
    ] {
        let rec = read(&bytes).unwrap();
        assert!(rec.loss.is_empty(), "{what}: {:?}", rec.loss);
        assert_eq!(rec.ticks, want.ticks, "{what}");
        assert_eq!(rec.metadata, want.metadata, "{what}");
        rec.require_joints().unwrap();
    }
}

#[test]
fn a_damaged_lz4_chunk_is_damage_naming_the_compression() {
    let mut bytes = synthetic_with(2000, 4096, None, Some(mcap::Compression::Lz4), true);
    // The third chunk (the first declares the schema and channel).
    let mut at = find_record(&bytes, 0x06);
    for _ in 0..2 {
        at += 9 + u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        while bytes[at] != 0x06 {
            at += 9 + u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        }
    }
    let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
    for b in &mut bytes[at + 9 + len / 2..at + 9 + len / 2 + 16] {
        *b ^= 0xA5;
    }
    let rec = read(&bytes).unwrap();
    let why = joined(rec.loss.damaged_records());
    assert!(
        why.contains("chunk record") && (why.contains("lz4") || why.contains("CRC")),
        "{why}"
    );
    assert!(!rec.ticks.is_empty(), "the other chunks are kept");
}

#[test]
fn a_bad_message_is_named_by_its_position_on_the_channel_not_its_sequence() {
    // Unchunked, so the messages are top-level records: every MCAP `sequence` set to 0 (what the
    // recorder writes) and the third message's payload made undecodable.
    let mut bytes = synthetic_with(5, 4096, None, None, false);
    let (mut at, mut seen) = (8, 0);
    while at + 9 <= bytes.len() - 8 {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x05 {
            let body = at + 9;
            bytes[body + 2..body + 6].fill(0);
            if seen == 2 {
                // A varint key that never ends: no protobuf parser takes it.
                bytes[body + 22..body + len].fill(0xFF);
            }
            seen += 1;
        }
        at += 9 + len;
    }
    assert_eq!(seen, 5);
    let rec = read(&bytes).unwrap();
    let bad: Vec<String> = rec.loss.bad_messages().map(|d| d.to_string()).collect();
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(
        bad[0].starts_with("/leg/joints message #2 (log time 1004000000 ns): "),
        "{}",
        bad[0]
    );
    assert_eq!(rec.ticks.len(), 4);
}

/// Regression for the read-ahead thread: a visitor that stops the scan mid-file gets its own
/// error back (the reader, blocked on a full queue, is released rather than waited for), having
/// seen every message before that point in file order and none after.
#[test]
fn a_visitor_that_stops_mid_file_ends_the_scan_with_its_error() {
    // About 60 chunks: many more than the reader holds ready.
    let bytes = synthetic(3000, 1024);
    let mut log_times = Vec::new();
    let result = scan_records(Path::new("stop.mcap"), &bytes, &mut |record| {
        if let mcap::records::Record::Message { header, .. } = record {
            log_times.push(header.log_time);
            if log_times.len() == 1000 {
                return Err(ReadError::Stopped {
                    path: "stop.mcap".into(),
                });
            }
        }
        Ok(())
    });
    assert!(
        matches!(result, Err(ReadError::Stopped { .. })),
        "{result:?}"
    );
    assert_eq!(log_times.len(), 1000);
    assert!(
        log_times.windows(2).all(|w| w[0] < w[1]),
        "out of file order"
    );
    // The whole scan, for comparison: the same first thousand.
    let mut all = Vec::new();
    scan_records(Path::new("all.mcap"), &bytes, &mut |record| {
        if let mcap::records::Record::Message { header, .. } = record {
            all.push(header.log_time);
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(all.len(), 3000);
    assert_eq!(&all[..1000], &log_times[..]);
}

/// A file of one joint-channel message per `(log time, joint 0's sample offset)`.
fn ticks_file(ticks: &[(u64, i64)]) -> Vec<u8> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = mcap::WriteOptions::new().create(&mut buf).unwrap();
        let schema = <LegJoints as foxglove::Encode>::get_schema().unwrap();
        let sid = w
            .add_schema(&schema.name, &schema.encoding, &schema.data)
            .unwrap();
        let cid = w
            .add_channel(sid, TOPIC_JOINTS, "protobuf", &BTreeMap::new())
            .unwrap();
        for (k, &(t, offset)) in ticks.iter().enumerate() {
            write_tick(&mut w, cid, k as u64, t, [k as i64, 0, 0], [offset, 0, 0]);
        }
        w.finish().unwrap();
    }
    buf.into_inner()
}

/// Reads `bytes` in blocks of `block_ticks`: the recording and the blocks handed over.
fn read_in_blocks(bytes: &[u8], block_ticks: usize) -> (Recording, Vec<Ticks>) {
    let mut blocks = Vec::new();
    let rec = Recording::from_bytes_in_blocks(
        Path::new("test.mcap"),
        bytes,
        ReadOptions::default(),
        block_ticks,
        &mut |_, ticks| blocks.push(ticks),
    )
    .unwrap();
    (rec, blocks)
}

/// The blocks one after the other, as one column set.
fn concatenated(blocks: &[Ticks]) -> Ticks {
    let mut all = Ticks::default();
    for b in blocks {
        all.tick.extend(&b.tick);
        all.log_time_nanos.extend(&b.log_time_nanos);
        all.lateness_micros.extend(&b.lateness_micros);
        all.limit_flags.extend(&b.limit_flags);
        for j in 0..JOINT_COUNT {
            all.sample_time_nanos[j].extend(&b.sample_time_nanos[j]);
            all.duty[j].extend(&b.duty[j]);
            all.counts[j].extend(&b.counts[j]);
            all.q_rad[j].extend(&b.q_rad[j]);
        }
    }
    all
}

#[test]
fn ticks_read_in_blocks_are_the_files_ticks_and_the_metadata_comes_first() {
    let bytes = synthetic(500, 4096);
    let whole = read(&bytes).unwrap();
    let mut sizes = Vec::new();
    let mut blocks = Vec::new();
    let rec = Recording::from_bytes_in_blocks(
        Path::new("test.mcap"),
        &bytes,
        ReadOptions::default(),
        64,
        &mut |so_far, ticks| {
            // The recorder writes its metadata before the first tick.
            assert!(so_far.metadata.contains_key(META_CALIBRATION));
            sizes.push(ticks.len());
            blocks.push(ticks);
        },
    )
    .unwrap();
    assert_eq!(sizes, [64, 64, 64, 64, 64, 64, 64, 52]);
    assert_eq!(concatenated(&blocks), whole.ticks);
    assert!(rec.ticks.is_empty());
    assert_eq!(rec.tick_count, 500);
    assert_eq!(
        rec.tick_log_time_range_nanos,
        whole.tick_log_time_range_nanos
    );
    assert_eq!(
        whole.tick_log_time_range_nanos,
        Some((1_000_000_000, 1_000_000_000 + 499 * 2_000_000))
    );
    rec.require_joints().unwrap();
}

#[test]
fn a_tick_out_of_order_is_refused_though_the_one_before_left_in_a_block() {
    let ms = 1_000_000;
    // Ticks 0..4, then one at tick 4's log time, then one whose joint-0 sample time is before
    // tick 5's (sampled 3 ms before its log time), then two good ones.
    let mut ticks: Vec<(u64, i64)> = (0..6).map(|k| (1_000 * ms + k * 2 * ms, 0)).collect();
    ticks.insert(5, (ticks[4].0, 0));
    ticks.insert(7, (ticks[6].0 + ms, -3 * ms as i64));
    ticks.push((ticks[7].0 + 2 * ms, 0));
    ticks.push((ticks[7].0 + 4 * ms, 0));
    let bytes = ticks_file(&ticks);
    let whole = read(&bytes).unwrap();
    assert_eq!(whole.loss.bad_message_count, 2, "{:?}", whole.loss);
    for block_ticks in [1, 5, 6, 100] {
        let (rec, blocks) = read_in_blocks(&bytes, block_ticks);
        assert_eq!(rec.loss.bad_message_count, 2, "blocks of {block_ticks}");
        assert_eq!(
            concatenated(&blocks),
            whole.ticks,
            "blocks of {block_ticks}"
        );
        assert_eq!(rec.tick_count, whole.ticks.len());
    }
    assert_eq!(whole.ticks.tick, [0, 1, 2, 3, 4, 6, 8, 9]);
}
