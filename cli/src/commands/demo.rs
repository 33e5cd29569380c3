//! `irispath demo` (wired once the demoetic world lands).

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<u8> {
    anyhow::bail!("demo is not wired yet")
}
