//! `driveby bench` (being written).

use crate::error::{Error, Result};

/// Options of `driveby bench`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `driveby bench`.
pub fn run(_args: Args) -> Result<()> {
    Err(Error::Unsupported(
        "driveby bench is not available in this build yet".into(),
    ))
}
