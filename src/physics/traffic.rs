//! Traffic (issue 16): several vehicles in one event, each with its own
//! start position, speed and constant acceleration, integrated together
//! by the [`FleetSolver`]; and the general driver that also runs a single
//! vehicle with unilateral contact.
//!
//! Vehicle k's front axle is at `x_k(t) = x0_k + v0_k t + a_k t²/2` (m,
//! x = 0 at the bridge entry), its axles `offset` behind it; the record
//! starts at t = 0 with every vehicle at its start (at or before the
//! bridge, which starts at rest) and ends when the last rear axle leaves
//! the bridge, or `run_out` metres after that (the vehicles drive on along
//! the road and the bridge vibrates freely). The road rate under an axle is
//! `ṙ = ẋ_k(t) r'(x)`.

use super::bridge::BridgeModel;
use super::contact::Contact;
use super::fleet::FleetSolver;
use super::grid::substeps;
use super::limits::{check_sampling, check_work, MAX_STEPS, MIN_SAMPLES, SPEED_RANGE};
use super::road::{RoadProfile, RoadSpec};
use super::vehicle::{static_state_on_road, Vehicle, MAX_DOF};
use super::wilson::{AxleInput, THETA};
use crate::error::{in_range, Error, Result};

pub use super::contact::{check_contact, has_axle_masses};
pub use super::grid::{Grid, Motion};

/// Most vehicles in one event.
pub const MAX_VEHICLES: usize = 16;
/// Most axles in one event, all vehicles together.
pub const MAX_TOTAL_AXLES: usize = 32;
/// Acceleration range (m/s²), ±2 g: a bound on the vehicle models, not on
/// the integrator or on tyre grip. The models are vertical (bounce, pitch,
/// axle hop) and leave out the longitudinal dynamics: the inertia m·a at
/// the centre of mass, which moves m·a·h/wheelbase of load between the
/// axles, is not modelled, and the cap (a modelling choice, not a limit
/// of the code) keeps that neglect bounded; 2 g takes in VBI-2D's 10 m/s²
/// accelerating-vehicle case with margin. Within it the record bounds each acceleration ([`TrafficSpec::grid`]): the
/// vehicle's speed must stay within [`SPEED_RANGE`] from t = 0 to the end
/// of the record, so that it neither stops, reverses nor passes 100 m/s
/// while the record runs. The integrator takes any such motion: it
/// evaluates x(t) and ẋ(t) exactly at every step and collocation time.
pub const ACCEL_RANGE: (f64, f64) = (-19.62, 19.62);
/// Farthest start before the bridge (m).
pub const MAX_START_DISTANCE: f64 = 10_000.0;
/// Longest run-out past the exit (m).
pub const MAX_RUN_OUT: f64 = 10_000.0;

/// An event with several vehicles.
#[derive(Debug, Clone, PartialEq)]
pub struct TrafficSpec {
    /// One motion per vehicle, in the order of the vehicles.
    pub motions: Vec<Motion>,
    /// Largest integration step (s); the step used divides 1/fs.
    pub dt: f64,
    /// Output rate (Hz).
    pub fs: f64,
    /// The road (shared by all vehicles).
    pub road: RoadSpec,
    /// Wheel contact law.
    pub contact: Contact,
    /// How far (m) every rear axle drives past the bridge's exit before the
    /// record ends (0: it ends when the last one leaves), 0 … [`MAX_RUN_OUT`].
    pub run_out: f64,
}

/// A wheel's time off the road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flight {
    /// Vehicle index (0-based).
    pub vehicle: usize,
    /// Axle of that vehicle (0 = front).
    pub axle: usize,
    /// Time the wheel left the road (s).
    pub start: f64,
    /// Time it landed again (s); `None` if still in flight at the end.
    pub end: Option<f64>,
}

/// One axle's record.
#[derive(Debug, Clone, PartialEq)]
pub struct AxleTrace {
    /// Vehicle index.
    pub vehicle: usize,
    /// Axle of that vehicle (0 = front).
    pub axle: usize,
    /// Acceleration of the DOF the contact spring holds, e_i·v̈ (m/s²).
    pub acc: Vec<f64>,
    /// The same before t = 0 on a grid with an approach (`Grid::n_pre`
    /// samples), at t = −(n_pre − 1)/fs … −1/fs, as a crossing's
    /// `approach_axle_acc`; empty without one.
    pub approach_acc: Vec<f64>,
    /// Interaction force on the bridge (or ground), F_i − P_i (N, upwards).
    pub contact_force: Vec<f64>,
    /// Road elevation under the axle (m).
    pub road: Vec<f64>,
    /// Road rate ṙ under the axle (m/s).
    pub road_rate: Vec<f64>,
    /// Smallest wheel load P_i − F_i over the whole run (N).
    pub min_wheel_load: f64,
}

/// The record of an event, sampled at `fs`.
#[derive(Debug, Clone, PartialEq)]
pub struct Traffic {
    /// Output rate (Hz).
    pub fs: f64,
    /// Integration step used (s).
    pub dt: f64,
    /// Time (s).
    pub t: Vec<f64>,
    /// Per vehicle: front-axle position (m).
    pub x_front: Vec<Vec<f64>>,
    /// Bridge deflection at the middle of its length (m).
    pub mid_disp: Vec<f64>,
    /// Bridge acceleration there (m/s²).
    pub mid_acc: Vec<f64>,
    /// Every axle of every vehicle, vehicle by vehicle, front first.
    pub axles: Vec<AxleTrace>,
    /// Per vehicle, per DOF: acceleration (m/s² or rad/s²).
    pub dof_acc: Vec<Vec<Vec<f64>>>,
    /// Wheels that left the road (unilateral contact), in time order.
    pub flights: Vec<Flight>,
}

impl TrafficSpec {
    /// Checks the event against `vehicles` on a bridge `length` m long and
    /// returns its time grid. Each acceleration must lie in [`ACCEL_RANGE`]
    /// and keep the vehicle's speed within [`SPEED_RANGE`] until its rear
    /// axle has left (and driven the run-out), and on to the end of the
    /// record, when the last vehicle has; an error names the acceleration
    /// range that would do, from the vehicle's start and speed.
    pub fn grid(&self, vehicles: &[Vehicle], length: f64) -> Result<Grid> {
        check_sampling(self.dt, self.fs, "--")?;
        self.road.validate("--")?;
        if self.motions.is_empty() || self.motions.len() > MAX_VEHICLES {
            return Err(Error::invalid(
                "--traffic",
                self.motions.len(),
                format!("must list 1 to {MAX_VEHICLES} vehicles"),
            ));
        }
        if vehicles.len() != self.motions.len() {
            return Err(Error::invalid(
                "--traffic",
                vehicles.len(),
                format!("vehicles given for {} motions", self.motions.len()),
            ));
        }
        let axles: usize = vehicles.iter().map(|v| v.axles.len()).sum();
        if axles > MAX_TOTAL_AXLES {
            return Err(Error::invalid(
                "--traffic",
                axles,
                format!("axles in all; at most {MAX_TOTAL_AXLES}"),
            ));
        }
        in_range(
            "--run-out",
            self.run_out,
            0.0,
            MAX_RUN_OUT,
            "m past the bridge's exit",
        )?;
        let mut t_end: f64 = 0.0;
        for (k, (m, v)) in self.motions.iter().zip(vehicles).enumerate() {
            let f = |what: &str| format!("--traffic vehicle {} {what}", k + 1);
            in_range(
                &f("start"),
                m.start,
                -MAX_START_DISTANCE,
                0.0,
                "m (at or before the bridge entry)",
            )?;
            in_range(&f("speed"), m.speed, SPEED_RANGE.0, SPEED_RANGE.1, "m/s")?;
            in_range(
                &f("acceleration"),
                m.accel,
                ACCEL_RANGE.0,
                ACCEL_RANGE.1,
                "m/s^2 (2 g: the vehicle models leave out the longitudinal load transfer)",
            )?;
            check_contact(v, self.contact, "--contact")?;
            let leave = length + v.wheelbase() + self.run_out;
            let (lo, hi) = accel_range_to(m, leave);
            let range = format!("from this start and speed it must be in [{lo:.4}, {hi:.4}] m/s^2");
            let t = m.time_at(leave).ok_or_else(|| {
                let past = if self.run_out > 0.0 {
                    format!(" and drives the --run-out {} m past it", self.run_out)
                } else {
                    String::new()
                };
                Error::invalid(
                    f("acceleration"),
                    m.accel,
                    format!(
                        "stops the vehicle at x = {:.3} m, before its rear axle leaves the bridge{past}; {range}",
                        m.start - m.speed * m.speed / (2.0 * m.accel)
                    ),
                )
            })?;
            let v_out = m.v(t);
            if !(SPEED_RANGE.0..=SPEED_RANGE.1).contains(&v_out) {
                return Err(Error::invalid(
                    f("acceleration"),
                    m.accel,
                    format!(
                        "reaches {v_out:.3} m/s before leaving; the speed must stay in [{}, {}] m/s, so {range}",
                        SPEED_RANGE.0, SPEED_RANGE.1
                    ),
                ));
            }
            t_end = t_end.max(t);
        }
        // The record runs on until the last vehicle has left: every speed
        // must stay in range to its end (v is linear in t, so at t_end).
        for (k, (m, v)) in self.motions.iter().zip(vehicles).enumerate() {
            let v_end = m.v(t_end);
            if !(SPEED_RANGE.0..=SPEED_RANGE.1).contains(&v_end) {
                let (lo, hi) = accel_range_to(m, length + v.wheelbase() + self.run_out);
                let (lo, hi) = (
                    lo.max((SPEED_RANGE.0 - m.speed) / t_end),
                    hi.min((SPEED_RANGE.1 - m.speed) / t_end),
                );
                return Err(Error::invalid(
                    format!("--traffic vehicle {} acceleration", k + 1),
                    m.accel,
                    format!(
                        "gives {v_end:.3} m/s at the end of the record (t = {t_end:.3} s, when the last vehicle has left); \
                         the speed must stay in [{}, {}] m/s over the whole record, so from this start and speed \
                         it must be in [{lo:.4}, {hi:.4}] m/s^2",
                        SPEED_RANGE.0, SPEED_RANGE.1
                    ),
                ));
            }
        }
        let (m, dt) = substeps(self.dt, self.fs);
        let grid = Grid {
            dt,
            fs: self.fs,
            m,
            n_pre: 0,
            n_out: (t_end * self.fs + 1e-9).floor() as usize + 1,
        };
        if grid.n_out < MIN_SAMPLES {
            return Err(Error::invalid(
                "--fs",
                self.fs,
                format!("gives {} samples over the {t_end:.3} s event; at least {MIN_SAMPLES} are needed", grid.n_out),
            ));
        }
        if grid.total() > MAX_STEPS {
            return Err(Error::invalid(
                "--dt",
                self.dt,
                format!(
                    "the {t_end:.1} s event would take {} steps; at most {MAX_STEPS}",
                    grid.total()
                ),
            ));
        }
        Ok(grid)
    }
}

/// The accelerations (m/s²) within [`ACCEL_RANGE`] that keep a vehicle
/// starting at `m.start` (m) with `m.speed` (m/s) within [`SPEED_RANGE`]
/// until its front axle reaches `x` (m, past the start): v² = v0² + 2a(x − x0).
fn accel_range_to(m: &Motion, x: f64) -> (f64, f64) {
    let (d, v0) = (x - m.start, m.speed);
    let (vmin, vmax) = SPEED_RANGE;
    (
        ((vmin * vmin - v0 * v0) / (2.0 * d)).max(ACCEL_RANGE.0),
        ((vmax * vmax - v0 * v0) / (2.0 * d)).min(ACCEL_RANGE.1),
    )
}

/// Simulates an event: `vehicles[k]` moves by `spec.motions[k]`.
pub fn simulate_traffic(
    bridge: &BridgeModel,
    vehicles: &[Vehicle],
    spec: &TrafficSpec,
) -> Result<Traffic> {
    let grid = spec.grid(vehicles, bridge.span())?;
    check_work(grid.total(), bridge.n_modes(), "--dt", spec.dt)?;
    let road = RoadProfile::shared(&spec.road);
    let t_last = grid.time(grid.total());
    let lo = spec
        .motions
        .iter()
        .zip(vehicles)
        .map(|(m, v)| m.x(0.0) - v.wheelbase())
        .fold(f64::INFINITY, f64::min);
    let hi = spec
        .motions
        .iter()
        .map(|m| m.x(t_last))
        .fold(f64::NEG_INFINITY, f64::max);
    road.require(lo, hi)?;
    let refs: Vec<&Vehicle> = vehicles.iter().collect();
    Ok(run(
        bridge,
        &refs,
        &spec.motions,
        &road,
        &grid,
        spec.contact,
    ))
}

/// Fills `out` with every axle's input at time t.
fn axles_at(
    vehicles: &[&Vehicle],
    motions: &[Motion],
    road: &RoadProfile,
    t: f64,
    out: &mut [AxleInput],
) {
    let mut i = 0;
    for (v, m) in vehicles.iter().zip(motions) {
        let (xf, c) = (m.x(t), m.v(t));
        for a in &v.axles {
            let x = xf - a.offset;
            let (r, slope) = road.eval(x);
            out[i] = AxleInput {
                x,
                r,
                rdot: c * slope,
            };
            i += 1;
        }
    }
}

/// Integrates and records an event on a checked grid (shared by traffic
/// and the single-vehicle crossing with unilateral contact).
pub fn run(
    bridge: &BridgeModel,
    vehicles: &[&Vehicle],
    motions: &[Motion],
    road: &RoadProfile,
    grid: &Grid,
    contact: Contact,
) -> Traffic {
    let na: usize = vehicles.iter().map(|v| v.axles.len()).sum();
    let mut owner = Vec::with_capacity(na);
    for (k, v) in vehicles.iter().enumerate() {
        for i in 0..v.axles.len() {
            owner.push((k, i));
        }
    }
    let mut start = vec![AxleInput::default(); na];
    axles_at(vehicles, motions, road, grid.time(0), &mut start);
    let mut v0: Vec<[f64; MAX_DOF]> = Vec::new();
    let mut i = 0;
    for v in vehicles {
        let r: Vec<f64> = start[i..i + v.axles.len()].iter().map(|a| a.r).collect();
        v0.push(static_state_on_road(v, &r));
        i += v.axles.len();
    }
    let mut solver = FleetSolver::new(
        bridge,
        vehicles,
        grid.dt,
        &v0,
        &start,
        contact == Contact::Unilateral,
    );
    let n = grid.n_out;
    let mut out = Traffic {
        fs: grid.fs,
        dt: grid.dt,
        t: Vec::with_capacity(n),
        x_front: vec![Vec::with_capacity(n); vehicles.len()],
        mid_disp: Vec::with_capacity(n),
        mid_acc: Vec::with_capacity(n),
        axles: owner
            .iter()
            .map(|&(vehicle, axle)| AxleTrace {
                vehicle,
                axle,
                acc: Vec::with_capacity(n),
                approach_acc: Vec::with_capacity(grid.n_pre.saturating_sub(1)),
                contact_force: Vec::with_capacity(n),
                road: Vec::with_capacity(n),
                road_rate: Vec::with_capacity(n),
                min_wheel_load: f64::INFINITY,
            })
            .collect(),
        dof_acc: vehicles
            .iter()
            .map(|v| vec![Vec::with_capacity(n); v.n_dof])
            .collect(),
        flights: Vec::new(),
    };
    let mid = bridge.span() / 2.0;
    let static_load: Vec<f64> = vehicles
        .iter()
        .flat_map(|v| v.axles.iter().map(|a| a.static_load))
        .collect();
    let record = |out: &mut Traffic, s: &FleetSolver, t: f64, at: &[AxleInput]| {
        let (d, a) = s.bridge_response(mid);
        out.t.push(t);
        out.mid_disp.push(d);
        out.mid_acc.push(a);
        for (k, m) in motions.iter().enumerate() {
            out.x_front[k].push(m.x(t));
        }
        let (_, _, vdd) = s.vehicle_state();
        let mut off = 0;
        let mut i = 0;
        for (k, v) in vehicles.iter().enumerate() {
            for (j, ax) in v.axles.iter().enumerate() {
                let acc = ax.acceleration(&vdd[off..off + v.n_dof]);
                let tr = &mut out.axles[i];
                tr.acc.push(acc);
                tr.contact_force
                    .push(s.suspension_force(i) - static_load[i]);
                tr.road.push(at[i].r);
                tr.road_rate.push(at[i].rdot);
                debug_assert_eq!((tr.vehicle, tr.axle), (k, j));
                i += 1;
            }
            for d in 0..v.n_dof {
                out.dof_acc[k][d].push(vdd[off + d]);
            }
            off += v.n_dof;
        }
    };
    if grid.n_pre == 0 {
        record(&mut out, &solver, 0.0, &start);
    }
    let mut next = vec![AxleInput::default(); na];
    let mut tau = vec![AxleInput::default(); na];
    let mut open: Vec<Option<usize>> = vec![None; na];
    for step in 1..=grid.total() {
        let t = grid.time(step);
        axles_at(vehicles, motions, road, t, &mut next);
        axles_at(
            vehicles,
            motions,
            road,
            t - grid.dt + THETA * grid.dt,
            &mut tau,
        );
        for i in solver.step(&next, &tau) {
            let (vehicle, axle) = owner[i];
            if solver.contact()[i] {
                if let Some(f) = open[i].take() {
                    out.flights[f].end = Some(t);
                }
            } else {
                open[i] = Some(out.flights.len());
                out.flights.push(Flight {
                    vehicle,
                    axle,
                    start: t,
                    end: None,
                });
            }
        }
        for i in 0..na {
            let load = static_load[i] - solver.suspension_force(i);
            let tr = &mut out.axles[i];
            if load < tr.min_wheel_load {
                tr.min_wheel_load = load;
            }
        }
        if step.is_multiple_of(grid.m) && step / grid.m >= grid.n_pre {
            record(&mut out, &solver, t, &next);
        } else if step.is_multiple_of(grid.m) {
            let (_, _, vdd) = solver.vehicle_state();
            let mut off = 0;
            let mut i = 0;
            for v in vehicles {
                for ax in &v.axles {
                    out.axles[i]
                        .approach_acc
                        .push(ax.acceleration(&vdd[off..off + v.n_dof]));
                    i += 1;
                }
                off += v.n_dof;
            }
        }
    }
    out
}
