//! `analyzer RUN.mcap --mcap-out analysis.mcap`: the input's records (schemas, channels,
//! messages, metadata, attachments) copied as they are, with the prediction beside them, so a
//! Foxglove user sees measured against predicted without Rerun:
//!
//! - `/analysis/joints` (`JointPrediction`, protobuf): one per analysed tick, at that tick's
//!   log time, written right after its `/leg/joints` message;
//! - `/analysis/tf` (`foxglove.FrameTransforms`): the k-step-ahead predicted leg, frames
//!   `predicted/…`, at the log time of each of the input's `/tf` messages;
//! - metadata `analysis`: horizon, state fit, where the parameters came from.
//!
//! Names and fields are `recorder::log_format`'s; nothing here spells a topic.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::Path;

use anyhow::{Context, Result, bail};
use dynamics::{LegModel, Vector3};
use foxglove::Encode;
use mcap::records::{MessageHeader, Metadata, Record};
use minibot_log::{
    FRAME_BODY, FRAME_PREFIX_PREDICTED, FrameTransform, FrameTransforms, JointPrediction,
    LegJoints, META_ANALYSIS, Quaternion, TOPIC_ANALYSIS_JOINTS, TOPIC_ANALYSIS_TF, TOPIC_JOINTS,
    TOPIC_TF, Vector3 as FoxVector3,
};
use prost::Message as _;

use crate::analysis::Analysis;
use crate::record_copy::{self, IdMap, Writer};
use minibot_log::JOINT_COUNT;

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct McapOutSummary {
    pub copied_messages: u64,
    pub prediction_messages: u64,
    pub predicted_transforms: u64,
}

/// Copies `input` to `out` with the prediction channels of `a` added.
pub fn write(
    input: &Path,
    out: &Path,
    a: &Analysis,
    params_source: &str,
) -> Result<McapOutSummary> {
    if out == input || (out.exists() && out.canonicalize().ok() == input.canonicalize().ok()) {
        bail!(
            "--mcap-out {} is the input file; write the analysis elsewhere",
            out.display()
        );
    }
    let bytes = std::fs::read(input).with_context(|| format!("cannot read {}", input.display()))?;
    let file =
        std::fs::File::create(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut writer = minibot_log::create_writer(BufWriter::new(file), &record_copy::writer_setup())
        .with_context(|| format!("cannot start {}", out.display()))?;
    let mut copy = Copier {
        rows: Rows::new(a)?,
        joints_channel: add_channel::<JointPrediction>(&mut writer, TOPIC_ANALYSIS_JOINTS)?,
        tf_channel: add_channel::<FrameTransforms>(&mut writer, TOPIC_ANALYSIS_TF)?,
        writer,
        ids: IdMap::default(),
        summary: McapOutSummary {
            copied_messages: 0,
            prediction_messages: 0,
            predicted_transforms: 0,
        },
        last_tf_row: None,
    };
    record_copy::scan_with(input, &bytes, |record| {
        copy.record(record)
            .with_context(|| format!("writing {}", out.display()))
    })?;
    if copy.rows.next < copy.rows.len() {
        bail!(
            "{}: {} of {} analysed ticks were not found again in the file",
            input.display(),
            copy.rows.len() - copy.rows.next,
            copy.rows.len()
        );
    }
    let mut note = BTreeMap::new();
    note.insert(
        "horizon_secs".to_owned(),
        a.options.horizon_secs.to_string(),
    );
    note.insert(
        "state_fit_secs".to_owned(),
        a.options.state_fit_secs.to_string(),
    );
    note.insert("parameters".to_owned(), params_source.to_owned());
    note.insert("model".to_owned(), "spatial".to_owned());
    note.insert("from".to_owned(), input.display().to_string());
    note.insert(
        "software_version".to_owned(),
        env!("CARGO_PKG_VERSION").to_owned(),
    );
    copy.writer.write_metadata(&Metadata {
        name: META_ANALYSIS.to_owned(),
        metadata: note,
    })?;
    copy.writer
        .finish()
        .with_context(|| format!("finishing {}", out.display()))?;
    Ok(copy.summary)
}

fn add_channel<T: Encode>(w: &mut Writer, topic: &str) -> Result<u16> {
    Ok(minibot_log::add_channel::<T, _>(w, topic)?)
}

/// The analysis, one row per analysed tick, consumed in order.
struct Rows<'a> {
    a: &'a Analysis,
    open_loop: &'a [Vec<f64>; JOINT_COUNT],
    k_step: &'a [Vec<f64>; JOINT_COUNT],
    next: usize,
    window: usize,
}

impl<'a> Rows<'a> {
    fn new(a: &'a Analysis) -> Result<Self> {
        Ok(Self {
            a,
            open_loop: a.open_loop_whole()?,
            k_step: a.horizon_columns()?,
            next: 0,
            window: 0,
        })
    }
    fn len(&self) -> usize {
        self.a.log_time_nanos.len()
    }

    /// Row `k` as a message; `window` is the index of the horizon window it is in.
    fn message(&self, k: usize, tick: u64, window: usize) -> JointPrediction {
        let a = self.a;
        let per_joint = |v: &[Vec<f64>; JOINT_COUNT]| -> Vec<f64> {
            (0..JOINT_COUNT).map(|j| v[j][k]).collect()
        };
        let measured = per_joint(&a.measured_q_rad);
        let predicted = per_joint(self.k_step);
        let open_loop = per_joint(self.open_loop);
        let diff =
            |p: &[f64]| -> Vec<f64> { p.iter().zip(&measured).map(|(p, m)| p - m).collect() };
        let (qm, qp) = (
            Vector3::from_column_slice(&measured),
            Vector3::from_column_slice(&predicted),
        );
        let (om, op) = (a.model.link_ends(&qm), a.model.link_ends(&qp));
        JointPrediction {
            tick,
            q_error_rad: diff(&predicted),
            q_open_loop_error_rad: diff(&open_loop),
            q_measured_rad: measured,
            q_pred_rad: predicted,
            q_open_loop_rad: open_loop,
            link_end_error_m: (1..4).map(|i| (op[i] - om[i]).norm()).collect(),
            window: window as u64,
        }
    }
}

struct Copier<'a> {
    writer: Writer,
    rows: Rows<'a>,
    joints_channel: u16,
    tf_channel: u16,
    ids: IdMap,
    summary: McapOutSummary,
    /// The row whose predicted leg was last written.
    last_tf_row: Option<usize>,
}

impl Copier<'_> {
    fn record(&mut self, record: Record<'_>) -> Result<()> {
        match record {
            Record::Schema { header, data } => self.ids.schema(&mut self.writer, &header, &data)?,
            Record::Channel(ch) => {
                self.ids.channel(&mut self.writer, &ch)?;
            }
            Record::Message { header, data } => {
                let Some(topic) = self.ids.message(&mut self.writer, &header, &data)? else {
                    return Ok(());
                };
                self.summary.copied_messages += 1;
                let (joints, tf) = (topic == TOPIC_JOINTS, topic == TOPIC_TF);
                if joints {
                    self.after_tick(header.log_time, &data)?;
                } else if tf {
                    self.after_tf(header.log_time)?;
                }
            }
            Record::Metadata(m) => self.writer.write_metadata(&m)?,
            Record::Attachment { header, data, .. } => {
                record_copy::attachment(&mut self.writer, header, data)?
            }
            _ => {}
        }
        Ok(())
    }

    /// The prediction row of this tick, if the analysis kept the tick (it drops bad ones).
    fn after_tick(&mut self, log_time: u64, data: &[u8]) -> Result<()> {
        let k = self.rows.next;
        if k >= self.rows.len() || self.rows.a.log_time_nanos[k] != log_time as i64 {
            return Ok(());
        }
        let Ok(tick) = LegJoints::decode(data) else {
            return Ok(());
        };
        let starts = &self.rows.a.horizon_window_starts;
        while self.rows.window + 1 < starts.len() && starts[self.rows.window + 1] <= k {
            self.rows.window += 1;
        }
        let msg = self.rows.message(k, tick.tick, self.rows.window);
        let seq = self.summary.prediction_messages as u32;
        self.write(self.joints_channel, seq, log_time, &msg)?;
        self.summary.prediction_messages += 1;
        self.rows.next += 1;
        Ok(())
    }

    /// The predicted leg at the latest analysed tick at or before this `/tf`.
    fn after_tf(&mut self, log_time: u64) -> Result<()> {
        let Some(k) = self.rows.next.checked_sub(1) else {
            return Ok(());
        };
        if self.last_tf_row == Some(k) {
            return Ok(());
        }
        self.last_tf_row = Some(k);
        let q: [f64; JOINT_COUNT] = std::array::from_fn(|j| self.rows.k_step[j][k]);
        let tf = predicted_transforms(&self.rows.a.model.params, log_time, &q);
        let seq = self.summary.predicted_transforms as u32;
        self.write(self.tf_channel, seq, log_time, &tf)?;
        self.summary.predicted_transforms += 1;
        Ok(())
    }

    fn write<T: Encode>(
        &mut self,
        channel_id: u16,
        sequence: u32,
        log_time: u64,
        msg: &T,
    ) -> Result<()> {
        let mut buf = Vec::with_capacity(256);
        msg.encode(&mut buf)
            .map_err(|e| anyhow::anyhow!("encoding a message for channel {channel_id}: {e}"))?;
        self.writer.write_to_known_channel(
            &MessageHeader {
                channel_id,
                sequence,
                log_time,
                publish_time: log_time,
            },
            &buf,
        )?;
        Ok(())
    }
}

/// The `/tf` chain at `q_rad` with every frame prefixed `predicted/`, hung from `body` by an
/// identity `body → predicted/body`: Foxglove's URDF layer with frame prefix `predicted/` then
/// finds every link of the URDF.
pub fn predicted_transforms(
    leg: &dynamics::LegParams,
    log_time_nanos: u64,
    q_rad: &[f64; JOINT_COUNT],
) -> FrameTransforms {
    let mut tf = minibot_log::leg_transforms(leg, log_time_nanos, q_rad);
    let stamp = tf.transforms.first().and_then(|t| t.timestamp);
    for t in &mut tf.transforms {
        t.parent_frame_id = format!("{FRAME_PREFIX_PREDICTED}{}", t.parent_frame_id);
        t.child_frame_id = format!("{FRAME_PREFIX_PREDICTED}{}", t.child_frame_id);
    }
    tf.transforms.insert(
        0,
        FrameTransform {
            timestamp: stamp,
            parent_frame_id: FRAME_BODY.to_owned(),
            child_frame_id: format!("{FRAME_PREFIX_PREDICTED}{FRAME_BODY}"),
            translation: Some(FoxVector3 {
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }),
            rotation: Some(Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            }),
        },
    );
    tf
}
