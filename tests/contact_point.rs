//! The contact-point reconstruction and the axle residual against an
//! independent solution: the vehicle's equations of motion integrated in
//! the test (RK4, 1e-4 s steps) on rigid ground with an ISO 8608 class-B
//! rough road under each wheel, `z_i = r(x_i(t))`. The road is synthesised
//! here as a sum of 400 cosines (0.05–10 cycle/m, class-B amplitudes,
//! seeded phases) so that `r''` is exact: the engine's own profile is a
//! cubic Hermite interpolant whose `r''` jumps at its grid nodes, and point
//! samples of those jumps alias (what the solver consumes is tested in
//! `tests/road_consumed.rs`). The oracle is the road's acceleration under
//! the wheel, `d²r(x_i(t))/dt² = c²·r''(x_i)`, low-passed by the
//! reconstruction's stated window (applied here with the test's own FFT).

// Index loops mirror the equations of motion written out in the test.
#![allow(clippy::needless_range_loop)]

use driveby::physics::contact_point::{axle_residual, contact_point_response, window};
use driveby::physics::vehicle::{lab_vehicle, with_wheels, Vehicle, VehicleSpec, MAX_DOF};
use rand::{Rng, SeedableRng};
use realfft::RealFftPlanner;

/// An ISO 8608 road as a sum of cosines: `r(x) = Σ A_k cos(2π n_k x + φ_k)`.
struct Road {
    terms: Vec<(f64, f64, f64)>,
}

impl Road {
    fn class_b(seed: u64) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (lo, hi, k) = (0.05f64, 10.0f64, 400);
        let dn = (hi - lo) / k as f64;
        let terms = (0..k)
            .map(|j| {
                let n = lo + (j as f64 + 0.5) * dn;
                let gd = 64e-6 * (n / 0.1).powi(-2);
                let amp = (2.0 * gd * dn).sqrt();
                (
                    std::f64::consts::TAU * n,
                    amp,
                    rng.random::<f64>() * std::f64::consts::TAU,
                )
            })
            .collect();
        Road { terms }
    }

    /// (r, r', r'') at x (m).
    fn eval(&self, x: f64) -> (f64, f64, f64) {
        self.terms.iter().fold((0.0, 0.0, 0.0), |acc, &(w, a, p)| {
            let (s, c) = (w * x + p).sin_cos();
            (acc.0 + a * c, acc.1 - a * w * s, acc.2 - a * w * w * c)
        })
    }
}

fn paper_half_car() -> Vehicle {
    VehicleSpec::default().build("--").unwrap()
}

/// The front axle's motion: (x (m), ẋ (m/s), ẍ (m/s²)) at time t (s).
type Motion<'a> = &'a dyn Fn(f64) -> (f64, f64, f64);

/// A constant speed `c` (m/s): x = c t.
fn constant(c: f64) -> impl Fn(f64) -> (f64, f64, f64) {
    move |t| (c * t, c, 0.0)
}

/// Axle accelerations `e_i·v̈` at `fs` over `t ∈ [0, t_end]`, the front axle
/// at `x = c t`, integrated from rest at `t = −2 s` (the start transient is
/// part of the motion: the reconstruction holds for any motion).
fn measure(v: &Vehicle, road: &Road, c: f64, fs: f64, t_end: f64) -> Vec<Vec<f64>> {
    measure_moving(v, road, &constant(c), fs, t_end)
}

/// [`measure`] for any front-axle motion.
fn measure_moving(v: &Vehicle, road: &Road, motion: Motion, fs: f64, t_end: f64) -> Vec<Vec<f64>> {
    let n = v.n_dof;
    let m = v.mass_matrix();
    let minv = m.clone().try_inverse().unwrap();
    let z_of = |t: f64| -> Vec<(f64, f64)> {
        v.axles
            .iter()
            .map(|a| {
                let (x, xd, _) = motion(t);
                let (r, dr, _) = road.eval(x - a.offset);
                (r, xd * dr)
            })
            .collect()
    };
    // State derivative of (q, q̇): M q̈ = −K_int q − C_int q̇ − Σ e_iᵀ F_i.
    let accel = |t: f64, q: &[f64], qd: &[f64]| -> Vec<f64> {
        let z = z_of(t);
        let mut f = vec![0.0; n];
        for p in 0..n {
            for s in 0..n {
                f[p] -= v.k_int[p][s] * q[s] + v.c_int[p][s] * qd[s];
            }
        }
        for (i, a) in v.axles.iter().enumerate() {
            let u: f64 = (0..n).map(|p| a.e[p] * q[p]).sum();
            let ud: f64 = (0..n).map(|p| a.e[p] * qd[p]).sum();
            let fi = a.k * (u - z[i].0) + a.c * (ud - z[i].1);
            for p in 0..n {
                f[p] -= a.e[p] * fi;
            }
        }
        (0..n)
            .map(|p| (0..n).map(|s| minv[(p, s)] * f[s]).sum())
            .collect()
    };
    let h = 1e-4;
    let per = (1.0 / (fs * h)).round() as usize;
    let mut q = vec![0.0; n];
    let mut qd = vec![0.0; n];
    let mut t = -2.0;
    let n_out = (t_end * fs).floor() as usize + 1;
    let mut out = vec![Vec::with_capacity(n_out); v.axles.len()];
    let start = (2.0 / h).round() as usize;
    let total = start + (n_out - 1) * per;
    for step in 0..=total {
        if step >= start && (step - start).is_multiple_of(per) {
            let acc = accel(t, &q, &qd);
            for (i, a) in v.axles.iter().enumerate() {
                out[i].push((0..n).map(|p| a.e[p] * acc[p]).sum());
            }
        }
        if step == total {
            break;
        }
        // Classic RK4 on (q, q̇).
        let add = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(d).map(|(a, b)| a + s * b).collect()
        };
        let k1q = qd.clone();
        let k1v = accel(t, &q, &qd);
        let q2 = add(&q, &k1q, h / 2.0);
        let v2 = add(&qd, &k1v, h / 2.0);
        let k2v = accel(t + h / 2.0, &q2, &v2);
        let q3 = add(&q, &v2, h / 2.0);
        let v3 = add(&qd, &k2v, h / 2.0);
        let k3v = accel(t + h / 2.0, &q3, &v3);
        let q4 = add(&q, &v3, h);
        let v4 = add(&qd, &k3v, h);
        let k4v = accel(t + h, &q4, &v4);
        for p in 0..n {
            q[p] += h / 6.0 * (k1q[p] + 2.0 * v2[p] + 2.0 * v3[p] + v4[p]);
            qd[p] += h / 6.0 * (k1v[p] + 2.0 * k2v[p] + 2.0 * k3v[p] + k4v[p]);
        }
        t = -2.0 + (step + 1) as f64 * h;
    }
    let _ = MAX_DOF;
    out
}

/// The road's acceleration under wheel `i`: c²·r''(c t − offset).
fn road_acc(road: &Road, c: f64, offset: f64, fs: f64, n: usize) -> Vec<f64> {
    road_acc_moving(road, &constant(c), offset, fs, n)
}

/// The road's acceleration under a wheel `offset` behind the front axle of
/// `motion`: d²r(x(t) − offset)/dt² = ẋ²·r'' + ẍ·r'.
fn road_acc_moving(road: &Road, motion: Motion, offset: f64, fs: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let (x, xd, xdd) = motion(k as f64 / fs);
            let (_, d1, d2) = road.eval(x - offset);
            xd * xd * d2 + xdd * d1
        })
        .collect()
}

/// The stated window applied to `x` (mirror-extended, as the reconstruction does).
fn low_pass(x: &[f64], fs: f64, cutoff: f64) -> Vec<f64> {
    let n = x.len();
    let mut p = RealFftPlanner::<f64>::new();
    let (f, b) = (p.plan_fft_forward(2 * n), p.plan_fft_inverse(2 * n));
    let mut buf: Vec<f64> = x.iter().chain(x.iter().rev()).copied().collect();
    let mut s = f.make_output_vec();
    f.process(&mut buf, &mut s).unwrap();
    for (k, v) in s.iter_mut().enumerate() {
        *v *= window(k as f64 * fs / (2 * n) as f64, cutoff, fs);
    }
    let last = s.len() - 1;
    s[0].im = 0.0;
    s[last].im = 0.0;
    let mut out = b.make_output_vec();
    b.process(&mut s, &mut out).unwrap();
    out.truncate(n);
    out.iter().map(|v| v / (2 * n) as f64).collect()
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Interior samples: away from the ends by `2/cutoff` s plus 0.25 s.
fn interior(n: usize, fs: f64, cutoff: f64) -> std::ops::Range<usize> {
    let e = ((2.0 / cutoff + 0.25) * fs).ceil() as usize;
    e..n - e
}

/// The reconstruction recovers each wheel's road acceleration on a rigid
/// rough road, for the paper half-car (symmetric), a laboratory vehicle
/// (asymmetric axle loads and stiffnesses) and a half-car on wheels
/// (unsprung masses, tyre springs without damping: |H⁻¹| ∝ ω²). Tolerance:
/// 2e-4 of the road acceleration's rms in the interior (measured 1–4e-5:
/// the mirror extension's leakage at the ends, the window's impulse
/// response decaying as 1/t³; RK4 at 1e-4 s contributes ~1e-8), 5e-3 for
/// the wheeled vehicle after its settling time (measured 2.3e-3).
#[test]
fn contact_points_recover_the_road_under_each_wheel() {
    let (fs, c, cutoff) = (200.0, 2.5, 30.0);
    let road = Road::class_b(7);
    let wheeled = with_wheels(paper_half_car(), 500.0, 2.0e6, 0.0);
    // Measuring the wheels, not the body, puts the body modes among the
    // inverse's poles: the start effect then decays with the body's 1.8 s
    // time constant, so that vehicle is judged after 3.3 of them (6 s).
    for (v, settle) in [
        (paper_half_car(), 0.0),
        (lab_vehicle(1), 0.0),
        (wheeled, 6.0),
    ] {
        let t_end = 8.0 + settle;
        let acc = measure(&v, &road, c, fs, t_end);
        let slices: Vec<&[f64]> = acc.iter().map(|a| a.as_slice()).collect();
        let got = contact_point_response(&v, &slices, fs, cutoff).unwrap();
        for (i, a) in v.axles.iter().enumerate() {
            let truth = low_pass(&road_acc(&road, c, a.offset, fs, acc[i].len()), fs, cutoff);
            let r = interior(truth.len(), fs, cutoff);
            let r = (r.start + (settle * fs) as usize)..r.end;
            let err: Vec<f64> = r.clone().map(|k| got[i][k] - truth[k]).collect();
            let rel = rms(&err) / rms(&truth[r.clone()]);
            // The raw axle signal is far from the road: the test means something.
            let raw: Vec<f64> = r.clone().map(|k| acc[i][k] - truth[k]).collect();
            let raw_rel = rms(&raw) / rms(&truth[r]);
            eprintln!(
                "{} axle {}: rel rms error {rel:.2e} (raw axle {raw_rel:.2})",
                v.name,
                i + 1
            );
            if std::env::var("DEBUG_CP").is_ok() {
                for w in (0..truth.len()).step_by(100) {
                    let e: Vec<f64> = (w..(w + 100).min(truth.len()))
                        .map(|k| got[i][k] - truth[k])
                        .collect();
                    eprintln!(
                        "  t={:.1}: err rms {:.3e} truth rms {:.3e}",
                        w as f64 / fs,
                        rms(&e),
                        rms(&truth[w..(w + 100).min(truth.len())])
                    );
                }
            }
            // Wheeled: what is left of the start effect, e^(−6/1.8) of ~0.2.
            let tol = if settle > 0.0 { 5e-3 } else { 2e-4 };
            assert!(rel < tol, "{} axle {}: {rel}", v.name, i + 1);
            assert!(raw_rel > 0.3, "{} axle {}: {raw_rel}", v.name, i + 1);
        }
    }
}

/// The reconstruction works in time, so a speed that changes within the
/// record (what `driveby compare` feeds it: real crossings are never at
/// one speed) changes nothing: the paper half-car accelerating uniformly
/// from 2.0 to 3.0 m/s over 8 s, and decelerating 3.0 → 2.0 m/s (the
/// oracle's road acceleration includes the ẍ·r' term, ≈ 1e-3 of it at
/// ẍ = 0.125 m/s², so leaving it out fails the test, measured 5.1e-4
/// against the 2e-4 tolerance; at the ±5 % of real crossings it is 10×
/// smaller). Tolerance as for the constant speed (2e-4; measured 1.9–4.5e-5).
#[test]
fn contact_points_hold_at_a_speed_that_varies_within_the_record() {
    let (fs, cutoff, t_end) = (200.0, 30.0, 8.0);
    let road = Road::class_b(11);
    let v = paper_half_car();
    for (v0, v1) in [(2.0, 3.0), (3.0, 2.0)] {
        let a = (v1 - v0) / t_end;
        let motion = move |t: f64| (v0 * t + 0.5 * a * t * t, v0 + a * t, a);
        let acc = measure_moving(&v, &road, &motion, fs, t_end);
        let slices: Vec<&[f64]> = acc.iter().map(|a| a.as_slice()).collect();
        let got = contact_point_response(&v, &slices, fs, cutoff).unwrap();
        for (i, ax) in v.axles.iter().enumerate() {
            let truth = low_pass(
                &road_acc_moving(&road, &motion, ax.offset, fs, acc[i].len()),
                fs,
                cutoff,
            );
            let r = interior(truth.len(), fs, cutoff);
            let err: Vec<f64> = r.clone().map(|k| got[i][k] - truth[k]).collect();
            let rel = rms(&err) / rms(&truth[r.clone()]);
            // Constant speed at the mean speed is a worse oracle: the test
            // can tell the motions apart.
            let mean = 0.5 * (v0 + v1);
            let wrong = low_pass(
                &road_acc(&road, mean, ax.offset, fs, acc[i].len()),
                fs,
                cutoff,
            );
            let off: Vec<f64> = r.clone().map(|k| wrong[k] - truth[k]).collect();
            let off_rel = rms(&off) / rms(&truth[r]);
            eprintln!(
                "{v0} → {v1} m/s, axle {}: rel rms error {rel:.2e} (constant-speed oracle off by {off_rel:.2})",
                i + 1
            );
            assert!(rel < 2e-4, "axle {}: {rel}", i + 1);
            assert!(off_rel > 0.1, "axle {}: {off_rel}", i + 1);
        }
    }
}

/// The residual cancels the road common to both wheel paths: at 2.5 m/s
/// and 100 Hz the paper half-car's 4.75 m wheelbase is 190 samples (a pure
/// shift), at 2 m/s 237.5 samples (the band-limited fractional delay).
/// Tolerance: 2e-4 of the contact acceleration's rms, as above (measured
/// ~1e-5); the raw axle accelerations, shifted alike, differ by > 10 % of
/// their rms (measured 18 %): each axle responds to both wheels.
#[test]
fn residual_cancels_the_common_road() {
    let v = paper_half_car();
    let (fs, cutoff) = (100.0, 30.0);
    let road = Road::class_b(11);
    for c in [2.5, 2.0] {
        let acc = measure(&v, &road, c, fs, 9.0);
        let slices: Vec<&[f64]> = acc.iter().map(|a| a.as_slice()).collect();
        let res = axle_residual(&v, &slices, fs, c, cutoff).unwrap();
        let contact = contact_point_response(&v, &slices, fs, cutoff).unwrap();
        let tau = v.wheelbase() / c;
        let start = (tau * fs).ceil() as usize;
        assert!(res[..start].iter().all(|&x| x == 0.0));
        let r = interior(res.len(), fs, cutoff);
        let r = (start + r.start)..r.end;
        let rel = rms(&res[r.clone()]) / rms(&contact[1][r.clone()]);
        // Without the delay (or with the raw axle signals) nothing cancels.
        let raw: Vec<f64> = r
            .clone()
            .map(|k| acc[1][k] - acc[0][k - start.min(k)])
            .collect();
        let raw_rel = rms(&raw) / rms(&acc[1][r]);
        eprintln!("c = {c}: residual rel rms {rel:.2e}, raw axle difference {raw_rel:.2}");
        assert!(rel < 2e-4, "c = {c}: {rel}");
        assert!(raw_rel > 0.1, "c = {c}: {raw_rel}");
    }
}

/// A moving force has no dynamics to invert; bad cutoffs are refused.
#[test]
fn bad_inputs_are_errors() {
    let v = paper_half_car();
    let a = vec![0.0; 100];
    let s: Vec<&[f64]> = vec![&a, &a];
    assert!(contact_point_response(&v, &s, 100.0, 60.0).is_err());
    assert!(contact_point_response(&v, &s, 100.0, 0.0).is_err());
    assert!(contact_point_response(&v, &s[..1], 100.0, 10.0).is_err());
    assert!(axle_residual(&v, &s, 100.0, 0.0, 10.0).is_err());
    let force = VehicleSpec {
        kind: Some(driveby::physics::vehicle::VehicleKind::MovingForce),
        ..Default::default()
    }
    .build("--")
    .unwrap();
    let one: Vec<&[f64]> = vec![&a];
    let e = contact_point_response(&force, &one, 100.0, 10.0).unwrap_err();
    assert!(e.to_string().contains("moving force"), "{e}");
}

/// The reconstruction as it was before the shared inverse table (issue 25):
/// per bin, `H(ω)` from [`Transfer`], inverted, applied and windowed, the
/// same expression; contact-point accelerations out.
fn per_bin_reference(v: &Vehicle, acc: &[&[f64]], fs: f64, cutoff: f64) -> Vec<Vec<f64>> {
    use driveby::dsp::mirror;
    use driveby::physics::contact_point::Transfer;
    use nalgebra::Complex;
    let n = acc[0].len();
    let transfer = Transfer::new(v).unwrap();
    let mut spectra: Vec<Vec<Complex<f64>>> =
        acc.iter().map(|a| mirror::spectrum(a).unwrap()).collect();
    let df = fs / (2 * n) as f64;
    for b in 0..spectra[0].len() {
        let f = b as f64 * df;
        let w = window(f, cutoff, fs);
        if w == 0.0 {
            spectra
                .iter_mut()
                .for_each(|s| s[b] = Complex::new(0.0, 0.0));
            continue;
        }
        let hinv = transfer
            .at(std::f64::consts::TAU * f)
            .unwrap()
            .try_inverse()
            .unwrap();
        let a: Vec<Complex<f64>> = spectra.iter().map(|s| s[b]).collect();
        for (i, s) in spectra.iter_mut().enumerate() {
            s[b] = (0..acc.len())
                .map(|j| hinv[(i, j)] * a[j])
                .sum::<Complex<f64>>()
                * w;
        }
    }
    spectra
        .into_iter()
        .map(|s| mirror::inverse(s, n).unwrap())
        .collect()
}

/// The shared inverse table (issue 25) is the per-bin inverse, bit for bit:
/// a first call (computed), a second (from the thread's cache), another
/// vehicle in between (its own table, not the first's: one that differs in
/// the axles' stiffness, and two on wheels that differ in the suspension,
/// inside K, alone), another record length and another cutoff; and the residual and contact points made
/// from one [`ContactSpectra`] are those of the separate calls.
#[test]
fn shared_inverse_table_is_the_per_bin_inverse_bit_for_bit() {
    use driveby::physics::contact_point::ContactSpectra;
    let a = paper_half_car();
    let b = VehicleSpec {
        stiffness: Some(4.0e5),
        ..VehicleSpec::default()
    }
    .build("--")
    .unwrap();
    // On wheels the suspension is inside K, the axles' k is the tyre's:
    // two wheeled vehicles that differ in the suspension alone.
    let wheeled = |k: Option<f64>| {
        VehicleSpec {
            stiffness: k,
            unsprung_mass: Some(500.0),
            tyre_stiffness: Some(1.75e6),
            ..VehicleSpec::default()
        }
        .build("--")
        .unwrap()
    };
    let (w1, w2) = (wheeled(None), wheeled(Some(4.0e5)));
    let road = Road::class_b(5);
    let fs = 100.0;
    let acc = measure(&a, &road, 2.0, fs, 6.0);
    let slices: Vec<&[f64]> = acc.iter().map(|x| x.as_slice()).collect();
    let short: Vec<&[f64]> = acc.iter().map(|x| &x[..401]).collect();
    for (v, sl, cutoff) in [
        (&a, &slices, 12.0),
        (&b, &slices, 12.0),
        (&a, &slices, 12.0),
        (&a, &short, 12.0),
        (&a, &slices, 20.0),
        (&b, &short, 20.0),
        (&w1, &slices, 12.0),
        (&w2, &slices, 12.0),
    ] {
        let want = per_bin_reference(v, sl, fs, cutoff);
        for _ in 0..2 {
            assert_eq!(contact_point_response(v, sl, fs, cutoff).unwrap(), want);
        }
        let shared = ContactSpectra::new(v, sl, fs, cutoff).unwrap();
        assert_eq!(shared.response().unwrap(), want);
        assert_eq!(
            shared.residual(v, fs, 2.0).unwrap(),
            axle_residual(v, sl, fs, 2.0, cutoff).unwrap()
        );
    }
    // The two vehicles' reconstructions differ: a stale table would not.
    assert_ne!(
        contact_point_response(&a, &slices, fs, 12.0).unwrap(),
        contact_point_response(&b, &slices, fs, 12.0).unwrap()
    );
}
