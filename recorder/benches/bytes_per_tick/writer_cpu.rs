//! The bench's second table: the writer's CPU per zstd level.

use std::io::Cursor;
use std::time::Duration;

use mcap::records::MessageHeader;
use minibot_log::Recording;

/// CPU time of the calling thread (the writer thread's own cost, whatever else the machine runs).
fn thread_cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to fill, a clock every Linux has.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// The writer's CPU per second of recording at each zstd level: the file's messages (as recorded)
/// through `minibot_log::create_writer`, one chunk per recorded chunk, median of 5 runs.
pub fn writer_cpu(original: &[u8], rec: &Recording) {
    let summary = mcap::Summary::read(original).unwrap().expect("a summary");
    let mut channels: Vec<_> = summary.channels.values().cloned().collect();
    channels.sort_by_key(|c| c.id);
    let chunks: Vec<Vec<(MessageHeader, Vec<u8>)>> = summary
        .chunk_indexes
        .iter()
        .map(|index| {
            summary
                .stream_chunk(original, index)
                .unwrap()
                .map(|m| {
                    let m = m.unwrap();
                    let header = MessageHeader {
                        channel_id: m.channel.id,
                        sequence: m.sequence,
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                    };
                    (header, m.data.into_owned())
                })
                .collect()
        })
        .collect();
    let t = &rec.ticks.log_time_nanos;
    let secs = (t[t.len() - 1] - t[0]) as f64 * 1e-9;
    let run = |level: u32| -> (Duration, usize) {
        let mut sink = Cursor::new(Vec::with_capacity(original.len()));
        let start = thread_cpu();
        let setup = minibot_log::WriterSetup {
            compression_level: level,
            chunk_size_bytes: None,
            ..minibot_log::WriterSetup::new("bytes_per_tick")
        };
        let mut w = minibot_log::create_writer(&mut sink, &setup).unwrap();
        for ch in &channels {
            let schema = ch.schema.as_ref().unwrap();
            let sid = w
                .add_schema(&schema.name, &schema.encoding, &schema.data)
                .unwrap();
            w.add_channel_with_id(ch.id, sid, &ch.topic, &ch.message_encoding, &ch.metadata)
                .unwrap();
        }
        for chunk in &chunks {
            for (header, data) in chunk {
                w.write_to_known_channel(header, data).unwrap();
            }
            w.flush().unwrap();
        }
        w.finish().unwrap();
        drop(w);
        (thread_cpu() - start, sink.into_inner().len())
    };
    println!(
        "\nthe writer's CPU per second of recording ({secs:.1} s, {} chunks; MCAP + zstd, median \
         of 5, this thread's CPU time)\n\n| zstd level | ms CPU per s | vs level 3 | file B |\n|---|---|---|---|",
        chunks.len()
    );
    let median = |level| {
        let mut runs: Vec<(Duration, usize)> = (0..5).map(|_| run(level)).collect();
        runs.sort();
        runs[2]
    };
    let (base, _) = median(3);
    for level in [1, 3, 9, 16, 18, 19, 22] {
        let (cpu, bytes) = median(level);
        println!(
            "| {level} | {:.2} | {:.2}× | {bytes} |",
            cpu.as_secs_f64() * 1e3 / secs,
            cpu.as_secs_f64() / base.as_secs_f64()
        );
    }
}
