//! The worked example of `driveby compare` (docs/compare.md): writes the
//! records of [`driveby::compare::synth::worked_example`] — 10 baseline and
//! 5 current crossings of the paper's half-car over the 15 m span, 10 %
//! damage at L/2, speed 2 m/s ± 5 % within each crossing — as measured
//! (200/256 Hz, lead-in, clock offset, 40 dB noise, g) and clean records.
//!
//! `cargo run --example compare_records -- DIR [AMPLITUDE] [SEED]` (seed 15 by default).

fn main() -> driveby::Result<()> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "out/compare-example".into()));
    let amplitude = match args.next() {
        Some(a) => a
            .parse::<f64>()
            .map_err(|_| driveby::Error::invalid("AMPLITUDE", a, "must be a number, e.g. 0.05"))?,
        None => 0.05,
    };
    let seed = match args.next() {
        Some(a) => a
            .parse::<u64>()
            .map_err(|_| driveby::Error::invalid("SEED", a, "must be a whole number >= 0"))?,
        None => driveby::compare::synth::EXAMPLE_SEED,
    };
    let wheelbase = driveby::compare::synth::worked_example(&dir, amplitude, seed)?;
    eprintln!(
        "compare_records: 10 baseline + 5 current records in {} (measured/ and clean/); wheelbase {wheelbase} m",
        dir.display()
    );
    Ok(())
}
