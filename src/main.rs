fn main() {
    std::process::exit(prrt::cli::main());
}
