//! Golden tests of the CPU Morlet CWT against PyWavelets
//! (`tests/fixtures/cwt`, written by `scripts/make_cwt_fixtures.py`), and
//! property tests of the fast paths against the naive §8 transform.
//!
//! Error measure: for every (signal, scale) row, `max |got − ref| / max |ref|`
//! over the row's samples; the largest over all rows must stay below the
//! bounds below, each set within about 10x of the achieved figure (printed by
//! the tests), so that a real loss of accuracy fails.
//!
//! The fixture set is explicit ([`common::CASES`]): a missing fixture file,
//! or one in the directory that the list does not name, fails the test.

mod common;

use driveby::cwt::kernel::{naive_cwt_row, naive_cwt_row_for};
use driveby::cwt::{CpuBackend, CwtBackend, CwtPlan, CwtPlanner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use common::{check_fixture_set, fixture, load, Case, CASES};

/// f64 against PyWavelets (float64): achieved 3.0e-14 (the `bench` case,
/// 2053 samples; 2.6e-15 … 3.0e-14 over the cases). Both sides are float64
/// sums of up to thousands of terms in different orders (FFT blocks here,
/// direct convolution in PyWavelets), so a few hundred ulps (eps = 2.2e-16)
/// of the row maximum is expected; 1e-12 leaves ~30x for FMA/SIMD and
/// summation-order differences between machines (the AVX2+FMA or the plain
/// variant of the hot loops runs, chosen at run time).
const F64_VS_PYWT: f64 = 1e-12;
/// The f32 path against a float64 reference (PyWavelets, or the naive
/// transform): achieved 3.3e-7 against PyWavelets and 3.9e-7 against the
/// naive transform on the random cases, i.e. f32 input rounding plus f32 FFT
/// round-off, about 3 eps (1.2e-7) of the row maximum. 3e-6 is ~8x of that.
const F32_VS_F64: f64 = 3e-6;
/// The f64 fast paths (FFT blocks, direct correlation) against the naive
/// float64 transform on the random cases: achieved 4.1e-13 (n up to 9000,
/// kernels up to 4000 taps: FFT round-off of the largest blocks); 4e-12 is
/// ~10x, room for the plain vs AVX2+FMA variants.
const F64_FAST_VS_NAIVE: f64 = 4e-12;
/// `normalize = true` against dividing by the population std beforehand,
/// per coefficient relative to max(|ref|, 1): achieved 4.1e-16 (the same
/// transform, the division done in another place: ~1 ulp); 4e-15 is ~10x.
const NORMALISATION: f64 = 4e-15;

/// Largest row-relative error of `got` against `want`, rows of `n` samples.
fn row_error(want: &[f64], got: impl Fn(usize) -> f64, n: usize) -> f64 {
    let mut worst = 0.0f64;
    for (r, row) in want.chunks(n).enumerate() {
        let peak = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = row
            .iter()
            .enumerate()
            .fold(0.0f64, |m, (b, &w)| m.max((got(r * n + b) - w).abs()));
        if peak > 0.0 {
            worst = worst.max(err / peak);
        } else {
            worst = worst.max(err);
        }
    }
    worst
}

/// (f64 error, f32 error) of one fixture case, raw or normalised
/// (`suffix` "coef" or "norm").
fn case_errors(case: Case, suffix: &str, normalize: bool) -> (f64, f64) {
    let name = case.name;
    let (xs, x) = load(&format!("{name}.x.npy"));
    let (_, scales) = load(&format!("{name}.scales.npy"));
    let (cs, want) = load(&format!("{name}.{suffix}.npy"));
    let (batch, n) = (xs[0], xs[1]);
    assert_eq!(cs, vec![batch, scales.len(), n], "{name}.{suffix}: shape");
    let plan = CwtPlanner::new().plan(n, &scales).unwrap();
    let mut be = CpuBackend::new();
    let mut out = vec![0.0f64; want.len()];
    be.transform_f64(&plan, &x, normalize, &mut out).unwrap();
    let e64 = row_error(&want, |i| out[i], n);
    let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
    let mut out32 = vec![0.0f32; want.len()];
    be.transform_f32(&plan, &x32, normalize, &mut out32)
        .unwrap();
    let e32 = row_error(&want, |i| out32[i] as f64, n);
    println!(
        "{name:6} normalize={normalize:5}: max row-relative error f64 {e64:.2e}, f32 {e32:.2e}"
    );
    (e64, e32)
}

#[test]
fn matches_pywavelets_fixtures() {
    // Every listed file present, nothing unlisted: no case is skipped.
    check_fixture_set();
    let mut worst = (0.0f64, 0.0f64);
    for case in CASES {
        for (suffix, normalize) in case.variants() {
            let (e64, e32) = case_errors(case, suffix, normalize);
            let name = case.name;
            assert!(
                e64 <= F64_VS_PYWT,
                "{name}.{suffix} f64: {e64:e} > {F64_VS_PYWT:e}"
            );
            assert!(
                e32 <= F32_VS_F64,
                "{name}.{suffix} f32: {e32:e} > {F32_VS_F64:e}"
            );
            worst = (worst.0.max(e64), worst.1.max(e32));
        }
    }
    println!("worst: f64 {:.2e}, f32 {:.2e}", worst.0, worst.1);
}

/// Every real wavelet at precision 10, 12 and 14 against `pywt.cwt(x,
/// scales, name, precision=p)` float64 (PyWavelets 1.9.0): the CPU backend
/// in f64 within [`F64_VS_PYWT`] and f32 within [`F32_VS_F64`] of each row's
/// maximum, the naive reference in f64 likewise; and the centre frequency
/// and frequencies exactly as `pywt.central_frequency` and `pywt.cwt`
/// return them (the frequencies to 1 ulp: driveby computes `cf·fs/a`,
/// PyWavelets `cf/a/sampling_period`).
#[test]
fn every_wavelet_and_precision_matches_pywavelets() {
    check_fixture_set();
    let mut be = CpuBackend::new();
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for r in common::wavelet_refs() {
        let n = r.n;
        let plan = CwtPlanner::new().plan_for(r.spec, n, &r.scales).unwrap();
        let mut out = vec![0.0f64; r.want.len()];
        be.transform_f64(&plan, &r.x, false, &mut out).unwrap();
        let e64 = row_error(&r.want, |i| out[i], n);
        let x32: Vec<f32> = r.x.iter().map(|&v| v as f32).collect();
        let mut out32 = vec![0.0f32; r.want.len()];
        be.transform_f32(&plan, &x32, false, &mut out32).unwrap();
        let e32 = row_error(&r.want, |i| out32[i] as f64, n);
        let mut naive = Vec::with_capacity(r.want.len());
        for s in 0..r.x.len() / n {
            for &a in &r.scales {
                naive.extend(naive_cwt_row_for(&r.spec, &r.x[s * n..(s + 1) * n], a).unwrap());
            }
        }
        let en = row_error(&r.want, |i| naive[i], n);
        println!("{} : f64 {e64:.2e}, f32 {e32:.2e}, naive {en:.2e}", r.spec);
        assert!(e64 <= F64_VS_PYWT, "{}: f64 {e64:e}", r.spec);
        assert!(e32 <= F32_VS_F64, "{}: f32 {e32:e}", r.spec);
        assert!(en <= F64_VS_PYWT, "{}: naive {en:e}", r.spec);
        worst = (worst.0.max(e64), worst.1.max(e32), worst.2.max(en));
        let (cf, freqs) = common::wavelet_frequencies(r.name, r.spec.precision.get());
        assert_eq!(
            r.spec.center_frequency(),
            cf,
            "{}: centre frequency",
            r.spec
        );
        for (&a, &f) in r.scales.iter().zip(&freqs) {
            let got = r.spec.scale_to_frequency(a, 100.0);
            assert!(
                (got - f).abs() <= 2.0 * f64::EPSILON * f,
                "{} scale {a}: {got} Hz vs {f} Hz",
                r.spec
            );
        }
    }
    println!(
        "wavelets: worst f64 {:.2e}, f32 {:.2e}, naive {:.2e}",
        worst.0, worst.1, worst.2
    );
}

/// Every complex wavelet of the complex set at precision 10 and 12 against
/// `pywt.cwt(x, scales, name, precision=p)` (PyWavelets 1.9.0, complex128):
/// the CPU backend's complex transform in f64 within [`F64_VS_PYWT`] and in
/// f32 within [`F32_VS_F64`] of each row's largest modulus (the real and
/// imaginary parts are each a real transform, so the real wavelets' bounds
/// hold); the centre frequency exactly `pywt.central_frequency`'s, the
/// frequencies to 2 ulp.
#[test]
fn every_complex_wavelet_matches_pywavelets() {
    use driveby::cwt::{transform_complex_f32, transform_complex_f64, RowOrder};
    use rustfft::num_complex::Complex;
    check_fixture_set();
    let planner = CwtPlanner::new();
    let mut be = CpuBackend::new();
    let mut worst = (0.0f64, 0.0f64);
    for r in common::complex_refs() {
        let n = r.n;
        let mut out = vec![Complex::new(0.0f64, 0.0); r.want.len()];
        transform_complex_f64(
            &mut be,
            &planner,
            r.spec,
            n,
            &r.scales,
            &r.x,
            false,
            RowOrder::SignalMajor,
            &mut out,
        )
        .unwrap();
        let x32: Vec<f32> = r.x.iter().map(|&v| v as f32).collect();
        let mut out32 = vec![Complex::new(0.0f32, 0.0); r.want.len()];
        transform_complex_f32(
            &mut be,
            &planner,
            r.spec,
            n,
            &r.scales,
            &x32,
            false,
            RowOrder::SignalMajor,
            &mut out32,
        )
        .unwrap();
        let (mut e64, mut e32) = (0.0f64, 0.0f64);
        for (row, want) in r.want.chunks(n).enumerate() {
            let peak = want.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            for (b, w) in want.iter().enumerate() {
                let g = out[row * n + b];
                let g32 = out32[row * n + b];
                let g32 = Complex::new(f64::from(g32.re), f64::from(g32.im));
                e64 = e64.max((g - w).norm() / peak);
                e32 = e32.max((g32 - w).norm() / peak);
            }
        }
        let what = format!("{} precision {}", r.name, r.spec.precision);
        println!("{what}: f64 {e64:.2e}, f32 {e32:.2e}");
        assert!(e64 <= F64_VS_PYWT, "{what}: f64 {e64:e}");
        assert!(e32 <= F32_VS_F64, "{what}: f32 {e32:e}");
        worst = (worst.0.max(e64), worst.1.max(e32));
        let (cf, freqs) = common::complex_frequencies(r.name, r.spec.precision.get());
        assert_eq!(
            r.spec.center_frequency(),
            cf,
            "{}: centre frequency",
            r.spec
        );
        for (&a, &f) in r.scales.iter().zip(&freqs) {
            let got = r.spec.scale_to_frequency(a, 100.0);
            assert!(
                (got - f).abs() <= 2.0 * f64::EPSILON * f,
                "{} scale {a}: {got} Hz vs {f} Hz",
                r.spec
            );
        }
    }
    println!(
        "complex wavelets: worst f64 {:.2e}, f32 {:.2e}",
        worst.0, worst.1
    );
}

/// Precision 10 and 12 give different transforms (PyWavelets 1.8 vs 1.9):
/// the fixtures differ by far more than the tolerance, so a spec that
/// ignored its precision would fail [`every_wavelet_and_precision_matches_pywavelets`].
#[test]
fn precisions_differ_in_the_fixtures() {
    let refs = common::wavelet_refs();
    let morl: Vec<&common::WaveletRef> = refs.iter().filter(|r| r.name == "morl").collect();
    let n = morl[0].n;
    let d = row_error(&morl[0].want, |i| morl[1].want[i], n);
    assert!(d > 1e-3, "precision 10 vs 12 differ by only {d:e}");
}

#[test]
fn too_small_scales_follow_pywavelets() {
    let path = fixture("too_small.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("fixture {} missing or unreadable: {e}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let scales = v["scale"].as_array().unwrap();
    let accepted = v["accepted"].as_array().unwrap();
    assert!(!scales.is_empty(), "too_small.json: no scales");
    assert_eq!(scales.len(), accepted.len(), "too_small.json: lengths");
    for (a, ok) in scales.iter().zip(accepted) {
        let a = a.as_f64().unwrap();
        let r = CwtPlan::new(8, &[a]);
        assert_eq!(r.is_ok(), ok.as_bool().unwrap(), "scale {a}");
        if let Err(e) = r {
            let msg = e.to_string();
            assert!(msg.contains("too small"), "{msg}");
            assert_eq!(e.exit_code(), 2);
        }
    }
}

#[test]
fn fast_paths_match_naive_on_random_cases() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x00c0_ffee);
    let mut be = CpuBackend::new();
    let mut worst = (0.0f64, 0.0f64);
    for case in 0..60 {
        let n = match case % 4 {
            0 => rng.random_range(1..40),
            1 => rng.random_range(40..400),
            2 => rng.random_range(400..3000),
            _ => rng.random_range(3000..9000),
        };
        let count = rng.random_range(1..6);
        let scales: Vec<f64> = (0..count)
            .map(|_| (rng.random_range((0.0625f64).ln()..(250.0f64).ln())).exp())
            .collect();
        let batch = rng.random_range(1..3);
        let x: Vec<f64> = (0..batch * n)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let plan = CwtPlan::new(n, &scales).unwrap();
        let mut out = vec![0.0f64; batch * count * n];
        be.transform_f64(&plan, &x, false, &mut out).unwrap();
        let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
        let mut out32 = vec![0.0f32; batch * count * n];
        be.transform_f32(&plan, &x32, false, &mut out32).unwrap();
        let mut want = Vec::with_capacity(out.len());
        for s in 0..batch {
            for &a in &scales {
                want.extend(naive_cwt_row(&x[s * n..(s + 1) * n], a).unwrap());
            }
        }
        let e64 = row_error(&want, |i| out[i], n);
        let e32 = row_error(&want, |i| out32[i] as f64, n);
        assert!(
            e64 <= F64_FAST_VS_NAIVE && e32 <= F32_VS_F64,
            "case {case}: n {n}, scales {scales:?}: f64 {e64:e}, f32 {e32:e}; plan {plan:?}"
        );
        worst = (worst.0.max(e64), worst.1.max(e32));
    }
    println!(
        "fast paths vs naive: worst f64 {:.2e}, f32 {:.2e}",
        worst.0, worst.1
    );
}

#[test]
fn normalisation_divides_by_population_std() {
    let n = 500;
    let x: Vec<f64> = (0..n)
        .map(|i| 2.0 + (i as f64 * 0.05).sin() * 7.0)
        .collect();
    let mean = x.iter().sum::<f64>() / n as f64;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let xn: Vec<f64> = x.iter().map(|v| v / sd).collect();
    let scales = [1.0, 6.5, 40.0];
    let a = driveby::cwt::cwt_f64(&x, n, &scales, true).unwrap();
    let b = driveby::cwt::cwt_f64(&xn, n, &scales, false).unwrap();
    let mut worst = 0.0f64;
    for (p, q) in a.iter().zip(&b) {
        let rel = (p - q).abs() / q.abs().max(1.0);
        worst = worst.max(rel);
        assert!(
            rel <= NORMALISATION,
            "{p} vs {q}: {rel:e} > {NORMALISATION:e}"
        );
    }
    println!("normalisation: worst {worst:.2e}");
}

#[test]
fn empty_batch_is_fine() {
    let plan = CwtPlan::new(16, &[2.0]).unwrap();
    let mut out: Vec<f32> = Vec::new();
    CpuBackend::new()
        .transform_f32(&plan, &[], true, &mut out)
        .unwrap();
}
