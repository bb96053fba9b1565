//! The recording's format, in one place: topic names, message types, metadata
//! record names and keys, and a reader. The recorder writes with it and the
//! analyzer reads with it, so the two cannot drift apart.
//!
//! All channels are protobuf. Custom messages derive `foxglove::Encode` (which
//! writes the schema as a FileDescriptorSet into the file) and `prost::Message`
//! with the same field numbers, so this crate can decode them again; the
//! field numbers follow declaration order (the derive's rule) and a test checks
//! that the two encodings agree.

mod analysis;
mod keys;
mod messages;
mod reader;
mod topics;
mod urdf;

pub use keys::*;
pub use messages::{LegJoints, LoopDiagnostics};
pub use reader::{LogReader, ReadError, SchemaInfo};
pub use topics::*;

pub use analysis::*;
pub use urdf::{ATTACHMENT_URDF, ATTACHMENT_URDF_MEDIA_TYPE, leg_urdf, robot_urdf};

/// Re-export of the well-known Foxglove schemas we use, for readers.
pub use foxglove::messages::{FrameTransform, FrameTransforms, Quaternion, Vector3};
