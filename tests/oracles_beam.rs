//! The FE beam against independent oracles written here (MODEL.md §2, §6, §9):
//! Type 1 damage (static flexibility by the unit-load method, frequencies by a
//! sine-basis Rayleigh–Ritz solution) and damping (Rayleigh coefficients from
//! the healthy analytic frequencies, logarithmic decrement of a free decay).
//! Nothing here compares against numbers the engine printed earlier.

use std::f64::consts::PI;

use driveby::physics::beam::{self, BeamSpec, Damage, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{parked, Parked};
use driveby::physics::vehicle::{Vehicle, VehicleKind, VehicleSpec, MAX_AXLES, MAX_DOF};
use driveby::physics::wilson::{AxleInput, CoupledSolver, ModalSolver, StepInput};
use nalgebra::DMatrix;

#[path = "common/decay.rs"]
mod decay;
use decay::log_decrement;

/// Damage positions of MODEL.md §6 and "the element at x" on the 15 m,
/// 30-element beam, written out by hand: (position, start, end) in m.
const SITES: [(f64, f64, f64); 2] = [(7.5, 7.5, 8.0), (9.375, 9.0, 9.5)];
const SEVERITIES: [f64; 2] = [0.10, 0.40];

fn span15() -> BeamSpec {
    BeamSpec::preset(Preset::Span15).unwrap()
}

fn damaged(position: f64, severity: f64) -> BeamSpec {
    let mut spec = span15();
    spec.damage = Some(Damage { position, severity });
    spec
}

fn moving_force(p: f64) -> Vehicle {
    VehicleSpec {
        kind: Some(VehicleKind::MovingForce),
        force: Some(p),
        ..Default::default()
    }
    .build("--")
    .unwrap()
}

/// `∫_a^b m(x)² dx` for the bending moment `m` of a unit load at `c` on a
/// simply supported span `l`: `m = x(l − c)/l` left of `c`, `c(l − x)/l` right of it.
fn int_m2(l: f64, c: f64, a: f64, b: f64) -> f64 {
    let (k1, k2) = ((l - c) / l, c / l);
    let left = |a: f64, b: f64| k1 * k1 * (b.powi(3) - a.powi(3)) / 3.0;
    let right = |a: f64, b: f64| k2 * k2 * ((l - a).powi(3) - (l - b).powi(3)) / 3.0;
    if b <= c {
        left(a, b)
    } else if a >= c {
        right(a, b)
    } else {
        left(a, c) + right(c, b)
    }
}

/// Unit-load (virtual work) midspan deflection magnitude under `p` at midspan
/// with EJ reduced to `(1 − s) EJ` on `[a, b]`:
/// `δ = ∫ M m / EJ(x) dx = (p/EJ)[∫_0^L m² + (1/(1 − s) − 1) ∫_a^b m²]`.
fn unit_load_midspan(l: f64, ej: f64, p: f64, a: f64, b: f64, s: f64) -> f64 {
    let c = l / 2.0;
    p / ej * (int_m2(l, c, 0.0, l) + (1.0 / (1.0 - s) - 1.0) * int_m2(l, c, a, b))
}

/// `∫_a^b sin(pπx/L) sin(qπx/L) dx` in closed form.
fn int_sin_sin(l: f64, p: usize, q: usize, a: f64, b: f64) -> f64 {
    let k = |n: usize| n as f64 * PI / l;
    if p == q {
        let kp = k(p);
        let f = |x: f64| x / 2.0 - (2.0 * kp * x).sin() / (4.0 * kp);
        f(b) - f(a)
    } else {
        let (km, kp) = (k(p) - k(q), k(p) + k(q));
        let f = |x: f64| (km * x).sin() / (2.0 * km) - (kp * x).sin() / (2.0 * kp);
        f(b) - f(a)
    }
}

/// Rayleigh–Ritz circular frequencies (rad/s, ascending) of the simply
/// supported beam with EJ reduced by `s` on `[a, b]`, basis `sin(iπx/L)`,
/// i = 1…n: `K_ij = ∫ EJ(x) φ_i'' φ_j''`, `M_ij = µL/2 δ_ij`.
///
/// `K` spans (n)⁴ in scale, so its smallest eigenvalues are computed from
/// `K⁻¹ = D^(−1/2) A⁻¹ D^(−1/2)` with `D = diag K` and `A = D^(−1/2) K D^(−1/2)`
/// (well conditioned): the largest eigenvalues of `K⁻¹` then carry full relative
/// precision, where a direct eigen-solve of `K` loses `cond(K) · ε` (measured:
/// ≈ 5e-7 relative on ω1 at n = 480, a tenth of the extrapolated 10 % shift's accuracy).
fn ritz_omegas(l: f64, ej: f64, mu: f64, damage: Option<(f64, f64, f64)>, n: usize) -> Vec<f64> {
    let k = DMatrix::from_fn(n, n, |i, j| {
        let (p, q) = (i + 1, j + 1);
        let curv = (p as f64 * PI / l).powi(2) * (q as f64 * PI / l).powi(2);
        let mut v = if p == q { l / 2.0 } else { 0.0 };
        if let Some((a, b, s)) = damage {
            v -= s * int_sin_sin(l, p, q, a, b);
        }
        ej * curv * v
    });
    let d: Vec<f64> = (0..n).map(|i| k[(i, i)].sqrt()).collect();
    let a = DMatrix::from_fn(n, n, |i, j| k[(i, j)] / (d[i] * d[j]));
    let ainv = a.cholesky().expect("K is positive definite").inverse();
    let kinv = DMatrix::from_fn(n, n, |i, j| ainv[(i, j)] / (d[i] * d[j]));
    let kinv = (&kinv + kinv.transpose()) * 0.5;
    let m = mu * l / 2.0;
    let mut w: Vec<f64> = kinv
        .symmetric_eigenvalues()
        .iter()
        .map(|g| (1.0 / (m * g)).sqrt())
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

/// Ritz frequencies extrapolated to n → ∞ from n = 240 and 480.
///
/// With EJ jumping at the ends of the damaged element the exact curvature jumps
/// there, its sine coefficients decay only like 1/i, and the Ritz frequency (an
/// upper bound) converges like 1/n: measured, the shift's error halves per
/// doubling (1.0 %, 0.52 %, 0.26 %, 0.13 % of the shift at n = 60…480 for 10 %
/// damage; 4.5 % … 0.62 % for 40 %). Richardson's `2 f(2n) − f(n)` removes the
/// 1/n term; the residual then falls 4× per doubling, to ≤ 1.5e-4 of the shift
/// at (240, 480). Sizes are multiples of 60 because the damaged element's ends
/// are multiples of L/30, so the phases `iπa/L` repeat every 60 terms and each
/// size holds whole periods of the oscillating part of the tail.
fn ritz_extrapolated(l: f64, ej: f64, mu: f64, damage: (f64, f64, f64)) -> [f64; 2] {
    let lo = ritz_omegas(l, ej, mu, Some(damage), 240);
    let hi = ritz_omegas(l, ej, mu, Some(damage), 480);
    [2.0 * hi[0] - lo[0], 2.0 * hi[1] - lo[1]]
}

/// The midspan static deflection of the parked moving force on every damaged
/// beam of MODEL.md §6 (10 % and 40 % at L/2 and 5L/8) equals the unit-load
/// closed form `δ = ∫ M m / EJ(x) dx` written here; half the severity is far off.
#[test]
fn damaged_static_deflection_matches_unit_load() {
    let p = 100e3;
    let veh = moving_force(p);
    let healthy = span15();
    let (l, ej) = (healthy.span, healthy.ej);
    // Settle: the slowest decay is mode 1's, time constant 1/(ξ ω1) ≈ 0.94 s;
    // 30 s leave e^(−32) ≈ 1e-14 of the initial overshoot (itself ≈ the static value).
    let w1 = 2.0 * PI * healthy.analytic_frequency(1);
    let tc = 1.0 / (healthy.damping * w1);
    let duration = 30.0;
    assert!(duration / tc > 30.0, "settling time {tc} s");
    for (pos, a, b) in SITES {
        for s in SEVERITIES {
            let spec = damaged(pos, s);
            assert_eq!(spec.damaged_element_range(), Some((a, b)));
            let bridge = BridgeModel::new(&spec);
            let Parked { mid_disp, .. } = parked(&bridge, &veh, l / 2.0, duration, 1e-3).unwrap();
            let want = -unit_load_midspan(l, ej, p, a, b, s);
            let half = -unit_load_midspan(l, ej, p, a, b, s / 2.0);
            let healthy_d = -unit_load_midspan(l, ej, p, a, b, 0.0);
            let err = (mid_disp - want).abs() / want.abs();
            let half_gap = (half - want).abs() / want.abs();
            eprintln!(
                "static, {s} at {pos} m: FE {mid_disp:.12e} vs unit load {want:.12e}, rel err {err:.2e}; \
                 damage effect {:.3e}, half-severity gap {half_gap:.3e}",
                (want - healthy_d).abs() / healthy_d.abs()
            );
            // Hermitian cubics are nodally exact for a nodal point load with
            // piecewise-constant EJ and settling leaves ≈ 1e-14, so what remains
            // is rounding in the modal basis (K's condition number ≈ 1e7): measured
            // 3e-12 to 6e-10 (the same at 20 s and 30 s, i.e. not a settling
            // residue); 1e-8 leaves a margin of 15.
            assert!(err < 1e-8, "{s} at {pos}: {mid_disp} vs {want} ({err:e})");
            // Half severity differs by ≥ 0.34 % (measured), > 3e5 tolerances away.
            assert!(
                half_gap > 1e3 * 1e-8,
                "half severity indistinguishable: {half_gap}"
            );
            assert!((mid_disp - half).abs() / half.abs() > 1e3 * 1e-8);
        }
    }
}

/// The damaged beam's first two frequencies against the sine-basis
/// Rayleigh–Ritz solution written here (Richardson-extrapolated): the relative
/// shift `(f_damaged − f_healthy)/f_healthy` of the FE model within 0.1 % of the
/// Ritz shift (half severity's shift is 38–48 % of it), and f1, f2 within 1e-5,
/// for `natural_frequencies` and for the `BridgeModel` the solver uses.
#[test]
fn damaged_frequencies_match_rayleigh_ritz() {
    let healthy = span15();
    let (l, ej, mu) = (healthy.span, healthy.ej, healthy.mu);
    let fe_h = beam::natural_frequencies(&healthy).unwrap();
    // The sine basis is exact for the uniform beam: Ritz's healthy values are f_n.
    let f_h = [healthy.analytic_frequency(1), healthy.analytic_frequency(2)];
    let disc = [fe_h[0] / f_h[0] - 1.0, fe_h[1] / f_h[1] - 1.0];
    eprintln!(
        "healthy FE discretisation error: f1 {:.2e}, f2 {:.2e}",
        disc[0], disc[1]
    );
    assert!(disc[0].abs() < 1e-6 && disc[1].abs() < 1e-5, "{disc:?}");
    for (pos, a, b) in SITES {
        for s in SEVERITIES {
            let spec = damaged(pos, s);
            let fe = beam::natural_frequencies(&spec).unwrap();
            let solver_f = BridgeModel::new(&spec).frequencies_hz();
            let ritz = ritz_extrapolated(l, ej, mu, (a, b, s)).map(|w| w / (2.0 * PI));
            let ritz_half = ritz_extrapolated(l, ej, mu, (a, b, s / 2.0)).map(|w| w / (2.0 * PI));
            for (what, f) in [("natural_frequencies", &fe), ("BridgeModel", &solver_f)] {
                for m in 0..2 {
                    let shift_fe = f[m] / fe_h[m] - 1.0;
                    let shift_ritz = ritz[m] / f_h[m] - 1.0;
                    let shift_half = ritz_half[m] / f_h[m] - 1.0;
                    let rel = (shift_fe - shift_ritz).abs() / shift_ritz.abs();
                    let rel_half = (shift_fe - shift_half).abs() / shift_half.abs();
                    let ferr = (f[m] / ritz[m] - 1.0).abs();
                    eprintln!(
                        "{what}, {s} at {pos} m, mode {}: f {:.6} Hz vs Ritz {:.6} ({ferr:.2e}); \
                         shift FE {shift_fe:.6e} vs Ritz {shift_ritz:.6e} ({rel:.2e} of it); \
                         vs half-severity Ritz shift {shift_half:.6e} ({rel_half:.2e})",
                        m + 1,
                        f[m],
                        ritz[m]
                    );
                    // Ritz residual ≤ 1.5e-4 of the shift (see `ritz_extrapolated`),
                    // FE error ≈ 1e-7 of f: 1e-3 of the shift is a 6× margin.
                    assert!(
                        rel < 1e-3,
                        "{what} mode {}: shift {shift_fe} vs {shift_ritz}",
                        m + 1
                    );
                    // Half severity's Ritz shift is 38–48 % of the full one, so the
                    // FE shift is ≥ 1.1 times it away from it (measured).
                    assert!(rel_half > 0.3, "half severity passes: {rel_half}");
                    // f itself: Ritz residual ≤ 1.5e-4 × 2.1 % ≈ 3e-6 plus the
                    // FE discretisation error (≤ 1.4e-6, measured above).
                    assert!(
                        ferr < 1e-5,
                        "{what} mode {}: {} vs {}",
                        m + 1,
                        f[m],
                        ritz[m]
                    );
                }
            }
        }
    }
}

/// Analytic healthy circular frequencies ω_n = (nπ/L)²√(EJ/µ) (rad/s), n = 1, 2.
fn analytic_omegas(spec: &BeamSpec) -> [f64; 2] {
    [1, 2].map(|n| 2.0 * PI * spec.analytic_frequency(n))
}

/// Paper Eq. 4: Rayleigh α (1/s), β (s) giving ξ at ω1, ω2, written out here.
fn rayleigh_oracle(xi: f64, w: [f64; 2]) -> (f64, f64) {
    (
        2.0 * xi * w[0] * w[1] / (w[0] + w[1]),
        2.0 * xi / (w[0] + w[1]),
    )
}

/// Free decay after a step load: a moving force `p` parked at L/4 from t = 0
/// on the beam at rest, stepped with the [`ModalSolver`] at `dt` for
/// `duration`. Returns, per step, the sine projections
/// `y_j(t) = (2/L) ∫ w(x, t) sin(jπx/L) dx` for j = 1, 2 (3-point Gauss per
/// element: the FE deflection is a cubic on each element, so the quadrature
/// error is that of cubic × sine, ≈ 1e-12 relative).
fn free_decay(spec: &BeamSpec, p: f64, dt: f64, duration: f64) -> [Vec<f64>; 2] {
    let bridge = BridgeModel::new(spec);
    let veh = moving_force(p);
    let l = spec.span;
    let mut at = [AxleInput::default(); MAX_AXLES];
    at[0].x = l / 4.0;
    let mut solver = ModalSolver::new(&bridge, &veh, dt, [0.0; MAX_DOF], &at);
    let input = StepInput { next: at, tau: at };
    let panels = 30;
    let h = l / panels as f64;
    let g = (0.6f64).sqrt();
    let mut quad = Vec::new(); // (x, weight·(2/L) sin(πx/L), weight·(2/L) sin(2πx/L))
    for e in 0..panels {
        let c = (e as f64 + 0.5) * h;
        for (u, w) in [(-g, 5.0 / 9.0), (0.0, 8.0 / 9.0), (g, 5.0 / 9.0)] {
            let x = c + u * h / 2.0;
            let wt = w * h / 2.0 * 2.0 / l;
            quad.push((x, wt * (PI * x / l).sin(), wt * (2.0 * PI * x / l).sin()));
        }
    }
    let steps = (duration / dt).round() as usize;
    let mut y = [Vec::with_capacity(steps), Vec::with_capacity(steps)];
    for _ in 0..steps {
        solver.step(&input);
        let (mut y1, mut y2) = (0.0, 0.0);
        for &(x, s1, s2) in &quad {
            let w = solver.bridge_response(x).0;
            y1 += s1 * w;
            y2 += s2 * w;
        }
        y[0].push(y1);
        y[1].push(y2);
    }
    y
}

/// Step of the free-decay runs (s). Wilson-θ perturbs a mode by terms in
/// ωΔt (3.6e-3 for mode 1, 1.4e-2 for mode 2 of the 15 m beam): measured, its
/// own numerical damping (ξ = 0 run) is 4e-9 (mode 1) and 2.6e-7 (mode 2),
/// the (ωΔt)³ law with coefficient ≈ 0.09, and the physical ξ comes out
/// low by ≈ 0.56 (ωΔt)² ξ (7e-6 and 1.1e-4 relative).
const DECAY_DT: f64 = 1e-4;

/// Measured (ξ1, ω1, ξ2, ω2) of a step-load free decay: mode 1 from 2 to 12
/// of its periods (after the start-up, the faster modes have decayed out of
/// the projection), mode 2 from 2 to 22 of its periods; 2.2 s in all.
fn measured_damping(spec: &BeamSpec) -> (f64, f64, f64, f64) {
    let w = analytic_omegas(spec);
    let (t1, t2) = (2.0 * PI / w[0], 2.0 * PI / w[1]);
    let y = free_decay(spec, 100e3, DECAY_DT, 12.2 * t1);
    let (x1, o1) = log_decrement(&y[0], DECAY_DT, 2.0 * t1, 12.0 * t1);
    let (x2, o2) = log_decrement(&y[1], DECAY_DT, 2.0 * t2, 22.0 * t2);
    (x1, o1, x2, o2)
}

/// Tolerance on a measured ξ, relative: the Wilson-θ bias at mode 2 is
/// 1.1e-4 (see [`DECAY_DT`]), the extremum refinement and sine-projection
/// leakage are below 1e-6; 1e-3 leaves a margin of 9 and is still 13× finer
/// than the healthy-vs-damaged Rayleigh effect checked below.
const XI_TOL: f64 = 1e-3;

/// Free decay of the healthy 15 m beam at its preset ξ = 3 %: the logarithmic
/// decrement of sine-projected modes 1 and 2 gives ξ_j = δ/√(4π² + δ²) = ξ
/// (Rayleigh fits ξ exactly at modes 1 and 2), and the decay period gives the
/// analytic ω_j. With ξ = 0 the measured ratio is Wilson-θ's numerical damping.
#[test]
fn free_decay_matches_rayleigh_ratio() {
    let mut undamped = span15();
    undamped.damping = 0.0;
    let (n1, _, n2, _) = measured_damping(&undamped);
    eprintln!("numerical damping at dt = {DECAY_DT} s: mode 1 {n1:.2e}, mode 2 {n2:.2e}");
    // Negligible next to XI_TOL × 1 % = 1e-5.
    assert!(n1.abs() < 1e-7 && n2.abs() < 2e-6, "{n1} {n2}");

    let spec = span15();
    assert_eq!(spec.damping, 0.03);
    let w = analytic_omegas(&spec);
    let (x1, o1, x2, o2) = measured_damping(&spec);
    let (e1, e2) = ((x1 / 0.03 - 1.0).abs(), (x2 / 0.03 - 1.0).abs());
    let (f1, f2) = ((o1 / w[0] - 1.0).abs(), (o2 / w[1] - 1.0).abs());
    eprintln!(
        "ξ = 3 %: mode 1 ξ {x1:.7} (rel err {e1:.2e}), ω {o1:.5} ({f1:.2e}); \
         mode 2 ξ {x2:.7} ({e2:.2e}), ω {o2:.5} ({f2:.2e})"
    );
    assert!(e1 < XI_TOL && e2 < XI_TOL, "ξ measured {x1}, {x2}");
    // Decay frequency: FE error ≤ 1.4e-6 plus Wilson's period elongation
    // ≈ 0.18 (ωΔt)² (2.3e-6, 3.7e-5 measured); 1e-4 bounds both.
    assert!(f1 < 1e-4 && f2 < 1e-4, "ω measured {o1}, {o2} vs {w:?}");
}

/// Damage Type 2 (MODEL.md §6): at ξ = 1 % and 5 % the measured decay of
/// modes 1 and 2 follows the requested ratio.
#[test]
fn free_decay_follows_type2_damping() {
    for xi in [0.01, 0.05] {
        let mut spec = span15();
        spec.damping = xi;
        let (x1, _, x2, _) = measured_damping(&spec);
        let (e1, e2) = ((x1 / xi - 1.0).abs(), (x2 / xi - 1.0).abs());
        eprintln!("ξ = {xi}: mode 1 {x1:.7} (rel err {e1:.2e}), mode 2 {x2:.7} ({e2:.2e})");
        assert!(e1 < XI_TOL && e2 < XI_TOL, "ξ = {xi}: measured {x1}, {x2}");
    }
}

/// Rayleigh α, β of a damaged beam (40 % at L/2 and at 5L/8) come from the
/// healthy beam (MODEL.md §6): they equal paper Eq. 4 at the analytic healthy
/// ω1, ω2 to within the healthy FE discretisation error, and differ from Eq. 4
/// at the damaged beam's ω1, ω2 (Ritz, written here) by far more.
#[test]
fn rayleigh_coefficients_come_from_healthy_beam() {
    for (pos, a, b) in SITES {
        let s = 0.40;
        let spec = damaged(pos, s);
        let xi = spec.damping;
        let (al, be) = BridgeModel::new(&spec).rayleigh;
        let (ah, bh) = rayleigh_oracle(xi, analytic_omegas(&spec));
        let ritz = ritz_extrapolated(spec.span, spec.ej, spec.mu, (a, b, s));
        let (ad, bd) = rayleigh_oracle(xi, ritz);
        let (ea, eb) = ((al / ah - 1.0).abs(), (be / bh - 1.0).abs());
        let (da, db) = ((ad / ah - 1.0).abs(), (bd / bh - 1.0).abs());
        eprintln!(
            "40 % at {pos} m: α {al:.6} vs healthy {ah:.6} ({ea:.2e}), damaged-beam {ad:.6} ({da:.2e}); \
             β {be:.6e} vs {bh:.6e} ({eb:.2e}), damaged-beam {bd:.6e} ({db:.2e})"
        );
        // FE ω1, ω2 of the healthy 30-element beam are within 1.4e-6 of the
        // analytic ones, so α, β are too (measured ≤ 1.1e-6); 1e-5 is a margin of 9.
        let tol = 1e-5;
        assert!(ea < tol && eb < tol, "α {al} β {be} vs {ah} {bh}");
        // The damaged-beam coefficients differ by ≥ 0.3 %, 300 tolerances.
        assert!(da > 100.0 * tol && db > 100.0 * tol, "{da} {db}");
        assert!((al / ad - 1.0).abs() > 100.0 * tol && (be / bd - 1.0).abs() > 100.0 * tol);
    }
}

/// Free decay of the damaged beam (40 % at L/2, ξ = 3 %): C = α_h M + β_h K_damaged
/// with the healthy α_h, β_h, so mode 1 decays with ξ1 = (α_h/ω1d + β_h ω1d)/2
/// at the damaged ω1d (Ritz, written here), ≈ 1.3 % above ξ, not ξ itself.
#[test]
fn damaged_free_decay_uses_healthy_rayleigh() {
    let (pos, a, b) = SITES[0];
    let s = 0.40;
    let spec = damaged(pos, s);
    let xi = spec.damping;
    let (ah, bh) = rayleigh_oracle(xi, analytic_omegas(&spec));
    let w1d = ritz_extrapolated(spec.span, spec.ej, spec.mu, (a, b, s))[0];
    let want = 0.5 * (ah / w1d + bh * w1d);
    let (x1, o1, _, _) = measured_damping(&spec);
    let err = (x1 / want - 1.0).abs();
    let off = (want / xi - 1.0).abs();
    eprintln!(
        "damaged ξ1: measured {x1:.7} vs healthy-Rayleigh {want:.7} (rel err {err:.2e}); \
         ξ itself is {off:.2e} away; ω1 {o1:.5} vs Ritz {w1d:.5}"
    );
    assert!(err < XI_TOL, "measured {x1} vs {want}");
    assert!(off > 5.0 * XI_TOL, "oracle indistinguishable from ξ: {off}");
    assert!(
        (x1 / xi - 1.0).abs() > 5.0 * XI_TOL,
        "decays with ξ = {xi} itself: {x1}"
    );
    // The decay frequency is the damaged one (Ritz residual 3e-6, Wilson 2.3e-6).
    assert!((o1 / w1d - 1.0).abs() < 1e-4, "{o1} vs {w1d}");
}
