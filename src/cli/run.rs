//! `driveby run` (being written).

use crate::error::{Error, Result};

/// Options of `driveby run`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `driveby run`.
pub fn run(_args: Args) -> Result<()> {
    Err(Error::Unsupported(
        "driveby run is not available in this build yet".into(),
    ))
}
