//! `driveby modes`: natural frequencies of a bridge model.

use super::bridge_args::BridgeArgs;
use crate::error::{Error, Result};
use crate::physics::beam;

/// Options of `driveby modes`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    #[command(flatten)]
    bridge: BridgeArgs,
    /// How many frequencies to print.
    #[arg(long, default_value_t = 6)]
    count: usize,
    /// Print a JSON object (`frequencies_hz`: ascending array, Hz).
    #[arg(long)]
    json: bool,
}

/// Runs `driveby modes`.
pub fn run(args: Args) -> Result<()> {
    let v = report(&args)?;
    if args.json {
        println!("{v}");
    } else {
        let f = v["frequencies_hz"].as_array().into_iter().flatten();
        let a = v["analytic_uniform_hz"].as_array().into_iter().flatten();
        println!("mode  frequency_hz  analytic_uniform_hz");
        for (i, (fe, fa)) in f.zip(a).enumerate() {
            let fe = fe.as_f64().unwrap_or(f64::NAN);
            match fa.as_f64() {
                Some(fa) => println!("{:>4}  {:>12.6}  {:>19.6}", i + 1, fe, fa),
                None => println!("{:>4}  {:>12.6}  {:>19}", i + 1, fe, "-"),
            }
        }
    }
    Ok(())
}

/// What `driveby modes --json` prints for `args` (validated first): the
/// bridge, `frequencies_hz` (ascending, Hz) and `analytic_uniform_hz`. Also
/// what the Python package's `driveby.modes` returns.
pub fn report(args: &Args) -> Result<serde_json::Value> {
    let spec = args.bridge.to_spec()?;
    if args.count == 0 {
        return Err(Error::invalid("--count", 0, "must be >= 1"));
    }
    let f = beam::natural_frequencies(&spec)?;
    let f = &f[..args.count.min(f.len())];
    // The analytic f_n are those of the simply supported span only (null otherwise).
    let analytic: Vec<Option<f64>> = (1..=f.len())
        .map(|n| {
            spec.is_simply_supported()
                .then(|| spec.analytic_frequency(n))
        })
        .collect();
    Ok(serde_json::json!({
            "bridge": args.bridge.bridge,
            "span_m": spec.span,
            "ej_nm2": spec.ej,
            "mu_kg_per_m": spec.mu,
            "elements": spec.elements,
            "damage": spec.damage.map(|d| serde_json::json!({"position_m": d.position, "severity": d.severity,
                "element": spec.element_at(d.position)})),
            "frequencies_hz": f,
            "analytic_uniform_hz": analytic,
            "supports": spec.supports_in_effect(true).iter().map(|s| s.text()).collect::<Vec<_>>(),
            "damage_items": spec.damages.len(),
    }))
}
