//! ×4 quadrature decoding from edge events. Pure logic, so it is tested here
//! and used by the `rpi` backend's event thread.
//!
//! Gray-code sequence for +1 steps (A leads B): 00 → 10 → 11 → 01 → 00, where
//! the state is (A, B). A change of both bits in one step means an edge was
//! lost; it is counted as illegal and adds nothing.

/// Which channel an edge came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuadChannel {
    A,
    B,
}

/// Decoder state for one encoder.
#[derive(Debug, Clone, Default)]
pub struct QuadratureDecoder {
    a: bool,
    b: bool,
    counts: i64,
    illegal_transitions: u64,
    missed_events: u64,
    last_seqno: [Option<u32>; 2],
    last_edge_time_nanos: u64,
}

/// Position of state (a, b) along the +1 sequence 00, 10, 11, 01.
fn phase(a: bool, b: bool) -> i8 {
    match (a, b) {
        (false, false) => 0,
        (true, false) => 1,
        (true, true) => 2,
        (false, true) => 3,
    }
}

impl QuadratureDecoder {
    /// Starts from the levels read on the pins at start-up.
    pub fn new(a: bool, b: bool) -> QuadratureDecoder {
        QuadratureDecoder {
            a,
            b,
            ..QuadratureDecoder::default()
        }
    }

    /// Feeds one edge: the channel, its new level, the kernel's per-line
    /// sequence number and timestamp.
    pub fn edge(&mut self, channel: QuadChannel, level: bool, seqno: u32, time_nanos: u64) {
        let slot = match channel {
            QuadChannel::A => 0,
            QuadChannel::B => 1,
        };
        if let Some(prev) = self.last_seqno[slot] {
            let gap = seqno.wrapping_sub(prev);
            if gap > 1 {
                self.missed_events += u64::from(gap - 1);
            }
        }
        self.last_seqno[slot] = Some(seqno);
        self.last_edge_time_nanos = time_nanos;

        let (mut a, mut b) = (self.a, self.b);
        match channel {
            QuadChannel::A => {
                if a == level {
                    // The opposite edge on A was lost: A went away and back.
                    self.illegal_transitions += 1;
                    return;
                }
                a = level;
            }
            QuadChannel::B => {
                if b == level {
                    self.illegal_transitions += 1;
                    return;
                }
                b = level;
            }
        }
        self.apply_state(a, b);
    }

    /// Moves to a new sampled state (used with level samples, and by `edge`).
    pub fn apply_state(&mut self, a: bool, b: bool) {
        let step = (phase(a, b) - phase(self.a, self.b)).rem_euclid(4);
        match step {
            0 => {}
            1 => self.counts += 1,
            3 => self.counts -= 1,
            _ => self.illegal_transitions += 1,
        }
        self.a = a;
        self.b = b;
    }

    pub fn counts(&self) -> i64 {
        self.counts
    }
    pub fn illegal_transitions(&self) -> u64 {
        self.illegal_transitions
    }
    pub fn missed_events(&self) -> u64 {
        self.missed_events
    }
    pub fn last_edge_time_nanos(&self) -> u64 {
        self.last_edge_time_nanos
    }
}
