//! The writer thread: drains the queue every poll, encodes each record, closes a chunk every flush
//! interval (fdatasync'd in real time), starts the next part of a split recording, and finishes
//! the file with `run_end` and the summary.

use std::fs::File;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::time::{Duration, Instant};

use foxglove::Encode;
use minibot_log::{EXIT_REASON_SPLIT, LegJoints, RunEndRecord};

use super::file::{self, Channels, McapFile, OpenFile};
use super::log_time_grid::LogTimeGrid;
use super::parts::{Parts, file_name, part_path};
use super::{FileHeader, RecordTap, TransformFn, WriterOptions, WriterReport};
use crate::{LogError, LogItem, TickRecord, fill_joints_message, loop_message};

/// How often the writer thread looks at the queue.
/// 50 ms: 20 wake-ups/s instead of 100 (each costs ~40 µs of kernel time on a VM); the
/// queue holds 2 s of ticks, and a flush is still on time to the poll.
const WRITER_POLL: Duration = Duration::from_millis(50);

pub(super) struct WriterThread {
    /// None once finished.
    writer: Option<McapFile>,
    sync: File,
    channels: Channels,
    /// The file being written.
    path: PathBuf,
    compression_level: u32,
    /// For a split recording: where it is, and the header every part starts with.
    split: Option<(Parts, FileHeader)>,
    transforms: Option<TransformFn>,
    tf_every: u64,
    flush_interval: Duration,
    /// With `flush_on_log_time`: a tick that crosses a boundary starts a new chunk.
    chunk_boundaries: Option<LogTimeGrid>,
    report: WriterReport,
    buf: Vec<u8>,
    joints: LegJoints,
    tap: Option<Box<dyn RecordTap>>,
}

impl WriterThread {
    pub fn new(
        opened: OpenFile,
        path: PathBuf,
        split: Option<(Parts, FileHeader)>,
        options: WriterOptions,
    ) -> WriterThread {
        WriterThread {
            writer: Some(opened.writer),
            sync: opened.sync,
            channels: opened.channels,
            path,
            compression_level: options.compression_level,
            split,
            transforms: options.transforms,
            tf_every: options.tf_every_n_ticks,
            flush_interval: options.flush_interval,
            chunk_boundaries: options
                .flush_on_log_time
                .then(|| LogTimeGrid::new(options.flush_interval)),
            report: WriterReport::default(),
            buf: Vec::with_capacity(512),
            joints: LegJoints::default(),
            tap: options.tap,
        }
    }

    pub fn run(
        &mut self,
        rx: Receiver<LogItem>,
        end_rx: Receiver<RunEndRecord>,
    ) -> Result<WriterReport, LogError> {
        let mut next_flush = Instant::now() + self.flush_interval;
        loop {
            // Poll instead of blocking in recv: the loop's try_send then never has to wake this
            // thread (no futex syscall per tick); 50 ms of latency on the way to disk costs
            // nothing.
            let mut disconnected = false;
            loop {
                match rx.try_recv() {
                    Ok(item) => {
                        if let Some(tap) = &self.tap {
                            tap.offer(&item);
                        }
                        self.write_item(item)?
                    }
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        disconnected = true;
                        break;
                    }
                }
            }
            if disconnected {
                break;
            }
            let now = Instant::now();
            if self.chunk_boundaries.is_none() && now >= next_flush {
                self.flush()?;
                next_flush += self.flush_interval;
                // After a long stall do not try to catch up with a burst of flushes.
                if next_flush < Instant::now() {
                    next_flush = Instant::now() + self.flush_interval;
                }
            }
            let until_flush = next_flush.saturating_duration_since(Instant::now());
            // Parked, not slept: `finish` unparks us so the end is not delayed.
            std::thread::park_timeout(until_flush.min(WRITER_POLL));
        }
        let mut run_end = end_rx.try_recv().ok();
        if let (Some(end), Some((parts, _))) = (run_end.as_mut(), &self.split) {
            end.part_ticks = Some(self.report.ticks_written - parts.ticks_before_part);
        }
        let bytes = self.close_file(run_end.as_ref())?;
        let (closed_bytes, parts) = match &self.split {
            Some((p, _)) => (p.closed_bytes, p.index + 1),
            None => (0, 1),
        };
        self.report.bytes_on_disk = closed_bytes + bytes;
        self.report.parts = parts;
        self.report.last_path = self.path.clone();
        Ok(std::mem::take(&mut self.report))
    }

    fn close_file(&mut self, run_end: Option<&RunEndRecord>) -> Result<u64, LogError> {
        let writer = self.writer.take().ok_or(LogError::WriterGone)?;
        file::close(writer, &self.sync, run_end)
    }

    /// Closes the current part (complete, with a `run_end` naming the next) and opens the next,
    /// whose first message is the tick at `log_time_nanos`.
    fn next_part(&mut self, log_time_nanos: u64) -> Result<(), LogError> {
        let Some((parts, _)) = &self.split else {
            return Ok(());
        };
        let next_path = part_path(&parts.base, parts.index + 1);
        let run_end = RunEndRecord {
            exit_reason: EXIT_REASON_SPLIT.to_string(),
            next_part: Some(file_name(&next_path)),
            part_ticks: Some(self.report.ticks_written - parts.ticks_before_part),
            ..RunEndRecord::default()
        };
        let bytes = self.close_file(Some(&run_end))?;
        let Some((parts, header)) = &mut self.split else {
            return Ok(());
        };
        parts.closed_bytes += bytes;
        parts.index += 1;
        parts.ticks_before_part = self.report.ticks_written;
        let mut part_header = parts.header(header);
        part_header.start_log_time_nanos = log_time_nanos;
        let opened = file::open(&next_path, self.compression_level, &part_header)?;
        self.writer = Some(opened.writer);
        self.sync = opened.sync;
        self.channels = opened.channels;
        self.path = next_path;
        Ok(())
    }

    fn w(&mut self) -> Result<&mut McapFile, LogError> {
        self.writer.as_mut().ok_or(LogError::WriterGone)
    }

    fn flush(&mut self) -> Result<(), LogError> {
        self.w()?.flush()?;
        self.sync.sync_data().map_err(LogError::Sync)?;
        self.report.flushes += 1;
        Ok(())
    }

    fn write_item(&mut self, item: LogItem) -> Result<(), LogError> {
        match item {
            LogItem::Tick(t) => self.write_tick(&t),
            LogItem::Loop(w) => {
                let msg = loop_message(&w);
                let ch = self.channels.loop_diag;
                self.write_with(ch, w.log_time_nanos, "LoopDiagnostics", prost_encode(&msg))
            }
            LogItem::InjectPanic => panic!("injected writer panic (test hook)"),
        }
    }

    fn write_tick(&mut self, t: &TickRecord) -> Result<(), LogError> {
        if let Some((parts, _)) = &mut self.split
            && parts.boundaries.crossed(t.log_time_nanos)
        {
            self.next_part(t.log_time_nanos)?;
        }
        if let Some(grid) = &mut self.chunk_boundaries
            && grid.crossed(t.log_time_nanos)
        {
            // Chunk closed, no fdatasync: a virtual-clock run has no power cut to survive,
            // and an hour of virtual time would otherwise cost 14 400 syncs.
            self.w()?.flush()?;
            self.report.flushes += 1;
        }
        // Reuse the message's vectors: no allocation per tick.
        let mut msg = std::mem::take(&mut self.joints);
        fill_joints_message(&mut msg, t);
        let result = self.write_with(
            self.channels.joints,
            t.log_time_nanos,
            "LegJoints",
            prost_encode(&msg),
        );
        self.joints = msg;
        result?;
        self.report.ticks_written += 1;
        if self.tf_every > 0
            && t.tick.is_multiple_of(self.tf_every)
            && let Some(f) = self.transforms.as_mut()
        {
            let tf = f(t.log_time_nanos, &t.q_rad);
            self.write_with(
                self.channels.tf,
                t.log_time_nanos,
                "FrameTransforms",
                |buf| tf.encode(buf).map_err(|e| e.to_string()),
            )?;
        }
        Ok(())
    }

    /// Writes the message `encode` puts in the buffer, with MCAP `sequence` 0: the field is
    /// optional in MCAP, nothing here reads it (a tick is numbered by its `tick` field, the reader
    /// finds gaps from it and from the log times), and a counter there cost 2 B per tick on disk
    /// (docs/recorder.md).
    ///
    /// Our own messages (`LegJoints`, `LoopDiagnostics`) are encoded by prost, not by the
    /// `foxglove::Encode` derive their schema comes from: the same fields and wire types, but
    /// repeated numbers packed (proto3's default, which the schema declares; every protobuf
    /// parser reads both) and fields at their default left out. The derive writes each repeated
    /// value with its own key and every zero: 1.5 B per tick more on disk.
    fn write_with(
        &mut self,
        channel_id: u16,
        log_time: u64,
        name: &'static str,
        encode: impl FnOnce(&mut Vec<u8>) -> Result<(), String>,
    ) -> Result<(), LogError> {
        self.buf.clear();
        encode(&mut self.buf).map_err(|reason| LogError::Encode {
            message: name,
            reason,
        })?;
        let buf = std::mem::take(&mut self.buf);
        let result = self.w()?.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: 0,
                log_time,
                publish_time: log_time,
            },
            &buf,
        );
        self.buf = buf;
        result?;
        self.report.messages_written += 1;
        Ok(())
    }
}

/// `write_with`'s encoder for our own messages: prost's encoding (see `write_with`).
fn prost_encode<M: prost::Message>(msg: &M) -> impl FnOnce(&mut Vec<u8>) -> Result<(), String> {
    move |buf| msg.encode(buf).map_err(|e| e.to_string())
}
