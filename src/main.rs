//! The `driveby` binary: parse, validate, run, map errors to exit codes
//! (2 for bad input, 1 for I/O or backend failures).

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // Mesa's Vulkan drivers probe for a Wayland display when a device is
    // opened and print "error: XDG_RUNTIME_DIR is invalid or not set" on a
    // headless machine. driveby never draws to a window: give the probe a
    // directory so it fails quietly. Done first, before any thread exists.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let cli =
        driveby::cli::Cli::parse_from(driveby::cli::join_negative_values(std::env::args_os()));
    match driveby::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("driveby: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
