//! What could not be read from a file, typed. A reader keeps everything good and lists the rest
//! here; nothing is a string until it is shown.

/// One thing in a file that could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Damage {
    /// The file stops without a footer: inside a record, or between records (a crash or a power
    /// cut). What the writer held after `at_byte` is lost; everything before is kept.
    #[error(
        "the file stops at byte {at_byte} without a footer (cut off by a crash or a power cut)"
    )]
    CutOff { at_byte: u64 },
    /// A top-level record that does not parse; skipped.
    #[error("record #{record} at byte {offset} (opcode {opcode:#04x}) does not parse: {reason}")]
    BadRecord {
        record: u64,
        offset: u64,
        opcode: u8,
        reason: String,
    },
    /// A chunk that cannot be opened; its messages are lost.
    #[error(
        "chunk record #{record} at byte {offset} (log time {start_nanos}..{end_nanos} ns): {fault}"
    )]
    BadChunk {
        record: u64,
        offset: u64,
        start_nanos: u64,
        end_nanos: u64,
        fault: ChunkFault,
    },
    /// A chunk whose content stops making sense part-way; the records before that point are kept.
    #[error("chunk record #{record} at byte {offset}: {reason}; the records before it were kept")]
    ChunkContent {
        record: u64,
        offset: u64,
        reason: String,
    },
    /// A schema record that redefines an id; ignored, the first definition is used.
    #[error(
        "schema record id {id} ({name} {encoding}) conflicts with the earlier schema {id} ({first_name} {first_encoding}); ignored, the first one is used"
    )]
    ConflictingSchema {
        id: u16,
        name: String,
        encoding: String,
        first_name: String,
        first_encoding: String,
    },
    /// A channel record that redefines an id; ignored, its messages are read as the first one's.
    #[error(
        "channel record id {id} (`{topic}`) conflicts with the earlier channel {id} (`{first_topic}`); ignored, its messages are read as the first one's"
    )]
    ConflictingChannel {
        id: u16,
        topic: String,
        first_topic: String,
    },
    /// A message that was dropped.
    #[error("{channel} message #{index} (log time {log_time_nanos} ns): {fault}")]
    BadMessage {
        /// The topic, or `channel id N` when the file never declared it.
        channel: String,
        /// Its position on its channel, from 0, in the order the file holds them (as the
        /// independent readers in tests/py and tests/js name it). Not the MCAP `sequence`: that
        /// field is optional, and the recorder writes 0 there.
        index: u64,
        log_time_nanos: u64,
        fault: MessageFault,
    },
}

/// Why a chunk could not be opened.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChunkFault {
    #[error("declares {declared} bytes uncompressed, more than the 1 GiB a chunk may hold here")]
    TooLarge { declared: u64 },
    #[error("{compression}: {reason}")]
    Decompress {
        compression: &'static str,
        reason: String,
    },
    #[error("holds {holds} bytes, its header says {declared}")]
    SizeMismatch { holds: u64, declared: u64 },
    #[error("CRC mismatch (stored {stored:08X}, computed {computed:08X})")]
    Crc { stored: u32, computed: u32 },
    #[error("unknown compression `{0}`")]
    UnknownCompression(String),
}

/// Why a message was dropped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MessageFault {
    #[error("on a channel the file never declared")]
    UnknownChannel,
    #[error("does not decode as {message}: {reason}")]
    Decode {
        message: &'static str,
        reason: String,
    },
    #[error(
        "expected {expected} values per field, got duty {duty}, counts {counts}, sample offsets {sample_offsets}, angles {angles}"
    )]
    FieldLengths {
        expected: usize,
        duty: usize,
        counts: usize,
        sample_offsets: usize,
        angles: usize,
    },
    #[error("joint{joint} duty is {value}, not a finite number")]
    NonFiniteDuty { joint: usize, value: f32 },
    #[error("log time is out of range")]
    LogTimeOutOfRange,
    #[error(
        "log time {log_time_nanos} ns does not come after the previous tick's {previous_nanos} ns"
    )]
    LogTimeNotAfter {
        log_time_nanos: i64,
        previous_nanos: i64,
    },
    #[error("joint{joint} sample offset {offset_nanos} ns is more than 10 s from the log time")]
    SampleOffsetFar { joint: usize, offset_nanos: i64 },
    #[error(
        "joint{joint} sample time {sample_time_nanos} ns does not come after the previous tick's {previous_nanos} ns"
    )]
    SampleTimeNotAfter {
        joint: usize,
        sample_time_nanos: i64,
        previous_nanos: i64,
    },
}

/// Everything lost from one file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DataLoss {
    /// In file order; bad messages only for the first [`DataLoss::MAX_LISTED_MESSAGES`].
    pub damage: Vec<Damage>,
    /// How many messages were dropped in all.
    pub bad_message_count: u64,
}

impl DataLoss {
    /// Bad messages listed one by one (the rest are counted).
    pub const MAX_LISTED_MESSAGES: usize = 5;

    pub fn is_empty(&self) -> bool {
        self.damage.is_empty() && self.bad_message_count == 0
    }

    /// Where the file was cut off, if it was.
    pub fn cut_off_at_byte(&self) -> Option<u64> {
        self.damage.iter().find_map(|d| match d {
            Damage::CutOff { at_byte } => Some(*at_byte),
            _ => None,
        })
    }

    /// Damage to records and chunks (not the cut, not single messages).
    pub fn damaged_records(&self) -> impl Iterator<Item = &Damage> {
        self.damage
            .iter()
            .filter(|d| !matches!(d, Damage::CutOff { .. } | Damage::BadMessage { .. }))
    }

    /// The bad messages listed.
    pub fn bad_messages(&self) -> impl Iterator<Item = &Damage> {
        self.damage
            .iter()
            .filter(|d| matches!(d, Damage::BadMessage { .. }))
    }

    /// Counts a bad message, listing it if few were listed so far.
    pub(crate) fn bad_message(&mut self, damage: Damage) {
        self.bad_message_count += 1;
        if self.bad_messages().count() < Self::MAX_LISTED_MESSAGES {
            self.damage.push(damage);
        }
    }
}
