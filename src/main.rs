//! The `satrender` command line: `render`, `info`, `bench` and `diff`.
#![forbid(unsafe_code)]

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
