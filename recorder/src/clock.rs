//! CLOCK_MONOTONIC: the time base of every log_time in the file. It never
//! jumps (NTP steps do not move it) and the kernel stamps GPIO edge events with
//! it, so encoder edge times and loop times share one clock.

use crate::Clock;

fn read(clock_id: libc::clockid_t) -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock ids used are always supported on Linux.
    let rc = unsafe { libc::clock_gettime(clock_id, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Nanoseconds on CLOCK_MONOTONIC.
pub fn monotonic_nanos() -> u64 {
    read(libc::CLOCK_MONOTONIC)
}

/// Nanoseconds since the Unix epoch (CLOCK_REALTIME).
pub fn realtime_nanos() -> u64 {
    read(libc::CLOCK_REALTIME)
}

/// CLOCK_REALTIME − CLOCK_MONOTONIC, measured by bracketing a realtime read
/// between two monotonic reads. Adding it to a log_time gives wall-clock time.
pub fn realtime_minus_monotonic_nanos() -> i128 {
    let before = monotonic_nanos();
    let real = realtime_nanos();
    let after = monotonic_nanos();
    let mid = before / 2 + after / 2;
    i128::from(real) - i128::from(mid)
}

/// The real clock with absolute-time sleeps.
#[derive(Debug, Default, Clone, Copy)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    fn now_nanos(&self) -> u64 {
        monotonic_nanos()
    }

    fn sleep_until_nanos(&mut self, deadline_nanos: u64) {
        let ts = libc::timespec {
            tv_sec: (deadline_nanos / 1_000_000_000) as libc::time_t,
            tv_nsec: (deadline_nanos % 1_000_000_000) as libc::c_long,
        };
        loop {
            // SAFETY: valid timespec, null remainder is allowed with TIMER_ABSTIME.
            let rc = unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &ts,
                    std::ptr::null_mut(),
                )
            };
            // EINTR: a signal (e.g. SIGINT) woke us; sleep again to the same deadline.
            if rc != libc::EINTR {
                break;
            }
        }
    }
}
