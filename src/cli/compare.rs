//! `driveby compare --baseline B1.csv … --current C1.csv … --out DIR`:
//! measured crossings in, ΔW maps, z-scores and indicators out
//! ([`crate::compare`]; docs/compare.md).

use std::path::PathBuf;

use super::cwt::KernelArgs;
use super::vehicle_args::VehicleArgs;
use crate::compare::align::Offset;
use crate::compare::record::{ChannelSpec, Layout, Motion, RecordFile, TimeBase, Units};
use crate::compare::{compare, output, CompareSpec};
use crate::error::{Error, Result};
use crate::physics::vehicle::VehicleKind;
use crate::study::transform::BackendChoice;

/// Highest `--sample-rate` (Hz).
pub const MAX_SAMPLE_RATE: f64 = 1e6;

/// Options of `driveby compare`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Healthy (baseline) records, CSV or .npy; FILE@ENTRY[:EXIT] gives the
    /// front axle's entry (and exit) time on the record's clock (s).
    #[arg(long, num_args = 1.., required = true, value_name = "FILE")]
    baseline: Vec<String>,
    /// Records to judge against the baseline (same form).
    #[arg(long, num_args = 1.., required = true, value_name = "FILE")]
    current: Vec<String>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Time column (s); or give --sample-rate for records without one.
    #[arg(long = "time-column", value_name = "NAME")]
    time_column: Option<String>,
    /// Sampling rate (Hz) of records without a time column (t = row / rate).
    #[arg(long = "sample-rate", value_name = "HZ")]
    sample_rate: Option<f64>,
    /// Acceleration channel NAME[:OFFSET] (repeatable): column name and its
    /// axle's distance behind the front axle (m, default 0).
    #[arg(long = "channel", required = true, value_name = "NAME[:OFFSET]")]
    channel: Vec<String>,
    /// Front-axle position column (m from the bridge's left support).
    #[arg(long = "position-column", value_name = "NAME")]
    position_column: Option<String>,
    /// Speed column (m/s), integrated from each record's ENTRY time.
    #[arg(long = "speed-column", value_name = "NAME")]
    speed_column: Option<String>,
    /// Units of the channels: m/s2 or g (a header may tag a column `NAME [g]`; mixed units are refused).
    #[arg(long, default_value = "m/s2")]
    units: String,
    /// Offset removed from each channel: mean (DC) or 1g (exactly 9.80665 m/s²).
    #[arg(long, default_value = "mean")]
    offset: String,
    /// Span L (m).
    #[arg(long)]
    span: f64,
    /// Front-to-rear axle distance (m): the window ends when the rear axle leaves.
    #[arg(long = "vehicle-length", default_value_t = 0.0)]
    vehicle_length: f64,
    /// Margin kept before the entry (m).
    #[arg(long, default_value_t = 1.0)]
    margin: f64,
    /// Margin kept after the rear axle leaves (m; default: --margin).
    #[arg(long = "margin-after")]
    margin_after: Option<f64>,
    /// Common sampling rate (Hz) every record is resampled to.
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// Log-spaced pseudo-frequencies FMIN:FMAX:COUNT (Hz), as the studies' default.
    #[arg(long, default_value = "0.5:10:64")]
    freqs: String,
    #[command(flatten)]
    kernel: KernelArgs,
    /// Band LO:HI (Hz) of the band indicators and the location (the studies
    /// use 0.75 × the lowest to 1.25 × the highest vehicle frequency); default: every row.
    #[arg(long = "band-hz", value_name = "LO:HI")]
    band_hz: Option<String>,
    /// Floor of the baseline spread, as a fraction of the RMS of the baseline mean map.
    #[arg(long = "spread-floor", default_value_t = 1e-3)]
    spread_floor: f64,
    /// Transform backend.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// The vehicle's model (sprung-mass, halfcar, lab-v1, lab-v2, lab-v3,
    /// quarter-car; parameters by the options below, as `driveby
    /// simulate`): adds the contact-point channels contact1, contact2 …
    /// reconstructed from the channels (one per axle, front first) and, for
    /// two axles, the two-wheel location.
    #[arg(long, value_name = "KIND")]
    vehicle: Option<String>,
    #[command(flatten)]
    vehicle_params: VehicleArgs,
    /// Band LO:HI (Hz) of the contact-point channels; default [f_hi/2, f_hi],
    /// f_hi = min(1.25 × the highest vehicle frequency, --bridge-hz / 2).
    #[arg(long = "contact-band-hz", value_name = "LO:HI")]
    contact_band_hz: Option<String>,
    /// The bridge's first natural frequency (Hz), where known: caps the contact band.
    #[arg(long = "bridge-hz", value_name = "HZ")]
    bridge_hz: Option<f64>,
}

fn pair(key: &str, s: &str, what: &str) -> Result<(f64, f64)> {
    let bad = || Error::invalid(key, s, format!("must be {what}"));
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let a: f64 = a.trim().parse().map_err(|_| bad())?;
    let b: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(a.is_finite() && b.is_finite() && b > a) {
        return Err(bad());
    }
    Ok((a, b))
}

/// The validated [`CompareSpec`] of the options.
pub fn spec(args: &Args) -> Result<CompareSpec> {
    let time = match (&args.time_column, args.sample_rate) {
        (Some(c), None) => TimeBase::Column(c.clone()),
        (None, Some(fs)) => {
            // Up to 1 MHz (accelerometers sample at most tens of kHz): a
            // larger rate makes the vehicle implausibly fast, not a record.
            if !(fs.is_finite() && fs > 0.0 && fs <= MAX_SAMPLE_RATE) {
                return Err(Error::invalid(
                    "--sample-rate",
                    crate::error::num(fs),
                    format!("must be > 0 and at most {MAX_SAMPLE_RATE:e} Hz"),
                ));
            }
            TimeBase::Rate(fs)
        }
        (Some(_), Some(fs)) => {
            return Err(Error::invalid(
                "--sample-rate",
                fs,
                "give --time-column or --sample-rate, not both",
            ))
        }
        (None, None) => {
            return Err(Error::invalid(
                "--time-column",
                "none",
                "give --time-column NAME or --sample-rate HZ",
            ))
        }
    };
    let motion = match (&args.position_column, &args.speed_column) {
        (Some(p), None) => Motion::Position(p.clone()),
        (None, Some(v)) => Motion::Speed(v.clone()),
        (None, None) => Motion::EntryExit,
        (Some(_), Some(v)) => {
            return Err(Error::invalid(
                "--speed-column",
                v,
                "give --position-column or --speed-column, not both",
            ))
        }
    };
    let channels = args
        .channel
        .iter()
        .map(|c| {
            let (name, off) = match c.rsplit_once(':') {
                Some((n, o)) => (
                    n.to_string(),
                    o.trim().parse::<f64>().map_err(|_| {
                        Error::invalid("--channel", c, "must be NAME or NAME:OFFSET (m)")
                    })?,
                ),
                None => (c.clone(), 0.0),
            };
            if name.is_empty() {
                return Err(Error::invalid("--channel", c, "the column name is empty"));
            }
            Ok(ChannelSpec {
                name,
                axle_offset_m: off,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let parts: Vec<&str> = args.freqs.split(':').collect();
    let bad = || {
        Error::invalid(
            "--freqs",
            &args.freqs,
            "must be FMIN:FMAX:COUNT, e.g. 0.5:10:64",
        )
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let fmin: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let fmax: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    let count: usize = parts[2].trim().parse().map_err(|_| bad())?;
    if !(fmin.is_finite() && fmin > 0.0 && fmax.is_finite() && fmax >= fmin)
        || count == 0
        || count > crate::cwt::MAX_SCALES
    {
        return Err(Error::invalid(
            "--freqs",
            &args.freqs,
            format!(
                "needs 0 < FMIN <= FMAX (Hz) and COUNT 1 to {}",
                crate::cwt::MAX_SCALES
            ),
        ));
    }
    let band_hz = args
        .band_hz
        .as_deref()
        .map(|s| pair("--band-hz", s, "LO:HI in Hz with LO < HI").map(|(a, b)| [a, b]))
        .transpose()?;
    let contact_band_hz = args
        .contact_band_hz
        .as_deref()
        .map(|s| pair("--contact-band-hz", s, "LO:HI in Hz with LO < HI").map(|(a, b)| [a, b]))
        .transpose()?;
    let vehicle = match &args.vehicle {
        Some(k) => Some(
            args.vehicle_params
                .spec(VehicleKind::parse(k, "--vehicle")?)
                .build("--")?,
        ),
        None if args.vehicle_params.any() => {
            return Err(Error::invalid(
                "--vehicle",
                "none",
                "the vehicle parameter options need --vehicle KIND",
            ))
        }
        None => None,
    };
    let files = |key: &str, v: &[String]| -> Result<Vec<RecordFile>> {
        v.iter().map(|s| RecordFile::parse(s, key)).collect()
    };
    let spec = CompareSpec {
        layout: Layout {
            time,
            motion,
            channels,
            units: Units::parse(&args.units, "--units")?,
        },
        baseline: files("--baseline", &args.baseline)?,
        current: files("--current", &args.current)?,
        span_m: args.span,
        vehicle_length_m: args.vehicle_length,
        margin_before_m: args.margin,
        margin_after_m: args.margin_after.unwrap_or(args.margin),
        rate_hz: args.rate,
        kernel: args.kernel.real_spec("compare")?,
        frequencies_hz: crate::cwt::log_frequencies(fmin, fmax, count)?,
        band_hz,
        offset: Offset::parse(&args.offset, "--offset")?,
        spread_floor: args.spread_floor,
        backend: args.backend,
        vehicle,
        contact_band_hz,
        bridge_hz: args.bridge_hz,
    };
    spec.check()?;
    Ok(spec)
}

/// Runs `driveby compare`.
pub fn run(args: Args) -> Result<()> {
    let spec = spec(&args)?;
    output::refuse_inputs(&spec, &args.out)?;
    let r = compare(&spec)?;
    output::write(&spec, &r, &args.out)?;
    if r.baseline.len() < 2 {
        eprintln!(
            "driveby: note: one baseline record: no spread, no z-score maps (they need >= 2)"
        );
    }
    for c in &r.comparisons {
        eprintln!(
            "driveby: {} {}: peak |ΔW| {:.4e}, location {:.3} m, max |z| {:.2}, z location {:.3} m",
            c.name,
            r.channels[c.channel].name,
            c.indicators.peak_abs_diff,
            c.indicators.location_m,
            c.max_abs_z,
            c.z_indicators.map_or(f64::NAN, |z| z.location_m)
        );
    }
    eprintln!(
        "driveby: {} baseline and {} current records → {}",
        r.baseline.len(),
        r.current.len(),
        args.out.display()
    );
    Ok(())
}
