//! `driveby simulate`: one crossing, its responses written as CSV.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use super::bridge_args::BridgeArgs;
use super::traffic::{on_road, report_flights};
use super::vehicle_args::VehicleArgs;
use crate::error::{Error, Result};
use crate::physics::beam::BeamSpec;
use crate::physics::bridge::BridgeModel;
use crate::physics::crossing::{self, Contact, Crossing, CrossingSpec};
use crate::physics::road::{RoadClass, RoadFile, RoadShape, RoadSpec};
use crate::physics::vehicle::{VehicleKind, VehicleSpec};

/// Options of `driveby simulate`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    #[command(flatten)]
    bridge: BridgeArgs,
    /// Vehicle: moving-force, sprung-mass, halfcar, lab-v1, lab-v2, lab-v3, quarter-car.
    #[arg(long, default_value = "halfcar")]
    vehicle: String,
    #[command(flatten)]
    vehicle_params: VehicleArgs,
    /// Vehicle speed (m/s).
    #[arg(long, default_value_t = 2.0)]
    speed: f64,
    /// Road: smooth, ISO 8608 class A..H, or a shape for verification:
    /// step:X:H, ramp:X1:X2:H, sine:WAVELENGTH:AMPLITUDE (m, x from the bridge entry).
    #[arg(long, default_value = "smooth")]
    road: String,
    /// Seed of the road profile.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Road profile from a CSV file with columns x_m, r_m (x from the bridge
    /// entry, m; r upwards, m) instead of a class; it must cover the whole travel.
    #[arg(long = "road-file", value_name = "PROFILE.csv")]
    road_file: Option<PathBuf>,
    /// Approach before the bridge (m); default 0 on smooth roads, max(10 m, 6 s × speed) on rough ones.
    #[arg(long)]
    approach: Option<f64>,
    /// Largest integration step (s); the step used divides 1/fs. Default
    /// 1e-3 s, or 1/fs above 1 kHz.
    #[arg(long)]
    dt: Option<f64>,
    /// Output sampling rate (Hz).
    #[arg(long, default_value_t = crossing::DEFAULT_FS)]
    fs: f64,
    /// Wheel contact: linear (the paper's; the spring also pulls) or
    /// unilateral (wheels leave the road and land again; vehicles with axle
    /// masses: quarter-car, sprung-mass, halfcar/lab with --unsprung-mass and --tyre-stiffness).
    #[arg(long, default_value = "linear")]
    contact: String,
    /// Traffic (repeatable): a vehicle KIND:START:SPEED[:ACCEL] — model,
    /// front-axle start (m, <= 0, from the bridge entry), speed (m/s) and
    /// constant acceleration (m/s², default 0) — all in one event from t = 0
    /// until the last vehicle leaves. The vehicle options (--mass, ...) apply
    /// to every vehicle they fit; --vehicle, --speed and --approach do not apply.
    #[arg(long = "traffic", value_name = "KIND:START:SPEED[:ACCEL]")]
    traffic: Vec<String>,
    /// With --traffic: how far (m) every vehicle's rear axle drives on past
    /// the bridge's exit before the record ends (default 0: it ends when
    /// the last one leaves); the bridge then vibrates freely, as a record
    /// that runs past the bridge would show.
    #[arg(long = "run-out", value_name = "M")]
    run_out: Option<f64>,
    /// Output CSV file (default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Parses `smooth` or an ISO class.
pub fn parse_road(s: &str, field: &str) -> Result<Option<RoadClass>> {
    if s.eq_ignore_ascii_case("smooth") {
        Ok(None)
    } else {
        RoadClass::parse(s, field).map(Some)
    }
}

/// Runs `driveby simulate`.
pub fn run(args: Args) -> Result<()> {
    run_inner(&args).map_err(|e| default_dt_named(&args, e))
}

/// An error about `--dt` when the user gave no `--dt`: the step is the
/// default min(1e-3 s, 1/fs), so the option to change is `--fs` (or an
/// explicit `--dt`); name that, not an option the user never typed.
fn default_dt_named(args: &Args, e: Error) -> Error {
    match e {
        Error::Invalid {
            name,
            value,
            allowed,
        } if name == "--dt" && args.dt.is_none() => Error::Invalid {
            name: "--fs".into(),
            value: args.fs.to_string(),
            allowed: format!(
                "with the default step --dt = min(1e-3 s, 1/fs) = {value} s: {allowed}"
            ),
        },
        other => other,
    }
}

/// The bridge, vehicle and crossing of `--traffic` (where `--approach`
/// does not apply: each vehicle's start is given).
fn traffic_inputs(args: &Args) -> Result<(BeamSpec, VehicleSpec, CrossingSpec)> {
    let (spec, vspec, cs) = inputs(args)?;
    if let Some(a) = args.approach {
        return Err(Error::invalid(
            "--approach",
            a,
            "does not apply with --traffic (give each vehicle's start)",
        ));
    }
    Ok((spec, vspec, cs))
}

/// `driveby simulate` itself; [`run`] names the options in its errors.
fn run_inner(args: &Args) -> Result<()> {
    if !args.traffic.is_empty() {
        let (spec, vspec, cs) = traffic_inputs(args)?;
        let run_out = args.run_out.unwrap_or(0.0);
        return super::traffic::run(
            &args.traffic,
            run_out,
            args.out.as_deref(),
            &spec,
            &vspec,
            &cs,
        );
    }
    let contact = Contact::parse(&args.contact, "--contact")?;
    let (out, f1) = simulate(args)?;
    match &args.out {
        Some(path) => crate::io::write_atomic(path, |w| write_csv(w, &out, contact))?,
        None => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            if let Err(e) = write_csv(&mut lock, &out, contact) {
                if e.kind() != std::io::ErrorKind::BrokenPipe {
                    return Err(Error::io("<stdout>", e));
                }
            }
        }
    }
    eprintln!(
        "driveby: {} samples at {} Hz, step {:.3e} s, {} axle(s), f1 = {:.3} Hz",
        out.t.len(),
        out.fs,
        out.dt,
        out.axle_acc.len(),
        f1
    );
    Ok(())
}

/// The columns `driveby simulate` writes for `args`, owned: one crossing's
/// ([`columns`]), or with `--traffic` the event's
/// ([`super::traffic::columns`]). What the Python package's
/// `driveby.simulate` returns.
pub fn simulate_columns(args: &Args) -> Result<Vec<(String, Vec<f64>)>> {
    if !args.traffic.is_empty() {
        let (spec, vspec, cs) = traffic_inputs(args)?;
        let (event, _) = super::traffic::event(
            &args.traffic,
            args.run_out.unwrap_or(0.0),
            &spec,
            &vspec,
            &cs,
        )?;
        return Ok(super::traffic::columns(&event));
    }
    let (c, _) = simulate(args)?;
    Ok(columns(&c)
        .into_iter()
        .map(|(n, v)| (n, v.to_vec()))
        .collect())
}

/// The crossing `driveby simulate` computes for `args` (validated first,
/// lift-off warnings on stderr) and the bridge's first natural frequency
/// (Hz). Also what the Python package's `driveby.simulate` returns.
pub fn simulate(args: &Args) -> Result<(Crossing, f64)> {
    let (spec, vspec, cs) = inputs(args)?;
    if !args.traffic.is_empty() {
        return Err(Error::invalid(
            "--traffic",
            args.traffic.join(" "),
            "several vehicles are written by `driveby simulate` only (one crossing here)",
        ));
    }
    if let Some(r) = args.run_out {
        return Err(Error::invalid(
            "--run-out",
            r,
            "applies with --traffic only (a single crossing ends when its rear axle leaves)",
        ));
    }
    let vehicle = vspec.build("--")?;
    let bridge = BridgeModel::try_new(&spec)?;
    let out = crossing::simulate(&bridge, &vehicle, &cs)?;
    report_flights(out.flights.iter().map(|f| (0, f)), false);
    for l in out.liftoff.iter().filter(|_| cs.contact == Contact::Linear) {
        eprintln!(
            "driveby: warning: wheel lift-off on axle {} at t = {:.4} s (minimum wheel load {:.1} N): \
             the linear contact model no longer holds",
            l.axle + 1,
            l.time,
            l.min_load
        );
    }
    Ok((out, bridge.frequencies_hz()[0]))
}

/// The bridge, vehicle and crossing `args` describe, validated.
fn inputs(args: &Args) -> Result<(BeamSpec, VehicleSpec, CrossingSpec)> {
    let spec = args.bridge.to_spec()?;
    let vspec = args
        .vehicle_params
        .spec(VehicleKind::parse(&args.vehicle, "--vehicle")?);
    let cs = CrossingSpec {
        speed: args.speed,
        dt: args.dt.unwrap_or_else(|| crossing::default_dt(args.fs)),
        fs: args.fs,
        approach: args.approach,
        road: RoadSpec {
            shape: RoadShape::parse(&args.road, "--road")?,
            class: match RoadShape::parse(&args.road, "--road")? {
                Some(_) => None,
                None => parse_road(&args.road, "--road")?,
            },
            seed: args.seed,
            file: args
                .road_file
                .as_deref()
                .map(RoadFile::load)
                .transpose()?
                .map(Arc::new),
            ..Default::default()
        },
        contact: Contact::parse(&args.contact, "--contact")?,
    };
    cs.validate("--")?;
    if let Some(out) = &args.out {
        // The road file and every EJ table of --damage are inputs.
        let tables: Vec<std::path::PathBuf> = spec
            .damages
            .iter()
            .filter_map(|d| match d {
                crate::physics::damage::DamageItem::Profile(p) => Some(p.name.clone().into()),
                _ => None,
            })
            .collect();
        let mut inputs: Vec<(&str, &std::path::Path)> =
            tables.iter().map(|t| ("--damage", t.as_path())).collect();
        if let Some(road) = &args.road_file {
            inputs.push(("--road-file", road));
        }
        crate::io::check_outputs_spare_inputs(&inputs, &[out])?;
    }
    Ok((spec, vspec, cs))
}
/// The columns of a crossing, in CSV order: `t,x_front,mid_disp,mid_acc,
/// axle1_acc[,axle2_acc],axle1_force[,axle2_force],road1_m,road1_rate_m_s
/// [,road2_m,road2_rate_m_s]` (s, m, m, m/s², m/s², N, m, m/s); the road
/// columns are what the solver consumed under each axle. The one list of
/// them: the CSV and the Python package's `driveby.simulate` use it.
pub fn columns(c: &Crossing) -> Vec<(String, &[f64])> {
    let mut cols: Vec<(String, &[f64])> = vec![
        ("t".into(), &c.t),
        ("x_front".into(), &c.x_front),
        ("mid_disp".into(), &c.mid_disp),
        ("mid_acc".into(), &c.mid_acc),
    ];
    for (i, a) in c.axle_acc.iter().enumerate() {
        cols.push((format!("axle{}_acc", i + 1), a));
    }
    for (i, f) in c.contact_force.iter().enumerate() {
        cols.push((format!("axle{}_force", i + 1), f));
    }
    for (i, (r, rd)) in c.road.iter().zip(&c.road_rate).enumerate() {
        cols.push((format!("road{}_m", i + 1), r));
        cols.push((format!("road{}_rate_m_s", i + 1), rd));
    }
    cols
}

/// Writes a crossing as CSV, the [`columns`] in order; time and position
/// in plain notation, the responses in exponent notation (both the
/// shortest text that reads back to the same f64). With unilateral
/// contact, `axle1_on_road[,axle2_on_road]` (1 or 0) follow.
pub fn write_csv(w: &mut dyn Write, c: &Crossing, contact: Contact) -> std::io::Result<()> {
    let cols = columns(c);
    let na = c.axle_acc.len();
    let mut header: Vec<String> = cols.iter().map(|(name, _)| name.clone()).collect();
    let unilateral = contact == Contact::Unilateral;
    if unilateral {
        header.extend((1..=na).map(|i| format!("axle{i}_on_road")));
    }
    writeln!(w, "{}", header.join(","))?;
    for k in 0..c.t.len() {
        for (j, (_, v)) in cols.iter().enumerate() {
            let sep = if j == 0 { "" } else { "," };
            if j < 2 {
                write!(w, "{sep}{}", v[k])?;
            } else {
                write!(w, "{sep}{:e}", v[k])?;
            }
        }
        if unilateral {
            for i in 0..na {
                write!(w, ",{}", on_road(&c.flights, 0, i, c.t[k]) as u8)?;
            }
        }
        writeln!(w)?;
    }
    Ok(())
}
