//! The Mini-Bot recording format, in one crate: what `recorder` writes and every reader reads.
//!
//! - **Channels**: topic names, frame names and attachments ([`TOPIC_JOINTS`], …) and the protobuf
//!   messages on them ([`LegJoints`], [`LoopDiagnostics`], the analyzer's [`JointPrediction`]); the
//!   URDF on `/robot_description` as a ROS 2 string ([`encode_robot_description`]).
//!   Custom messages derive `foxglove::Encode` (which writes the schema into the file as a
//!   FileDescriptorSet) and `prost::Message` with the same field numbers, so one struct is both the
//!   writer's and the reader's.
//! - **Metadata**: the record names and keys, and their one codec: typed records
//!   ([`RecorderRecord`], [`RobotRecord`], [`CalibrationRecord`], [`SimTruthRecord`],
//!   [`RunEndRecord`], [`PartRecord`]) that are written and read by the same code, so a key cannot
//!   be spelled, formatted or defaulted differently on the two sides. Errors name the record and
//!   the key.
//! - **The leg**: its frame transforms ([`leg_transforms`]) and URDF ([`leg_urdf`]).
//! - **Writing**: the MCAP writer set-up every writer of these files uses ([`create_writer`]).
//! - **Reading**: one damage-tolerant reader ([`Recording`]): record by record, so a file cut off by
//!   a crash is read up to its last complete chunk; a damaged chunk is skipped and described as a
//!   typed [`Damage`]; zstd, lz4 and uncompressed chunks, unchunked files, and files re-written by
//!   other MCAP tools are read alike.
//!
//! Architecture Invariant: nothing here does I/O but [`Recording::open`] (the file read front to
//! back, a record at a time) and the writers callers hand in; no clap, signals, threads, rerun or
//! polars.

mod analysis;
mod encoder_decoding;
mod frames;
mod keys;
mod messages;
mod metadata;
mod names;
mod reader;
mod robot_description;
mod sampled_angle;
mod topics;
mod urdf;
mod writer;

pub use analysis::*;
/// The nominal leg a config and the `robot` record name (`si`, `paper`): the model's own.
pub use dynamics::Preset;
pub use encoder_decoding::{DecodingError, EncoderDecoding};
pub use frames::leg_transforms;
pub use keys::*;
pub use messages::{LIMIT_FLAG_CURRENT, LIMIT_FLAG_SOFT_LIMIT, LegJoints, LoopDiagnostics};
pub use metadata::{
    CalibrationRecord, DUTY_SEMANTICS, JointCalibrationRecord, LOG_TIME_CLOCK, MetadataError,
    MetadataMap, ModelParams, PartRecord, PwmKind, RecorderRecord, RobotRecord, RunEndRecord,
    SimTruthRecord, ZERO_POSE_AT_START, record_or_missing,
};
pub use names::{NameError, check_name};
pub use reader::{
    Attachment, ChannelInfo, ChunkFault, Damage, DataLoss, MessageFault, ReadError, ReadOptions,
    Recording, Scan, Ticks, scan_records,
};
pub use robot_description::*;
pub use sampled_angle::{sampled_angles_rad, sampled_angles_rad_after};
pub use topics::*;
pub use urdf::{ATTACHMENT_URDF, ATTACHMENT_URDF_MEDIA_TYPE, leg_urdf, robot_urdf};
pub use writer::{
    WriterSetup, WriterSetupError, add_channel, create_writer, write_robot_description,
};

/// The well-known Foxglove schemas the format uses, for readers and writers.
pub use foxglove::messages::{FrameTransform, FrameTransforms, Quaternion, Timestamp, Vector3};

/// The number of joints of one leg (M1 `hip_roll`, M2 `hip_pitch`, M3 `knee`): every repeated
/// per-joint field has this many values, index 0 = M1.
pub const JOINT_COUNT: usize = 3;
