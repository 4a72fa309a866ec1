//! The resampler and interpolators of `driveby::dsp` against analytic
//! signals: the accuracies their doc comments state.

use driveby::dsp::interp;
use driveby::dsp::sinc::{Resampler, PASSBAND_ERROR, STOPBAND_GAIN};
use std::f64::consts::TAU;

/// Max |resampled − exact| of a unit sinusoid of `f` Hz taken from `fs_in`
/// to `fs_out`, over output times at least the kernel's half-width from the
/// record's ends; `jitter` is the relative clock jitter of the input times.
fn sine_error(f: f64, fs_in: f64, fs_out: f64, jitter: f64) -> (f64, f64) {
    let r = Resampler::between(fs_in, fs_out);
    let dur = 20.0;
    let n = (dur * fs_in) as usize;
    // Deterministic jitter: a fixed irrational-step sequence in [-1, 1].
    let t: Vec<f64> = (0..n)
        .map(|k| (k as f64 + jitter * ((k as f64 * 0.618_033_988_7).fract() * 2.0 - 1.0)) / fs_in)
        .collect();
    let x: Vec<f64> = t.iter().map(|&t| (TAU * f * t + 0.3).sin()).collect();
    let hw = r.half_width_s();
    let at: Vec<f64> = (0..)
        .map(|k| hw + 0.1 + k as f64 / fs_out)
        .take_while(|&t| t < dur - hw - 0.1)
        .collect();
    let y = r.resample(&t, &x, &at);
    let err = at
        .iter()
        .zip(&y)
        .map(|(&t, &y)| (y - (TAU * f * t + 0.3).sin()).abs())
        .fold(0.0, f64::max);
    let amp = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    (err, amp)
}

#[test]
fn passband_within_the_stated_error() {
    for (fs_in, fs_out) in [
        (256.0, 100.0),
        (200.0, 100.0),
        (100.0, 100.0),
        (50.0, 100.0),
    ] {
        let fc = Resampler::between(fs_in, fs_out).cutoff_hz;
        for frac in [0.01, 0.1, 0.3, 0.5, 0.75] {
            let (e, _) = sine_error(frac * fc, fs_in, fs_out, 0.0);
            eprintln!("fs {fs_in}->{fs_out}: f = {:.2} Hz: err {e:.2e}", frac * fc);
            assert!(
                e < PASSBAND_ERROR,
                "fs {fs_in}->{fs_out}, f = {} Hz: {e}",
                frac * fc
            );
        }
    }
}

#[test]
fn stopband_attenuated_as_stated() {
    for (fs_in, fs_out) in [(256.0, 100.0), (200.0, 100.0), (1000.0, 100.0)] {
        let fc = Resampler::between(fs_in, fs_out).cutoff_hz;
        for frac in [1.25, 1.5, 2.0] {
            let f = frac * fc;
            if f >= fs_in / 2.0 {
                continue;
            }
            let (_, amp) = sine_error(f, fs_in, fs_out, 0.0);
            eprintln!("fs {fs_in}->{fs_out}: f = {f:.2} Hz: gain {amp:.2e}");
            assert!(
                amp < STOPBAND_GAIN,
                "fs {fs_in}->{fs_out}, f = {f} Hz: gain {amp}"
            );
        }
    }
}

#[test]
fn clock_jitter_of_one_percent_costs_little_at_low_frequency() {
    // 1 % jitter of the sample times, taken into account through the
    // actual times and their spacing: a 10 Hz tone from 256 Hz to 100 Hz
    // comes back within 1 % (the time error of the samples, 1 % of a step,
    // is 2π·10·0.01/256 ≈ 2.5e-3 of the amplitude; the bound leaves room).
    let (e, _) = sine_error(10.0, 256.0, 100.0, 0.01);
    eprintln!("jitter: {e:.2e}");
    assert!(e < 1e-2, "{e}");
}

#[test]
fn linear_interpolation_error_bound_holds() {
    // f = sin(x), h = 0.01: |error| ≤ h²/8·max|f''| = 1.25e-5.
    let xs: Vec<f64> = (0..1000).map(|k| k as f64 * 0.01).collect();
    let ys: Vec<f64> = xs.iter().map(|x| x.sin()).collect();
    let mut worst: f64 = 0.0;
    for k in 0..9990 {
        let x = k as f64 * 0.001 + 0.0003;
        worst = worst.max((interp::linear(&xs, &ys, x) - x.sin()).abs());
    }
    assert!(worst <= 0.01f64.powi(2) / 8.0 * 1.000_001, "{worst}");
    assert!(
        worst > 0.5 * 0.01f64.powi(2) / 8.0,
        "the bound is tight: {worst}"
    );
}
