//! Crossings advanced together in SIMD lanes ([`simulate_lanes`]): a batch
//! of independent crossings, each with its own bridge, vehicle, road,
//! speed and record length, stepped W at a time by
//! [`LaneSolver`](super::wilson::LaneSolver), each giving the same
//! [`Crossing`] as [`simulate_driven`] with the modal solver, bit for bit.
//!
//! Grouped into lanes: crossings with linear contact whose vehicle shapes
//! (DOFs, axles) agree, in the order given; each lane steps by its own
//! Δt (a pass at another speed has its own fs). The
//! rest (unilateral contact, which goes through the fleet solver) run one
//! at a time. A crossing identical to an earlier one of the batch (the
//! same bridge model, vehicle and inputs, by bits) is simulated once and
//! copied. A group shorter than W is padded with copies of its last
//! crossing that never step their modes, and a lane whose record ends
//! early is retired ([`LaneSolver::retire`]): only the cheap lane-wise
//! part of their steps is still done, beside the others'.

use super::bridge::BridgeModel;
use super::contact::Contact;
use super::crossing::{
    axle_inputs, checked_drive, checked_grid, checked_road, simulate_driven, start_state, Ahead,
    Crossing, CrossingSpec, Drive, Recorder, SolverKind,
};
use super::grid::Grid;
use super::road::RoadProfile;
use super::vehicle::{Vehicle, MAX_AXLES};
use super::wilson::{lane_width, AxleInput, LaneSolver, StepInput};
use crate::error::Result;
use std::sync::Arc;

/// One crossing of a batch: what [`simulate_driven`] takes, with the modal solver.
#[derive(Debug, Clone, Copy)]
pub struct LaneJob<'a> {
    /// The bridge (its own: a pass at another temperature has its own model).
    pub bridge: &'a BridgeModel,
    /// The vehicle.
    pub vehicle: &'a Vehicle,
    /// The crossing.
    pub spec: &'a CrossingSpec,
    /// Acceleration from the entry on (m/s², 0 for constant speed).
    pub accel: f64,
}

/// A crossing checked and ready to step.
struct Ready<'a> {
    job: LaneJob<'a>,
    steps: Grid,
    road: Arc<RoadProfile>,
    drive: Drive,
    /// The grid, the drive and the axle offsets by bits: with the road,
    /// what the axles' inputs depend on ([`same_inputs`]).
    inputs: Vec<u64>,
    /// Every number of the vehicle by bits ([`identical`]).
    vehicle: Vec<u64>,
}

impl Ready<'_> {
    #[inline(always)]
    fn axles(&self, t: f64) -> [AxleInput; MAX_AXLES] {
        axle_inputs(self.job.vehicle, &self.road, &self.drive, t)
    }
}

/// Simulates every job, W at a time ([`lane_width`]: 4 lanes with
/// AVX2+FMA, AVX-512 or not; one at a time otherwise), in job order;
/// each result equals `simulate_driven(bridge, vehicle, spec, accel,
/// SolverKind::Modal)` bit for bit, errors included.
pub fn simulate_lanes(jobs: &[LaneJob]) -> Vec<Result<Crossing>> {
    simulate_lanes_in(jobs, lane_width())
}

/// [`simulate_lanes`] with `width` lanes (1, 2, 4 or 8; others run one
/// at a time): the lanes a CPU does not have in one register take two or
/// more, and give the same bits.
pub fn simulate_lanes_in(jobs: &[LaneJob], width: usize) -> Vec<Result<Crossing>> {
    let width = if matches!(width, 2 | 4 | 8) { width } else { 1 };
    let mut out: Vec<Option<Result<Crossing>>> = (0..jobs.len()).map(|_| None).collect();
    let mut ready: Vec<(usize, Ready)> = Vec::new();
    for (k, j) in jobs.iter().enumerate() {
        match prepare(j) {
            Ok(Some(r)) => ready.push((k, r)),
            Ok(None) => {
                out[k] = Some(simulate_driven(
                    j.bridge,
                    j.vehicle,
                    j.spec,
                    j.accel,
                    SolverKind::Modal,
                ))
            }
            Err(e) => out[k] = Some(Err(e)),
        }
    }
    // A crossing identical to an earlier one of the batch (the same
    // bridge model, vehicle and inputs: the passes of an idealised study)
    // is simulated once and copied.
    let mut copies: Vec<(usize, usize)> = Vec::new();
    let mut kept: Vec<(usize, Ready)> = Vec::with_capacity(ready.len());
    for (k, r) in ready {
        match kept.iter().find(|(_, e)| identical(e, &r)) {
            Some((e, _)) => copies.push((k, *e)),
            None => kept.push((k, r)),
        }
    }
    let ready = kept;
    // Groups of consecutive compatible crossings, at most `width` each.
    let mut i = 0;
    while i < ready.len() {
        let key = lane_key(&ready[i].1);
        let mut n = 1;
        while i + n < ready.len() && n < width && lane_key(&ready[i + n].1) == key {
            n += 1;
        }
        let group: Vec<&Ready> = ready[i..i + n].iter().map(|(_, r)| r).collect();
        let done = match width {
            8 => run_group::<8>(&group),
            4 => run_group::<4>(&group),
            2 => run_group::<2>(&group),
            _ => run_group::<1>(&group),
        };
        for ((k, _), c) in ready[i..i + n].iter().zip(done) {
            out[*k] = Some(Ok(c));
        }
        i += n;
    }
    for (k, e) in copies {
        out[k] = match &out[e] {
            Some(Ok(c)) => Some(Ok(c.clone())),
            _ => unreachable!("the crossing copied is simulated first"),
        };
    }
    out.into_iter()
        .map(|r| r.expect("every job is simulated"))
        .collect()
}

/// What lanes of one group must share: the vehicle's DOFs and axles.
fn lane_key(r: &Ready) -> (usize, usize) {
    (r.job.vehicle.n_dof, r.job.vehicle.axles.len())
}

/// Whether two crossings' axles see the same inputs at every step: one
/// road (the same shared profile), drive, grid and axle offsets, by bits.
fn same_inputs(a: &Ready, b: &Ready) -> bool {
    Arc::ptr_eq(&a.road, &b.road) && a.inputs == b.inputs
}

/// Whether two crossings are the same crossing: one bridge model, a
/// vehicle equal by bits, and the same inputs ([`same_inputs`]; linear
/// contact both, as every crossing in lanes).
fn identical(a: &Ready, b: &Ready) -> bool {
    std::ptr::eq(a.job.bridge, b.job.bridge) && a.vehicle == b.vehicle && same_inputs(a, b)
}

/// The grid, the drive and the axle offsets of a crossing, by bits.
fn inputs_bits(g: &Grid, d: &Drive, v: &Vehicle) -> Vec<u64> {
    let mut bits = vec![g.dt.to_bits(), g.fs.to_bits(), g.m as u64, g.n_pre as u64];
    bits.extend([g.n_out as u64, d.speed.to_bits(), d.accel.to_bits()]);
    bits.extend(v.axles.iter().map(|x| x.offset.to_bits()));
    bits
}

/// Every number of a vehicle, by bits.
fn vehicle_bits(v: &Vehicle) -> Vec<u64> {
    let mut bits = vec![v.n_dof as u64];
    for m in [&v.mass, &v.k_int, &v.c_int] {
        bits.extend(m.iter().flatten().map(|x| x.to_bits()));
    }
    for a in &v.axles {
        bits.extend([a.offset, a.k, a.c, a.static_load].map(f64::to_bits));
        bits.extend(a.e.map(f64::to_bits));
    }
    bits
}

/// The checks [`simulate_driven`] makes, in its order; `None` for a
/// crossing that does not go into lanes (unilateral contact).
fn prepare<'a>(j: &LaneJob<'a>) -> Result<Option<Ready<'a>>> {
    let drive = if j.accel == 0.0 {
        Drive {
            speed: j.spec.speed,
            accel: 0.0,
        }
    } else {
        checked_drive(j.bridge, j.vehicle, j.spec, j.accel, SolverKind::Modal)?
    };
    let steps = checked_grid(j.bridge, j.vehicle, j.spec, drive.accel)?;
    let road = checked_road(j.vehicle, j.spec, &steps, &drive)?;
    if j.spec.contact != Contact::Linear {
        return Ok(None);
    }
    Ok(Some(Ready {
        job: *j,
        inputs: inputs_bits(&steps, &drive, j.vehicle),
        vehicle: vehicle_bits(j.vehicle),
        steps,
        road,
        drive,
    }))
}

/// Steps the `group` (1 … W crossings of one [`lane_key`]) in W lanes.
fn run_group<const W: usize>(group: &[&Ready]) -> Vec<Crossing> {
    let n = group.len();
    assert!((1..=W).contains(&n), "a group of {n} in {W} lanes");
    let lane = |l: usize| group[l.min(n - 1)];
    let starts: [[AxleInput; MAX_AXLES]; W] = std::array::from_fn(|l| {
        let r = lane(l);
        r.axles(r.steps.time(0))
    });
    let v0 = std::array::from_fn(|l| start_state(lane(l).job.vehicle, &starts[l]));
    let mut solver = LaneSolver::<W>::new(
        std::array::from_fn(|l| lane(l).job.bridge),
        std::array::from_fn(|l| lane(l).job.vehicle),
        std::array::from_fn(|l| lane(l).steps.dt),
        v0,
        &starts,
    )
    .expect("lanes of one key share the vehicle's shape");
    let mut recs: Vec<Recorder> = group
        .iter()
        .map(|r| Recorder::new(r.job.bridge, r.job.vehicle, r.job.spec, &r.steps, r.drive))
        .collect();
    for (l, (rec, r)) in recs.iter_mut().zip(group).enumerate() {
        rec.begin(
            &solver.observe(l),
            solver.bridge_response(l, rec.mid),
            &r.axles(0.0),
        );
    }
    let mut ahead: Vec<Ahead> = (0..W).map(|_| Ahead::new()).collect();
    // A lane driven exactly as an earlier one (the same road, drive, grid
    // and axle offsets: the passes of one run of an idealised study)
    // takes that lane's inputs instead of evaluating the same calls again.
    let source: [usize; W] =
        std::array::from_fn(|l| (0..l).find(|&e| same_inputs(lane(e), lane(l))).unwrap_or(l));
    let totals: [usize; W] = std::array::from_fn(|l| lane(l).steps.total());
    let longest = totals.iter().copied().max().unwrap_or(0);
    let mut input = [StepInput::default(); W];
    // Lanes that only pad the group never step their modes.
    for l in n..W {
        solver.retire(l);
    }
    for step in 1..=longest {
        for l in 0..n {
            if step <= totals[l] {
                input[l] = if source[l] == l {
                    let r = lane(l);
                    ahead[l].input(step, &r.steps, &|t| r.axles(t))
                } else {
                    input[source[l]]
                };
            }
        }
        solver.step(&input);
        for (l, rec) in recs.iter_mut().enumerate() {
            if step <= totals[l] {
                let s = &solver;
                rec.after_step(
                    step,
                    &s.observe(l),
                    |x| s.bridge_response(l, x),
                    &input[l].next,
                );
            }
            if step == totals[l] {
                solver.retire(l);
            }
        }
    }
    recs.into_iter().map(Recorder::finish).collect()
}
