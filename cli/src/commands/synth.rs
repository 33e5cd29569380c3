//! `irispath synth` (wired once the synthetic world lands).

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<u8> {
    anyhow::bail!("synth is not wired yet")
}
