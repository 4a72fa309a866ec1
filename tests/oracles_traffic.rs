//! Several vehicles, changing speed (issue 16): the general solver against
//! the fast one, the linearity of the bridge, and a constant-acceleration
//! moving force against a modal solution written here.

use std::f64::consts::PI;

use driveby::physics::beam::{BeamSpec, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate_with, Contact, CrossingSpec, SolverKind};
use driveby::physics::road::{RoadClass, RoadSpec};
use driveby::physics::traffic::{simulate_traffic, Motion, TrafficSpec};
use driveby::physics::vehicle::{Vehicle, VehicleKind, VehicleSpec};
#[path = "common/vehicles.rs"]
mod vehicles;
use vehicles::vehicle;

#[path = "common/decay.rs"]
mod decay;
use decay::log_decrement;

fn force(p: f64) -> Vehicle {
    VehicleSpec {
        kind: Some(VehicleKind::MovingForce),
        force: Some(p),
        ..Default::default()
    }
    .build("")
    .unwrap()
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// One vehicle through the general solver equals the fast modal solver to
/// rounding, for every vehicle shape (0 to 4 DOFs, 1 or 2 axles) on a
/// class A road with its approach: the same equations, the elimination in
/// another order and G from H = ΦD⁻¹Φᵀ; asserted 1e-9 of each signal's
/// peak (measured ≤ 3e-12).
#[test]
fn fleet_solver_equals_modal_solver_for_one_vehicle() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let wheeled = VehicleSpec {
        unsprung_mass: Some(800.0),
        tyre_stiffness: Some(3.5e6),
        tyre_damping: Some(2e3),
        ..Default::default()
    }
    .build("")
    .unwrap();
    assert_eq!(wheeled.n_dof, 4);
    for veh in [
        vehicle(VehicleKind::MovingForce),
        vehicle(VehicleKind::SprungMass),
        vehicle(VehicleKind::HalfCar),
        vehicle(VehicleKind::QuarterCar),
        wheeled,
    ] {
        let cs = CrossingSpec {
            road: RoadSpec {
                class: Some(RoadClass::A),
                seed: 3,
                ..Default::default()
            },
            ..Default::default()
        };
        let a = simulate_with(&bridge, &veh, &cs, SolverKind::Modal).unwrap();
        let b = simulate_with(&bridge, &veh, &cs, SolverKind::Fleet).unwrap();
        assert_eq!(a.t, b.t);
        let mut sig = vec![(&a.mid_disp, &b.mid_disp), (&a.mid_acc, &b.mid_acc)];
        for i in 0..a.axle_acc.len() {
            sig.push((&a.axle_acc[i], &b.axle_acc[i]));
            sig.push((&a.contact_force[i], &b.contact_force[i]));
            // The approach record too (what the position-locked channels
            // take before the bridge), sample for sample.
            assert_eq!(a.approach_axle_acc[i].len(), b.approach_axle_acc[i].len());
            assert!(!a.approach_axle_acc[i].is_empty());
            sig.push((&a.approach_axle_acc[i], &b.approach_axle_acc[i]));
        }
        for (k, (x, y)) in sig.iter().enumerate() {
            let e = max_diff(x, y) / max_abs(x).max(1e-300);
            assert!(e < 1e-9, "{}: signal {k}: {e:e}", veh.name);
        }
        for (x, y) in a.min_wheel_load.iter().zip(&b.min_wheel_load) {
            assert!((x - y).abs() < 1e-9 * x.abs());
        }
    }
}

/// [`traffic`] at a step of 1e-4 s and 1 kHz output (the modal oracles' grid).
fn traffic_1khz(motions: Vec<Motion>) -> TrafficSpec {
    TrafficSpec {
        dt: 1e-4,
        fs: 1000.0,
        ..traffic(motions)
    }
}

fn traffic(motions: Vec<Motion>) -> TrafficSpec {
    TrafficSpec {
        motions,
        dt: 1e-3,
        fs: 100.0,
        road: RoadSpec::default(),
        contact: Contact::Linear,
        run_out: 0.0,
    }
}

/// Two moving forces in one event equal the sum of the two single-force
/// events (the bridge is linear and starts at rest), over the shorter
/// record: deflection within 1e-12 of its peak (measured 2e-13) and
/// acceleration within 1e-10 (measured 1.4e-11: the acceleration is
/// carried by the high modes, whose shapes hold the eigen-solve's
/// rounding, K's condition ≈ 1e7 times ε).
/// One force accelerates, the other enters later, so both are on the
/// bridge together for part of the event.
#[test]
fn two_moving_forces_superpose() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let m1 = Motion {
        start: 0.0,
        speed: 10.0,
        accel: 0.0,
    };
    let m2 = Motion {
        start: -6.0,
        speed: 8.0,
        accel: 1.5,
    };
    let (f1, f2) = (force(1.2e5), force(0.7e5));
    let both =
        simulate_traffic(&bridge, &[f1.clone(), f2.clone()], &traffic(vec![m1, m2])).unwrap();
    let one = simulate_traffic(&bridge, &[f1], &traffic(vec![m1])).unwrap();
    let two = simulate_traffic(&bridge, &[f2], &traffic(vec![m2])).unwrap();
    let n = one.t.len().min(two.t.len());
    assert!(n > 100 && both.t.len() >= n);
    for (b, x, y, tol) in [
        (&both.mid_disp, &one.mid_disp, &two.mid_disp, 1e-12),
        (&both.mid_acc, &one.mid_acc, &two.mid_acc, 1e-10),
    ] {
        let sum: Vec<f64> = (0..n).map(|k| x[k] + y[k]).collect();
        let e = max_diff(&b[..n], &sum) / max_abs(&sum);
        eprintln!("superposition: {e:.2e} of the peak");
        assert!(e < tol, "{e:e}");
    }
    // Both forces are on the bridge together at some sample.
    assert!((0..n)
        .any(|k| (0.0..15.0).contains(&both.x_front[0][k])
            && (0.0..15.0).contains(&both.x_front[1][k])));
    // Per vehicle and axle outputs: the contact force of a moving force is −P on the bridge.
    assert_eq!(both.axles.len(), 2);
    assert!((both.axles[1].contact_force[n / 2] + 0.7e5).abs() < 1e-6);
}

/// A constant force crossing with constant acceleration (x = v0 t + a t²/2)
/// against the modal solution written here: 20 modes of the simply
/// supported beam, `q̈_j + (α + βω_j²) q̇_j + ω_j² q_j = −(2P/µL) sin(jπx(t)/L)`,
/// Rayleigh α, β from the analytic ω1, ω2, integrated by RK4 at 1e-5 s.
/// The FE model's frequencies differ from the analytic ones by < 1e-5 and
/// the truncation after 20 modes leaves < 1e-4 of the midspan deflection,
/// so the 1 % of the issue is a wide margin (measured 2e-5 of the peak,
/// Wilson-θ's period error at Δt = 1e-4 s included).
#[test]
fn accelerating_force_matches_modal_solution() {
    let spec = BeamSpec::preset(Preset::Span15).unwrap();
    let bridge = BridgeModel::new(&spec);
    let (l, ej, mu, xi) = (spec.span, spec.ej, spec.mu, spec.damping);
    let p = 1.5e5;
    let m = Motion {
        start: 0.0,
        speed: 4.0,
        accel: 3.0,
    };
    let ts = traffic_1khz(vec![m]);
    let out = simulate_traffic(&bridge, &[force(p)], &ts).unwrap();
    // The oracle.
    let modes = 20;
    let w: Vec<f64> = (1..=modes)
        .map(|j| (j as f64 * PI / l).powi(2) * (ej / mu).sqrt())
        .collect();
    let (alpha, beta) = (
        2.0 * xi * w[0] * w[1] / (w[0] + w[1]),
        2.0 * xi / (w[0] + w[1]),
    );
    // The kinematics written here, not read from the engine's `Motion`.
    let pos = |t: f64| 4.0 * t + 0.5 * 3.0 * t * t;
    let rhs = |t: f64, y: &[f64], dy: &mut [f64]| {
        let x = pos(t);
        for j in 0..modes {
            let load = if (0.0..=l).contains(&x) {
                -2.0 * p / (mu * l) * ((j + 1) as f64 * PI * x / l).sin()
            } else {
                0.0
            };
            dy[2 * j] = y[2 * j + 1];
            dy[2 * j + 1] =
                load - (alpha + beta * w[j] * w[j]) * y[2 * j + 1] - w[j] * w[j] * y[2 * j];
        }
    };
    let h = 1e-5;
    let mut y = vec![0.0; 2 * modes];
    let mut t = 0.0;
    let mut want = Vec::new();
    let per = (1.0 / (ts.fs * h)).round() as usize;
    let mid = |y: &[f64]| {
        (0..modes)
            .map(|j| y[2 * j] * ((j + 1) as f64 * PI / 2.0).sin())
            .sum::<f64>()
    };
    want.push(mid(&y));
    let (mut k1, mut k2, mut k3, mut k4) = (
        vec![0.0; 2 * modes],
        vec![0.0; 2 * modes],
        vec![0.0; 2 * modes],
        vec![0.0; 2 * modes],
    );
    let mut tmp = vec![0.0; 2 * modes];
    while want.len() < out.t.len() {
        for _ in 0..per {
            rhs(t, &y, &mut k1);
            for i in 0..y.len() {
                tmp[i] = y[i] + 0.5 * h * k1[i];
            }
            rhs(t + 0.5 * h, &tmp, &mut k2);
            for i in 0..y.len() {
                tmp[i] = y[i] + 0.5 * h * k2[i];
            }
            rhs(t + 0.5 * h, &tmp, &mut k3);
            for i in 0..y.len() {
                tmp[i] = y[i] + h * k3[i];
            }
            rhs(t + h, &tmp, &mut k4);
            for i in 0..y.len() {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
        }
        want.push(mid(&y));
    }
    let e = max_diff(&out.mid_disp, &want) / max_abs(&want);
    let t_exit = m.time_at(l).unwrap();
    eprintln!(
        "accelerating force: {} samples to {:.3} s (exit at {t_exit:.3} s, speed {:.2} m/s): {e:.2e} of the peak {:.3e} m",
        out.t.len(),
        out.t.last().unwrap(),
        m.v(t_exit),
        max_abs(&want)
    );
    assert!(e < 1e-2, "{e:e}");
    // The same force at constant speed is a different history: well outside the tolerance.
    let cs = traffic_1khz(vec![Motion { accel: 0.0, ..m }]);
    let flat = simulate_traffic(&bridge, &[force(p)], &cs).unwrap();
    let n = flat.t.len().min(want.len());
    assert!(max_diff(&flat.mid_disp[..n], &want[..n]) / max_abs(&want) > 0.1);
}

/// Bad events are one-line errors naming the field, value and range.
#[test]
fn bad_traffic_is_refused() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let f = force(1e5);
    let cases = [
        (
            Motion {
                start: 2.0,
                speed: 5.0,
                accel: 0.0,
            },
            "start",
        ),
        (
            Motion {
                start: -1.0,
                speed: 0.0,
                accel: 0.0,
            },
            "speed",
        ),
        (
            Motion {
                start: -1.0,
                speed: 2.0,
                accel: -1.0,
            },
            "stops the vehicle",
        ),
        (
            Motion {
                start: -1.0,
                speed: 2.0,
                accel: 20.0,
            },
            "acceleration",
        ),
    ];
    for (m, want) in cases {
        let e = simulate_traffic(&bridge, std::slice::from_ref(&f), &traffic(vec![m]))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want) && e.contains("--traffic vehicle 1"), "{e}");
    }
    let e = simulate_traffic(
        &bridge,
        &[f.clone(), f.clone()],
        &traffic(vec![Motion {
            start: 0.0,
            speed: 5.0,
            accel: 0.0,
        }]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--traffic"), "{e}");
}

/// With a run-out the event goes on after the last axle leaves: its
/// samples up to the exit are those of the event without one, bit for
/// bit, and after the exit the bridge vibrates freely. A moving force at
/// 10 m/s, 40 m of run-out (4 s): from 0.3 s after the exit (when the
/// third mode, with Rayleigh damping 1.9 ζ at 9 f1, has decayed below
/// 0.5 %) the midspan deflection's peaks give the first mode's damped
/// period 1/(f1·√(1 − ζ²)), f1 of the FE model, and its logarithmic
/// decrement 2πζ/√(1 − ζ²) (Rayleigh damping gives mode 1 exactly ζ),
/// both from the extrema by `decay::log_decrement` (parabola-refined at
/// 1 kHz, least-squares over ≈ 20 cycles); the bounds 1e-4 and 1e-3 leave room for Wilson-θ's period error
/// and the third mode's remainder, and fail for a damping 0.1 % off.
#[test]
fn run_out_continues_the_event_with_the_bridge_in_free_vibration() {
    let spec = BeamSpec::preset(Preset::Span15).unwrap();
    let bridge = BridgeModel::new(&spec);
    let m = Motion {
        start: 0.0,
        speed: 10.0,
        accel: 0.0,
    };
    let mut ts = traffic_1khz(vec![m]);
    let short = simulate_traffic(&bridge, &[force(1e5)], &ts).unwrap();
    ts.run_out = 40.0;
    let long = simulate_traffic(&bridge, &[force(1e5)], &ts).unwrap();
    let n = short.t.len();
    assert_eq!(long.t.len(), n + 4000, "4 s more at 1 kHz");
    assert_eq!(long.t[..n], short.t[..]);
    assert_eq!(long.mid_disp[..n], short.mid_disp[..]);
    assert_eq!(long.mid_acc[..n], short.mid_acc[..]);
    assert_eq!(long.x_front[0][..n], short.x_front[0][..]);
    assert!((long.x_front[0].last().unwrap() - 55.0).abs() < 1e-9);
    // Free vibration after the exit at t = 1.5 s.
    let zeta = spec.damping;
    let f1 = bridge.frequencies_hz()[0];
    let (xi, omega) = log_decrement(&long.mid_disp, 1.0 / ts.fs, 1.8, 5.5);
    let period = 2.0 * PI / (omega * (1.0 - xi * xi).sqrt());
    let want_period = 1.0 / (f1 * (1.0 - zeta * zeta).sqrt());
    let decrement = 2.0 * PI * xi / (1.0 - xi * xi).sqrt();
    let want_decrement = 2.0 * PI * zeta / (1.0 - zeta * zeta).sqrt();
    eprintln!(
        "free vibration after the exit: period {period:.6} s vs {want_period:.6} s ({:.1e}), \
         decrement {decrement:.5} vs {want_decrement:.5} ({:.1e}) (f1 {f1:.4} Hz, zeta {zeta})",
        period / want_period - 1.0,
        decrement / want_decrement - 1.0
    );
    assert!((period / want_period - 1.0).abs() < 1e-4, "period {period}");
    assert!(
        (decrement / want_decrement - 1.0).abs() < 1e-3,
        "decrement {decrement}"
    );
    // Without damping the same record would not decay: the decrement measures ζ.
    assert!(zeta > 0.005, "the preset is damped: {zeta}");
}

/// A run-out out of [0, 10 km] is refused naming `--run-out`; a vehicle that
/// stops before the end of its run-out is refused naming its acceleration.
#[test]
fn bad_run_out_is_refused() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let f = force(1e5);
    let m = Motion {
        start: 0.0,
        speed: 5.0,
        accel: 0.0,
    };
    for bad in [-1.0, 2e4, f64::NAN] {
        let mut ts = traffic(vec![m]);
        ts.run_out = bad;
        let e = simulate_traffic(&bridge, std::slice::from_ref(&f), &ts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--run-out"), "{e}");
    }
    // Decelerating at 0.5 m/s²: stops 25 m after the start, past the 15 m
    // span but before 15 + 20 m.
    let mut ts = traffic(vec![Motion { accel: -0.5, ..m }]);
    assert!(simulate_traffic(&bridge, std::slice::from_ref(&f), &ts).is_ok());
    ts.run_out = 20.0;
    let e = simulate_traffic(&bridge, std::slice::from_ref(&f), &ts)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--traffic vehicle 1 acceleration") && e.contains("--run-out 20 m"),
        "{e}"
    );
}
