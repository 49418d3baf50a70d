//! `granular`: the user's command line (see `granular --help`).
fn main() -> std::process::ExitCode {
    coordinator::app::main_with_args(std::env::args_os())
}
