fn main() {
    if let Err(msg) = shellcrush::cli::run() {
        eprintln!("error: {msg}");
        std::process::exit(1);
    }
}
