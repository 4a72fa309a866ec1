//! The complex wavelets (`cmorB-C`, `shanB-C`, `fbspM-B-C`) on the CPU,
//! against oracles the engine did not compute: PyWavelets' algorithm
//! written out here in complex arithmetic from the closed-form ψ, and the
//! analytic-signal property of the complex Morlet on a pure tone. The
//! comparison with PyWavelets 1.9.0 itself is python/tests (`pywt.cwt`,
//! float64 within 1e-12 of each row's largest value); the GPU's is
//! tests/gpu_vs_cpu.rs.

use std::f64::consts::PI;

use driveby::cwt::{
    transform_complex_f32, transform_complex_f64, CpuBackend, CwtPlanner, KernelSpec, Precision,
    RowOrder, Wavelet,
};
use rustfft::num_complex::Complex;

type C64 = Complex<f64>;

/// ψ in closed form, B and C rounded to float32 as PyWavelets keeps them.
fn psi(name: &str, t: f64) -> C64 {
    let f = |v: &str| f64::from(v.parse::<f32>().unwrap());
    let sinc = |u: f64| {
        if u == 0.0 {
            1.0
        } else {
            (PI * u).sin() / (PI * u)
        }
    };
    let carrier = |c: f64| C64::from_polar(1.0, 2.0 * PI * c * t);
    let (family, rest) = name.split_at(4);
    let p: Vec<&str> = rest.split('-').collect();
    match family {
        "cmor" => {
            let (b, c) = (f(p[0]), f(p[1]));
            carrier(c) * ((-t * t / b).exp() / (PI * b).sqrt())
        }
        "shan" => {
            let (b, c) = (f(p[0]), f(p[1]));
            carrier(c) * (b.sqrt() * sinc(b * t))
        }
        _ => {
            let (m, b, c) = (p[0].parse::<f64>().unwrap(), f(p[1]), f(p[2]));
            carrier(c) * (b.sqrt() * sinc(b * t / m).powf(m))
        }
    }
}

/// `pywt.cwt` of one real signal at one scale, as its Python source does it
/// (1.9.0, `method='conv'`), in complex arithmetic: ψ on `linspace(lo, hi,
/// 2^p)`, `int_psi = conj(cumsum(ψ)·step)`, sampled at
/// `floor(arange(a·width + 1)/(a·step))` (indices off the table dropped),
/// reversed, full convolution, `−√a·diff`, centred trim.
fn pywt_row(name: &str, support: (f64, f64), p: u32, x: &[f64], a: f64) -> Vec<C64> {
    let len = 1usize << p;
    let step = (support.1 - support.0) / (len - 1) as f64;
    let mut acc = C64::new(0.0, 0.0);
    let int_psi: Vec<C64> = (0..len)
        .map(|k| {
            let t = if k == len - 1 {
                support.1
            } else {
                k as f64 * step + support.0
            };
            acc += psi(name, t);
            (acc * step).conj()
        })
        .collect();
    let width = support.1 - support.0;
    let count = (a * width + 1.0).ceil() as usize;
    let mut h: Vec<C64> = (0..count)
        .map(|j| (j as f64 / (a * step)) as usize)
        .filter(|&i| i < len)
        .map(|i| int_psi[i])
        .collect();
    h.reverse();
    let n = x.len();
    let mut conv = vec![C64::new(0.0, 0.0); n + h.len() - 1];
    for (i, &xi) in x.iter().enumerate() {
        for (k, &hk) in h.iter().enumerate() {
            conv[i + k] += hk * xi;
        }
    }
    let coef: Vec<C64> = conv.windows(2).map(|w| (w[1] - w[0]) * -a.sqrt()).collect();
    let d = (coef.len() - n) as f64 / 2.0;
    coef[d.floor() as usize..coef.len() - d.ceil() as usize].to_vec()
}

fn signal(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / 100.0;
            (2.0 * PI * 3.0 * t).cos() + 0.3 * (2.0 * PI * 11.0 * t + 0.2).sin() + 0.1 * t
        })
        .collect()
}

/// Every complex family, float64, direct and FFT scales (1 … 60 samples,
/// a 600-sample record): equal to PyWavelets' algorithm written out in
/// complex arithmetic, within 1e-12 of each row's largest modulus (the
/// closed-form ψ and the FFT path round differently; measured ≤ 3e-14).
/// The imaginary part's sign is the conjugate's: a sign error fails it.
#[test]
fn complex_rows_equal_pywavelets_algorithm_in_complex_arithmetic() {
    let x = signal(600);
    let scales = [1.0, 2.5, 7.0, 20.0, 60.0];
    let planner = CwtPlanner::new();
    let mut cpu = CpuBackend::new();
    for name in [
        "cmor1.5-1.0",
        "cmor0.7-2.5",
        "shan1.5-1.0",
        "fbsp2-1.0-0.5",
        "fbsp3-0.4-1.25",
    ] {
        let w: Wavelet = name.parse().unwrap();
        let p = 10;
        let spec = KernelSpec::new(w, Precision::new("p", p as i64).unwrap());
        let mut out = vec![C64::new(0.0, 0.0); scales.len() * x.len()];
        transform_complex_f64(
            &mut cpu,
            &planner,
            spec,
            x.len(),
            &scales,
            &x,
            false,
            RowOrder::SignalMajor,
            &mut out,
        )
        .unwrap();
        for (i, &a) in scales.iter().enumerate() {
            let want = pywt_row(name, w.support(), p, &x, a);
            let got = &out[i * x.len()..(i + 1) * x.len()];
            let top = want.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let worst = got
                .iter()
                .zip(&want)
                .map(|(g, w)| (g - w).norm())
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-12 * top,
                "{name} scale {a}: worst {worst:e} of {top:e}"
            );
        }
    }
}

/// The analytic-signal oracle: the complex Morlet's transform of a tone
/// cos(ω n) at the scale matched to it is c·e^{iωb} — a constant modulus
/// and a phase advancing by +ω per sample (the negative-frequency image is
/// exp(−π²B(2C)²) ≈ 1e-26 down for cmor1.5-1.0). Checked away from the
/// record's ends (3 cones of influence), on float32 and float64,
/// normalised, at precision 16: phase step within 5e-5 rad of ω and
/// modulus within 5e-5 relative of its mean. What is left is the
/// integrated table's sampling at ⌊j/(a·Δ)⌋, a ripple of order Δ/a:
/// measured 8e-6 rad and 2.2e-5 at precision 16 (1.4e-4 at 12), float32
/// alike. A sign error in the imaginary part turns the phase backwards.
#[test]
fn complex_morlet_of_a_tone_is_a_rotating_phasor() {
    let n = 2000;
    let fs = 100.0;
    let f0 = 4.0;
    let omega = 2.0 * PI * f0 / fs;
    let x: Vec<f64> = (0..n).map(|i| (omega * i as f64).cos()).collect();
    let w: Wavelet = "cmor1.5-1.0".parse().unwrap();
    let spec = KernelSpec::new(w, Precision::new("p", 16).unwrap());
    let a = spec.frequency_to_scale(f0, fs);
    let planner = CwtPlanner::new();
    let mut cpu = CpuBackend::new();
    let mut z64 = vec![C64::new(0.0, 0.0); n];
    transform_complex_f64(
        &mut cpu,
        &planner,
        spec,
        n,
        &[a],
        &x,
        true,
        RowOrder::SignalMajor,
        &mut z64,
    )
    .unwrap();
    let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
    let mut z32 = vec![Complex::<f32>::new(0.0, 0.0); n];
    transform_complex_f32(
        &mut cpu,
        &planner,
        spec,
        n,
        &[a],
        &x32,
        true,
        RowOrder::SignalMajor,
        &mut z32,
    )
    .unwrap();
    let z32: Vec<C64> = z32
        .iter()
        .map(|c| C64::new(f64::from(c.re), f64::from(c.im)))
        .collect();
    let guard = (3.0 * w.coi_scales() * a).ceil() as usize;
    for (what, z) in [("float64", &z64), ("float32", &z32)] {
        let inner = &z[guard..n - guard];
        let mean = inner.iter().map(|c| c.norm()).sum::<f64>() / inner.len() as f64;
        assert!(mean > 0.1, "{what}: modulus {mean}");
        let (mut dp, mut dm) = (0.0f64, 0.0f64);
        for pair in inner.windows(2) {
            dp = dp.max(((pair[1] / pair[0]).arg() - omega).abs());
            dm = dm.max((pair[0].norm() / mean - 1.0).abs());
        }
        eprintln!("{what}: worst phase step error {dp:e} rad, modulus {dm:e}");
        for (k, pair) in inner.windows(2).enumerate() {
            let step = (pair[1] / pair[0]).arg();
            assert!(
                (step - omega).abs() < 5e-5,
                "{what}: phase step {step} at {}, want +{omega}",
                guard + k
            );
            assert!(
                (pair[0].norm() / mean - 1.0).abs() < 5e-5,
                "{what}: modulus {} at {}, mean {mean}",
                pair[0].norm(),
                guard + k
            );
        }
    }
}

/// Scale-major rows (`pywt.cwt`'s layout) hold the same values as
/// signal-major ones, and a real wavelet through the complex entry point
/// has a zero imaginary part and the real transform's real part.
#[test]
fn complex_entry_point_orders_rows_and_keeps_real_wavelets_real() {
    let n = 300;
    let x: Vec<f64> = signal(2 * n);
    let scales = [1.5, 9.0];
    let planner = CwtPlanner::new();
    let mut cpu = CpuBackend::new();
    let spec = KernelSpec::new("shan0.5-1.0".parse().unwrap(), Precision::DEFAULT);
    let run = |order, spec| {
        let mut cpu = CpuBackend::new();
        let mut out = vec![C64::new(0.0, 0.0); 2 * scales.len() * n];
        transform_complex_f64(
            &mut cpu, &planner, spec, n, &scales, &x, true, order, &mut out,
        )
        .unwrap();
        out
    };
    let sig = run(RowOrder::SignalMajor, spec);
    let sca = run(RowOrder::ScaleMajor, spec);
    for s in 0..2 {
        for i in 0..scales.len() {
            assert_eq!(
                &sig[(s * scales.len() + i) * n..][..n],
                &sca[(i * 2 + s) * n..][..n]
            );
        }
    }
    let morl = KernelSpec::new(Wavelet::Morl, Precision::DEFAULT);
    let c = run(RowOrder::SignalMajor, morl);
    let plan = planner.plan_for(morl, n, &scales).unwrap();
    let mut real = vec![0.0; c.len()];
    driveby::cwt::CwtBackend::transform_f64(&mut cpu, &plan, &x, true, &mut real).unwrap();
    assert!(c.iter().zip(&real).all(|(c, &r)| c.re == r && c.im == 0.0));
}
