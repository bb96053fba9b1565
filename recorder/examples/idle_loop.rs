//! The CPU floor of a fixed-rate loop on this machine: the recorder's own clock
//! (`MonotonicClock`, absolute-time `clock_nanosleep`) ticking at `--rate` with no
//! work at all. `benches/cpu_per_tick.py` runs it beside the recorder so the
//! recorder's CPU is quoted against what any sleeping loop costs here.
//!
//! `cargo run --release -p recorder --example idle_loop -- RATE_HZ SECS`

use recorder::{Clock, MonotonicClock};

fn main() {
    let mut args = std::env::args().skip(1);
    let rate_hz: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1000.0);
    let secs: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let period_nanos = (1e9 / rate_hz) as u64;
    let ticks = (secs * rate_hz) as u64;
    let mut clock = MonotonicClock;
    let mut deadline = clock.now_nanos();
    for _ in 0..ticks {
        deadline += period_nanos;
        clock.sleep_until_nanos(deadline);
    }
}
