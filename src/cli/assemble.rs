//! `satrender assemble`: join the crop EXRs of a tiled (farm) render into one frame.

use anyhow::{Context, Result};
use clap::Args;
use satrender::film::assemble::assemble;
use satrender::film::check_output_path;
use std::path::PathBuf;

/// Arguments of `satrender assemble`.
#[derive(Args, Debug)]
pub struct AssembleArgs {
    /// The assembled frame (OpenEXR; written atomically, only if every check passes).
    #[arg(short, long, value_name = "FRAME.exr")]
    pub output: PathBuf,
    /// The tiles: crop EXRs of one frame (same display window, channels and metadata),
    /// e.g. from `satrender render --tile I --tiles NX,NY`.
    #[arg(value_name = "TILE.exr", required = true)]
    pub tiles: Vec<PathBuf>,
    /// Accept pixels no tile covers; they are 0 in every channel (alpha 0: transparent).
    #[arg(long)]
    pub allow_gaps: bool,
    /// No output except errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `satrender assemble`.
pub fn run(args: AssembleArgs) -> Result<()> {
    check_output_path(&args.output).context("output")?;
    if let Some(t) = args.tiles.iter().find(|t| same_file(t, &args.output)) {
        anyhow::bail!("{}: the output would overwrite one of the tiles", t.display());
    }
    let report = assemble(&args.tiles, &args.output, args.allow_gaps)?;
    if !args.quiet {
        let gaps = if report.gap_pixels > 0 {
            format!(", {} uncovered pixels left transparent", report.gap_pixels)
        } else {
            String::new()
        };
        eprintln!(
            "assembled {} tiles into {}x{} ({} channels{gaps}) -> {}",
            report.tiles,
            report.width,
            report.height,
            report.channels.len(),
            args.output.display()
        );
    }
    Ok(())
}

/// Whether two paths name the same existing file.
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
