//! `driveby devices`: the GPU adapters wgpu can see (name, backend, device
//! type), and the one `--backend gpu|auto` would use.

use crate::cwt::gpu::{list_adapters, AdapterSummary, GpuContext};
use crate::error::{Error, Result};

/// Options of `driveby devices`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON (`{"adapters": [...], "preferred": {...} | null}`) instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(serde::Serialize)]
struct Report {
    adapters: Vec<AdapterSummary>,
    preferred: Option<AdapterSummary>,
}

/// Runs `driveby devices`. Finding no adapter is not an error: the list is
/// empty and `auto` will use the CPU.
pub fn run(args: Args) -> Result<()> {
    let adapters = list_adapters();
    let preferred = GpuContext::try_new()?.map(|c| c.adapter.clone());
    if args.json {
        let report = Report {
            adapters,
            preferred,
        };
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::Backend(format!("cannot encode JSON: {e}")))?;
        println!("{text}");
        return Ok(());
    }
    if adapters.is_empty() {
        println!("no GPU adapter found: --backend auto uses the CPU, --backend gpu fails");
        return Ok(());
    }
    let w = adapters
        .iter()
        .map(|a| a.name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    println!("{:<w$}  {:<7}  {:<14}  driver", "name", "backend", "type");
    for a in &adapters {
        let kind = if a.software {
            format!("{} (software)", a.device_type)
        } else {
            a.device_type.clone()
        };
        println!(
            "{:<w$}  {:<7}  {:<14}  {}",
            a.name, a.backend, kind, a.driver
        );
    }
    match preferred {
        Some(p) => println!("\n--backend gpu/auto uses: {p}"),
        None => println!("\nno adapter could be opened: --backend auto uses the CPU"),
    }
    Ok(())
}
