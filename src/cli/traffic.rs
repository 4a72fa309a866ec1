//! `driveby simulate --traffic`: several vehicles in one event (issue 16),
//! its CSV, and the lift-off intervals of unilateral contact.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};
use crate::physics::beam::BeamSpec;
use crate::physics::bridge::BridgeModel;
use crate::physics::crossing::{Contact, CrossingSpec};
use crate::physics::traffic::{simulate_traffic, Flight, Motion, Traffic, TrafficSpec};
use crate::physics::vehicle::{Vehicle, VehicleKind, VehicleSpec};

/// Parses `KIND:START:SPEED[:ACCEL]`.
fn parse_traffic(s: &str) -> Result<(VehicleKind, Motion)> {
    let parts: Vec<&str> = s.split(':').collect();
    let bad = || {
        Error::invalid(
            "--traffic",
            s,
            "must be KIND:START:SPEED[:ACCEL] (m, m/s, m/s^2)",
        )
    };
    if !(3..=4).contains(&parts.len()) {
        return Err(bad());
    }
    let num = |t: &str| t.trim().parse::<f64>().map_err(|_| bad());
    Ok((
        VehicleKind::parse(parts[0].trim(), "--traffic")?,
        Motion {
            start: num(parts[1])?,
            speed: num(parts[2])?,
            accel: parts.get(3).map_or(Ok(0.0), |a| num(a))?,
        },
    ))
}

/// The event `driveby simulate --traffic ...` computes (warnings on
/// stderr), with its vehicles; also what the Python package's
/// `driveby.simulate(traffic=[...])` returns.
pub fn event(
    traffic: &[String],
    run_out: f64,
    spec: &BeamSpec,
    vspec: &VehicleSpec,
    cs: &CrossingSpec,
) -> Result<(Traffic, Vec<Vehicle>)> {
    let mut vehicles = Vec::new();
    let mut motions = Vec::new();
    for t in traffic {
        let (kind, m) = parse_traffic(t)?;
        vehicles.push(vehicle_of_kind(vspec, kind)?);
        motions.push(m);
    }
    let ts = TrafficSpec {
        motions,
        dt: cs.dt,
        fs: cs.fs,
        road: cs.road.clone(),
        contact: cs.contact,
        run_out,
    };
    let bridge = BridgeModel::try_new(spec)?;
    let out = simulate_traffic(&bridge, &vehicles, &ts)?;
    report_flights(out.flights.iter().map(|f| (f.vehicle + 1, f)), true);
    for a in out
        .axles
        .iter()
        .filter(|a| a.min_wheel_load < 0.0 && cs.contact == Contact::Linear)
    {
        eprintln!(
            "driveby: warning: vehicle {} axle {}: minimum wheel load {:.1} N: the linear contact model no longer holds",
            a.vehicle + 1,
            a.axle + 1,
            a.min_wheel_load
        );
    }
    Ok((out, vehicles))
}

/// `driveby simulate --traffic ...`: several vehicles in one event until
/// every rear axle is `run_out` m past the exit, the CSV to `out` (standard
/// output without it).
pub fn run(
    traffic: &[String],
    run_out: f64,
    out_path: Option<&Path>,
    spec: &BeamSpec,
    vspec: &VehicleSpec,
    cs: &CrossingSpec,
) -> Result<()> {
    let (out, vehicles) = event(traffic, run_out, spec, vspec, cs)?;
    match out_path {
        Some(path) => crate::io::write_atomic(path, |w| write_traffic_csv(w, &out))?,
        None => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            if let Err(e) = write_traffic_csv(&mut lock, &out) {
                if e.kind() != std::io::ErrorKind::BrokenPipe {
                    return Err(Error::io("<stdout>", e));
                }
            }
        }
    }
    eprintln!(
        "driveby: {} samples at {} Hz, step {:.3e} s, {} vehicle(s), {} axle(s)",
        out.t.len(),
        out.fs,
        out.dt,
        vehicles.len(),
        out.axles.len()
    );
    Ok(())
}

/// The vehicle options applied to one traffic vehicle of `kind`: only those that fit it.
fn vehicle_of_kind(vspec: &VehicleSpec, kind: VehicleKind) -> Result<Vehicle> {
    let mut v = VehicleSpec {
        kind: Some(kind),
        ..vspec.clone()
    };
    // Drop the overrides this kind refuses, one at a time, keeping the rest.
    for _ in 0..10 {
        match v.build("--") {
            Ok(b) => return Ok(b),
            Err(Error::Invalid { name, allowed, .. }) if allowed.starts_with("does not apply") => {
                match name.as_str() {
                    "--force" => v.force = None,
                    "--mass" => v.mass = None,
                    "--inertia" => v.inertia = None,
                    "--stiffness" => v.stiffness = None,
                    "--suspension-damping" => v.damping = None,
                    "--axle-distance" => v.axle_distance = None,
                    "--unsprung-mass" => v.unsprung_mass = None,
                    "--tyre-stiffness" => v.tyre_stiffness = None,
                    "--tyre-damping" => v.tyre_damping = None,
                    _ => return v.build("--"),
                }
            }
            Err(e) => return Err(e),
        }
    }
    v.build("--")
}

/// Prints each wheel's flight (unilateral contact) to standard error.
pub(super) fn report_flights<'f>(
    flights: impl Iterator<Item = (usize, &'f Flight)>,
    traffic: bool,
) {
    for (veh, f) in flights {
        let who = if traffic {
            format!("vehicle {veh} axle {}", f.axle + 1)
        } else {
            format!("axle {}", f.axle + 1)
        };
        match f.end {
            Some(e) => eprintln!("driveby: {who} off the road t = {:.4} .. {e:.4} s", f.start),
            None => eprintln!(
                "driveby: {who} off the road from t = {:.4} s to the end",
                f.start
            ),
        }
    }
}

/// Whether the wheel of `axle` of `vehicle` is on the road at time t (s), from the flights.
pub(super) fn on_road(flights: &[Flight], vehicle: usize, axle: usize, t: f64) -> bool {
    !flights.iter().any(|f| {
        f.vehicle == vehicle && f.axle == axle && t >= f.start && f.end.is_none_or(|e| t < e)
    })
}

/// An event's columns, in CSV order: `t,mid_disp,mid_acc`, then per vehicle
/// k `v{k}_x_front` and per axle i `v{k}_axle{i}_acc,v{k}_axle{i}_force,
/// v{k}_road{i}_m,v{k}_road{i}_rate_m_s,v{k}_axle{i}_on_road` (s, m, m/s²,
/// m, m/s², N, m, m/s, 1 while the wheel touches the road else 0). The one
/// list of them: the CSV and the Python package use it.
pub fn columns(c: &Traffic) -> Vec<(String, Vec<f64>)> {
    let mut cols = vec![
        ("t".to_string(), c.t.clone()),
        ("mid_disp".into(), c.mid_disp.clone()),
        ("mid_acc".into(), c.mid_acc.clone()),
    ];
    for (k, x) in c.x_front.iter().enumerate() {
        let v = k + 1;
        cols.push((format!("v{v}_x_front"), x.clone()));
        for a in c.axles.iter().filter(|a| a.vehicle == k) {
            let i = a.axle + 1;
            let on: Vec<f64> =
                c.t.iter()
                    .map(|&t| f64::from(u8::from(on_road(&c.flights, k, a.axle, t))))
                    .collect();
            cols.push((format!("v{v}_axle{i}_acc"), a.acc.clone()));
            cols.push((format!("v{v}_axle{i}_force"), a.contact_force.clone()));
            cols.push((format!("v{v}_road{i}_m"), a.road.clone()));
            cols.push((format!("v{v}_road{i}_rate_m_s"), a.road_rate.clone()));
            cols.push((format!("v{v}_axle{i}_on_road"), on));
        }
    }
    cols
}

/// Writes an event as CSV ([`columns`]): time and positions as `{}`, the
/// on-road flags as 0/1, everything else in e-notation.
pub fn write_traffic_csv(w: &mut dyn Write, c: &Traffic) -> std::io::Result<()> {
    let cols = columns(c);
    let names: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
    writeln!(w, "{}", names.join(","))?;
    for n in 0..c.t.len() {
        for (j, (name, v)) in cols.iter().enumerate() {
            if j > 0 {
                write!(w, ",")?;
            }
            if name == "t" || name.ends_with("_x_front") {
                write!(w, "{}", v[n])?;
            } else if name.ends_with("_on_road") {
                write!(w, "{}", v[n] as u8)?;
            } else {
                write!(w, "{:e}", v[n])?;
            }
        }
        writeln!(w)?;
    }
    Ok(())
}
