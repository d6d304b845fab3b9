fn main() -> std::process::ExitCode {
    // Die quietly on a closed pipe (`prrt plan | head`) like other Unix tools, instead of
    // panicking on the next print.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    keep_freed_memory();
    prrt::cli::main()
}

/// Keep freed memory in the process instead of handing it back to the kernel. By default glibc
/// maps every block of 128 kB or more on its own and unmaps it when freed, and gives the top of
/// the heap back past 128 kB free; the next plan then takes a page fault on every page it
/// touches again. A planner grows many such blocks (the tree's component tables, its index,
/// its paths): in a run of first solutions in one process (`prrt bench`; the campaigns and a
/// robot's replanning are the same), the faults and the kernel calls behind them were about
/// 9 % of the time (docs/BENCHMARKS.md, "Freed memory kept"). 32 MB is glibc's largest mapping
/// threshold; the heap keeps up to 256 MB free.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only sets allocator parameters; it is called before any other thread
    // exists. A refused value leaves glibc's default, which is correct, only slower.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
}
