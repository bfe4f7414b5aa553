//! The `satrender` command line: `render`, `info`, `bench` and `diff`.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
