//! Golden tests of the CPU Morlet CWT against PyWavelets
//! (`tests/fixtures/cwt`, written by `scripts/make_cwt_fixtures.py`), and
//! property tests of the fast paths against the naive §8 transform.
//!
//! Error measure: for every (signal, scale) row, `max |got − ref| / max |ref|`
//! over the row's samples; the largest over all rows must stay below 1e-9
//! (f64 path) or 1e-5 (f32 path, against the float64 reference).

use std::path::PathBuf;

use driveby::cwt::kernel::naive_cwt_row;
use driveby::cwt::{CpuBackend, CwtBackend, CwtPlan, CwtPlanner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/cwt")
        .join(name)
}

/// Reads an f64 `.npy` fixture: (shape, values).
fn load(name: &str) -> (Vec<usize>, Vec<f64>) {
    let bytes = std::fs::read(fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().iter().map(|&s| s as usize).collect();
    (shape, npy.into_vec().unwrap())
}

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

/// (f64 error, f32 error) of one fixture case, raw or normalised.
fn case_errors(name: &str, normalize: bool) -> (f64, f64) {
    let (xs, x) = load(&format!("{name}.x.npy"));
    let (_, scales) = load(&format!("{name}.scales.npy"));
    let (cs, want) = load(&format!(
        "{name}.{}.npy",
        if normalize { "norm" } else { "coef" }
    ));
    let (batch, n) = (xs[0], xs[1]);
    assert_eq!(cs, vec![batch, scales.len(), n]);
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
    let mut worst = (0.0f64, 0.0f64);
    for name in ["short", "prime", "odd", "bench", "one"] {
        for normalize in [false, true] {
            if normalize && name == "one" {
                continue; // a single sample is constant
            }
            let (e64, e32) = case_errors(name, normalize);
            assert!(e64 <= 1e-9, "{name} f64: {e64:e}");
            assert!(e32 <= 1e-5, "{name} f32: {e32:e}");
            worst = (worst.0.max(e64), worst.1.max(e32));
        }
    }
    println!("worst: f64 {:.2e}, f32 {:.2e}", worst.0, worst.1);
}

#[test]
fn too_small_scales_follow_pywavelets() {
    let text = std::fs::read_to_string(fixture("too_small.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let scales = v["scale"].as_array().unwrap();
    let accepted = v["accepted"].as_array().unwrap();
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
            e64 <= 1e-10 && e32 <= 1e-5,
            "case {case}: n {n}, scales {scales:?}: f64 {e64:e}, f32 {e32:e}; plan {plan:?}"
        );
    }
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
    for (p, q) in a.iter().zip(&b) {
        assert!((p - q).abs() <= 1e-12 * q.abs().max(1.0));
    }
}

#[test]
fn empty_batch_is_fine() {
    let plan = CwtPlan::new(16, &[2.0]).unwrap();
    let mut out: Vec<f32> = Vec::new();
    CpuBackend::new()
        .transform_f32(&plan, &[], true, &mut out)
        .unwrap();
}
