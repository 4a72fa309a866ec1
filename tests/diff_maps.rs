//! Difference maps through the backend trait on the CPU: `diff_maps_f32`
//! forms ΔW as the transform of the difference of the normalised signals
//! (the transform is linear). Against an f64 reference ΔW = W64(x_o/σ_o) −
//! W64(x_r/σ_r) it is at least as accurate as subtracting two f32 maps (which
//! cancels when ΔW is small), and its peaks, band peak and band row follow
//! the map rules of `cwt::maps`.

use driveby::cwt::maps::{self, DiffRequest, Keep, MapShape};
use driveby::cwt::{cwt_f64, CpuBackend, CwtBackend, CwtPlan};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn difference_transform_matches_f64_and_beats_f32_subtraction() {
    let n = 1000;
    let scales: Vec<f64> = (0..24).map(|i| 4.0 * 1.15f64.powi(i)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // A rough "road" response and a copy with a small local change (1e-3).
    let base: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / 100.0;
            (2.0 * std::f64::consts::PI * 2.0 * t).sin() + 0.3 * rng.random::<f64>()
        })
        .collect();
    let other: Vec<f64> = base
        .iter()
        .enumerate()
        .map(|(k, v)| v + 1e-3 * (-((k as f64 - 500.0) / 30.0).powi(2)).exp())
        .collect();
    let xr: Vec<f32> = base.iter().map(|&v| v as f32).collect();
    let xo: Vec<f32> = other.iter().map(|&v| v as f32).collect();
    // f64 reference from the f32 inputs the backends see.
    let to64 = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<_>>();
    let wr = cwt_f64(&to64(&xr), n, &scales, true).unwrap();
    let wo = cwt_f64(&to64(&xo), n, &scales, true).unwrap();
    let want: Vec<f64> = wo.iter().zip(&wr).map(|(a, b)| a - b).collect();
    let max = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));

    let plan = CwtPlan::new(n, &scales).unwrap();
    let mut cpu = CpuBackend::new();
    let band = 10..14;
    let keep = [Keep {
        diff: true,
        coefficients: false,
    }];
    let req = DiffRequest {
        references: &xr,
        others: &xo,
        reference_of: &[0],
        normalize: true,
        band: band.clone(),
        keep: &keep,
    };
    let got = cpu.diff_maps_f32(&plan, &req).unwrap();
    let dw = got[0].diff.as_ref().unwrap();
    let err_new = dw
        .iter()
        .zip(&want)
        .fold(0.0f64, |m, (a, b)| m.max((*a as f64 - b).abs()));
    // The old way: two f32 maps, subtracted.
    let mut w32r = vec![0.0f32; scales.len() * n];
    let mut w32o = vec![0.0f32; scales.len() * n];
    cpu.transform_f32(&plan, &xr, true, &mut w32r).unwrap();
    cpu.transform_f32(&plan, &xo, true, &mut w32o).unwrap();
    let err_old = w32o
        .iter()
        .zip(&w32r)
        .zip(&want)
        .fold(0.0f64, |m, ((a, b), c)| m.max(((a - b) as f64 - c).abs()));
    eprintln!(
        "ΔW vs f64 (max |ΔW| {max:.2e}): difference transform {:.2e}, f32 subtraction {:.2e} (relative to max)",
        err_new / max,
        err_old / max
    );
    // f32 transform of a signal of size ΔW: a few f32 ulps of max |ΔW|
    // (measured 1.1e-7; the f32 subtraction: 8.2e-4).
    assert!(err_new <= 1e-6 * max, "difference transform {err_new:e}");
    assert!(err_new <= err_old, "{err_new:e} vs {err_old:e}");

    // The reductions follow the map rules on the returned map.
    let shape = MapShape {
        n_scales: scales.len(),
        n,
    };
    let peak = maps::peak_abs(dw, shape.n_scales, n, 0..shape.n_scales).unwrap();
    let bpeak = maps::peak_abs(dw, shape.n_scales, n, band).unwrap();
    assert_eq!(got[0].reductions.peak, peak);
    assert_eq!(got[0].reductions.band_peak, bpeak);
    let row = bpeak.scale_index;
    assert_eq!(got[0].band_row, dw[row * n..(row + 1) * n].to_vec());
    // Keeping the coefficient maps takes the two-transform path and returns both.
    let keep2 = [Keep {
        diff: true,
        coefficients: true,
    }];
    let req2 = DiffRequest {
        keep: &keep2,
        ..req.clone()
    };
    let both = cpu.diff_maps_f32(&plan, &req2).unwrap();
    let (cr, co) = both[0].coefficients.as_ref().unwrap();
    assert_eq!(cr, &w32r);
    assert_eq!(co, &w32o);
}
