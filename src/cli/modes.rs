//! `driveby modes` (being written).

use crate::error::{Error, Result};

/// Options of `driveby modes`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `driveby modes`.
pub fn run(_args: Args) -> Result<()> {
    Err(Error::Unsupported(
        "driveby modes is not available in this build yet".into(),
    ))
}
