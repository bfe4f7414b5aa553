//! `satrender bench`.

use clap::Args;

/// Arguments of `satrender bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {}

/// Runs `satrender bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("'bench' is not built yet")
}
