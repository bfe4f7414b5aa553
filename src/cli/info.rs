//! `satrender info`.

use clap::Args;

/// Arguments of `satrender info`.
#[derive(Args, Debug)]
pub struct InfoArgs {}

/// Runs `satrender info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("'info' is not built yet")
}
