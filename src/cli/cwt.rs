//! `driveby cwt` (being written).

use crate::error::{Error, Result};

/// Options of `driveby cwt`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `driveby cwt`.
pub fn run(_args: Args) -> Result<()> {
    Err(Error::Unsupported(
        "driveby cwt is not available in this build yet".into(),
    ))
}
