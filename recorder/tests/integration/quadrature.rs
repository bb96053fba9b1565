//! ×4 quadrature decoding, against the Gray-code sequence written out here.

use recorder::{QuadChannel::*, QuadratureDecoder};

#[test]
fn forward_sequence_counts_up_four_per_cycle() {
    // A leads B: (A,B) 00 -> 10 -> 11 -> 01 -> 00.
    let mut d = QuadratureDecoder::new(false, false);
    let edges = [(A, true), (B, true), (A, false), (B, false)];
    for (i, (ch, level)) in edges.iter().cycle().take(8).enumerate() {
        d.edge(*ch, *level, i as u32 / 2 + 1, 1000 * i as u64);
    }
    assert_eq!(d.counts(), 8);
    assert_eq!(d.illegal_transitions(), 0);
}

#[test]
fn reverse_sequence_counts_down() {
    // B leads A: 00 -> 01 -> 11 -> 10 -> 00.
    let mut d = QuadratureDecoder::new(false, false);
    for (ch, level) in [(B, true), (A, true), (B, false), (A, false)] {
        d.edge(ch, level, 0, 0);
    }
    assert_eq!(d.counts(), -4);
}

#[test]
fn lost_edge_is_counted_as_illegal() {
    let mut d = QuadratureDecoder::new(false, false);
    d.edge(A, true, 1, 0);
    // A rises again: its falling edge was lost.
    d.edge(A, true, 2, 0);
    assert_eq!(d.illegal_transitions(), 1);
    // A jump of two states from sampled levels is illegal too.
    d.apply_state(false, true); // 10 -> 01
    assert_eq!(d.illegal_transitions(), 2);
    assert_eq!(d.counts(), 1);
}

#[test]
fn sequence_gaps_count_missed_events() {
    let mut d = QuadratureDecoder::new(false, false);
    d.edge(A, true, 10, 0);
    d.edge(A, false, 13, 0); // 11 and 12 missing
    d.edge(B, true, 1, 0); // first B event: no gap yet
    d.edge(B, false, 2, 0);
    assert_eq!(d.missed_events(), 2);
    assert_eq!(d.last_edge_time_nanos(), 0);
}
