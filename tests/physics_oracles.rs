//! The physics core against the analytic oracles of MODEL.md §9. Nothing here
//! compares against numbers the engine printed earlier.

use std::f64::consts::PI;

use driveby::physics::beam::{self, BeamSpec, Damage, Preset, G};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate, simulate_with, CrossingSpec, SolverKind};
use driveby::physics::road::{RoadClass, RoadSpec};
use driveby::physics::vehicle::{VehicleKind, VehicleSpec, LAB_VEHICLES};

fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

/// FE frequencies of the Table 1 beams within 0.2 % of f_n = (n²π/2L²)√(EJ/µ),
/// n = 1…3, at the default element count; and converged to 0.1 % already at 10.
#[test]
fn table1_frequencies_match_analytic() {
    for p in [Preset::Span15, Preset::Span25, Preset::Span35] {
        let spec = BeamSpec::preset(p).unwrap();
        let f = beam::natural_frequencies(&spec).unwrap();
        for n in 1..=3 {
            let fa = spec.analytic_frequency(n);
            let err = (f[n - 1] - fa).abs() / fa;
            assert!(
                err < 2e-3,
                "{p:?} mode {n}: FE {} vs analytic {fa} ({err:e})",
                f[n - 1]
            );
            assert!(
                err < 1e-4,
                "default mesh not converged: {p:?} mode {n} err {err:e}"
            );
        }
        let mut coarse = spec.clone();
        coarse.elements = 10;
        let fc = beam::natural_frequencies(&coarse).unwrap();
        for n in 1..=3 {
            let fa = spec.analytic_frequency(n);
            assert!((fc[n - 1] - fa).abs() / fa < 1e-3, "10 elements, mode {n}");
        }
    }
    // Paper Table 1 column: 5.66, 4.09, 3.01 Hz (rounded).
    let f15 = beam::natural_frequencies(&BeamSpec::preset(Preset::Span15).unwrap()).unwrap()[0];
    assert!((f15 - 5.66).abs() < 0.01);
}

/// Frýba's moving-force solution on the undamped beam (MODEL.md §9), midspan
/// deflection over the crossing within 1 % relative L2.
#[test]
fn moving_force_matches_fryba() {
    let mut spec = BeamSpec::preset(Preset::Span15).unwrap();
    spec.damping = 0.0;
    let bridge = BridgeModel::new(&spec);
    let p = 100e3;
    let veh = VehicleSpec {
        kind: Some(VehicleKind::MovingForce),
        force: Some(p),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    for c in [2.0, 10.0, 30.0] {
        let cs = CrossingSpec {
            speed: c,
            dt: 5e-4,
            fs: 200.0,
            ..Default::default()
        };
        let out = simulate(&bridge, &veh, &cs).unwrap();
        let (l, ej, mu) = (spec.span, spec.ej, spec.mu);
        let fryba: Vec<f64> = out
            .t
            .iter()
            .filter(|&&t| t <= l / c)
            .map(|&t| {
                (1..=60)
                    .map(|j| {
                        let jf = j as f64;
                        let w = (jf * PI / l).powi(2) * (ej / mu).sqrt();
                        let om = jf * PI * c / l;
                        let r = om / w;
                        -(2.0 * p * l.powi(3) / (jf.powi(4) * PI.powi(4) * ej))
                            * ((om * t).sin() - r * (w * t).sin())
                            / (1.0 - r * r)
                            * (jf * PI / 2.0).sin()
                    })
                    .sum()
            })
            .collect();
        let got = &out.mid_disp[..fryba.len()];
        let e = rel_l2(got, &fryba);
        eprintln!("Fryba c = {c} m/s: relative L2 error {e:.2e}");
        assert!(e < 0.01, "c = {c}: {e}");
    }
}

/// A vehicle parked on the bridge settles to the static deflection: P L³/(48 EJ)
/// for one load at midspan; P a(3L² − 4a²)/(48 EJ) per load at distance a from
/// its nearer support (both axles of the half-car straddling midspan).
#[test]
fn parked_vehicle_settles_to_static_deflection() {
    let spec = BeamSpec::preset(Preset::Span15).unwrap();
    let bridge = BridgeModel::new(&spec);
    let (l, ej) = (spec.span, spec.ej);
    // Damped suspension so the vehicle settles too.
    let sm = VehicleSpec {
        kind: Some(VehicleKind::SprungMass),
        damping: Some(2e4),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    let w = driveby::physics::crossing::parked(&bridge, &sm, l / 2.0, 40.0, 1e-3)
        .unwrap()
        .mid_disp;
    let p = sm.weight();
    let want = -p * l.powi(3) / (48.0 * ej);
    assert!(
        (w - want).abs() / want.abs() < 1e-3,
        "sprung mass: {w} vs {want}"
    );

    let hc = VehicleSpec::default().build("--").unwrap();
    let d = 2.375;
    let w = driveby::physics::crossing::parked(&bridge, &hc, l / 2.0 + d, 40.0, 1e-3)
        .unwrap()
        .mid_disp;
    let a = l / 2.0 - d;
    let per = |pi: f64| pi * a * (3.0 * l * l - 4.0 * a * a) / (48.0 * ej);
    let want = -(per(hc.axles[0].static_load) + per(hc.axles[1].static_load));
    assert!(
        (w - want).abs() / want.abs() < 1e-3,
        "half-car: {w} vs {want}"
    );
}

/// The paper half-car's bounce √(ΣK/m)/2π = 2.00 Hz and pitch √(ΣK D²/I)/2π = 1.98 Hz
/// (MODEL.md §1), and the 20 Hz variant.
#[test]
fn halfcar_frequencies() {
    let hc = VehicleSpec::default().build("--").unwrap();
    let f = hc.frequencies_hz();
    let bounce = (2.0 * 1.42e6 / 18_000.0f64).sqrt() / (2.0 * PI);
    let pitch = (2.0 * 1.42e6 * 2.375f64.powi(2) / 103_840.0).sqrt() / (2.0 * PI);
    assert!((f[0] - pitch).abs() / pitch < 1e-9, "{f:?}");
    assert!((f[1] - bounce).abs() / bounce < 1e-9, "{f:?}");
    assert!((bounce - 2.00).abs() < 0.005 && (pitch - 1.98).abs() < 0.005);
    let stiff = VehicleSpec {
        stiffness: Some(1.42e8),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    assert!((stiff.frequencies_hz()[1] - 20.0).abs() < 0.05);
}

/// Laboratory vehicles against Table 2 (MODEL.md §7). V1 and V3 match both
/// frequencies within 1 %; V2's tabulated bounce (3.62 Hz) does not follow
/// from its own masses and stiffnesses, which give √(ΣK/m)/2π = 3.71 Hz.
#[test]
fn lab_vehicles_against_table2() {
    for (i, kind) in [VehicleKind::LabV1, VehicleKind::LabV2, VehicleKind::LabV3]
        .into_iter()
        .enumerate()
    {
        let v = VehicleSpec {
            kind: Some(kind),
            ..Default::default()
        }
        .build("--")
        .unwrap();
        let f = v.frequencies_hz();
        let t = &LAB_VEHICLES[i];
        let (bounce, pitch) = (f[0], f[1]);
        let uncoupled = ((t.k[0] + t.k[1]) / (t.masses[0] + t.masses[1])).sqrt() / (2.0 * PI);
        assert!(
            (bounce - uncoupled).abs() / uncoupled < 0.01,
            "{kind:?} bounce {bounce} vs {uncoupled}"
        );
        assert!(
            (pitch - t.pitch_hz).abs() / t.pitch_hz < 0.01,
            "{kind:?} pitch {pitch}"
        );
        if kind == VehicleKind::LabV2 {
            assert!((bounce - 3.71).abs() < 0.01, "V2 bounce {bounce}");
            assert!(
                (bounce - t.bounce_hz).abs() / t.bounce_hz > 0.02,
                "V2 discrepancy vanished?"
            );
        } else {
            assert!(
                (bounce - t.bounce_hz).abs() / t.bounce_hz < 0.01,
                "{kind:?} bounce {bounce}"
            );
        }
        assert!((v.weight() - (t.masses[0] + t.masses[1]) * G).abs() < 1e-9);
    }
}

/// A sprung mass (5750 kg, 1.595e6 N/m) crossing the 25 m beam at 25 m/s
/// against an independent solution written here: the analytic sine modes of
/// the beam (10 modes), the vehicle DOF, integrated by classical RK4 at a
/// fine step. Midspan deflection and vehicle acceleration within 2 % (relative L2).
#[test]
fn sprung_mass_matches_independent_modal_solution() {
    let mut spec = BeamSpec::preset(Preset::Span25).unwrap();
    spec.damping = 0.0;
    let bridge = BridgeModel::new(&spec);
    let (mv, kv) = (5750.0, 1.595e6);
    let veh = VehicleSpec {
        kind: Some(VehicleKind::SprungMass),
        mass: Some(mv),
        stiffness: Some(kv),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    let c = 25.0;
    let out = simulate(
        &bridge,
        &veh,
        &CrossingSpec {
            speed: c,
            dt: 2.5e-4,
            fs: 200.0,
            ..Default::default()
        },
    )
    .unwrap();

    // Independent model: state [y, ẏ, q_1..q_n, q̇_1..q̇_n], modal mass µL/2.
    let (l, ej, mu) = (spec.span, spec.ej, spec.mu);
    let nm = 10;
    let p = mv * G;
    let omega: Vec<f64> = (1..=nm)
        .map(|j| (j as f64 * PI / l).powi(2) * (ej / mu).sqrt())
        .collect();
    let deriv = |t: f64, s: &[f64]| -> Vec<f64> {
        let x = c * t;
        let on = (0.0..=l).contains(&x);
        let phi: Vec<f64> = (1..=nm)
            .map(|j| {
                if on {
                    (j as f64 * PI * x / l).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let w: f64 = (0..nm).map(|j| phi[j] * s[2 + j]).sum();
        let f = kv * (s[0] - w); // suspension force, upwards on the beam
        let mut d = vec![0.0; s.len()];
        d[0] = s[1];
        d[1] = -f / mv;
        for j in 0..nm {
            d[2 + j] = s[2 + nm + j];
            d[2 + nm + j] = -omega[j].powi(2) * s[2 + j] + 2.0 / (mu * l) * phi[j] * (f - p);
        }
        d
    };
    let h: f64 = 1e-5;
    let mut s = vec![0.0; 2 + 2 * nm];
    let mut t = 0.0;
    let mut ref_disp = Vec::new();
    let mut ref_acc = Vec::new();
    let every = (1.0 / (200.0 * h)).round() as usize;
    let n_out = out.t.len();
    let mut k = 0usize;
    loop {
        if k.is_multiple_of(every) {
            let mid: f64 = (0..nm)
                .map(|j| ((j + 1) as f64 * PI / 2.0).sin() * s[2 + j])
                .sum();
            ref_disp.push(mid);
            ref_acc.push(deriv(t, &s)[1]);
            if ref_disp.len() == n_out {
                break;
            }
        }
        let k1 = deriv(t, &s);
        let s2: Vec<f64> = s.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = deriv(t + 0.5 * h, &s2);
        let s3: Vec<f64> = s.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = deriv(t + 0.5 * h, &s3);
        let s4: Vec<f64> = s.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = deriv(t + h, &s4);
        for i in 0..s.len() {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
        k += 1;
    }
    // Compare while the vehicle is on the bridge.
    let on = out.t.iter().filter(|&&t| t <= l / c).count();
    let ed = rel_l2(&out.mid_disp[..on], &ref_disp[..on]);
    let ea = rel_l2(&out.axle_acc[0][..on], &ref_acc[..on]);
    eprintln!(
        "sprung mass vs modal RK4: midspan deflection {ed:.2e}, vehicle acceleration {ea:.2e}"
    );
    assert!(ed < 0.02 && ea < 0.02, "deflection {ed}, acceleration {ea}");
}

/// Halving Δt converges at second order (Wilson-θ): successive differences
/// shrink by about 4×.
#[test]
fn converges_as_dt_halves() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let veh = VehicleSpec::default().build("--").unwrap();
    let run = |dt: f64| {
        let cs = CrossingSpec {
            speed: 10.0,
            dt,
            fs: 100.0,
            ..Default::default()
        };
        simulate(&bridge, &veh, &cs).unwrap()
    };
    let r: Vec<_> = [2e-3, 1e-3, 5e-4, 2.5e-4].into_iter().map(run).collect();
    let diff = |a: &[f64], b: &[f64]| rel_l2(a, b);
    let e1 = diff(&r[0].axle_acc[0], &r[1].axle_acc[0]);
    let e2 = diff(&r[1].axle_acc[0], &r[2].axle_acc[0]);
    let e3 = diff(&r[2].axle_acc[0], &r[3].axle_acc[0]);
    let m1 = diff(&r[0].mid_disp, &r[1].mid_disp);
    let m2 = diff(&r[1].mid_disp, &r[2].mid_disp);
    let m3 = diff(&r[2].mid_disp, &r[3].mid_disp);
    eprintln!(
        "axle acc successive diffs {e1:.2e} {e2:.2e} {e3:.2e}; midspan {m1:.2e} {m2:.2e} {m3:.2e};"
    );
    assert!(
        e2 < e1 / 3.0 && e3 < e2 / 3.0,
        "axle acceleration not converging: {e1} {e2} {e3}"
    );
    assert!(
        m2 < m1 / 3.0 && m3 < m2 / 3.0,
        "midspan deflection not converging: {m1} {m2} {m3}"
    );
    assert!(e3 < 1e-3);
}

/// The same seed gives bit-identical output; another seed a different road.
#[test]
fn same_seed_bit_identical() {
    let bridge = BridgeModel::new(&BeamSpec::preset(Preset::Span15).unwrap());
    let veh = VehicleSpec::default().build("--").unwrap();
    let cs = |seed| CrossingSpec {
        speed: 10.0,
        road: RoadSpec {
            class: Some(RoadClass::A),
            seed,
            ..Default::default()
        },
        ..Default::default()
    };
    let a = simulate(&bridge, &veh, &cs(7)).unwrap();
    let b = simulate(&bridge, &veh, &cs(7)).unwrap();
    let c = simulate(&bridge, &veh, &cs(8)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.axle_acc, c.axle_acc);
}

/// The structured modal solver and the dense refactorising solver integrate
/// the same equations, so they agree to rounding (a change of basis).
#[test]
fn modal_solver_equals_dense_solver() {
    let mut spec = BeamSpec::preset(Preset::Span15).unwrap();
    spec.elements = 12;
    spec.damage = Some(Damage {
        position: 7.5,
        severity: 0.4,
    });
    let bridge = BridgeModel::new(&spec);
    let veh = VehicleSpec::default().build("--").unwrap();
    let cs = CrossingSpec {
        speed: 20.0,
        road: RoadSpec {
            class: Some(RoadClass::B),
            seed: 3,
            ..Default::default()
        },
        approach: Some(5.0),
        ..Default::default()
    };
    let a = simulate_with(&bridge, &veh, &cs, SolverKind::Modal).unwrap();
    let b = simulate_with(&bridge, &veh, &cs, SolverKind::Dense).unwrap();
    for (x, y) in [
        (&a.mid_disp, &b.mid_disp),
        (&a.axle_acc[0], &b.axle_acc[0]),
        (&a.axle_acc[1], &b.axle_acc[1]),
        (&a.contact_force[1], &b.contact_force[1]),
    ] {
        let e = rel_l2(x, y);
        assert!(e < 1e-8, "modal vs dense: {e}");
    }
}

/// Quarter-car on rigid ground: the two roots of the 2-DOF characteristic
/// equation m_s m_u ω⁴ − (m_s(k_s + k_t) + m_u k_s) ω² + k_s k_t = 0.
#[test]
fn quarter_car_frequencies() {
    let v = VehicleSpec {
        kind: Some(VehicleKind::QuarterCar),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    let (ms, mu, ks, kt) = (v.mass[0][0], v.mass[1][1], v.k_int[0][0], v.axles[0].k);
    let b = ms * (ks + kt) + mu * ks;
    let disc = (b * b - 4.0 * ms * mu * ks * kt).sqrt();
    let w2 = [(b - disc) / (2.0 * ms * mu), (b + disc) / (2.0 * ms * mu)];
    let f = v.frequencies_hz();
    for (got, w2) in f.iter().zip(w2) {
        let want = w2.sqrt() / (2.0 * PI);
        assert!((got - want).abs() / want < 1e-9, "{got} vs {want}");
    }
    // And it settles to the static deflection under its full weight.
    let spec = BeamSpec::preset(Preset::Span15).unwrap();
    let bridge = BridgeModel::new(&spec);
    let mut damped = v.clone();
    damped.axles[0].c = 2e4;
    let w = driveby::physics::crossing::parked(&bridge, &damped, spec.span / 2.0, 40.0, 1e-3)
        .unwrap()
        .mid_disp;
    let want = -v.weight() * spec.span.powi(3) / (48.0 * spec.ej);
    assert!((w - want).abs() / want.abs() < 1e-3, "{w} vs {want}");
}
