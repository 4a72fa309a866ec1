//! Deterministic road shapes for verification (issue 16): step, ramp and
//! sine, consumed exactly as written, and a sprung mass's steady state on
//! a sine road against its closed-form frequency response.

use std::f64::consts::PI;

use driveby::physics::beam::BeamSpec;
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate, CrossingSpec};
use driveby::physics::road::{RoadShape, RoadSpec};
use driveby::physics::vehicle::{VehicleKind, VehicleSpec};

fn shape_road(s: &str) -> RoadSpec {
    RoadSpec {
        shape: RoadShape::parse(s, "--road").unwrap(),
        ..Default::default()
    }
}

/// A bridge so stiff (EJ 1e14 N m², 10 m) that its deflection under the
/// vehicles here is ≤ 1e-7 m, 1e-5 of the road amplitudes: the ground is
/// in effect rigid, and the vehicle sees the road alone.
fn rigid_bridge() -> BridgeModel {
    let mut b = BeamSpec::custom(10.0, 1e14, 1000.0);
    b.elements = 10;
    BridgeModel::new(&b)
}

/// The consumed road equals the written shape at every axle position, its
/// rate is c·r'(x), and the shapes parse from their text forms.
#[test]
fn shapes_are_consumed_as_written() {
    let bridge = rigid_bridge();
    let veh = VehicleSpec::default().build("").unwrap();
    let c = 5.0;
    for (text, r_of) in [
        (
            "step:3:0.02",
            Box::new(|x: f64| if x >= 3.0 { 0.02 } else { 0.0 }) as Box<dyn Fn(f64) -> f64>,
        ),
        (
            "ramp:-2:4:-0.03",
            Box::new(|x: f64| -0.03 * ((x + 2.0) / 6.0).clamp(0.0, 1.0)),
        ),
        (
            "sine:2.5:0.004",
            Box::new(|x: f64| 0.004 * (2.0 * PI * x / 2.5).sin()),
        ),
    ] {
        let cs = CrossingSpec {
            speed: c,
            approach: Some(5.0),
            road: shape_road(text),
            ..Default::default()
        };
        let out = simulate(&bridge, &veh, &cs).unwrap();
        for (i, off) in [0.0, 4.75].iter().enumerate() {
            for k in 0..out.t.len() {
                let x = out.x_front[k] - off;
                let want = r_of(x);
                assert!(
                    (out.road[i][k] - want).abs() < 1e-15,
                    "{text} axle {i} at {x}"
                );
                // The sine's rate c·r'(x); the step and the ramp's flat parts have r' = 0.
                if text.starts_with("sine") {
                    let rd = c * 0.004 * 2.0 * PI / 2.5 * (2.0 * PI * x / 2.5).cos();
                    assert!((out.road_rate[i][k] - rd).abs() < 1e-14);
                }
                if text.starts_with("ramp") && x > -2.0 && x < 4.0 {
                    assert!((out.road_rate[i][k] - c * -0.03 / 6.0).abs() < 1e-15);
                }
            }
        }
    }
    for bad in [
        "step:1",
        "ramp:4:2:0.1",
        "sine:0:0.01",
        "sine:1:2",
        "stair:1:2",
    ] {
        let e = RoadShape::parse(bad, "--road").unwrap_err().to_string();
        assert!(e.contains("--road"), "{bad}: {e}");
    }
    assert_eq!(RoadShape::parse("B", "--road").unwrap(), None);
}

/// A damped sprung mass (m, k, c) driven by a sine road of wavelength λ at
/// speed v is a base-excited oscillator at ω = 2πv/λ: the steady-state
/// acceleration amplitude is ω²·A·|k + icω| / |k − mω² + icω|. After an
/// approach of ten decay times the start-up transient is e^(−10) of
/// itself; Wilson-θ's amplitude error at ωΔt = 0.016 is ≈ 1e-4. Asserted
/// within 0.5 % at three speeds (below, near and above resonance).
#[test]
fn sprung_mass_on_sine_road_matches_frequency_response() {
    let (m, k, cdamp) = (5750.0, 1.595e6, 2.0e4);
    let veh = VehicleSpec {
        kind: Some(VehicleKind::SprungMass),
        mass: Some(m),
        stiffness: Some(k),
        damping: Some(cdamp),
        ..Default::default()
    }
    .build("")
    .unwrap();
    let (lambda, amp) = (4.0, 0.005);
    let wn = (k / m).sqrt();
    let zeta = cdamp / (2.0 * (k * m).sqrt());
    let decay = 1.0 / (zeta * wn);
    let bridge = rigid_bridge();
    for v in [6.0, 10.6, 16.0] {
        let w = 2.0 * PI * v / lambda;
        let num = (k * k + (cdamp * w).powi(2)).sqrt();
        let den = ((k - m * w * w).powi(2) + (cdamp * w).powi(2)).sqrt();
        let want = w * w * amp * num / den;
        let cs = CrossingSpec {
            speed: v,
            fs: 1000.0,
            approach: Some(10.0 * decay * v),
            road: shape_road(&format!("sine:{lambda}:{amp}")),
            ..Default::default()
        };
        let out = simulate(&bridge, &veh, &cs).unwrap();
        let got = out.axle_acc[0].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        // The record covers ≥ 1.5 road periods, so its peak is the amplitude
        // to within the sampling: 1 kHz puts ≥ 60 samples in a period, a
        // peak error ≤ 1 − cos(π/60) ≈ 1.4e-3.
        let e = (got - want).abs() / want;
        eprintln!(
            "v = {v} m/s (ω/ωn = {:.2}): peak {got:.5} vs {want:.5} m/s² ({e:.2e})",
            w / wn
        );
        assert!(e < 5e-3, "{v}: {e:e}");
    }
}
