//! Crossings in SIMD lanes (issue 25 item 3): every crossing of a batch
//! run by `simulate_lanes` equals the same crossing run alone by
//! `simulate_driven` with the modal solver, bit for bit, in every field
//! of its record, whatever its neighbours and however the batch is cut
//! into lanes: every vehicle kind, rough and smooth roads, damaged and
//! healthy bridges, and lanes that differ in speed (so in record length),
//! bridge temperature, vehicle load, road seed and track, and speed change.

use driveby::physics::beam::{BeamSpec, Damage, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate_driven, Contact, Crossing, CrossingSpec, SolverKind};
use driveby::physics::lanes::{simulate_lanes, simulate_lanes_in, LaneJob};
use driveby::physics::road::{RoadClass, RoadSpec};
use driveby::physics::vehicle::{Vehicle, VehicleKind, VehicleSpec};
#[path = "common/vehicles.rs"]
mod vehicles;
use driveby::physics::wilson::lane_width;
use vehicles::vehicle;

/// Every number of a crossing's record, as bits (so −0.0 ≠ 0.0 and NaN = NaN).
fn bits(c: &Crossing) -> Vec<u64> {
    let mut v = vec![c.fs.to_bits(), c.dt.to_bits()];
    let series = [&c.t, &c.x_front, &c.mid_disp, &c.mid_acc];
    for s in series {
        v.push(s.len() as u64);
        v.extend(s.iter().map(|x| x.to_bits()));
    }
    let groups = [
        &c.axle_acc,
        &c.approach_axle_acc,
        &c.contact_force,
        &c.road,
        &c.road_rate,
        &c.dof_acc,
    ];
    for g in groups {
        v.push(g.len() as u64);
        for s in g {
            v.push(s.len() as u64);
            v.extend(s.iter().map(|x| x.to_bits()));
        }
    }
    v.extend(c.min_wheel_load.iter().map(|x| x.to_bits()));
    for l in &c.liftoff {
        v.extend([l.axle as u64, l.time.to_bits(), l.min_load.to_bits()]);
    }
    v.push(c.flights.len() as u64);
    v
}

/// The paper's half-car given wheels: 4 DOFs, the step's general (not
/// unrolled) form, with a tyre dashpot.
fn wheeled_halfcar() -> Vehicle {
    VehicleSpec {
        kind: Some(VehicleKind::HalfCar),
        unsprung_mass: Some(400.0),
        tyre_stiffness: Some(1.75e6),
        tyre_damping: Some(2.0e3),
        ..Default::default()
    }
    .build("")
    .unwrap()
}

fn beam(severity: f64) -> BridgeModel {
    let mut b = BeamSpec::preset(Preset::Span15).unwrap();
    if severity > 0.0 {
        b.damage = Some(Damage {
            position: 7.5,
            severity,
        });
    }
    BridgeModel::new(&b)
}

fn rough(class: RoadClass, seed: u64, track: f64) -> RoadSpec {
    RoadSpec {
        class: Some(class),
        seed,
        track,
        ..Default::default()
    }
}

fn spec(speed: f64, road: RoadSpec) -> CrossingSpec {
    CrossingSpec {
        speed,
        road,
        approach: Some(4.0),
        ..Default::default()
    }
}

/// Runs `jobs` alone and in lanes of every width (3, not a width, runs
/// one at a time), and compares each.
fn check(jobs: &[LaneJob], what: &str) {
    let alone: Vec<_> = jobs
        .iter()
        .map(|j| simulate_driven(j.bridge, j.vehicle, j.spec, j.accel, SolverKind::Modal))
        .collect();
    let mut runs = vec![(lane_width(), simulate_lanes(jobs))];
    for w in [1, 2, 3, 4, 8] {
        runs.push((w, simulate_lanes_in(jobs, w)));
    }
    for (w, got) in runs {
        assert_eq!(got.len(), jobs.len());
        for (k, (a, b)) in alone.iter().zip(&got).enumerate() {
            match (a, b) {
                (Ok(a), Ok(b)) => assert!(
                    bits(a) == bits(b),
                    "{what}: job {k} in lanes of {w} differs from the crossing alone"
                ),
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{what}: job {k}"),
                _ => panic!("{what}: job {k} in lanes of {w}: {a:?} alone, {b:?} in lanes"),
            }
        }
    }
}

/// Every vehicle kind, each in a batch of its own (lanes of one shape):
/// nine crossings over a damaged bridge on class A roads of different
/// seeds and tracks, so a lane of 8 gets a remainder of 1.
#[test]
fn every_vehicle_kind_in_lanes_is_the_crossing_alone() {
    let bridge = beam(0.3);
    let kinds = [
        VehicleKind::MovingForce,
        VehicleKind::SprungMass,
        VehicleKind::HalfCar,
        VehicleKind::LabV1,
        VehicleKind::LabV2,
        VehicleKind::LabV3,
        VehicleKind::QuarterCar,
    ];
    let mut vehicles: Vec<(String, Vehicle)> = kinds
        .iter()
        .map(|k| (format!("{k:?}"), vehicle(*k)))
        .collect();
    vehicles.push(("wheeled halfcar".into(), wheeled_halfcar()));
    let specs: Vec<CrossingSpec> = (0..9)
        .map(|k| spec(2.0, rough(RoadClass::A, 7 + k, 0.1 * k as f64)))
        .collect();
    for (name, v) in &vehicles {
        let jobs: Vec<LaneJob> = specs
            .iter()
            .map(|s| LaneJob {
                bridge: &bridge,
                vehicle: v,
                spec: s,
                accel: 0.0,
            })
            .collect();
        check(&jobs, name);
    }
}

/// Lanes that differ as a realistic study's passes do: speed (so record
/// length: 1.9, 2.0, 2.05 m/s), speed with the sampling rate scaled as a
/// study's jittered passes are (so each lane its own step Δt), bridge
/// temperature (EJ × 1.02), load (mass × 1.1), road class, seed and track, smooth roads, healthy and
/// damaged bridges, a speed change over the bridge; lanes that share
/// every input but the bridge and the load (their inputs are evaluated
/// once), and one that shares all but the rear axle's; and, in the same
/// batch, a lab vehicle (another shape: its own group), a crossing with
/// unilateral contact (run alone) and two the checks refuse (their error
/// is the crossing alone's).
#[test]
fn lanes_that_differ_are_each_the_crossing_alone() {
    let healthy = beam(0.0);
    let damaged = beam(0.4);
    let warm = healthy.with_stiffness_factor(1.02).unwrap();
    let half = vehicle(VehicleKind::HalfCar);
    let loaded = half.with_load(1.1, 1.05);
    let lab = vehicle(VehicleKind::LabV2);
    let quarter = vehicle(VehicleKind::QuarterCar);
    // The half-car with its axles 0.2 mm further apart: the same record
    // length (988 samples) at 2 m/s, but not the same inputs at the rear axle.
    let longer = VehicleSpec {
        kind: Some(VehicleKind::HalfCar),
        axle_distance: Some(2.3751),
        ..Default::default()
    }
    .build("")
    .unwrap();
    let smooth = CrossingSpec {
        speed: 2.0,
        ..Default::default()
    };
    let a = |seed| spec(2.0, rough(RoadClass::A, seed, 0.0));
    let specs = [
        a(1),                                    // 0
        spec(1.9, rough(RoadClass::A, 1, 0.0)),  // 1: slower, longer record
        spec(2.05, rough(RoadClass::B, 2, 0.3)), // 2: faster, class B, off-track
        smooth.clone(),                          // 3: smooth, no approach
        a(3),                                    // 4
        CrossingSpec {
            contact: Contact::Unilateral,
            ..a(4)
        }, // 5: unilateral
        CrossingSpec {
            speed: 500.0,
            ..a(5)
        }, // 6: refused speed
        a(6),                                    // 7
        CrossingSpec { fs: 1.0, ..a(7) },        // 8: refused: too few samples
        // 9, 10: speed-jittered passes, sampled at fs·c_k/c as a study
        // samples them (position-synchronous): each its own step Δt.
        CrossingSpec {
            speed: 2.02,
            fs: 1.01 * a(8).fs,
            ..a(8)
        },
        CrossingSpec {
            speed: 1.97,
            fs: 0.985 * a(1).fs,
            ..a(1)
        },
    ];
    let job = |bridge, vehicle, k: usize, accel| LaneJob {
        bridge,
        vehicle,
        spec: &specs[k],
        accel,
    };
    let jobs = [
        job(&damaged, &half, 0, 0.0),
        job(&healthy, &loaded, 0, 0.0), // the inputs of the lane before
        job(&damaged, &longer, 0, 0.0), // the same but for the rear axle's
        job(&healthy, &half, 1, 0.0),
        job(&warm, &loaded, 2, 0.0),
        job(&damaged, &half, 3, 0.0),
        job(&warm, &half, 4, 0.05),
        job(&damaged, &quarter, 5, 0.0),
        job(&healthy, &half, 6, 0.0),
        job(&damaged, &lab, 7, 0.0),
        job(&healthy, &half, 8, 0.0),
        job(&healthy, &loaded, 0, -0.05),
        job(&damaged, &half, 4, 0.0),
        job(&healthy, &half, 7, 0.0),
        job(&damaged, &half, 0, 0.0), // job 0 again: simulated once, copied
        job(&healthy, &half, 0, 0.0), // job 0 but for the bridge
        job(&damaged, &loaded, 0, 0.0), // job 0 but for the load
        job(&damaged, &half, 9, 0.0), // another Δt, beside job 0's
        job(&warm, &loaded, 10, 0.0), // a third Δt
        job(&healthy, &half, 9, 0.03), // 9's Δt, with a speed change
    ];
    check(&jobs, "mixed batch");
    // The same jobs in another order: other neighbours, other groups.
    let mut reversed = jobs.to_vec();
    reversed.reverse();
    check(&reversed, "mixed batch reversed");
}

/// A study's simulate stage does not depend on how its crossings are
/// cut into lane groups (the group size follows the thread count): run 0
/// of detection-variability's mems (passes identical but for the sensor,
/// so simulated once), speed, speed-change, load, temperature, wander and
/// traffic cases (the first 40 passes of each, every channel kind the
/// study reads) by `simulate_all` in pools of 1, 2 and 3 threads, against
/// `simulate_one` on each job alone, signal by signal, bit for bit.
#[test]
fn a_study_does_not_depend_on_the_lane_grouping() {
    use driveby::study::jobs::{crossing_jobs, Job};
    use driveby::study::simulate::{simulate_all, simulate_one, BridgeCache};
    use driveby::study::spec::Study;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/detection-variability.toml"
    ))
    .unwrap();
    let study = Study::parse(&text, "detection-variability").unwrap();
    let plan = study.signal_plan();
    let wanted = [
        "speed",
        "speed-change",
        "load",
        "temperature",
        "wander",
        "traffic",
    ];
    let mut jobs = Vec::new();
    for w in wanted {
        let k = study
            .scenarios
            .iter()
            .position(|s| s.case == w)
            .unwrap_or_else(|| panic!("no case {w:?}"));
        let mut js = crossing_jobs(
            &study,
            Job {
                scenario: k,
                run: 0,
            },
        );
        js.truncate(40);
        jobs.extend(js);
    }
    assert!(jobs.len() >= 200, "{} jobs", jobs.len());
    let mut bridges = BridgeCache::default();
    bridges.prepare(&jobs).unwrap();
    let bits = |s: &[Vec<f32>]| -> Vec<u32> { s.iter().flatten().map(|v| v.to_bits()).collect() };
    let alone: Vec<Vec<u32>> = jobs
        .iter()
        .map(|j| {
            bits(
                &simulate_one(bridges.get(&j.setup.beam), j, &plan)
                    .unwrap()
                    .signals,
            )
        })
        .collect();
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let got = pool.install(|| simulate_all(&bridges, &jobs, &plan, &|| {}).unwrap());
        for (k, (a, g)) in alone.iter().zip(&got).enumerate() {
            assert!(*a == bits(&g.signals), "job {k} with {threads} threads");
        }
    }
}
