//! CPU time from the kernel's scheduler clocks. Wall time alone cannot tell a slow run of ours
//! from a CPU the host gave less of; CPU time beside it can. `getrusage` advances in clock
//! ticks, too coarse for runs of a millisecond, so these read `clock_gettime`. Which CPU a
//! thread is on tells whether two threads ran side by side at all.

/// CPU seconds used by the whole process so far (all threads). NaN if the clock is refused.
pub fn process_cpu_seconds() -> f64 {
    read(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU seconds the calling thread has been on a CPU so far. NaN if the clock is refused.
pub fn thread_cpu_seconds() -> f64 {
    read(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// The CPU the calling thread is running on, if the kernel says.
pub fn current_cpu() -> Option<usize> {
    // SAFETY: sched_getcpu takes no arguments and only reads the thread's CPU.
    usize::try_from(unsafe { libc::sched_getcpu() }).ok()
}

fn read(clock: libc::clockid_t) -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime fills the timespec it is given.
    if unsafe { libc::clock_gettime(clock, &mut t) } != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_thread_spends_no_more_cpu_than_wall_time_and_some_on_work() {
        let (wall, cpu) = (std::time::Instant::now(), thread_cpu_seconds());
        let mut x = 0u64;
        for i in 0..5_000_000u64 {
            x = std::hint::black_box(x.wrapping_mul(31).wrapping_add(i));
        }
        let (spent, elapsed) = (thread_cpu_seconds() - cpu, wall.elapsed().as_secs_f64());
        assert!(spent > 0.0, "the loop took CPU time: {spent}");
        // The kernel's clocks are nanosecond-grained; allow one tick of rounding either way.
        assert!(spent <= elapsed + 1e-3, "cpu {spent} s > wall {elapsed} s");
        assert!(process_cpu_seconds() >= spent);
    }
}
