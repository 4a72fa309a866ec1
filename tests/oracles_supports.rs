//! Beams with supports anywhere and damage lists (issue 16) against
//! oracles written here: the exact frequency equation of a continuous
//! Euler–Bernoulli beam (transfer matrices of Krylov functions), the
//! rigid-body modes of a beam on soft springs, the clamped–clamped beam,
//! and equivalences between damage forms. Nothing is compared with
//! numbers the engine printed earlier.

use std::f64::consts::PI;
use std::sync::Arc;

use driveby::physics::beam::{self, BeamSpec, Damage, Preset};
use driveby::physics::bridge::BridgeModel;
use driveby::physics::crossing::{simulate, CrossingSpec};
use driveby::physics::damage::{DamageItem, EjProfile};
use driveby::physics::supports::{Restraint, Support};
use driveby::physics::vehicle::VehicleSpec;

fn span15() -> BeamSpec {
    BeamSpec::preset(Preset::Span15).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Krylov functions S, T, U, V of z = βx: the solution of w'''' = β⁴w is
/// `w = w0 S + w0'/β T + w0''/β² U + w0'''/β³ V` and S' = βV, T' = βS, U' = βT, V' = βU.
fn krylov(z: f64) -> [f64; 4] {
    let (ch, sh, c, s) = (z.cosh(), z.sinh(), z.cos(), z.sin());
    [
        (ch + c) / 2.0,
        (sh + s) / 2.0,
        (ch - c) / 2.0,
        (sh - s) / 2.0,
    ]
}

/// Transfer matrix of the state (w, w', w'', w''') over a length x of a
/// uniform beam at wavenumber β.
fn transfer(beta: f64, x: f64) -> [[f64; 4]; 4] {
    let [s, t, u, v] = krylov(beta * x);
    let b = beta;
    [
        [s, t / b, u / (b * b), v / (b * b * b)],
        [b * v, s, t / b, u / (b * b)],
        [b * b * u, b * v, s, t / b],
        [b * b * b * t, b * b * u, b * v, s],
    ]
}

fn det(mut a: Vec<Vec<f64>>) -> f64 {
    let n = a.len();
    let mut d = 1.0;
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            d = -d;
        }
        d *= a[c][c];
        let pivot = a[c].clone();
        for row in a.iter_mut().skip(c + 1) {
            let f = row[c] / pivot[c];
            for (x, p) in row.iter_mut().zip(&pivot).skip(c) {
                *x -= f * p;
            }
        }
    }
    d
}

/// Frequency determinant of a continuous beam over `spans` (m), pinned at
/// every span end: unknowns w'(0), w'''(0) and the n − 1 interior
/// reactions (jumps of w'''); conditions w = 0 at every interior support
/// and w = w'' = 0 at the far end.
fn continuous_det(spans: &[f64], beta: f64) -> f64 {
    let n = spans.len();
    let unknowns = n + 1;
    // Columns: state as a linear function of the unknowns.
    let mut state = vec![vec![0.0; unknowns]; 4];
    state[1][0] = 1.0;
    state[3][1] = 1.0;
    let mut rows = Vec::new();
    for (k, &l) in spans.iter().enumerate() {
        let t = transfer(beta, l);
        let mut next = vec![vec![0.0; unknowns]; 4];
        for i in 0..4 {
            for j in 0..4 {
                for u in 0..unknowns {
                    next[i][u] += t[i][j] * state[j][u];
                }
            }
        }
        state = next;
        rows.push(state[0].clone());
        if k + 1 < n {
            state[3][2 + k] += 1.0;
        } else {
            rows.push(state[2].clone());
        }
    }
    det(rows)
}

/// The lowest `count` roots λ = βL1 (L1 the first span) of the frequency
/// determinant, found by scanning and bisection.
fn continuous_lambdas(spans: &[f64], count: usize) -> Vec<f64> {
    let l1 = spans[0];
    let f = |lam: f64| continuous_det(spans, lam / l1);
    let mut out = Vec::new();
    let mut a = 0.5;
    let step = 1e-3;
    while out.len() < count {
        let b = a + step;
        if f(a).signum() != f(b).signum() {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..100 {
                let m = 0.5 * (lo + hi);
                if f(lo).signum() == f(m).signum() {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        a = b;
    }
    out
}

/// f = λ²/(2πL²)·√(EJ/µ) for λ = βL (Hz).
fn freq_of_lambda(lam: f64, l: f64, ej: f64, mu: f64) -> f64 {
    lam * lam / (2.0 * PI * l * l) * (ej / mu).sqrt()
}

/// Two equal continuous spans on rigid supports: f1 is the single span's
/// analytic f1 and f2/f1 = (3.9266/π)² ≈ 1.5622 (the pinned–clamped
/// span), each within 0.2 % (issue 16). With 30 elements per span the FE
/// error is far below that (measured and printed); the oracle itself is
/// checked against the textbook λ2 = 3.9266 first.
#[test]
fn two_equal_spans_match_analytic() {
    let lam = continuous_lambdas(&[15.0, 15.0], 2);
    eprintln!("two spans, exact λ: {lam:?}");
    assert!((lam[0] - PI).abs() < 1e-9 && (lam[1] - 3.9266).abs() < 1e-4);
    let single = span15();
    let spec = span15().with_spans(&[15.0, 15.0]);
    spec.validate("").unwrap();
    assert_eq!((spec.span, spec.elements), (30.0, 60));
    let f = beam::natural_frequencies(&spec).unwrap();
    let f1 = single.analytic_frequency(1);
    let ratio = (3.9266f64 / PI).powi(2);
    let e1 = rel(f[0], f1);
    let e2 = rel(f[1] / f[0], ratio);
    eprintln!(
        "two spans: f1 {:.6} Hz vs {f1:.6} ({e1:.2e}); f2/f1 {:.6} vs {ratio:.6} ({e2:.2e})",
        f[0],
        f[1] / f[0]
    );
    assert!(e1 < 2e-3 && e2 < 2e-3, "{e1:e} {e2:e}");
    // The FE model itself converges much further: 1e-5 of the exact roots.
    let exact2 = freq_of_lambda(lam[1], 15.0, single.ej, single.mu);
    assert!(rel(f[0], f1) < 1e-5 && rel(f[1], exact2) < 1e-5, "{f:?}");
    // The solver's modal model agrees with `natural_frequencies`.
    let fm = BridgeModel::new(&spec).frequencies_hz();
    assert!(rel(fm[1], f[1]) < 1e-12);
}

/// Three spans 12 + 15 + 12 m against the exact frequency equation (first
/// three modes, within 1e-4: 30 elements per span put the FE error at
/// ≈ 1e-6 for the first modes; the spans are unequal so no mode is a
/// single-span one and the interior supports are truly tested).
#[test]
fn three_spans_match_frequency_equation() {
    let spans = [12.0, 15.0, 12.0];
    let base = span15();
    let lam = continuous_lambdas(&spans, 3);
    let spec = span15().with_spans(&spans);
    spec.validate("").unwrap();
    let f = beam::natural_frequencies(&spec).unwrap();
    for (i, l) in lam.iter().enumerate() {
        let want = freq_of_lambda(*l, spans[0], base.ej, base.mu);
        let e = rel(f[i], want);
        eprintln!(
            "three spans mode {}: FE {:.6} Hz vs exact {want:.6} ({e:.2e})",
            i + 1,
            f[i]
        );
        assert!(e < 1e-4, "mode {}: {e:e}", i + 1);
    }
    // Dropping the interior supports is a different bridge: far off.
    let mut plain = span15();
    plain.span = 39.0;
    plain.elements = 90;
    assert!(rel(beam::natural_frequencies(&plain).unwrap()[0], f[0]) > 0.5);
}

fn on_springs(k: f64, kr: Option<f64>) -> BeamSpec {
    let mut s = span15();
    let rot = kr.map_or(Restraint::Free, Restraint::Spring);
    s.supports = vec![
        Support {
            position: 0.0,
            vertical: Restraint::Spring(k),
            rotational: rot,
        },
        Support {
            position: 15.0,
            vertical: Restraint::Spring(k),
            rotational: rot,
        },
    ];
    s.validate("").unwrap();
    s
}

/// A span on two vertical springs k: f1 tends to the pinned value as
/// k → ∞ and to the rigid-body bounce √(2k/(µL))/2π as k → 0 (and f2 to
/// the rocking √(6k/(µL))/2π). The deviations fall with k (resp. 1/k) in
/// proportion (measured ≈ 10× per decade; asserted > 5×) and reach 4e-6
/// (stiff) and 4e-5 (soft) at the ends of the tested decades.
#[test]
fn span_on_springs_tends_to_pinned_and_to_bounce() {
    let base = span15();
    let pinned = beam::natural_frequencies(&base).unwrap()[0];
    let kb = 48.0 * base.ej / base.span.powi(3); // the span's midspan stiffness
    let mut last = f64::INFINITY;
    for m in [1e2, 1e3, 1e4, 1e5] {
        let f = beam::natural_frequencies(&on_springs(m * kb, None)).unwrap()[0];
        let e = rel(f, pinned);
        eprintln!("k = {m:e}·48EJ/L³: f1 {f:.8} vs pinned {pinned:.8} ({e:.2e})");
        assert!(f < pinned && e < last / 5.0, "{e:e} after {last:e}");
        last = e;
    }
    assert!(last < 1e-5, "{last:e}");
    let ml = base.mu * base.span;
    let mut last = [f64::INFINITY; 2];
    for m in [1e-2, 1e-3, 1e-4] {
        let k = m * kb;
        let f = beam::natural_frequencies(&on_springs(k, None)).unwrap();
        let bounce = (2.0 * k / ml).sqrt() / (2.0 * PI);
        let rocking = (6.0 * k / ml).sqrt() / (2.0 * PI);
        let e = [rel(f[0], bounce), rel(f[1], rocking)];
        eprintln!(
            "k = {m:e}·48EJ/L³: f1 {:.6e} vs bounce {bounce:.6e} ({:.2e}), f2 vs rocking {:.2e}",
            f[0], e[0], e[1]
        );
        assert!(
            e[0] < last[0] / 5.0 && e[1] < last[1] / 5.0,
            "{e:?} after {last:?}"
        );
        last = e;
    }
    // Below 1e-4·48EJ/L³ the rounding of the eigen-solve (K spans ≈ 1e13
    // in scale there) stops the decrease at ≈ 1e-6: the decades end here.
    assert!(last[0] < 1e-4 && last[1] < 1e-4, "{last:?}");
    // Stiff rotational springs as well clamp the span: λ1 → 4.7300.
    let clamped = freq_of_lambda(4.730_040_7, 15.0, base.ej, base.mu);
    let f =
        beam::natural_frequencies(&on_springs(1e6 * kb, Some(1e6 * kb * 15.0 * 15.0))).unwrap()[0];
    eprintln!("clamped by springs: {f:.6} vs {clamped:.6}");
    assert!(rel(f, clamped) < 1e-4);
    // ...and rigid restraints are the same beam exactly in the limit.
    let mut rigid = span15();
    rigid.supports = vec![
        Support {
            position: 0.0,
            vertical: Restraint::Rigid,
            rotational: Restraint::Rigid,
        },
        Support {
            position: 15.0,
            vertical: Restraint::Rigid,
            rotational: Restraint::Rigid,
        },
    ];
    assert!(rel(beam::natural_frequencies(&rigid).unwrap()[0], clamped) < 1e-5);
}

/// Explicit default supports are the default beam, bit for bit.
#[test]
fn explicit_pins_are_the_default_beam() {
    let mut s = span15();
    s.damage = Some(Damage {
        position: 7.5,
        severity: 0.1,
    });
    let mut t = s.clone();
    t.supports = vec![Support::pin(0.0), Support::pin(15.0)];
    assert!(t.is_simply_supported());
    assert_eq!(
        beam::natural_frequencies(&s).unwrap(),
        beam::natural_frequencies(&t).unwrap()
    );
}

/// Bad supports and damage lists are one-line errors naming the field, the
/// value and what is allowed.
#[test]
fn bad_supports_and_damages_are_refused() {
    let msg = |s: &BeamSpec| s.validate("--").unwrap_err().to_string();
    let mut s = span15();
    s.supports = vec![Support::pin(7.3), Support::pin(15.0)];
    let m = msg(&s);
    assert!(
        m.contains("--support position") && m.contains("7.3") && m.contains("node"),
        "{m}"
    );
    s.supports = vec![Support::pin(7.5)];
    let m = msg(&s);
    assert!(m.contains("must hold the beam"), "{m}");
    let mut s = span15();
    s.damages = vec![DamageItem::Interval {
        from: 8.0,
        to: 7.0,
        severity: 0.1,
    }];
    assert!(msg(&s).contains("--damage end"), "{}", msg(&s));
    s.damages = vec![DamageItem::Support {
        position: 7.5,
        vertical: Some(Restraint::Free),
        rotational: None,
    }];
    assert!(msg(&s).contains("names no support"), "{}", msg(&s));
    // Freeing one end support of a simple span leaves a mechanism.
    s.damages = vec![DamageItem::Support {
        position: 15.0,
        vertical: Some(Restraint::Free),
        rotational: None,
    }];
    assert!(msg(&s).contains("must hold the beam"), "{}", msg(&s));
    let none = |_: &str| -> driveby::error::Result<Arc<EjProfile>> { unreachable!() };
    for (text, want) in [
        ("element:7.5", "element:X:S"),
        ("interval:1:2:1.5", "severity"),
        ("crack:3", "element:X:S, interval"),
        ("support:0:soft", "rigid, free or a stiffness"),
        ("support:0:-5", "[0.001, 1000000000000000]"),
    ] {
        let e = DamageItem::parse_list(text, 15.0, "--damage", &none)
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{text}: {e}");
    }
}

/// Damage as a tabulated EJ(x) equal to one element's loss (EJ × 0.9 on
/// 7.5–8.0 m, a jump at each end) gives the element damage's frequencies
/// and crossing to rounding. Both are built from the closed-form element
/// matrix (the table's quadrature only adds EJ(x) − EJ_ref, zero here), so
/// they agree exactly; asserted to 1e-12 on frequencies and 1e-9 of the
/// peak on a crossing (the rounding of the eigen-solve, K's condition
/// ≈ 1e7, if the two paths ever differ by an ulp).
#[test]
fn ej_table_equals_element_damage() {
    let s = span15();
    let ej = s.ej;
    let table = EjProfile::from_rows(
        "table",
        vec![0.0, 7.5, 7.5, 8.0, 8.0, 15.0],
        vec![ej, ej, 0.9 * ej, 0.9 * ej, ej, ej],
    )
    .unwrap();
    let mut a = s.clone();
    a.damage = Some(Damage {
        position: 7.5,
        severity: 0.1,
    });
    let mut b = s.clone();
    b.damages = vec![DamageItem::Profile(Arc::new(table))];
    b.validate("").unwrap();
    let mut c = s.clone();
    c.damages = vec![DamageItem::Element {
        position: 7.5,
        severity: 0.1,
    }];
    let (fa, fb, fc) = (
        beam::natural_frequencies(&a).unwrap(),
        beam::natural_frequencies(&b).unwrap(),
        beam::natural_frequencies(&c).unwrap(),
    );
    let worst = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| rel(*p, *q))
            .fold(0.0, f64::max)
    };
    eprintln!(
        "EJ table vs element: {:.2e}; list element vs element {:.2e}",
        worst(&fa, &fb),
        worst(&fa, &fc)
    );
    assert!(worst(&fa, &fb) < 1e-12 && worst(&fa, &fc) < 1e-12);
    // The loss is there: f1 drops by ≈ 0.1 % (10 % over 1/30 of the span near midspan).
    assert!(rel(fa[0], beam::natural_frequencies(&s).unwrap()[0]) > 5e-4);
    let veh = VehicleSpec::default().build("").unwrap();
    let cs = CrossingSpec::default();
    let xa = simulate(&BridgeModel::new(&a), &veh, &cs).unwrap();
    let xb = simulate(&BridgeModel::new(&b), &veh, &cs).unwrap();
    for (p, q) in [
        (&xa.axle_acc[0], &xb.axle_acc[0]),
        (&xa.mid_disp, &xb.mid_disp),
    ] {
        let peak = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = p
            .iter()
            .zip(q)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
        eprintln!("crossing: max diff {:.2e} of peak {peak:.3e}", d);
        assert!(d < 1e-9 * peak, "{d:e} vs {peak:e}");
    }
}

/// Damage over a length with both ends off the nodes converges: f1 with
/// 60 and 120 elements differ by less than 0.05 % (issue 16). A jump of EJ
/// inside an element puts a kink in the exact curvature that the cubic
/// cannot follow, so the convergence is first order (measured: the
/// 120 → 480 change is ≈ 0.7 of the 60 → 120 one, the sum of a halving
/// series); asserted below 1.5 times it.
#[test]
fn interval_damage_off_nodes_converges() {
    let f_at = |n: usize| {
        let mut s = span15();
        s.elements = n;
        s.damages = vec![DamageItem::Interval {
            from: 7.31,
            to: 8.47,
            severity: 0.3,
        }];
        s.validate("").unwrap();
        beam::natural_frequencies(&s).unwrap()
    };
    let (a, b, c) = (f_at(60), f_at(120), f_at(480));
    let d = rel(a[0], b[0]);
    eprintln!(
        "interval 7.31–8.47 m, 30 %: f1 {:.8} (60) {:.8} (120) {:.8} (480): Δ60→120 {d:.2e}",
        a[0], b[0], c[0]
    );
    assert!(d < 5e-4, "{d:e}");
    assert!(rel(b[0], c[0]) < 1.5 * d, "{:e}", rel(b[0], c[0]));
    // It is a real loss: f1 falls by more than 100 times the tolerance.
    assert!(rel(b[0], span15().analytic_frequency(1)) > 20.0 * 5e-4);
}

/// A tapered beam, EJ(x) falling linearly from EJ to 0.6 EJ, given as a
/// two-row table: the FE static midspan deflection under a midspan load
/// (K w = f solved directly) against the unit-load integral
/// `δ = P ∫ m(x)² / EJ(x) dx` evaluated here by Simpson's rule (2·10⁵
/// intervals, error ≈ 1e-15). With a smooth EJ the FE error is
/// second-order small: measured 2e-8 at 30 elements; asserted 1e-5.
#[test]
fn tapered_ej_table_static_deflection_matches_unit_load() {
    let s = span15();
    let (l, ej, p) = (s.span, s.ej, 1e5);
    let ejx = |x: f64| ej * (1.0 - 0.4 * x / l);
    let mut t = s.clone();
    t.damages = vec![DamageItem::Profile(Arc::new(
        EjProfile::from_rows("taper", vec![0.0, l], vec![ej, 0.6 * ej]).unwrap(),
    ))];
    t.validate("").unwrap();
    let a = beam::assemble(&t, true);
    let mid = beam::assemble(&t, true).free_index[2 * (t.elements / 2)].unwrap();
    let mut f = nalgebra::DVector::zeros(a.k.nrows());
    f[mid] = -p;
    let w = a.k.clone().lu().solve(&f).unwrap()[mid];
    let m = |x: f64| if x <= l / 2.0 { x / 2.0 } else { (l - x) / 2.0 };
    let n = 200_000;
    let h = l / n as f64;
    let g = |x: f64| m(x) * m(x) / ejx(x);
    let mut sum = g(0.0) + g(l);
    for i in 1..n {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(i as f64 * h);
    }
    let want = -p * sum * h / 3.0;
    let e = rel(w, want);
    let uniform = -p * l.powi(3) / (48.0 * ej);
    eprintln!("tapered: FE {w:.10e} vs unit load {want:.10e} ({e:.2e}); uniform {uniform:.4e}");
    assert!(e < 1e-5, "{e:e}");
    assert!(rel(want, uniform) > 0.1);
}
