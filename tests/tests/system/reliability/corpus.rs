//! Bad input for the analyzer, made from a real recording: cut at many offsets, a flipped byte
//! and a wrong CRC inside a chunk, huge declared lengths, an unknown compression, an unknown
//! schema encoding, a missing channel, NaN and infinite values, log times going backwards, a
//! conflicting duplicate channel id, NaN metadata, an empty file and one that is not MCAP.
//!
//! Each must give either one clear error naming the file and the record (exit 1) or a warning
//! naming them with everything else analysed (exit 3); never a panic (exit 101) or a signal.
//! The analyzer runs under RLIMIT_AS ([`ADDRESS_SPACE_LIMIT`]) for the huge declared lengths:
//! an allocation sized by one of them (up to 16 EiB declared) would fail and abort the process.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

use minibot_log::{
    JF_COUNTS_PER_RAD, KEY_LEG_M2_KG, LegJoints, META_CALIBRATION, META_ROBOT, TOPIC_JOINTS,
    joint_key,
};
use minibot_tests::{scratch, workspace_bin};
use prost::Message as _;

use super::stderr;
use crate::rewrite::copy_metadata_and_attachments;

/// Address space the analyzer gets here: far more than it needs for these small files (a few
/// hundred MB of mappings), far less than any absurd declared length.
const ADDRESS_SPACE_LIMIT: u64 = 4 << 30;

/// A real recording: 1.6 s in real time, so the file has several 0.25 s chunks.
fn base(dir: &Path) -> Vec<u8> {
    let file = dir.join("base.mcap");
    let config = super::test_config(dir);
    let args = "--backend sim --quiet --duration 1.6 --profile sine --amplitude 0.4 --frequency 2";
    let mut args: Vec<&str> = args.split(' ').collect();
    args.extend([
        "--config",
        config.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
    ]);
    minibot_tests::ok(&minibot_tests::run("recorder", &args));
    std::fs::read(file).unwrap()
}

/// The analyzer's analysis of `file` (`--json --no-rerun`) under [`ADDRESS_SPACE_LIMIT`].
fn analyse(file: &Path) -> Output {
    analyzer_limited(&[file.to_str().unwrap(), "--json", "--no-rerun"])
}

fn analyzer_limited(args: &[&str]) -> Output {
    let mut cmd = Command::new(workspace_bin("analyzer"));
    cmd.args(args);
    // SAFETY: only async-signal-safe calls between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: ADDRESS_SPACE_LIMIT,
                rlim_max: ADDRESS_SPACE_LIMIT,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.output().unwrap()
}

/// Exit 1 with one error line naming the file and every one of `names`.
fn assert_error(out: &Output, file: &Path, names: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "{}: {err}", file.display());
    assert_eq!(err.matches("error:").count(), 1, "{err}");
    assert!(
        err.contains(file.to_str().unwrap()),
        "the file is named: {err}"
    );
    for name in names {
        assert!(err.contains(name), "`{name}` missing from: {err}");
    }
}

/// Exit 3 with a warning naming the file and every one of `names`, and a report of the rest.
/// Returns the ticks analysed.
fn assert_warning(out: &Output, file: &Path, names: &[&str]) -> u64 {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(3), "{}: {err}", file.display());
    assert!(
        err.contains("warning:") && err.contains(file.to_str().unwrap()),
        "{err}"
    );
    for name in names {
        assert!(err.contains(name), "`{name}` missing from: {err}");
    }
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("a JSON report");
    report["ticks"].as_u64().unwrap()
}

/// Offsets of the top-level records with opcode `op`.
fn records(bytes: &[u8], op: u8) -> Vec<usize> {
    let mut at = 8;
    let mut found = Vec::new();
    while at + 9 <= bytes.len() && &bytes[at..] != b"\x89MCAP0\r\n" {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == op {
            found.push(at);
        }
        at += 9 + len;
    }
    found
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// What to change when rewriting a recording message by message.
#[derive(Default)]
struct Edit {
    schema_encoding: Option<&'static str>,
    topic: Option<&'static str>,
    /// (tick index, message, log time) → edited in place.
    tick: Option<fn(usize, &mut LegJoints, &mut u64)>,
    /// (record, key, value)
    metadata: Option<(&'static str, String, &'static str)>,
}

/// `bytes` rewritten through the mcap writer with `edit` applied: the same metadata,
/// attachments and messages otherwise.
fn rewrite(bytes: &[u8], edit: &Edit) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(16 << 10))
        .create(&mut out)
        .unwrap();
    copy_metadata_and_attachments(bytes, &mut w, |m| {
        if let Some((name, key, value)) = &edit.metadata
            && m.name == *name
        {
            m.metadata.insert(key.clone(), value.to_string());
        }
    });
    let mut joints: Option<Arc<mcap::Channel>> = None;
    let mut k = 0;
    for message in mcap::MessageStream::new(bytes).unwrap() {
        let mut message = message.unwrap();
        if message.channel.topic == TOPIC_JOINTS {
            let channel = joints.get_or_insert_with(|| {
                let mut ch = (*message.channel).clone();
                if let Some(t) = edit.topic {
                    ch.topic = t.to_owned();
                }
                if let (Some(enc), Some(schema)) = (edit.schema_encoding, &ch.schema) {
                    let mut s = (**schema).clone();
                    s.encoding = enc.to_owned();
                    ch.schema = Some(Arc::new(s));
                }
                Arc::new(ch)
            });
            message.channel = channel.clone();
            if let Some(f) = edit.tick {
                let mut msg = LegJoints::decode(&message.data[..]).unwrap();
                f(k, &mut msg, &mut message.log_time);
                message.publish_time = message.log_time;
                message.data = Cow::Owned(msg.encode_to_vec());
            }
            k += 1;
        }
        w.write(&message).unwrap();
    }
    w.finish().unwrap();
    drop(w);
    out.into_inner()
}

#[test]
fn a_file_cut_at_many_offsets_is_read_up_to_the_cut() {
    let dir = scratch("corpus-cut");
    let bytes = base(&dir);
    let whole = analyse(&write(&dir, "whole.mcap", &bytes));
    assert_eq!(whole.status.code(), Some(0), "{}", stderr(&whole));
    // 60 cuts through the file, and the awkward ones: inside the magic, just after it, one byte
    // short of the end.
    let mut cuts: Vec<usize> = (1..60).map(|i| i * bytes.len() / 60).collect();
    cuts.extend([0, 4, 8, 9, 17, bytes.len() - 1, bytes.len() - 8]);
    let mut last_ticks = 0;
    for (i, &cut) in cuts.iter().enumerate() {
        let file = write(&dir, &format!("cut-{cut}.mcap"), &bytes[..cut]);
        let info = analyzer_limited(&["info", file.to_str().unwrap()]);
        match info.status.code() {
            Some(3) => assert!(String::from_utf8_lossy(&info.stdout).contains("data loss:")),
            // Only the closing magic is gone: the footer and everything before it are there.
            Some(0) if cut >= bytes.len() - 8 => {}
            Some(1) => assert_error(&info, &file, &[]),
            other => panic!("cut at {cut}: exit {other:?}: {}", stderr(&info)),
        }
        // The full analysis on every sixth cut (it simulates, so it costs more).
        if i % 6 == 0 {
            let out = analyse(&file);
            if out.status.code() == Some(1) {
                assert_error(&out, &file, &[]);
            } else {
                let ticks = assert_warning(&out, &file, &["recovered"]);
                assert!(ticks >= last_ticks, "cut at {cut}: {ticks} < {last_ticks}");
                last_ticks = ticks;
            }
        }
    }
    assert!(last_ticks > 500, "late cuts keep most ticks ({last_ticks})");
}

#[test]
fn damaged_chunks_lose_only_themselves() {
    let dir = scratch("corpus-chunks");
    let bytes = base(&dir);
    let chunks = records(&bytes, 0x06);
    assert!(chunks.len() >= 5, "{} chunks", chunks.len());
    let whole = {
        let out = analyse(&write(&dir, "whole.mcap", &bytes));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["ticks"]
            .as_u64()
            .unwrap()
    };
    let third = chunks[2];
    let record = "chunk record #";

    // A wrong CRC in the chunk header: that chunk's ticks are dropped, the rest analysed.
    let mut crc = bytes.clone();
    crc[third + 9 + 24] ^= 0x01;
    let file = write(&dir, "crc.mcap", &crc);
    let ticks = assert_warning(&analyse(&file), &file, &[record, "CRC mismatch"]);
    assert!(ticks < whole && ticks > whole / 2, "{ticks} of {whole}");

    // A flipped byte in the compressed data: zstd or the CRC notices.
    let mut flipped = bytes.clone();
    let len = u64::from_le_bytes(bytes[third + 1..third + 9].try_into().unwrap()) as usize;
    flipped[third + 9 + len / 2] ^= 0x5A;
    let file = write(&dir, "flipped.mcap", &flipped);
    let ticks = assert_warning(&analyse(&file), &file, &[record]);
    assert!(ticks < whole && ticks > whole / 2, "{ticks} of {whole}");

    // An unknown compression name.
    let mut unknown = bytes.clone();
    let name_at = third + 9 + 28 + 4;
    assert_eq!(&unknown[name_at..name_at + 4], b"zstd");
    unknown[name_at..name_at + 4].copy_from_slice(b"zstx");
    let file = write(&dir, "compression.mcap", &unknown);
    assert_warning(
        &analyse(&file),
        &file,
        &[record, "unknown compression `zstx`"],
    );

    // A chunk declaring 1 TiB uncompressed: refused before anything is reserved.
    let mut huge = bytes.clone();
    huge[third + 9 + 16..third + 9 + 24].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let file = write(&dir, "uncompressed-size.mcap", &huge);
    assert_warning(&analyse(&file), &file, &[record, "1099511627776"]);

    // A chunk record declaring 16 EiB: the file is read up to it.
    let mut huge = bytes.clone();
    huge[third + 1..third + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let file = write(&dir, "record-length.mcap", &huge);
    let ticks = assert_warning(
        &analyse(&file),
        &file,
        &[&format!("cut off at byte {third}")],
    );
    assert!(ticks > 0 && ticks < whole / 2, "{ticks} of {whole}");

    // A string inside a metadata record declaring 4 GiB (the fuzzer's finding): that record is
    // lost; the analysis does not need it (`sim_truth`: only `--true-params` reads it).
    let mut huge = bytes.clone();
    let name = b"sim_truth";
    let meta = *records(&bytes, 0x0C)
        .iter()
        .find(|&&at| bytes[at + 13..].starts_with(name))
        .expect("a sim_truth metadata record");
    huge[meta + 9..meta + 13].copy_from_slice(&u32::MAX.to_le_bytes());
    let file = write(&dir, "string-length.mcap", &huge);
    let ticks = assert_warning(
        &analyse(&file),
        &file,
        &[&format!("at byte {meta}"), "opcode 0x0c", "4294967295"],
    );
    assert_eq!(ticks, whole);
}

#[test]
fn bad_records_and_values_are_named() {
    let dir = scratch("corpus-values");
    let bytes = base(&dir);

    let file = write(
        &dir,
        "schema-encoding.mcap",
        &rewrite(
            &bytes,
            &Edit {
                schema_encoding: Some("jsonschema"),
                ..Edit::default()
            },
        ),
    );
    assert_error(
        &analyse(&file),
        &file,
        &["channel `/leg/joints`", "jsonschema"],
    );

    let file = write(
        &dir,
        "missing-channel.mcap",
        &rewrite(
            &bytes,
            &Edit {
                topic: Some("/leg/joints_v0"),
                ..Edit::default()
            },
        ),
    );
    assert_error(
        &analyse(&file),
        &file,
        &["no channel `/leg/joints`", "/leg/joints_v0"],
    );

    let file = write(
        &dir,
        "nan.mcap",
        &rewrite(
            &bytes,
            &Edit {
                tick: Some(|k, msg, _| match k {
                    100 => msg.duty[1] = f32::NAN,
                    200 => msg.duty[2] = f32::INFINITY,
                    _ => {}
                }),
                ..Edit::default()
            },
        ),
    );
    let ticks = assert_warning(
        &analyse(&file),
        &file,
        &[
            "2 bad tick message(s)",
            "joint1 duty is NaN",
            "joint2 duty is inf",
            "/leg/joints message",
        ],
    );
    assert!(ticks > 700, "{ticks}");

    let file = write(
        &dir,
        "backwards.mcap",
        &rewrite(
            &bytes,
            &Edit {
                tick: Some(|k, msg, log_time| {
                    if k == 300 {
                        // The sample times are offsets from the log time: they go back with it.
                        *log_time -= 1_000_000_000;
                        // (Within the tick: a joint's last edge since the previous read.)
                        assert!(msg.sample_offset_nanos.iter().all(|&o| o.abs() < 5_000_000));
                    }
                }),
                ..Edit::default()
            },
        ),
    );
    assert_warning(
        &analyse(&file),
        &file,
        &["1 bad tick message(s)", "does not come after"],
    );

    let file = write(
        &dir,
        "nan-calibration.mcap",
        &rewrite(
            &bytes,
            &Edit {
                metadata: Some((META_CALIBRATION, joint_key(1, JF_COUNTS_PER_RAD), "NaN")),
                ..Edit::default()
            },
        ),
    );
    assert_error(
        &analyse(&file),
        &file,
        &["`calibration`", "joint1.counts_per_rad", "NaN"],
    );

    let file = write(
        &dir,
        "inf-robot.mcap",
        &rewrite(
            &bytes,
            &Edit {
                metadata: Some((META_ROBOT, KEY_LEG_M2_KG.to_owned(), "inf")),
                ..Edit::default()
            },
        ),
    );
    assert_error(&analyse(&file), &file, &["`robot`", "leg.m2_kg", "inf"]);

    // A second channel record with the joints channel's id and another topic, before the end of
    // the data section: reported, the first definition kept.
    let topic_at = 9 + 2 + 2 + 4;
    let summary_channel = *records(&bytes, 0x04)
        .iter()
        .find(|&&at| bytes[at + topic_at..].starts_with(TOPIC_JOINTS.as_bytes()))
        .expect("the joints channel in the summary");
    let len = u64::from_le_bytes(
        bytes[summary_channel + 1..summary_channel + 9]
            .try_into()
            .unwrap(),
    ) as usize;
    let mut channel = bytes[summary_channel..summary_channel + 9 + len].to_vec();
    let topic_at = 9 + 2 + 2 + 4;
    assert_eq!(
        &channel[topic_at..topic_at + TOPIC_JOINTS.len()],
        TOPIC_JOINTS.as_bytes()
    );
    channel[topic_at..topic_at + TOPIC_JOINTS.len()].copy_from_slice(b"/leg/jointz");
    let data_end = records(&bytes, 0x0F)[0];
    let mut duplicate = bytes[..data_end].to_vec();
    duplicate.extend_from_slice(&channel);
    duplicate.extend_from_slice(&bytes[data_end..]);
    let file = write(&dir, "duplicate-channel.mcap", &duplicate);
    assert_warning(&analyse(&file), &file, &["conflicts", "/leg/jointz"]);
}

#[test]
fn empty_and_foreign_files_are_one_clear_error() {
    let dir = scratch("corpus-foreign");
    let mut parquet = b"PAR1".to_vec();
    parquet.extend_from_slice(&[0; 64]);
    let cases: BTreeMap<&str, Vec<u8>> = [
        ("empty.mcap", Vec::new()),
        ("table.mcap", parquet),
        ("magic-only.mcap", b"\x89MCAP0\r\n".to_vec()),
    ]
    .into();
    for (name, bytes) in cases {
        let file = write(&dir, name, &bytes);
        let names: &[&str] = if name == "magic-only.mcap" {
            &["/leg/joints"]
        } else {
            &["not an MCAP file"]
        };
        assert_error(&analyse(&file), &file, names);
    }
}
