//! Command-line front end. `anyhow` lives here and nowhere else: each subcommand
//! turns the library's typed errors into one message and a non-zero exit.

mod assemble;
mod bench;
mod diff;
mod info;
mod render;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// satrender: glTF 2.0 to OpenEXR with 5-ray bundles and summed-area-table texture filtering.
#[derive(Parser, Debug)]
#[command(name = "satrender", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render a glTF scene (or the built-in default scene) to OpenEXR.
    Render(Box<render::RenderArgs>),
    /// Print what a glTF scene contains.
    Info(info::InfoArgs),
    /// Benchmark ray-bundle throughput of every backend and strategy.
    Bench(bench::BenchArgs),
    /// Compare two EXR images (RMSE, PSNR, relative MSE, FLIP).
    Diff(diff::DiffArgs),
    /// Join the tiles of a farm render (crop EXRs) into one frame, checked and exact.
    Assemble(assemble::AssembleArgs),
}

/// Parses arguments, runs the subcommand, prints any error and returns the exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C / SIGTERM: drop any half-written output file, then exit like a shell would
    // report the signal (128 + SIGINT). If the handler cannot be installed the default
    // action still kills the process, and the previous output stays intact.
    let _ = ctrlc::set_handler(|| {
        satrender::film::remove_pending_files();
        eprintln!("satrender: interrupted; no output written");
        std::process::exit(130);
    });
    let result = match cli.command {
        Command::Render(a) => render::run(*a),
        Command::Info(a) => info::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Diff(a) => diff::run(a),
        Command::Assemble(a) => assemble::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("satrender: error: {}", error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes joined by `": "`, skipping a cause whose text the message
/// already contains (the library's errors print their OS error themselves, and
/// anyhow's `{:#}` would repeat it: "x.glb: No such file (os error 2): No such file
/// (os error 2)").
fn error_chain(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if out.contains(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::error_chain;
    use anyhow::Context;

    #[test]
    fn an_os_error_is_printed_once() {
        let os = std::io::Error::from(std::io::ErrorKind::NotFound);
        let film = satrender::film::FilmError::Io { path: "out/x.exr".into(), source: os };
        let e = Err::<(), _>(film).context("output").unwrap_err();
        let text = error_chain(&e);
        assert_eq!(
            text,
            format!("output: out/x.exr: {}", std::io::Error::from(std::io::ErrorKind::NotFound))
        );
        assert_eq!(text.matches("not found").count(), 1, "{text}");
    }
}
