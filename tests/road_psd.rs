//! ISO 8608 profiles: the Welch PSD of a generated profile follows G_d(n) and
//! its variance equals the closed form ∫ G_d dn = G_d(n0) n0² (1/n_min − 1/n_max).

use driveby::physics::road::{RoadClass, RoadProfile, RoadSpec};
use realfft::RealFftPlanner;

/// One-sided Welch PSD (m³ = m²/(cycle/m)) with a Hann window and 50 % overlap.
fn welch(x: &[f64], dx: f64, seg: usize) -> (Vec<f64>, Vec<f64>) {
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(seg);
    let win: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / seg as f64).cos())
        .collect();
    let u: f64 = win.iter().map(|w| w * w).sum();
    let mut psd = vec![0.0; seg / 2 + 1];
    let mut count = 0;
    let mut start = 0;
    let mut buf = fft.make_input_vec();
    let mut spec = fft.make_output_vec();
    while start + seg <= x.len() {
        for i in 0..seg {
            buf[i] = x[start + i] * win[i];
        }
        fft.process(&mut buf, &mut spec).unwrap();
        for (p, z) in psd.iter_mut().zip(&spec) {
            *p += z.norm_sqr();
        }
        count += 1;
        start += seg / 2;
    }
    let scale = dx / (u * count as f64);
    for (k, p) in psd.iter_mut().enumerate() {
        *p *= scale * if k == 0 || k == seg / 2 { 1.0 } else { 2.0 };
    }
    let n: Vec<f64> = (0..=seg / 2)
        .map(|k| k as f64 / (seg as f64 * dx))
        .collect();
    (n, psd)
}

#[test]
fn profile_psd_follows_iso8608_and_variance_is_closed_form() {
    for (class, seed) in [(RoadClass::A, 1u64), (RoadClass::B, 2), (RoadClass::D, 3)] {
        let spec = RoadSpec {
            class: Some(class),
            seed,
            ..Default::default()
        };
        // A whole period (800 m) so the sample variance is exactly Σ A_k²/2.
        let prof = RoadProfile::generate(&spec, 0.0, 800.0);
        let (r, dx) = prof.samples();
        let var: f64 = r.iter().map(|v| v * v).sum::<f64>() / r.len() as f64;
        let want = spec.variance();
        assert!(
            (var - want).abs() / want < 1e-6,
            "{class:?}: variance {var} vs closed form {want}"
        );

        // Welch with 50 m segments: average the ratio PSD/G_d in octave bands 0.1–9.5 cycle/m.
        let (n, psd) = welch(r, dx, (50.0 / dx) as usize);
        let mut lo: f64 = 0.1;
        while lo < 9.0 {
            let hi = (lo * 2.0).min(9.5); // below n_max = 10 cycle/m, where the synthesis stops
            let ratios: Vec<f64> = n
                .iter()
                .zip(&psd)
                .filter(|(f, _)| **f >= lo && **f < hi)
                .map(|(f, p)| p / spec.psd(*f))
                .collect();
            let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
            // Deterministic amplitudes, random phases: the band ratio scatters by a few %
            // (window leakage of the steep n⁻² spectrum raises the lowest band slightly).
            assert!(
                (mean - 1.0).abs() < 0.15,
                "{class:?} band {lo}-{hi}: PSD/G_d = {mean}"
            );
            lo = hi;
        }
    }
}

#[test]
fn profile_interpolation_is_smooth_and_slope_consistent() {
    let spec = RoadSpec {
        class: Some(RoadClass::A),
        seed: 9,
        ..Default::default()
    };
    let prof = RoadProfile::generate(&spec, -20.0, 40.0);
    // Central difference of r matches the returned slope r'.
    let h = 1e-5;
    for i in 0..500 {
        let x = -19.0 + i as f64 * 0.117;
        let (_, d) = prof.eval(x);
        let fd = (prof.eval(x + h).0 - prof.eval(x - h).0) / (2.0 * h);
        assert!(
            (d - fd).abs() < 1e-4 * (1.0 + d.abs()),
            "x = {x}: slope {d} vs finite difference {fd}"
        );
    }
    assert_eq!(RoadProfile::smooth().eval(3.0), (0.0, 0.0));
}
