//! `driveby simulate` (being written).

use crate::error::{Error, Result};

/// Options of `driveby simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `driveby simulate`.
pub fn run(_args: Args) -> Result<()> {
    Err(Error::Unsupported(
        "driveby simulate is not available in this build yet".into(),
    ))
}
