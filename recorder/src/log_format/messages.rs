//! Custom protobuf messages. Field order = protobuf field number (1, 2, …) for
//! `foxglove::Encode`; the `prost` tags restate those numbers so we can decode.
//! Per-joint values are repeated fields indexed by joint (0 = M1), so Foxglove
//! plots e.g. `/leg/joints.q_rad[1]`.
//!
//! Do not reorder, insert or remove fields: the derive numbers them by position.

/// One control tick (topic [`super::TOPIC_JOINTS`]); log_time = the tick's
/// sample time on CLOCK_MONOTONIC.
#[derive(Clone, PartialEq, foxglove::Encode, prost::Message)]
pub struct LegJoints {
    /// Tick index from 0.
    #[prost(uint64, tag = "1")]
    pub tick: u64,
    /// Signed duty per joint in [-1, 1] written at this tick and held until the
    /// next tick's sample time (+ drives towards +q).
    #[prost(double, repeated, tag = "2")]
    pub duty: Vec<f64>,
    /// Encoder counts per joint, ×4 quadrature, `encoder_inverted` applied; 0 at start.
    #[prost(sint64, repeated, tag = "3")]
    pub counts: Vec<i64>,
    /// CLOCK_MONOTONIC time each joint's counts were sampled at, ns.
    #[prost(uint64, repeated, tag = "4")]
    pub sample_time_nanos: Vec<u64>,
    /// Joint angle per joint, rad: counts / counts_per_rad (the sim's exact
    /// angle when run with `--sim-ideal`).
    #[prost(double, repeated, tag = "5")]
    pub q_rad: Vec<f64>,
    /// How late this tick woke up after its deadline, ns (negative: early).
    #[prost(sint64, tag = "6")]
    pub lateness_nanos: i64,
}

/// Loop health over the last window (topic [`super::TOPIC_LOOP`]).
#[derive(Clone, PartialEq, foxglove::Encode, prost::Message)]
pub struct LoopDiagnostics {
    /// Last tick in the window.
    #[prost(uint64, tag = "1")]
    pub tick: u64,
    /// Ticks per second measured over the window.
    #[prost(double, tag = "2")]
    pub loop_rate_hz: f64,
    /// Worst lateness in the window, ns.
    #[prost(sint64, tag = "3")]
    pub worst_lateness_nanos: i64,
    /// Longest time from wake-up to outputs written in the window, ns.
    #[prost(uint64, tag = "4")]
    pub worst_compute_nanos: u64,
    /// Ticks whose period was missed entirely since start (lateness > one period).
    #[prost(uint64, tag = "5")]
    pub overruns: u64,
    /// Tick records the writer queue could not take since start (lost from the file).
    #[prost(uint64, tag = "6")]
    pub dropped_records: u64,
    /// Illegal quadrature transitions per joint since start.
    #[prost(uint64, repeated, tag = "7")]
    pub illegal_transitions: Vec<u64>,
    /// Kernel edge events lost per joint since start (sequence gaps).
    #[prost(uint64, repeated, tag = "8")]
    pub missed_events: Vec<u64>,
}
