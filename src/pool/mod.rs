//! Worker pools for the Monte Carlo batches, plain or pinned. A batch is cut into one shard
//! per worker, so a batch is as slow as its slowest worker, and a worker that waits for a CPU
//! holds the whole batch up. An operating system that packs threads onto few CPUs (some
//! virtual machines do, to let the host take back idle virtual CPUs) queues the second worker
//! behind the first while the other CPU idles, and the shards run one after the other
//! (docs/BENCHMARKS.md, "Two threads"). A pinned pool holds worker i to the i-th CPU the
//! process may use, so no two workers share one. Pinning is opt-in: on a machine busy with
//! other work a pinned worker cannot move off a loaded CPU, where a plain one can.

use rayon::{ThreadPool, ThreadPoolBuildError, ThreadPoolBuilder};

/// A pool of `threads` workers (0: one per CPU), each held to its own CPU when `pinned`.
pub fn build(threads: usize, pinned: bool) -> Result<ThreadPool, ThreadPoolBuildError> {
    let builder = ThreadPoolBuilder::new().num_threads(threads);
    if !pinned {
        return builder.build();
    }
    let cpus = allowed_cpus();
    builder
        .start_handler(move |worker| {
            if !cpus.is_empty() {
                // A refused pin leaves the worker free to move: slower on some hosts, not wrong.
                let _ = pin_to(cpus[worker % cpus.len()]);
            }
        })
        .build()
}

/// A pool of one worker held to `cpu` (free to move if the system refuses): to time the same
/// work on each CPU in turn (`prrt bench --only threads`).
pub fn build_on(cpu: usize) -> Result<ThreadPool, ThreadPoolBuildError> {
    ThreadPoolBuilder::new()
        .num_threads(1)
        .start_handler(move |_| {
            let _ = pin_to(cpu);
        })
        .build()
}

/// The CPUs this process may run on, in order.
pub fn allowed_cpus() -> Vec<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: sched_getaffinity fills the zeroed set it is given, of the size it is told.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } == 0 {
            return (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| unsafe { libc::CPU_ISSET(c, &set) })
                .collect();
        }
    }
    Vec::new()
}

/// Hold the calling thread to `cpu`; false if the system refused.
pub fn pin_to(cpu: usize) -> bool {
    #[cfg(target_os = "linux")]
    {
        if cpu >= libc::CPU_SETSIZE as usize {
            return false;
        }
        // SAFETY: the set is zeroed, then one CPU below CPU_SETSIZE is added; the call reads it.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        unsafe { libc::CPU_SET(cpu, &mut set) };
        unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = cpu;
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pinned_pool_holds_each_worker_to_its_own_allowed_cpu() {
        let cpus = allowed_cpus();
        assert!(!cpus.is_empty(), "a process may run somewhere");
        let threads = cpus.len().min(4);
        let pool = build(threads, true).unwrap();
        let mut seen: Vec<(usize, Vec<usize>)> = pool.broadcast(|ctx| (ctx.index(), allowed_cpus()));
        seen.sort();
        for (worker, allowed) in seen {
            assert_eq!(allowed, [cpus[worker]], "worker {worker}");
        }
        // A pool of one on a CPU of choice: the last one allowed.
        let last = *cpus.last().unwrap();
        assert_eq!(build_on(last).unwrap().broadcast(|_| allowed_cpus()), [vec![last]]);
        // A plain pool's workers keep the whole set.
        let plain = build(threads, false).unwrap();
        assert!(plain.broadcast(|_| allowed_cpus()).iter().all(|a| *a == cpus));
    }
}
