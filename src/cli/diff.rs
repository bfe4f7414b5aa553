//! `satrender diff`.

use clap::Args;

/// Arguments of `satrender diff`.
#[derive(Args, Debug)]
pub struct DiffArgs {}

/// Runs `satrender diff`.
pub fn run(args: DiffArgs) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("'diff' is not built yet")
}
