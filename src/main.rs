fn main() -> std::process::ExitCode {
    // Die quietly on a closed pipe (`prrt plan | head`) like other Unix tools, instead of
    // panicking on the next print.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    prrt::cli::main()
}
