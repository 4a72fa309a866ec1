//! The road the solver consumed, per axle, over the whole record: it equals
//! the profile at that axle's position, ṙ is c·r'(x) and the time derivative
//! of r along the path, one seed gives one road whatever the speed, approach
//! or vehicle, and the rough road does not end before the record does.

use std::f64::consts::PI;

use driveby::physics::beam::{BeamSpec, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate, Crossing, CrossingSpec};
use driveby::physics::road::{RoadClass, RoadProfile, RoadSpec};
use driveby::physics::vehicle::VehicleKind;
#[path = "common/vehicles.rs"]
mod vehicles;
use realfft::RealFftPlanner;
use vehicles::vehicle;

fn rough(class: RoadClass, seed: u64) -> RoadSpec {
    RoadSpec {
        class: Some(class),
        seed,
        ..Default::default()
    }
}

/// Every vehicle kind over a rough road: at every output sample and for every
/// axle, the consumed r and ṙ are bit for bit the profile's r(x) and c·r'(x)
/// at x = x_front − offset; and ṙ is the time derivative of r along the path
/// (central differences at fs = 1 kHz: at 2 m/s the shortest road wave,
/// 0.1 m, spans 50 samples, so the difference is within (2π/50)²/6 ≈ 0.3 % of
/// the rate's amplitude; bound 2 % of its rms).
#[test]
fn consumed_road_is_the_profile_under_each_axle() {
    let kinds = [
        (VehicleKind::MovingForce, Preset::Span15, 2.0),
        (VehicleKind::SprungMass, Preset::Span15, 2.0),
        (VehicleKind::HalfCar, Preset::Span15, 2.0),
        (VehicleKind::QuarterCar, Preset::Span25, 2.0),
        (VehicleKind::LabV1, Preset::Lab, 0.93),
        (VehicleKind::LabV3, Preset::Lab, 1.63),
    ];
    for (kind, preset, speed) in kinds {
        let bridge = BridgeModel::new(&BeamSpec::preset(preset).unwrap());
        let veh = vehicle(kind);
        let cs = CrossingSpec {
            speed,
            fs: 1000.0,
            road: rough(RoadClass::B, 21),
            ..Default::default()
        };
        let out = simulate(&bridge, &veh, &cs).unwrap();
        let prof = RoadProfile::new(&cs.road);
        let n = out.t.len();
        // The record runs until the rear axle leaves the bridge.
        let last_rear = out.x_front[n - 1] - veh.wheelbase();
        assert!(
            last_rear > bridge.span() - speed / cs.fs - 1e-9,
            "{kind:?}: the record stops with the rear axle at {last_rear} m"
        );
        for (i, ax) in veh.axles.iter().enumerate() {
            let (r, rd) = (&out.road[i], &out.road_rate[i]);
            assert_eq!(r.len(), n);
            for k in 0..n {
                let (want, slope) = prof.eval(out.x_front[k] - ax.offset);
                assert_eq!(r[k], want, "{kind:?} axle {i} r at t = {}", out.t[k]);
                assert_eq!(
                    rd[k],
                    speed * slope,
                    "{kind:?} axle {i} ṙ at t = {}",
                    out.t[k]
                );
            }
            let rms = (rd.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            assert!(rms > 0.0);
            let mut worst: f64 = 0.0;
            for k in 1..n - 1 {
                let fd = (r[k + 1] - r[k - 1]) * cs.fs / 2.0;
                worst = worst.max((fd - rd[k]).abs());
            }
            assert!(
                worst < 0.02 * rms,
                "{kind:?} axle {i}: ṙ vs dr/dt {worst:e} (rms {rms:e})"
            );
            // Axle 2 sees what axle 1 saw one wheelbase earlier.
            if i == 1 {
                let lag = (ax.offset / speed * cs.fs).round() as usize;
                if ((lag as f64) / cs.fs * speed - ax.offset).abs() < 1e-9 {
                    for (now, then) in r[lag..].iter().zip(&out.road[0]) {
                        assert!((now - then).abs() < 1e-12);
                    }
                }
            }
        }
    }
}

/// One seed, one road: the profile depends on (class, seed, n_min, n_max)
/// alone. Crossings at two speeds, with two approaches and two vehicles give
/// the same r(x) on [−50 m, L + 10 m], bit for bit, and their consumed
/// columns agree wherever they sample the same position.
#[test]
fn one_road_per_seed_whatever_the_crossing() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let span = bridge.span();
    let setups = [
        (VehicleKind::HalfCar, 2.0, None, 100.0),
        (VehicleKind::HalfCar, 5.0, None, 250.0),
        (VehicleKind::HalfCar, 2.0, Some(40.0), 100.0),
        (VehicleKind::SprungMass, 2.0, Some(3.0), 100.0),
    ];
    let runs: Vec<(CrossingSpec, Crossing)> = setups
        .iter()
        .map(|&(kind, speed, approach, fs)| {
            let cs = CrossingSpec {
                speed,
                fs,
                approach,
                road: rough(RoadClass::A, 7),
                ..Default::default()
            };
            let out = simulate(&bridge, &vehicle(kind), &cs).unwrap();
            (cs, out)
        })
        .collect();
    let grid: Vec<f64> = (0..=13_000)
        .map(|i| -50.0 + i as f64 * (span + 60.0) / 13_000.0)
        .collect();
    let reference: Vec<(f64, f64)> = grid
        .iter()
        .map(|&x| RoadProfile::new(&runs[0].0.road).eval(x))
        .collect();
    for (cs, _) in &runs[1..] {
        let prof = RoadProfile::new(&cs.road);
        for (x, want) in grid.iter().zip(&reference) {
            assert_eq!(prof.eval(*x), *want, "x = {x}");
        }
    }
    // Front-axle columns: every run samples x = 0.02 k m (fs = 50 c).
    let base = &runs[0].1;
    for (_, out) in &runs[1..] {
        let m = out.road[0].len().min(base.road[0].len());
        for k in 0..m {
            assert!((out.x_front[k] - base.x_front[k]).abs() < 1e-12);
            // Same position up to the rounding of c·t (1e-15 m).
            assert!(
                (out.road[0][k] - base.road[0][k]).abs() < 1e-12,
                "front axle at x = {}",
                base.x_front[k]
            );
        }
    }
}

/// Band power of a signal sampled at fs (Hz) between f_lo and f_hi (Hz), by
/// Welch's method (Hann window, 50 % overlap, segments of `seg` samples).
fn welch_band_power(x: &[f64], fs: f64, seg: usize, f_lo: f64, f_hi: f64) -> f64 {
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(seg);
    let win: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / seg as f64).cos())
        .collect();
    let u: f64 = win.iter().map(|w| w * w).sum();
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    let (mut total, mut count, mut start) = (0.0, 0, 0);
    while start + seg <= x.len() {
        let mean = x[start..start + seg].iter().sum::<f64>() / seg as f64;
        for i in 0..seg {
            buf[i] = (x[start + i] - mean) * win[i];
        }
        fft.process(&mut buf, &mut spec).unwrap();
        for (k, z) in spec.iter().enumerate() {
            let f = k as f64 * fs / seg as f64;
            if f >= f_lo && f <= f_hi {
                total += 2.0 * z.norm_sqr() / (u * fs);
            }
        }
        count += 1;
        start += seg / 2;
    }
    total * fs / seg as f64 / count as f64
}

/// The rough road lasts as long as the record: over 8 seeds, the 10–40 Hz
/// Welch power of the axle-1 contact force in the last 20 % of the record is
/// within ×1.5 of the first 80 %'s (a frozen road past the bridge would drop
/// it 24–1400×), at 2 and at 5 m/s.
#[test]
fn contact_force_stays_rough_to_the_end_of_the_record() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let veh = vehicle(VehicleKind::HalfCar);
    for speed in [2.0, 5.0] {
        let (mut head, mut tail) = (0.0, 0.0);
        let mut worst: f64 = 1.0;
        for seed in 0..8 {
            let cs = CrossingSpec {
                speed,
                road: rough(RoadClass::A, 100 + seed),
                ..Default::default()
            };
            let out = simulate(&bridge, &veh, &cs).unwrap();
            let f = &out.contact_force[0];
            let cut = f.len() * 4 / 5;
            let h = welch_band_power(&f[..cut], out.fs, 64, 10.0, 40.0);
            let t = welch_band_power(&f[cut..], out.fs, 64, 10.0, 40.0);
            worst = worst.max(h / t).max(t / h);
            head += h;
            tail += t;
        }
        let ratio = tail / head;
        eprintln!(
            "{speed} m/s: 10–40 Hz contact-force power, last 20 % / first 80 % = {ratio:.3} \
             (8 seeds; worst single seed ×{worst:.2})"
        );
        assert!(
            ratio > 1.0 / 1.5 && ratio < 1.5,
            "{speed} m/s: last 20 % / first 80 % = {ratio}"
        );
    }
}

/// Issue 25: the per-thread road cache. A shared profile is the new one bit
/// for bit (rough classes, on and off the centre track), it is reused for
/// an equal spec and not for another seed or track, and a crossing run
/// where the cache is warm equals one run on a fresh thread.
#[test]
fn a_shared_road_is_the_new_one_bit_for_bit() {
    for (class, track) in [
        (RoadClass::A, 0.0),
        (RoadClass::B, 0.3),
        (RoadClass::C, -1.2),
    ] {
        let spec = RoadSpec {
            track,
            ..rough(class, 77)
        };
        let (a, b) = (RoadProfile::shared(&spec), RoadProfile::new(&spec));
        for i in 0..20_000 {
            let x = -300.0 + i as f64 * 0.0317;
            let (ra, sa) = a.eval(x);
            let (rb, sb) = b.eval(x);
            assert_eq!(
                (ra.to_bits(), sa.to_bits()),
                (rb.to_bits(), sb.to_bits()),
                "x = {x}"
            );
        }
        assert!(std::sync::Arc::ptr_eq(&a, &RoadProfile::shared(&spec)));
        let other_seed = RoadSpec {
            seed: 78,
            ..spec.clone()
        };
        assert!(!std::sync::Arc::ptr_eq(
            &a,
            &RoadProfile::shared(&other_seed)
        ));
        let other_track = RoadSpec {
            track: track + 0.1,
            ..spec.clone()
        };
        assert!(!std::sync::Arc::ptr_eq(
            &a,
            &RoadProfile::shared(&other_track)
        ));
    }
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let v = vehicle(VehicleKind::HalfCar);
    let spec = CrossingSpec {
        road: rough(RoadClass::A, 5),
        ..CrossingSpec::default()
    };
    let warm = {
        simulate(&bridge, &v, &spec).unwrap();
        simulate(&bridge, &v, &spec).unwrap()
    };
    let cold = std::thread::scope(|s| {
        s.spawn(|| simulate(&bridge, &v, &spec).unwrap())
            .join()
            .unwrap()
    });
    assert_eq!(warm.axle_acc, cold.axle_acc);
    assert_eq!(warm.mid_acc, cold.mid_acc);
}
