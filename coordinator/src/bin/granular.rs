//! `granular`: the user's command line (see `granular --help`).
fn main() -> std::process::ExitCode {
    coordinator::cli::main_with_args(std::env::args_os())
}
