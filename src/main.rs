//! The `needlesteer` binary.

fn main() -> std::process::ExitCode {
    needlesteer::cli::main()
}
