//! One crossing: a vehicle drives at constant speed from an approach over the
//! bridge until its rear axle leaves, and its responses are sampled at `fs`
//! with t = 0 when the front axle enters the bridge (MODEL.md §3–5).

use super::bridge::BridgeModel;
use super::contact::check_contact;
use super::grid::{Grid, Motion};
use super::road::{RoadProfile, RoadSpec};
use super::traffic::{self, Flight};
use super::vehicle::{static_state_on_road, Vehicle, MAX_AXLES};
use super::wilson::{
    AxleInput, CoupledSolver, DenseSolver, ModalSolver, Observation, StepInput, THETA,
};
use crate::error::{in_range, non_negative, positive, Error, Result};

pub use super::contact::Contact;
pub use super::grid::substeps;
pub use super::limits::{
    check_sampling, check_work, FS_RANGE, MAX_MODE_STEPS, MAX_STEPS, MIN_SAMPLES, SPEED_RANGE,
};

/// Default output rate (Hz), as in the paper.
pub const DEFAULT_FS: f64 = 100.0;
/// Default largest integration step (s).
pub const DEFAULT_DT: f64 = 1e-3;

/// The default largest step (s) at output rate `fs` (Hz): [`DEFAULT_DT`],
/// or 1/fs where that is shorter (fs above 1 kHz), so that a default never
/// refuses an output rate. The step used is then the largest step ≤ 1 ms
/// that divides 1/fs ([`crate::physics::grid::substeps`]).
pub fn default_dt(fs: f64) -> f64 {
    DEFAULT_DT.min(1.0 / fs)
}
/// Default approach on rough roads, as travel time (s): about three decay
/// times of the paper half-car's start-up transient (1.8 s each).
pub const DEFAULT_APPROACH_TIME: f64 = 6.0;
/// Shortest default approach on rough roads (m).
pub const MIN_DEFAULT_APPROACH: f64 = 10.0;

/// How a crossing is driven and sampled.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossingSpec {
    /// Vehicle speed c (m/s).
    pub speed: f64,
    /// Largest integration step (s); the step used divides 1/fs exactly.
    pub dt: f64,
    /// Output sampling rate (Hz).
    pub fs: f64,
    /// Approach length before the bridge (m); `None`: 0 on a smooth road,
    /// max(10 m, 6 s × speed) on a rough one (a class or a road file). The
    /// start is rounded up to a whole output sample, t0 = −⌈approach·fs/c⌉/fs,
    /// so the distance driven before the bridge may exceed it by < c/fs.
    pub approach: Option<f64>,
    /// The road.
    pub road: RoadSpec,
    /// Wheel contact law (default linear, as in the paper).
    pub contact: Contact,
}

impl Default for CrossingSpec {
    fn default() -> Self {
        CrossingSpec {
            speed: 2.0,
            dt: DEFAULT_DT,
            fs: DEFAULT_FS,
            approach: None,
            road: RoadSpec::default(),
            contact: Contact::Linear,
        }
    }
}

impl CrossingSpec {
    /// Checks every parameter; `prefix` names fields (`--` on the CLI).
    pub fn validate(&self, prefix: &str) -> Result<()> {
        in_range(
            &format!("{prefix}speed"),
            self.speed,
            SPEED_RANGE.0,
            SPEED_RANGE.1,
            "m/s",
        )?;
        check_sampling(self.dt, self.fs, prefix)?;
        if let Some(a) = self.approach {
            non_negative(&format!("{prefix}approach"), a, "m")?;
            if a > 10_000.0 {
                return Err(Error::invalid(
                    format!("{prefix}approach"),
                    a,
                    "must be <= 10000 m",
                ));
            }
        }
        self.road.validate(prefix)
    }

    /// The approach length actually used (m).
    pub fn approach_length(&self) -> f64 {
        self.approach.unwrap_or(if self.road.is_rough() {
            (DEFAULT_APPROACH_TIME * self.speed).max(MIN_DEFAULT_APPROACH)
        } else {
            0.0
        })
    }

    /// Integration sub-steps per output sample and the step used (s).
    pub fn substeps(&self) -> (usize, f64) {
        substeps(self.dt, self.fs)
    }
}

/// A wheel that lost contact: the total wheel load P_i − F_i became
/// negative (linear contact), or the wheel left the road (unilateral).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftOff {
    /// Axle index (0 = front).
    pub axle: usize,
    /// First time the load was negative, or the wheel left the road (s, t = 0 at bridge entry).
    pub time: f64,
    /// Smallest wheel load over the crossing (N; negative with linear contact).
    pub min_load: f64,
}

/// The responses of one crossing, sampled at `fs` from t = 0 (front axle
/// enters) until the rear axle leaves. SI units, upwards positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// Output rate (Hz).
    pub fs: f64,
    /// Integration step used (s).
    pub dt: f64,
    /// Time (s).
    pub t: Vec<f64>,
    /// Front-axle position (m).
    pub x_front: Vec<f64>,
    /// Bridge midspan deflection (m).
    pub mid_disp: Vec<f64>,
    /// Bridge midspan acceleration (m/s²).
    pub mid_acc: Vec<f64>,
    /// Per axle: vertical acceleration of the vehicle above it, paper Eq. 2 (m/s²).
    pub axle_acc: Vec<Vec<f64>>,
    /// Per axle: the same on the approach, at the output samples
    /// t = −(n−1)/fs … −1/fs before the entry (n the approach's samples;
    /// empty without an approach): what the sensor
    /// recorded before the bridge, for filters whose start effect must fall
    /// before it ([`super::locked`]).
    pub approach_axle_acc: Vec<Vec<f64>>,
    /// Per axle: interaction force on the bridge (or ground), F_i − P_i (N, upwards).
    pub contact_force: Vec<Vec<f64>>,
    /// Per axle: road elevation r_i the solver consumed at each sample (m).
    pub road: Vec<Vec<f64>>,
    /// Per axle: road rate ṙ_i = c·r'(x_i) the solver consumed (m/s).
    pub road_rate: Vec<Vec<f64>>,
    /// Per vehicle DOF: its acceleration (m/s² or rad/s²), e.g. bounce and
    /// pitch of a half-car, sprung and unsprung mass of a quarter-car.
    pub dof_acc: Vec<Vec<f64>>,
    /// Per axle: smallest total wheel load P_i − F_i over the whole run, approach included (N).
    pub min_wheel_load: Vec<f64>,
    /// Wheels that lifted off, if any (first time per axle).
    pub liftoff: Vec<LiftOff>,
    /// With unilateral contact: every interval a wheel spent off the road,
    /// approach included (times in s from the bridge entry); empty otherwise.
    pub flights: Vec<Flight>,
}

/// Which solver integrates the crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverKind {
    /// The structured modal solver (default).
    Modal,
    /// The dense refactorise-every-step reference.
    Dense,
    /// The general multi-vehicle solver ([`super::fleet`]), which also
    /// runs every crossing with unilateral contact.
    Fleet,
}

/// Simulates one crossing with the fast solver.
pub fn simulate(bridge: &BridgeModel, vehicle: &Vehicle, spec: &CrossingSpec) -> Result<Crossing> {
    simulate_with(bridge, vehicle, spec, SolverKind::Modal)
}

/// How the vehicle moves in a crossing: `spec.speed` (m/s) on the
/// approach, then, from the front axle's entry (t = 0), a constant
/// acceleration `accel` (m/s², 0 for today's constant-speed crossing) until
/// the rear axle leaves. The speed must stay inside [`SPEED_RANGE`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Speed on the approach and at the entry (m/s).
    pub speed: f64,
    /// Acceleration from the entry on (m/s²).
    pub accel: f64,
}

impl Drive {
    /// Front-axle position (m) at time `t` (s, 0 at the entry).
    #[inline]
    pub fn x(&self, t: f64) -> f64 {
        if t <= 0.0 {
            self.speed * t
        } else {
            self.speed * t + 0.5 * self.accel * t * t
        }
    }

    /// Speed (m/s) at time `t` (s).
    #[inline]
    pub fn v(&self, t: f64) -> f64 {
        if t <= 0.0 {
            self.speed
        } else {
            self.speed + self.accel * t
        }
    }

    /// Time (s) at which the front axle reaches `x ≥ 0` (m), if it does.
    pub fn time_at(&self, x: f64) -> Option<f64> {
        Motion {
            start: 0.0,
            speed: self.speed,
            accel: self.accel,
        }
        .time_at(x)
    }
}

/// Simulates one crossing whose speed changes at a constant rate over the
/// bridge ([`Drive`]) with the chosen solver; `accel = 0` is
/// [`simulate_with`], bit for bit. Linear contact only. The general
/// solver ([`SolverKind::Fleet`]) accelerates over the whole record, so it
/// takes an accelerating crossing only without an approach.
pub fn simulate_driven(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    accel: f64,
    kind: SolverKind,
) -> Result<Crossing> {
    if accel == 0.0 {
        return simulate_with(bridge, vehicle, spec, kind);
    }
    let drive = checked_drive(bridge, vehicle, spec, accel, kind)?;
    simulate_motion(bridge, vehicle, spec, kind, drive)
}

/// The drive of a crossing accelerating at `accel` (m/s², ≠ 0) from the
/// entry, checked: finite, linear contact, the speed in [`SPEED_RANGE`]
/// until the rear axle leaves, no approach for the general solver.
pub(super) fn checked_drive(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    accel: f64,
    kind: SolverKind,
) -> Result<Drive> {
    if kind == SolverKind::Fleet && spec.approach_length() > 0.0 {
        return Err(Error::invalid(
            "approach",
            spec.approach_length(),
            "an accelerating crossing by the general solver needs approach = 0 m",
        ));
    }
    if !accel.is_finite() {
        return Err(Error::invalid("acceleration", accel, "must be finite"));
    }
    if spec.contact != Contact::Linear {
        return Err(Error::invalid(
            "contact",
            "unilateral",
            "a crossing whose speed changes runs with linear contact only",
        ));
    }
    let drive = Drive {
        speed: spec.speed,
        accel,
    };
    let end = bridge.span() + vehicle.wheelbase();
    let v_end = drive.time_at(end).map(|t| drive.v(t));
    match v_end {
        Some(v) if v >= SPEED_RANGE.0 && v <= SPEED_RANGE.1 => {}
        _ => {
            return Err(Error::invalid(
                "acceleration",
                accel,
                format!(
                    "the speed from {} m/s at the entry must stay in [{}, {}] m/s until the rear axle leaves",
                    spec.speed, SPEED_RANGE.0, SPEED_RANGE.1
                ),
            ))
        }
    }
    Ok(drive)
}

/// Simulates one crossing with the chosen solver.
pub fn simulate_with(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    kind: SolverKind,
) -> Result<Crossing> {
    let drive = Drive {
        speed: spec.speed,
        accel: 0.0,
    };
    simulate_motion(bridge, vehicle, spec, kind, drive)
}

/// The one crossing driver behind [`simulate_with`] and [`simulate_driven`].
fn simulate_motion(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    kind: SolverKind,
    drive: Drive,
) -> Result<Crossing> {
    let steps = checked_grid(bridge, vehicle, spec, drive.accel)?;
    let dt = steps.dt;
    let road = checked_road(vehicle, spec, &steps, &drive)?;
    if spec.contact == Contact::Unilateral || kind == SolverKind::Fleet {
        check_contact(vehicle, spec.contact, "--contact")?;
        return Ok(by_fleet(
            bridge,
            vehicle,
            &road,
            &steps,
            &drive,
            spec.contact,
            &[],
        ));
    }
    let axle_at = |t: f64| axle_inputs(vehicle, &road, &drive, t);
    let start = axle_at(steps.time(0));
    let v0 = start_state(vehicle, &start);
    // One virtual call per step is noise next to the step itself.
    let mut solver: Box<dyn CoupledSolver + '_> = match kind {
        SolverKind::Modal => Box::new(ModalSolver::new(bridge, vehicle, dt, v0, &start)),
        SolverKind::Dense => Box::new(DenseSolver::new(bridge, vehicle, dt, v0, &start)),
        SolverKind::Fleet => unreachable!("handled above"),
    };
    let mut rec = Recorder::new(bridge, vehicle, spec, &steps, drive);
    rec.begin(
        &solver.observe(),
        solver.bridge_response(rec.mid),
        &axle_at(0.0),
    );
    let mut ahead = Ahead::new();
    for step in 1..=steps.total() {
        let input = ahead.input(step, &steps, &axle_at);
        solver.step(&input);
        let s = solver.as_ref();
        rec.after_step(step, &s.observe(), |x| s.bridge_response(x), &input.next);
    }
    Ok(rec.finish())
}

/// Where each axle of `vehicle` is at time `t` (s) of `drive` and the road
/// under it: what every solver consumes.
#[inline(always)]
pub(super) fn axle_inputs(
    vehicle: &Vehicle,
    road: &RoadProfile,
    drive: &Drive,
    t: f64,
) -> [AxleInput; MAX_AXLES] {
    let mut out = [AxleInput::default(); MAX_AXLES];
    let (xf, v) = (drive.x(t), drive.v(t));
    for (i, a) in vehicle.axles.iter().enumerate() {
        let x = xf - a.offset;
        let (r, slope) = road.eval(x);
        out[i] = AxleInput {
            x,
            r,
            rdot: v * slope,
        };
    }
    out
}

/// The vehicle's static state on the road under its axles at the start.
pub(super) fn start_state(
    vehicle: &Vehicle,
    start: &[AxleInput; MAX_AXLES],
) -> [f64; super::vehicle::MAX_DOF] {
    let road0: Vec<f64> = start[..vehicle.axles.len()].iter().map(|a| a.r).collect();
    static_state_on_road(vehicle, &road0)
}

/// The road and drive under the axles, a chunk of steps ahead: each
/// evaluation is a chain of divisions and a table look-up that the steps
/// would otherwise wait on one at a time (the same calls, so the same bits).
pub(super) struct Ahead {
    buf: [StepInput; Self::CHUNK],
}

impl Ahead {
    const CHUNK: usize = 64;

    pub(super) fn new() -> Self {
        Ahead {
            buf: [StepInput::default(); Self::CHUNK],
        }
    }

    /// The inputs of step `step` (1-based) of `grid`: the axles at its end
    /// and at its collocation time t − Δt + θΔt.
    #[inline]
    pub(super) fn input(
        &mut self,
        step: usize,
        grid: &Grid,
        axle_at: &impl Fn(f64) -> [AxleInput; MAX_AXLES],
    ) -> StepInput {
        let slot = (step - 1) % Self::CHUNK;
        if slot == 0 {
            let dt = grid.dt;
            for (k, inp) in self
                .buf
                .iter_mut()
                .enumerate()
                .take(grid.total() + 1 - step)
            {
                let t = grid.time(step + k);
                *inp = StepInput {
                    next: axle_at(t),
                    tau: axle_at(t - dt + THETA * dt),
                };
            }
        }
        self.buf[slot]
    }
}

/// The crossing's road, shared ([`RoadProfile::shared`]), checked to
/// cover every position the axles travel over on `steps` of `drive`.
pub(super) fn checked_road(
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    steps: &Grid,
    drive: &Drive,
) -> Result<std::sync::Arc<RoadProfile>> {
    let road = RoadProfile::shared(&spec.road);
    let (lo, hi) = grid_travel(steps, drive, vehicle.wheelbase());
    road.require(lo, hi)?;
    Ok(road)
}

/// The crossing's time grid ([`crossing_grid`]), checked with the spec
/// and the vehicle: enough samples, not too many steps, not too much work.
pub(super) fn checked_grid(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    accel: f64,
) -> Result<Grid> {
    spec.validate("--")?;
    if vehicle.axles.is_empty() || vehicle.axles.len() > MAX_AXLES {
        return Err(Error::invalid(
            "vehicle axles",
            vehicle.axles.len(),
            "must be 1 or 2",
        ));
    }
    let c = spec.speed;
    let steps = crossing_grid(bridge.span(), vehicle.wheelbase(), spec, accel);
    let dt = steps.dt;
    if steps.n_out < MIN_SAMPLES {
        return Err(Error::invalid(
            "--fs",
            spec.fs,
            format!(
                "gives {} samples over the {:.3} s crossing at {c} m/s; at least {MIN_SAMPLES} are needed",
                steps.n_out,
                (bridge.span() + vehicle.wheelbase()) / c
            ),
        ));
    }
    if steps.total() > MAX_STEPS {
        return Err(Error::invalid(
            "--speed",
            c,
            format!(
                "the crossing ({:.1} m of travel, approach included) would take {} steps of {dt:.2e} s; \
                 at most {MAX_STEPS}: raise the speed, shorten the approach or the span, or raise --dt",
                c * (steps.time(steps.total()) - steps.time(0)) + vehicle.wheelbase(),
                steps.total()
            ),
        ));
    }
    check_work(steps.total(), bridge.n_modes(), "--dt", spec.dt)?;
    Ok(steps)
}

/// One vehicle by the general driver, recorded as a [`Crossing`]: at the
/// drive's speed, accelerating over the whole record (callers give an
/// accelerating drive no approach).
fn by_fleet(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    road: &RoadProfile,
    steps: &Grid,
    drive: &Drive,
    contact: Contact,
    others: &[Passing],
) -> Crossing {
    let motion = Motion {
        start: 0.0,
        speed: drive.speed,
        accel: drive.accel,
    };
    let vehicles: Vec<&Vehicle> = std::iter::once(vehicle)
        .chain(others.iter().map(|o| &o.vehicle))
        .collect();
    let motions: Vec<Motion> = std::iter::once(motion)
        .chain(others.iter().map(|o| o.motion))
        .collect();
    let tr = traffic::run(bridge, &vehicles, &motions, road, steps, contact);
    // The crossing's vehicle is vehicle 0: its axles come first.
    let axles: Vec<&traffic::AxleTrace> = tr.axles.iter().filter(|a| a.vehicle == 0).collect();
    let flights: Vec<Flight> = tr
        .flights
        .iter()
        .filter(|f| f.vehicle == 0)
        .copied()
        .collect();
    let mut liftoff = Vec::new();
    for (i, a) in axles.iter().enumerate() {
        if let Some(f) = flights.iter().find(|f| f.axle == i) {
            liftoff.push(LiftOff {
                axle: i,
                time: f.start,
                min_load: a.min_wheel_load,
            });
        }
    }
    Crossing {
        fs: tr.fs,
        dt: tr.dt,
        x_front: tr.x_front.into_iter().next().unwrap_or_default(),
        t: tr.t,
        mid_disp: tr.mid_disp,
        mid_acc: tr.mid_acc,
        min_wheel_load: axles.iter().map(|a| a.min_wheel_load).collect(),
        axle_acc: axles.iter().map(|a| a.acc.clone()).collect(),
        approach_axle_acc: axles.iter().map(|a| a.approach_acc.clone()).collect(),
        contact_force: axles.iter().map(|a| a.contact_force.clone()).collect(),
        road: axles.iter().map(|a| a.road.clone()).collect(),
        road_rate: axles.iter().map(|a| a.road_rate.clone()).collect(),
        dof_acc: tr.dof_acc.into_iter().next().unwrap_or_default(),
        liftoff,
        flights,
    }
}

/// Another vehicle on the bridge during a crossing: its model and its
/// motion, the front axle at `motion.start` (m, positive ahead of the
/// bridge entry) when the crossing's front axle enters (t = 0).
#[derive(Debug, Clone)]
pub struct Passing {
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Its motion (constant speed: `accel` = 0).
    pub motion: Motion,
}

/// One crossing with other vehicles on the bridge (issue 23's "other
/// traffic"), by the general fleet solver on the crossing's own grid:
/// the same approach, samples and end as [`simulate_with`], so the
/// crossing's vehicle's record compares sample by sample with a crossing
/// alone; the others load the bridge (its midspan responses carry them)
/// and share the crossing's road. Constant speeds, each other vehicle at
/// or before the entry when the record starts (the bridge starts at
/// rest). With no others it is `simulate_with(.., SolverKind::Fleet)`.
pub fn simulate_in_traffic(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    spec: &CrossingSpec,
    others: &[Passing],
) -> Result<Crossing> {
    if others.is_empty() {
        return simulate_with(bridge, vehicle, spec, SolverKind::Fleet);
    }
    if others.len() + 1 > traffic::MAX_VEHICLES {
        return Err(Error::invalid(
            "traffic vehicles",
            others.len(),
            format!(
                "at most {} besides the crossing's",
                traffic::MAX_VEHICLES - 1
            ),
        ));
    }
    let axles = vehicle.axles.len() + others.iter().map(|o| o.vehicle.axles.len()).sum::<usize>();
    if axles > traffic::MAX_TOTAL_AXLES {
        return Err(Error::invalid(
            "traffic axles",
            axles,
            format!("at most {} in all", traffic::MAX_TOTAL_AXLES),
        ));
    }
    let steps = checked_grid(bridge, vehicle, spec, 0.0)?;
    check_contact(vehicle, spec.contact, "--contact")?;
    let (t0, t_last) = (steps.time(0), steps.time(steps.total()));
    let drive = Drive {
        speed: spec.speed,
        accel: 0.0,
    };
    let (mut lo, mut hi) = grid_travel(&steps, &drive, vehicle.wheelbase());
    for (k, o) in others.iter().enumerate() {
        let field = |what: &str| format!("traffic vehicle {} {what}", k + 1);
        in_range(
            &field("speed"),
            o.motion.speed,
            SPEED_RANGE.0,
            SPEED_RANGE.1,
            "m/s",
        )?;
        if o.motion.accel != 0.0 {
            return Err(Error::invalid(
                field("acceleration"),
                o.motion.accel,
                "must be 0 (other traffic drives at constant speed)",
            ));
        }
        let x0 = o.motion.x(t0);
        if !(o.motion.start.is_finite() && x0 <= 0.0) {
            return Err(Error::invalid(
                field("start"),
                o.motion.start,
                format!(
                    "m puts its front axle at x = {x0:.3} m when the record starts ({t0:.3} s): it must be at or before the entry then, start <= speed x approach time = {:.3} m",
                    -o.motion.speed * t0
                ),
            ));
        }
        check_contact(&o.vehicle, spec.contact, "--contact")?;
        lo = lo.min(x0 - o.vehicle.wheelbase());
        hi = hi.max(o.motion.x(t_last));
    }
    let road = RoadProfile::shared(&spec.road);
    road.require(lo, hi)?;
    Ok(by_fleet(
        bridge,
        vehicle,
        &road,
        &steps,
        &drive,
        spec.contact,
        others,
    ))
}

/// Positions (m, x = 0 at the bridge entry) the axles of `vehicle` travel
/// over in a crossing of a span of `span` m: the road must cover them.
pub fn travel(span: f64, vehicle: &Vehicle, spec: &CrossingSpec) -> (f64, f64) {
    let g = crossing_grid(span, vehicle.wheelbase(), spec, 0.0);
    let drive = Drive {
        speed: spec.speed,
        accel: 0.0,
    };
    grid_travel(&g, &drive, vehicle.wheelbase())
}

/// Output samples and integration steps (approach included) of a crossing
/// of a span of `span` m by `vehicle`: what [`simulate`] produces and takes,
/// for size and time estimates before any work.
pub fn size(span: f64, vehicle: &Vehicle, spec: &CrossingSpec) -> (usize, usize) {
    let s = crossing_grid(span, vehicle.wheelbase(), spec, 0.0);
    (s.n_out, s.total())
}

/// The interaction force on the bridge (or ground) at axle `i`, F_i − P_i
/// (N, upwards), from the solver's suspension force F_i.
fn contact_force(vehicle: &Vehicle, o: &Observation, i: usize) -> f64 {
    o.suspension_force[i] - vehicle.axles[i].static_load
}

/// The time grid of a crossing of a span (m) by a vehicle of this
/// wheelbase (m) accelerating at `accel` (m/s²) from the entry: the
/// approach before t = 0, samples until the rear axle leaves.
fn crossing_grid(span: f64, wheelbase: f64, spec: &CrossingSpec, accel: f64) -> Grid {
    let (m, dt) = spec.substeps();
    let c = spec.speed;
    let t_end = if accel == 0.0 {
        (span + wheelbase) / c
    } else {
        Motion {
            start: 0.0,
            speed: c,
            accel,
        }
        .time_at(span + wheelbase)
        .unwrap_or((span + wheelbase) / c)
    };
    Grid {
        dt,
        fs: spec.fs,
        m,
        n_pre: (spec.approach_length() / c * spec.fs).ceil() as usize,
        n_out: (t_end * spec.fs + 1e-9).floor() as usize + 1,
    }
}

/// Positions (m) every axle covers, from the rear axle at the start of
/// the approach to the front axle at the last sample.
fn grid_travel(g: &Grid, drive: &Drive, wheelbase: f64) -> (f64, f64) {
    (drive.x(g.time(0)) - wheelbase, drive.x(g.time(g.total())))
}

/// A crossing's record, filled step by step from what the solver
/// reports: the samples from t = 0 (and the axles on the approach), the
/// smallest wheel loads and the first lift-off of each wheel.
pub(super) struct Recorder<'v> {
    vehicle: &'v Vehicle,
    grid: Grid,
    drive: Drive,
    /// Midspan (m), where the bridge response is recorded.
    pub(super) mid: f64,
    out: Crossing,
    first_lift: [Option<f64>; MAX_AXLES],
}

impl<'v> Recorder<'v> {
    pub(super) fn new(
        bridge: &BridgeModel,
        vehicle: &'v Vehicle,
        spec: &CrossingSpec,
        grid: &Grid,
        drive: Drive,
    ) -> Self {
        let Grid {
            dt, n_pre, n_out, ..
        } = *grid;
        let na = vehicle.axles.len();
        let nv = vehicle.n_dof;
        Recorder {
            vehicle,
            grid: *grid,
            drive,
            mid: bridge.span() / 2.0,
            out: Crossing {
                fs: spec.fs,
                dt,
                t: Vec::with_capacity(n_out),
                x_front: Vec::with_capacity(n_out),
                mid_disp: Vec::with_capacity(n_out),
                mid_acc: Vec::with_capacity(n_out),
                axle_acc: vec![Vec::with_capacity(n_out); na],
                approach_axle_acc: vec![Vec::with_capacity(n_pre.saturating_sub(1)); na],
                contact_force: vec![Vec::with_capacity(n_out); na],
                road: vec![Vec::with_capacity(n_out); na],
                road_rate: vec![Vec::with_capacity(n_out); na],
                dof_acc: vec![Vec::with_capacity(n_out); nv],
                min_wheel_load: vec![f64::INFINITY; na],
                liftoff: Vec::new(),
                flights: Vec::new(),
            },
            first_lift: [None; MAX_AXLES],
        }
    }

    fn record(&mut self, o: &Observation, (d, a): (f64, f64), t: f64, at: &[AxleInput]) {
        let (out, vehicle) = (&mut self.out, self.vehicle);
        let nv = vehicle.n_dof;
        out.t.push(t);
        out.x_front.push(self.drive.x(t));
        out.mid_disp.push(d);
        out.mid_acc.push(a);
        for (i, ax) in vehicle.axles.iter().enumerate() {
            out.axle_acc[i].push(ax.acceleration(&o.vdd[..nv]));
            out.contact_force[i].push(contact_force(vehicle, o, i));
            out.road[i].push(at[i].r);
            out.road_rate[i].push(at[i].rdot);
        }
        for k in 0..nv {
            out.dof_acc[k].push(o.vdd[k]);
        }
    }

    /// Before the first step: the sample at t = 0 when there is no approach
    /// (`at`: the axles at t = 0; `resp`: the bridge at midspan).
    pub(super) fn begin(&mut self, o: &Observation, resp: (f64, f64), at: &[AxleInput]) {
        if self.grid.n_pre == 0 {
            self.record(o, resp, 0.0, at);
        }
    }

    /// After step `step` (1-based): the wheel loads, and the sample when
    /// the step ends on one (`resp(x)`: the bridge's deflection and
    /// acceleration at `x`, m, called for midspan then).
    #[inline]
    pub(super) fn after_step(
        &mut self,
        step: usize,
        o: &Observation,
        resp: impl FnOnce(f64) -> (f64, f64),
        next: &[AxleInput],
    ) {
        let t = self.grid.time(step);
        let vehicle = self.vehicle;
        for i in 0..vehicle.axles.len() {
            let load = -contact_force(vehicle, o, i);
            if load < self.out.min_wheel_load[i] {
                self.out.min_wheel_load[i] = load;
            }
            if load < 0.0 && self.first_lift[i].is_none() {
                self.first_lift[i] = Some(t);
            }
        }
        let m = self.grid.m;
        if step.is_multiple_of(m) && step / m >= self.grid.n_pre {
            self.record(o, resp(self.mid), t, next);
        } else if step.is_multiple_of(m) {
            let nv = vehicle.n_dof;
            for (i, ax) in vehicle.axles.iter().enumerate() {
                self.out.approach_axle_acc[i].push(ax.acceleration(&o.vdd[..nv]));
            }
        }
    }

    /// The crossing, with its lift-offs.
    pub(super) fn finish(mut self) -> Crossing {
        for (i, fl) in self
            .first_lift
            .iter()
            .enumerate()
            .take(self.vehicle.axles.len())
        {
            if let Some(time) = fl {
                self.out.liftoff.push(LiftOff {
                    axle: i,
                    time: *time,
                    min_load: self.out.min_wheel_load[i],
                });
            }
        }
        self.out
    }
}

/// The state a parked vehicle settled to.
#[derive(Debug, Clone, PartialEq)]
pub struct Parked {
    /// Bridge midspan deflection (m, upwards).
    pub mid_disp: f64,
    /// Per axle: interaction force on the bridge, F_i − P_i (N, upwards).
    pub contact_force: Vec<f64>,
}

/// A vehicle parked with its front axle at `x_front` (m): the loads are
/// applied at t = 0 to the bridge at rest and the coupled system is
/// integrated for `duration` (s) with step `dt` (s), for the static oracles.
pub fn parked(
    bridge: &BridgeModel,
    vehicle: &Vehicle,
    x_front: f64,
    duration: f64,
    dt: f64,
) -> Result<Parked> {
    positive("duration", duration, "s")?;
    positive("dt", dt, "s")?;
    let mut at = [AxleInput::default(); MAX_AXLES];
    for (i, a) in vehicle.axles.iter().enumerate() {
        at[i].x = x_front - a.offset;
    }
    let mut solver = ModalSolver::new(bridge, vehicle, dt, [0.0; super::vehicle::MAX_DOF], &at);
    let steps = (duration / dt).ceil() as usize;
    let input = StepInput { next: at, tau: at };
    for _ in 0..steps {
        solver.step(&input);
    }
    let o = solver.observe();
    Ok(Parked {
        mid_disp: solver.bridge_response(bridge.span() / 2.0).0,
        contact_force: (0..vehicle.axles.len())
            .map(|i| contact_force(vehicle, &o, i))
            .collect(),
    })
}
