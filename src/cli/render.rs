//! `satrender render`.

use clap::Args;

/// Arguments of `satrender render`.
#[derive(Args, Debug)]
pub struct RenderArgs {}

/// Runs `satrender render`.
pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    let _ = args;
    anyhow::bail!("'render' is not built yet")
}
