//! Other traffic during a pass (issue 23): another vehicle on the bridge,
//! by the fleet solver on the pass's own grid. Against an oracle written
//! here (a second vehicle at a crawl adds the closed-form static deflection
//! of its weight at its position) and the study's draws reaching the solver.

use driveby::physics::beam::BeamSpec;
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{
    simulate_in_traffic, simulate_with, CrossingSpec, Passing, SolverKind,
};
use driveby::physics::grid::Motion;
use driveby::physics::vehicle::VehicleKind;
#[path = "common/vehicles.rs"]
mod vehicles;
use driveby::study::jobs::{crossing_jobs, Job};
use driveby::study::simulate::{simulate_one, BridgeCache};
use driveby::study::spec::Study;
use vehicles::vehicle;

/// Midspan deflection (m, downwards positive) of a simply supported beam
/// (span `l` m, EJ `ej` N m²) under a point load `p` N at `a` m:
/// p·b(3l² − 4b²)/(48 EJ), b = min(a, l − a); 0 off the beam.
fn static_midspan(p: f64, a: f64, l: f64, ej: f64) -> f64 {
    if !(0.0..=l).contains(&a) {
        return 0.0;
    }
    let b = a.min(l - a);
    p * b * (3.0 * l * l - 4.0 * b * b) / (48.0 * ej)
}

/// A moving force (the paper truck's weight, 176.6 kN) beside the paper
/// half-car at a crawl (0.5 m/s; speed parameter c/(2 f₁ L) < 0.01, so
/// quasi-static) on a smooth road: the midspan deflection with it minus
/// without it is the closed-form static deflection of its weight at its
/// position x = start + c·t, for a force behind the half-car (it enters
/// later) and one ahead (on the bridge when the half-car enters, started
/// on a 12 m approach). The half-car adds no static stiffness (its spring
/// carries its own weight), so the difference is the bare beam's. Bound:
/// 1.5 % of the peak static deflection (modal truncation and the small
/// dynamic part at a crawl); measured 0.29 % (behind) and 0.27 % (ahead).
#[test]
fn a_second_vehicle_adds_its_static_deflection_where_it_is() {
    let (l, ej) = (15.0, 1.846e10);
    let bridge = BridgeModel::new(&BeamSpec::custom(l, ej, 28125.0));
    let probe = vehicle(VehicleKind::HalfCar);
    let force = vehicle(VehicleKind::MovingForce);
    let p = force.axles[0].static_load;
    let peak = static_midspan(p, l / 2.0, l, ej);
    for (start, approach) in [(-4.0, None), (3.0, Some(12.0))] {
        let spec = CrossingSpec {
            speed: 0.5,
            approach,
            ..Default::default()
        };
        let alone = simulate_with(&bridge, &probe, &spec, SolverKind::Fleet).unwrap();
        let other = Passing {
            vehicle: force.clone(),
            motion: Motion {
                start,
                speed: 0.5,
                accel: 0.0,
            },
        };
        let both = simulate_in_traffic(&bridge, &probe, &spec, &[other]).unwrap();
        assert_eq!(both.t, alone.t);
        assert_eq!(both.axle_acc.len(), probe.axles.len());
        let mut worst = 0.0f64;
        let mut seen = 0.0f64;
        for (n, &t) in both.t.iter().enumerate() {
            let want = static_midspan(p, start + 0.5 * t, l, ej);
            let got = alone.mid_disp[n] - both.mid_disp[n];
            worst = worst.max((got - want).abs());
            seen = seen.max(want);
        }
        assert!(
            seen > 0.5 * peak,
            "start {start}: the force never reached midspan"
        );
        assert!(
            worst <= 0.015 * peak,
            "start {start}: {worst:.3e} m off, peak {peak:.3e} m ({:.2} %)",
            100.0 * worst / peak
        );
        eprintln!(
            "start {start} m: worst {:.3} % of the peak",
            100.0 * worst / peak
        );
        // The probe's own record changes with the other's load on the bridge.
        assert_ne!(both.axle_acc[0], alone.axle_acc[0]);
    }
}

/// An other vehicle on the bridge when the record starts is refused (the
/// bridge starts at rest), naming the field and the largest start.
#[test]
fn a_vehicle_on_the_bridge_at_the_start_is_refused() {
    let bridge = BridgeModel::new(&BeamSpec::custom(15.0, 1.846e10, 28125.0));
    let spec = CrossingSpec {
        speed: 2.0,
        ..Default::default()
    };
    let other = Passing {
        vehicle: vehicle(VehicleKind::MovingForce),
        motion: Motion {
            start: 1.0,
            speed: 2.0,
            accel: 0.0,
        },
    };
    let e = simulate_in_traffic(&bridge, &vehicle(VehicleKind::HalfCar), &spec, &[other])
        .unwrap_err()
        .to_string();
    assert!(e.contains("traffic vehicle 1 start"), "{e}");
}

fn traffic_study(extra: &str) -> Result<Study, String> {
    Study::parse(
        &format!(
            r#"
[base]
bridge = "15"
speed = 2.0
road = "A"
[montecarlo]
runs = 2
seed = 4
passes = 64
[montecarlo.variability]
{extra}
[output]
channels = ["axle1", "locked1"]
maps = false
"#
        ),
        "t",
    )
    .map_err(|e| e.to_string())
}

/// A study's traffic: about the stated share of passes has another vehicle
/// (0.3 of 256: within 4 binomial σ = ±0.115), its gap uniform within the
/// range; a pass with one equals [`simulate_in_traffic`] called directly,
/// bit for bit, and a pass without one the crossing alone.
#[test]
fn drawn_traffic_reaches_the_solver() {
    let s = traffic_study(
        "traffic = 0.3\ntraffic-vehicle = \"moving-force\"\ntraffic-gap = [-10.0, 8.0]",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let jobs = crossing_jobs(
        &s,
        Job {
            scenario: 0,
            run: 1,
        },
    );
    let gaps: Vec<f64> = jobs.iter().filter_map(|j| j.draw.traffic).collect();
    let share = gaps.len() as f64 / jobs.len() as f64;
    assert!((share - 0.3).abs() < 0.115, "{share}");
    assert!(gaps.iter().all(|g| (-10.0..=8.0).contains(g)));
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    assert!((mean + 1.0).abs() < 2.0, "mean gap {mean}");
    let with = jobs.iter().find(|j| j.draw.traffic.is_some()).unwrap();
    let without = jobs.iter().find(|j| j.draw.traffic.is_none()).unwrap();
    let mut cache = BridgeCache::default();
    cache.prepare(std::slice::from_ref(with)).unwrap();
    let bridge = cache.get(&with.setup.beam);
    let probe = with.setup.vehicle.build("").unwrap();
    for job in [with, without] {
        let got = simulate_one(bridge, job, &s.signal_plan()).unwrap().signals;
        let mut spec = job.setup.crossing.clone();
        spec.road.seed = job.road_seed.unwrap();
        let others: Vec<Passing> = job
            .draw
            .traffic
            .map(|start| Passing {
                vehicle: vehicle(VehicleKind::MovingForce),
                motion: Motion {
                    start,
                    speed: 2.0,
                    accel: 0.0,
                },
            })
            .into_iter()
            .collect();
        let c = if others.is_empty() {
            simulate_with(bridge, &probe, &spec, SolverKind::Modal).unwrap()
        } else {
            simulate_in_traffic(bridge, &probe, &spec, &others).unwrap()
        };
        let want: Vec<f32> = c.axle_acc[0].iter().map(|&v| v as f32).collect();
        assert_eq!(got[0], want, "traffic {:?}", job.draw.traffic);
    }
}

/// Bad traffic keys are refused with the key, the value and the range.
#[test]
fn bad_traffic_keys_are_refused() {
    for (extra, key) in [
        ("traffic = 0.3", "traffic-gap"),
        ("traffic = 1.5\ntraffic-gap = [0.0, 1.0]", "traffic"),
        ("traffic-gap = [0.0, 1.0]", "traffic-gap"),
        ("traffic = 0.3\ntraffic-gap = [5.0, 1.0]", "traffic-gap"),
        ("traffic = 0.3\ntraffic-gap = [0.0, 20.0]", "traffic-gap"),
        (
            "traffic = 0.3\ntraffic-gap = [0.0, 1.0]\ntraffic-vehicle = \"bus\"",
            "traffic-vehicle",
        ),
        (
            "traffic = 0.3\ntraffic-gap = [0.0, 1.0]\ntraffic-speed = 0.0",
            "traffic-speed",
        ),
        (
            "traffic = 0.3\ntraffic-gap = [0.0, 1.0]\nspeed-change = 0.02",
            "traffic",
        ),
    ] {
        let e = traffic_study(extra).map(|_| ()).unwrap_err();
        assert!(
            e.contains(&format!("montecarlo.variability.{key}")),
            "{extra}: {e}"
        );
    }
}
