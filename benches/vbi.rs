//! VBI crossing throughput (issue 2): the reference crossing — 15 m preset,
//! paper half-car, 2 m/s, class A road, 30 elements, 1 ms step, 100 Hz output —
//! on one thread, across both cores with rayon, and with the dense
//! refactorise-every-step baseline for the ratio; and the same crossings
//! advanced together in SIMD lanes (issue 25), each lane on a road of its
//! own seed (so no lane shares another's inputs).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rayon::prelude::*;

use driveby::physics::beam::{BeamSpec, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate, simulate_with, Contact, CrossingSpec, SolverKind};
use driveby::physics::lanes::{simulate_lanes, LaneJob};
use driveby::physics::road::{RoadClass, RoadSpec};
use driveby::physics::traffic::{simulate_traffic, Motion, TrafficSpec};
use driveby::physics::vehicle::VehicleSpec;
use driveby::physics::wilson::lane_width;

fn reference(seed: u64) -> CrossingSpec {
    CrossingSpec {
        speed: 2.0,
        dt: 1e-3,
        fs: 100.0,
        approach: None,
        road: RoadSpec {
            class: Some(RoadClass::A),
            seed,
            ..Default::default()
        },
        ..Default::default()
    }
}

fn bench(c: &mut Criterion) {
    let mut spec = BeamSpec::preset(Preset::Span15).unwrap();
    spec.elements = 30;
    let bridge = BridgeModel::new(&spec);
    let veh = VehicleSpec::default().build("").unwrap();

    let mut g = c.benchmark_group("vbi");
    g.throughput(Throughput::Elements(1));
    g.bench_function("crossing_modal_1thread", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            simulate(&bridge, &veh, &reference(seed)).unwrap()
        })
    });
    let batch = 64u64;
    g.throughput(Throughput::Elements(batch));
    g.bench_function("crossings_modal_rayon_x64", |b| {
        b.iter(|| {
            (0..batch)
                .into_par_iter()
                .map(|s| simulate(&bridge, &veh, &reference(s)).unwrap().axle_acc[0].len())
                .sum::<usize>()
        })
    });
    // Lanes: one group of the CPU's lane width on one thread, and 64
    // crossings in groups across the cores.
    let lanes = lane_width() as u64;
    let run_lanes = |seeds: std::ops::Range<u64>| {
        let specs: Vec<CrossingSpec> = seeds.map(reference).collect();
        let jobs: Vec<LaneJob> = specs
            .iter()
            .map(|spec| LaneJob {
                bridge: &bridge,
                vehicle: &veh,
                spec,
                accel: 0.0,
            })
            .collect();
        simulate_lanes(&jobs)
            .into_iter()
            .map(|c| c.unwrap().axle_acc[0].len())
            .sum::<usize>()
    };
    g.throughput(Throughput::Elements(lanes));
    g.bench_function("crossings_lanes_1thread", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += lanes;
            run_lanes(seed..seed + lanes)
        })
    });
    g.throughput(Throughput::Elements(batch));
    g.bench_function("crossings_lanes_rayon_x64", |b| {
        b.iter(|| {
            (0..batch / lanes)
                .into_par_iter()
                .map(|k| run_lanes(k * lanes..(k + 1) * lanes))
                .sum::<usize>()
        })
    });
    g.throughput(Throughput::Elements(1));
    g.sample_size(10);
    g.bench_function("crossing_dense_baseline_1thread", |b| {
        b.iter(|| simulate_with(&bridge, &veh, &reference(1), SolverKind::Dense).unwrap())
    });
    g.finish();
}

/// The general solver (issue 16): the reference crossing through it, and
/// one event with N paper half-cars (2N axles) on the 15 m bridge, all
/// from the entry at 10 m/s on a smooth road (the same 1.98 s, 1 975
/// steps for every N), for the cost per added axle.
fn fleet(c: &mut Criterion) {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let veh = VehicleSpec::default().build("").unwrap();
    let mut g = c.benchmark_group("fleet");
    g.throughput(Throughput::Elements(1));
    g.bench_function("crossing_fleet_1thread", |b| {
        let mut seed = 0;
        b.iter(|| {
            seed += 1;
            simulate_with(&bridge, &veh, &reference(seed), SolverKind::Fleet).unwrap()
        })
    });
    for n in [1usize, 2, 4, 8] {
        let vehicles = vec![veh.clone(); n];
        let spec = TrafficSpec {
            motions: vec![
                Motion {
                    start: 0.0,
                    speed: 10.0,
                    accel: 0.0,
                };
                n
            ],
            dt: 1e-3,
            fs: 100.0,
            road: RoadSpec::default(),
            contact: Contact::Linear,
            run_out: 0.0,
        };
        g.bench_function(format!("traffic_halfcars_{n}_axles_{}", 2 * n), |b| {
            b.iter(|| simulate_traffic(&bridge, &vehicles, &spec).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench, fleet);
criterion_main!(benches);
