//! Unilateral wheel contact (issue 16): a wheel leaves the road and lands
//! again. Free-fall time off a step, energy conservation without damping
//! (against the integrator's own dissipation, measured here with an
//! independent Wilson-θ loop), and non-negative wheel loads of the 20 Hz
//! vehicle on a class A road.

use driveby::physics::beam::{BeamSpec, Preset, G};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate, Contact, CrossingSpec};
use driveby::physics::fleet::FleetSolver;
use driveby::physics::road::{RoadClass, RoadProfile, RoadShape, RoadSpec};
use driveby::physics::vehicle::{static_state_on_road, Vehicle, VehicleKind, VehicleSpec};
use driveby::physics::wilson::{AxleInput, THETA};

/// A bridge so stiff that it does not matter (the tests run on its approach).
fn rigid_bridge() -> BridgeModel {
    let mut b = BeamSpec::custom(10.0, 1e14, 1000.0);
    b.elements = 10;
    BridgeModel::new(&b)
}

fn quarter(ks: f64, kt: f64, cs: f64) -> Vehicle {
    VehicleSpec {
        kind: Some(VehicleKind::QuarterCar),
        mass: Some(4500.0),
        unsprung_mass: Some(500.0),
        stiffness: Some(ks),
        tyre_stiffness: Some(kt),
        damping: Some(cs),
        tyre_damping: Some(0.0),
        ..Default::default()
    }
    .build("")
    .unwrap()
}

/// A quarter-car running off a step of height h = 5 cm onto a rigid road
/// flies for the free-fall time √(2h/g) = 0.1010 s. The vehicle is made
/// nearly rigid (suspension and tyre 1e9 N/m, 225 Hz internal mode) so
/// that it falls as one body: the gap to close is h − δ_t with the static
/// tyre deflection δ_t = (m_s + m_u) g / k_t = 4.9e-5 m (−0.05 % on the
/// time), contact switches at step ends (±Δt = 1e-4 s each, ±0.2 %).
/// Asserted within 0.5 %. The paper's linear contact never lets go: its
/// wheel load goes negative instead.
#[test]
fn quarter_car_off_a_step_flies_for_the_free_fall_time() {
    let h = 0.05;
    let veh = quarter(1e9, 1e9, 0.0);
    let cs = CrossingSpec {
        speed: 5.0,
        dt: 1e-4,
        approach: Some(10.0),
        road: RoadSpec {
            shape: Some(RoadShape::Step {
                at: -6.0,
                height: -h,
            }),
            ..Default::default()
        },
        contact: Contact::Unilateral,
        ..Default::default()
    };
    let out = simulate(&rigid_bridge(), &veh, &cs).unwrap();
    let f = out.flights.first().expect("the wheel leaves the road");
    let t = f.end.unwrap() - f.start;
    let want = (2.0 * h / G).sqrt();
    let e = (t - want).abs() / want;
    eprintln!(
        "step {h} m: first flight {:.4}..{:.4} s = {t:.5} s vs √(2h/g) = {want:.5} s ({e:.2e}); {} flights",
        f.start,
        f.end.unwrap(),
        out.flights.len()
    );
    assert!(e < 5e-3, "{e:e}");
    // It leaves at the step: x = −6 m, 1.2 s before the bridge entry at 5 m/s.
    assert!((f.start - (-6.0 / 5.0)).abs() < 2e-4, "{}", f.start);
    assert!(out.min_wheel_load[0] >= 0.0);
    let linear = simulate(
        &rigid_bridge(),
        &veh,
        &CrossingSpec {
            contact: Contact::Linear,
            ..cs
        },
    )
    .unwrap();
    assert!(linear.flights.is_empty() && linear.min_wheel_load[0] < -1e5);
}

/// Relative energy lost in `t_end` seconds by an undamped oscillator of
/// circular frequency `w` under Wilson-θ (θ = 1.421) with step `dt`,
/// integrated here independently of the engine (MODEL.md §4).
fn wilson_energy_loss(w: f64, dt: f64, t_end: f64) -> f64 {
    let tau = THETA * dt;
    let (a0, a1) = (6.0 / (tau * tau), 3.0 / tau);
    let a2 = 2.0 * a1; // undamped: the C terms (a3) drop out
    let (a4, a5, a6) = (a0 / THETA, -a2 / THETA, 1.0 - 3.0 / THETA);
    let (a7, a8) = (dt / 2.0, dt * dt / 6.0);
    let (mut u, mut v, mut a) = (1.0, 0.0, -w * w);
    let k = w * w;
    let e0 = 0.5 * k;
    for _ in 0..(t_end / dt) as usize {
        let ut = (a0 * u + a2 * v + 2.0 * a) / (k + a0);
        let an = a4 * (ut - u) + a5 * v + a6 * a;
        let vn = v + a7 * (an + a);
        let un = u + dt * v + a8 * (an + 2.0 * a);
        (u, v, a) = (un, vn, an);
    }
    1.0 - (0.5 * k * u * u + 0.5 * v * v) / e0
}

/// With zero damping the quarter-car that drops off a step and bounces on
/// its tyre keeps its energy E = ½ m_s ẏ_s² + ½ m_u ẏ_u² + Σ m g y +
/// ½ k_s (δ_s − (y_s − y_u))² + ½ k_t (compression)⁺² (displacements from
/// static equilibrium, δ the static deflections): after the step (which
/// takes the tyre's stored energy with it) E stays within the integrator's
/// stated dissipation — Wilson-θ's energy loss for an undamped oscillator
/// at the wheel-hop frequency over the run, computed by the independent
/// loop above — plus the switching error, ½ k_t (v Δt)² per contact change
/// at the impact speed v ≤ √(2gh) (contact changes fall on step ends).
#[test]
fn zero_damping_conserves_energy_through_flights() {
    let (ms, mu, ks, kt) = (4500.0, 500.0, 5e5, 2e6);
    let veh = quarter(ks, kt, 0.0);
    let h = 0.05;
    let (dt, c, t_end) = (1e-4, 5.0, 4.0);
    let bridge = rigid_bridge();
    let road = RoadProfile::new(&RoadSpec {
        shape: Some(RoadShape::Step {
            at: -95.0,
            height: -h,
        }),
        ..Default::default()
    });
    let x0 = -100.0;
    let at = |t: f64| {
        let x = x0 + c * t;
        let (r, s) = road.eval(x);
        AxleInput { x, r, rdot: c * s }
    };
    let v0 = static_state_on_road(&veh, &[0.0]);
    let mut solver = FleetSolver::new(&bridge, &[&veh], dt, &[v0], &[at(0.0)], true);
    let (ds, dtyre) = (ms * G / ks, (ms + mu) * G / kt);
    let energy = |s: &FleetSolver, r: f64| {
        let (v, vd, _) = s.vehicle_state();
        let comp = (dtyre - (v[1] - r)).max(0.0);
        0.5 * ms * vd[0] * vd[0]
            + 0.5 * mu * vd[1] * vd[1]
            + G * (ms * v[0] + mu * v[1])
            + 0.5 * ks * (ds - (v[0] - v[1])).powi(2)
            + 0.5 * kt * comp * comp
    };
    let steps = (t_end / dt) as usize;
    let mut switches = 0;
    let mut e_ref = None;
    let mut worst: f64 = 0.0;
    for n in 1..=steps {
        let t = n as f64 * dt;
        let flips = solver.step(&[at(t)], &[at(t - dt + THETA * dt)]);
        switches += flips.len();
        let e = energy(&solver, at(t).r);
        if switches > 0 {
            let e0 = *e_ref.get_or_insert(e);
            worst = worst.max((e - e0).abs());
        }
    }
    let e0 = e_ref.expect("the wheel leaves the road");
    // The scale: the potential energy the drop releases.
    let scale = (ms + mu) * G * h;
    let w_hop = ((ks + kt) / mu).sqrt();
    let dissipation = wilson_energy_loss(w_hop, dt, t_end) * scale;
    let v_imp = (2.0 * G * h).sqrt();
    let switching = switches as f64 * 0.5 * kt * (v_imp * dt).powi(2);
    let bound = dissipation + switching;
    eprintln!(
        "energy: {switches} contact changes; worst |E − E0| = {worst:.3e} J of {scale:.1} J \
         (E0 = {e0:.3e}); bound {bound:.3e} J = Wilson {dissipation:.2e} + switching {switching:.2e}"
    );
    assert!(switches >= 4, "{switches}");
    assert!(worst <= bound, "{worst:e} > {bound:e}");
    // With suspension damping the energy does fall: the check can fail.
    let damped = quarter(ks, kt, 5e3);
    let mut s2 = FleetSolver::new(&bridge, &[&damped], dt, &[v0], &[at(0.0)], true);
    let mut e_first = None;
    let mut e_last = 0.0;
    for n in 1..=steps {
        let t = n as f64 * dt;
        let fl = s2.step(&[at(t)], &[at(t - dt + THETA * dt)]);
        let e = energy(&s2, at(t).r);
        if !fl.is_empty() && e_first.is_none() {
            e_first = Some(e);
        }
        e_last = e;
    }
    assert!(e_first.unwrap() - e_last > 100.0 * bound);
}

/// The paper's 20 Hz half-car (K = 1.42e8 N/m, C = 1e4 N s/m) given wheels
/// of 1000 kg per axle on tyres of 1.42e9 N/m (ten times the suspension,
/// so the body modes stay near 20 Hz) crosses the 15 m bridge on a class A
/// road at 2 m/s (Δt = 2.5e-4 s, MODEL.md §4). With linear contact its
/// wheel load goes far below zero (−5.1e5 N against +9.8e4 N static);
/// with unilateral contact the wheels fly (their 199 Hz hop on undamped
/// tyres makes them bounce often) and every wheel load, at every step, is
/// ≥ 0, from the contact law: an airborne wheel carries nothing and a
/// wheel on the road is never pulled (a wheel that touches and leaves
/// within one step ends the step released; see `physics::fleet`).
#[test]
fn twenty_hz_vehicle_keeps_non_negative_wheel_loads() {
    let veh = VehicleSpec {
        stiffness: Some(1.42e8),
        unsprung_mass: Some(1000.0),
        tyre_stiffness: Some(1.42e9),
        ..Default::default()
    }
    .build("")
    .unwrap();
    eprintln!(
        "20 Hz vehicle with wheels, on rigid ground: {:?} Hz",
        veh.frequencies_hz()
    );
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let cs = CrossingSpec {
        dt: 2.5e-4,
        road: RoadSpec {
            class: Some(RoadClass::A),
            seed: 1,
            ..Default::default()
        },
        ..Default::default()
    };
    let lin = simulate(&bridge, &veh, &cs).unwrap();
    let uni = simulate(
        &bridge,
        &veh,
        &CrossingSpec {
            contact: Contact::Unilateral,
            ..cs.clone()
        },
    )
    .unwrap();
    let p: Vec<f64> = veh.axles.iter().map(|a| a.static_load).collect();
    // The recorded wheel load P − F is minus the interaction force F − P.
    let load = |c: &driveby::physics::crossing::Crossing| -> f64 {
        c.contact_force
            .iter()
            .flat_map(|f| f.iter().map(|f| -f))
            .fold(f64::INFINITY, f64::min)
    };
    eprintln!(
        "linear: min wheel load {:.3e} N (static {:.3e}); unilateral: min {:.3e} N over the run, \
         {:.3e} N recorded, {} flights",
        lin.min_wheel_load
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
        p[0],
        uni.min_wheel_load
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
        load(&uni),
        uni.flights.len()
    );
    assert!(lin.min_wheel_load.iter().any(|&l| l < -0.1 * p[0]));
    assert!(!uni.flights.is_empty());
    assert!(load(&uni) >= 0.0, "{}", load(&uni));
    assert!(
        uni.min_wheel_load.iter().all(|&l| l >= -2e-3 * p[0]),
        "{:?}",
        uni.min_wheel_load
    );
}
