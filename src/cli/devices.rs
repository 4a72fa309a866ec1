//! `driveby devices` (being written).

use crate::error::{Error, Result};

/// Options of `driveby devices`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `driveby devices`.
pub fn run(_args: Args) -> Result<()> {
    Err(Error::Unsupported(
        "driveby devices is not available in this build yet".into(),
    ))
}
