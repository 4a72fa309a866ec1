//! The `driveby` binary: parse, validate, run, map errors to exit codes
//! (2 for bad input, 1 for I/O or backend failures).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = driveby::cli::Cli::parse();
    match driveby::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("driveby: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
