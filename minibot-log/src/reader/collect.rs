//! Records → a [`Recording`]: channels, metadata, attachments, and the ticks of `/leg/joints`
//! checked one by one (a bad tick is counted and skipped, the others kept).

use std::collections::BTreeMap;

use mcap::records::Record;
use prost::Message as _;

use super::damage::{Damage, MessageFault};
use super::joints_wire::{self, JointsWire};
use super::recording::{Attachment, ChannelInfo, Recording};
use super::{ReadError, ReadOptions};
use crate::{
    FrameTransforms, JOINT_COUNT, LegJoints, LoopDiagnostics, TOPIC_JOINTS, TOPIC_LOOP, TOPIC_TF,
};

/// Sample times must sit within ±10 s of their message's log time, so one wild value cannot
/// poison every tick after it (this also keeps log_time + offset inside i64).
const NEAR_NANOS: i64 = 10_000_000_000;

/// What a channel's messages are decoded as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Joints,
    Loop,
    Tf,
    Other,
}

/// Takes the ticks read so far, as a block, whenever `rec.ticks` holds `block_ticks` of them
/// (and the rest at the end): the reader then holds one block at a time.
pub(crate) type BlockSink<'s> = (usize, &'s mut dyn FnMut(&Recording, super::Ticks));

pub(crate) struct Collector<'a, 's> {
    pub rec: &'a mut Recording,
    pub options: ReadOptions,
    blocks: Option<BlockSink<'s>>,
    /// The last tick kept: its log time and sample times (the checks compare with it; it may
    /// have left in a block).
    last_tick: Option<(i64, [i64; JOINT_COUNT])>,
    schemas: BTreeMap<u16, (String, String)>,
    /// Channel id → (index in `rec.channels`, what its messages are).
    channels: BTreeMap<u16, (usize, Kind)>,
    /// Messages seen so far on each channel id the file never declared.
    undeclared: BTreeMap<u16, u64>,
}

impl<'a, 's> Collector<'a, 's> {
    pub fn new(
        rec: &'a mut Recording,
        options: ReadOptions,
        blocks: Option<BlockSink<'s>>,
    ) -> Collector<'a, 's> {
        Collector {
            rec,
            options,
            blocks,
            last_tick: None,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            undeclared: BTreeMap::new(),
        }
    }

    pub fn record(&mut self, record: Record<'_>) -> Result<(), ReadError> {
        match record {
            Record::Schema { header, .. } => {
                let schema = (header.name, header.encoding);
                match self.schemas.get(&header.id) {
                    // Repeated in the summary: the same record again.
                    Some(first) if *first == schema => {}
                    Some(first) => self.rec.loss.damage.push(Damage::ConflictingSchema {
                        id: header.id,
                        name: schema.0,
                        encoding: schema.1,
                        first_name: first.0.clone(),
                        first_encoding: first.1.clone(),
                    }),
                    None => {
                        self.schemas.insert(header.id, schema);
                    }
                }
            }
            Record::Channel(ch) => self.channel(ch),
            Record::Message { header, data } => {
                let Some(&(index, kind)) = self.channels.get(&header.channel_id) else {
                    let seen = self.undeclared.entry(header.channel_id).or_default();
                    *seen += 1;
                    self.rec.loss.bad_message(Damage::BadMessage {
                        channel: format!("channel id {}", header.channel_id),
                        index: *seen - 1,
                        log_time_nanos: header.log_time,
                        fault: MessageFault::UnknownChannel,
                    });
                    return Ok(());
                };
                let ch = &mut self.rec.channels[index];
                ch.message_count += 1;
                let at = ch.message_count - 1;
                let t = header.log_time;
                ch.log_time_range_nanos = Some(match ch.log_time_range_nanos {
                    Some((a, b)) => (a.min(t), b.max(t)),
                    None => (t, t),
                });
                match kind {
                    Kind::Joints => self.joint_message(at, t, &data),
                    // Decoded either way: a bad one is counted.
                    Kind::Loop => {
                        let keep = self.options.loop_diagnostics;
                        self.decoded(at, t, &data, TOPIC_LOOP, |r, m| {
                            if keep {
                                r.loop_diagnostics.push((t, m));
                            }
                        })
                    }
                    Kind::Tf if self.options.transforms => {
                        self.decoded(at, t, &data, TOPIC_TF, |r, m| {
                            r.transforms.push((t, m));
                        })
                    }
                    Kind::Tf | Kind::Other => {}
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

    fn channel(&mut self, ch: mcap::records::Channel) {
        if let Some(&(index, _)) = self.channels.get(&ch.id) {
            let first = &self.rec.channels[index];
            let schema_name = self.schemas.get(&ch.schema_id).map(|s| s.0.as_str());
            if first.topic != ch.topic
                || first.message_encoding != ch.message_encoding
                || schema_name.unwrap_or_default() != first.schema_name
            {
                self.rec.loss.damage.push(Damage::ConflictingChannel {
                    id: ch.id,
                    topic: ch.topic,
                    first_topic: first.topic.clone(),
                });
            }
            return;
        }
        let (schema_name, schema_encoding) =
            self.schemas.get(&ch.schema_id).cloned().unwrap_or_default();
        // Decoded only when the schema is ours: a channel of the same topic from another writer
        // is listed, and the reader's caller refuses it by name (`Recording::require_joints`).
        let ours = |message: &dyn Fn() -> Option<foxglove::Schema>| {
            message().is_some_and(|s| s.name == schema_name) && ch.message_encoding == "protobuf"
        };
        let kind = match ch.topic.as_str() {
            TOPIC_JOINTS if ours(&<LegJoints as foxglove::Encode>::get_schema) => Kind::Joints,
            TOPIC_LOOP if ours(&<LoopDiagnostics as foxglove::Encode>::get_schema) => Kind::Loop,
            TOPIC_TF if ours(&<FrameTransforms as foxglove::Encode>::get_schema) => Kind::Tf,
            _ => Kind::Other,
        };
        self.channels.insert(ch.id, (self.rec.channels.len(), kind));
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

    /// Decodes a message of a small channel and keeps it; a bad one is counted.
    fn decoded<M: prost::Message + Default>(
        &mut self,
        index: u64,
        log_time: u64,
        data: &[u8],
        topic: &str,
        keep: impl FnOnce(&mut Recording, M),
    ) {
        match M::decode(data) {
            Ok(m) => keep(self.rec, m),
            Err(e) => self.rec.loss.bad_message(Damage::BadMessage {
                channel: topic.to_owned(),
                index,
                log_time_nanos: log_time,
                fault: MessageFault::Decode {
                    message: std::any::type_name::<M>()
                        .rsplit("::")
                        .next()
                        .unwrap_or("message"),
                    reason: e.to_string(),
                },
            }),
        }
    }

    /// Decodes one tick and checks it; a bad one is counted and skipped, the others kept. The
    /// allocation-free decoder reads it; one it refuses goes to prost, which says why (or, were
    /// the two ever to disagree, decodes it: prost's reading is the definition).
    fn joint_message(&mut self, index: u64, log_time: u64, data: &[u8]) {
        let decoded = joints_wire::decode(data).or_else(|_| {
            LegJoints::decode(data)
                .map(|m| JointsWire::from_message(&m))
                .map_err(|e| MessageFault::Decode {
                    message: "LegJoints",
                    reason: e.to_string(),
                })
        });
        let fault = match decoded.and_then(|msg| self.check(log_time, &msg).map(|()| msg)) {
            Ok(msg) => {
                self.keep(log_time, &msg);
                return;
            }
            Err(fault) => fault,
        };
        self.rec.loss.bad_message(Damage::BadMessage {
            channel: TOPIC_JOINTS.to_owned(),
            index,
            log_time_nanos: log_time,
            fault,
        });
    }

    fn check(&self, log_time: u64, msg: &JointsWire) -> Result<(), MessageFault> {
        let n = [
            msg.duty.len,
            msg.counts.len,
            msg.sample_offset_nanos.len,
            msg.q_rad.len,
        ];
        if n.iter().any(|&k| k != JOINT_COUNT) {
            return Err(MessageFault::FieldLengths {
                expected: JOINT_COUNT,
                duty: n[0],
                counts: n[1],
                sample_offsets: n[2],
                angles: n[3],
            });
        }
        let duty = &msg.duty.first;
        if let Some(joint) = (0..JOINT_COUNT).find(|&j| !duty[j].is_finite()) {
            return Err(MessageFault::NonFiniteDuty {
                joint,
                value: duty[joint],
            });
        }
        if log_time > i64::MAX as u64 - NEAR_NANOS as u64 {
            return Err(MessageFault::LogTimeOutOfRange);
        }
        let offsets = &msg.sample_offset_nanos.first;
        if let Some(joint) =
            (0..JOINT_COUNT).find(|&j| offsets[j].unsigned_abs() > NEAR_NANOS as u64)
        {
            return Err(MessageFault::SampleOffsetFar {
                joint,
                offset_nanos: offsets[joint],
            });
        }
        // The replay holds each tick's duty from its log time to the next one's.
        let last = self.last_tick.as_ref();
        if let Some(&(previous, _)) = last
            && log_time as i64 <= previous
        {
            return Err(MessageFault::LogTimeNotAfter {
                log_time_nanos: log_time as i64,
                previous_nanos: previous,
            });
        }
        // Sample times go forward on every joint.
        for (j, offset) in offsets.iter().enumerate() {
            let sample_time = log_time as i64 + offset;
            if let Some(&(_, samples)) = last
                && sample_time <= samples[j]
            {
                let previous = samples[j];
                return Err(MessageFault::SampleTimeNotAfter {
                    joint: j,
                    sample_time_nanos: sample_time,
                    previous_nanos: previous,
                });
            }
        }
        Ok(())
    }

    fn keep(&mut self, log_time: u64, msg: &JointsWire) {
        let log_time = log_time as i64;
        let samples = std::array::from_fn(|j| log_time + msg.sample_offset_nanos.first[j]);
        self.last_tick = Some((log_time, samples));
        self.rec.tick_count += 1;
        let first = self.rec.tick_log_time_range_nanos.map_or(log_time, |r| r.0);
        self.rec.tick_log_time_range_nanos = Some((first, log_time));
        let plot_fields = self.options.plot_fields;
        let ticks = &mut self.rec.ticks;
        ticks.tick.push(msg.tick);
        ticks.log_time_nanos.push(log_time);
        for (j, sample) in samples.into_iter().enumerate() {
            ticks.sample_time_nanos[j].push(sample);
            ticks.duty[j].push(msg.duty.first[j]);
            ticks.counts[j].push(msg.counts.first[j]);
            if plot_fields {
                ticks.q_rad[j].push(msg.q_rad.first[j]);
            }
        }
        if plot_fields {
            ticks.lateness_micros.push(msg.lateness_micros);
            ticks.limit_flags.push(msg.limit_flags);
        }
        if let Some((block_ticks, _)) = self.blocks
            && self.rec.ticks.len() >= block_ticks
        {
            self.hand_over();
        }
    }

    /// Hands the ticks read so far to the block sink, if there is one and they are not none.
    pub fn hand_over(&mut self) {
        if let Some((_, sink)) = &mut self.blocks
            && !self.rec.ticks.is_empty()
        {
            let block = std::mem::take(&mut self.rec.ticks);
            sink(self.rec, block);
        }
    }
}
