//! Golden tests GPU ↔ CPU for the Morlet CWT and the difference maps.
//!
//! Every test gets its backend from [`gpu_or_skip`]: with no adapter it
//! fails under CI (see [`is_ci`]: `CI` set to anything but `false` or `0`)
//! and otherwise prints a loud SKIPPED line to stderr. Every test ends by
//! asserting that no chunk silently fell back to the CPU (the device-loss
//! test, that one did). On a software adapter (lavapipe) the data are small
//! and a low chunk limit forces the chunked paths.

mod common;

use std::io::Write;
use std::sync::Arc;

use driveby::cwt::gpu::{DiffKernels, GpuBackend};
use driveby::cwt::kernel;
use driveby::cwt::maps::{self, MapReductions, MapShape};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Relative L2 bound per map (the issue's).
const REL_L2: f64 = 1e-4;
/// Max-abs bound per map, relative to the map's largest reference value.
const MAX_ABS: f64 = 1e-4;

/// The CI rule, in one place, as a pure function of the `CI` variable's
/// value: set to anything but `false` or `0` (case-insensitive, surrounding
/// whitespace ignored) is CI; unset or empty is not.
fn is_ci(value: Option<&str>) -> bool {
    match value.map(str::trim) {
        None | Some("") => false,
        Some(v) => !(v.eq_ignore_ascii_case("false") || v == "0"),
    }
}

/// Whether this process runs under CI ([`is_ci`] of `$CI`).
fn under_ci() -> bool {
    is_ci(std::env::var("CI").ok().as_deref())
}

/// The adapter rule: a backend on the preferred adapter, or `None` after a
/// loud message when there is none — except under CI ([`under_ci`]), where a
/// missing adapter fails the test.
fn gpu_or_skip(test: &str) -> Option<GpuBackend> {
    match GpuBackend::try_new() {
        Ok(Some(b)) => {
            eprintln!("{test}: GPU adapter {}", b.adapter());
            Some(b)
        }
        Ok(None) => {
            if under_ci() {
                panic!(
                    "{test}: no GPU adapter found and CI is set (CI={:?}; install \
                     mesa-vulkan-drivers libvulkan1)",
                    std::env::var("CI").unwrap_or_default()
                );
            }
            // Through the stderr handle, not eprintln!: libtest captures the
            // print macros of passing tests, and this line must be seen.
            let _ = writeln!(
                std::io::stderr(),
                "\n{bar}\nSKIPPED: no GPU adapter ({test}); set CI=1 to make this a failure\n{bar}",
                bar = "*".repeat(60)
            );
            None
        }
        Err(e) => panic!("{test}: GPU adapter found but unusable: {e}"),
    }
}

/// The end of every GPU test: all its work ran on the device.
fn assert_no_fallback(gpu: &GpuBackend, test: &str) {
    assert!(
        gpu.fallback_reason().is_none(),
        "{test}: the backend fell back to the CPU: {:?}",
        gpu.fallback_reason()
    );
}

#[test]
fn ci_rule() {
    for (value, ci) in [
        (None, false),
        (Some(""), false),
        (Some("true"), true),
        (Some("1"), true),
        (Some("yes"), true),
        (Some("false"), false),
        (Some("FALSE"), false),
        (Some("0"), false),
        (Some(" 0 "), false),
    ] {
        assert_eq!(is_ci(value), ci, "CI={value:?}");
    }
}

fn random_signals(seed: u64, batch: usize, n: usize) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..batch * n)
        .map(|i| {
            // Noise plus a slow oscillation, so low and high scales both carry energy.
            let t = (i % n) as f32;
            rng.random_range(-1.0f32..1.0) + (0.05 * t).sin()
        })
        .collect()
}

/// The reference: the naive §8 transform in f64 of each (normalised) signal.
fn reference_transform(signals: &[f32], n: usize, scales: &[f64], normalize: bool) -> Vec<f32> {
    let mut out = Vec::with_capacity(signals.len() * scales.len());
    for x in signals.chunks_exact(n) {
        let mut v: Vec<f64> = x.iter().map(|&s| s as f64).collect();
        if normalize {
            let mean = v.iter().sum::<f64>() / n as f64;
            let std = (v.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
            v.iter_mut().for_each(|s| *s /= std);
        }
        for &a in scales {
            out.extend(
                kernel::naive_cwt_row(&v, a)
                    .unwrap()
                    .iter()
                    .map(|&c| c as f32),
            );
        }
    }
    out
}

/// Relative L2 and max-abs (relative to the reference's max) differences.
#[must_use]
#[derive(Debug, Clone, Copy, Default)]
struct Diff {
    rel_l2: f64,
    max_abs_rel: f64,
}

impl Diff {
    fn of(got: &[f32], want: &[f32]) -> Diff {
        assert_eq!(got.len(), want.len());
        let (mut num, mut den, mut max_d, mut max_w) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (&g, &w) in got.iter().zip(want) {
            let d = g as f64 - w as f64;
            num += d * d;
            den += (w as f64).powi(2);
            max_d = max_d.max(d.abs());
            max_w = max_w.max((w as f64).abs());
        }
        Diff {
            rel_l2: if den > 0.0 {
                (num / den).sqrt()
            } else {
                num.sqrt()
            },
            max_abs_rel: if max_w > 0.0 { max_d / max_w } else { max_d },
        }
    }

    fn worst(self, o: Diff) -> Diff {
        Diff {
            rel_l2: self.rel_l2.max(o.rel_l2),
            max_abs_rel: self.max_abs_rel.max(o.max_abs_rel),
        }
    }

    fn assert_within(self, what: &str) {
        eprintln!(
            "{what}: worst rel L2 {:.3e}, worst max-abs/max {:.3e}",
            self.rel_l2, self.max_abs_rel
        );
        assert!(
            self.rel_l2 <= REL_L2,
            "{what}: rel L2 {} > {REL_L2}",
            self.rel_l2
        );
        assert!(
            self.max_abs_rel <= MAX_ABS,
            "{what}: max abs {} > {MAX_ABS}",
            self.max_abs_rel
        );
    }
}

/// Per-map comparison of two batches of maps.
fn compare_maps(got: &[f32], want: &[f32], map_len: usize) -> Diff {
    got.chunks_exact(map_len)
        .zip(want.chunks_exact(map_len))
        .fold(Diff::default(), |acc, (g, w)| acc.worst(Diff::of(g, w)))
}

/// A device reduction agrees with the CPU one when its value is within the
/// bound and it lies where the CPU map has (within the bound) the same value:
/// f32 rounding may move a peak between two near-equal maxima.
fn check_reductions(
    got: &[MapReductions],
    want: &[MapReductions],
    cpu_maps: &[f32],
    shape: MapShape,
) {
    assert_eq!(got.len(), want.len());
    let mut worst = 0.0f64;
    for (m, (g, w)) in got.iter().zip(want).enumerate() {
        let map = &cpu_maps[m * shape.len()..(m + 1) * shape.len()];
        for (gp, wp) in [(g.peak, w.peak), (g.band_peak, w.band_peak)] {
            let rel = (gp.value as f64 - wp.value as f64).abs() / (wp.value as f64).max(1e-30);
            worst = worst.max(rel);
            assert!(rel <= REL_L2, "map {m}: peak {gp:?} vs CPU {wp:?}");
            let at = map[gp.scale_index * shape.n + gp.sample].abs() as f64;
            assert!(
                (at - wp.value as f64).abs() <= REL_L2 * wp.value as f64,
                "map {m}: device peak at {gp:?} where the CPU map has {at}, CPU peak {wp:?}"
            );
        }
    }
    eprintln!("reductions: worst relative peak difference {worst:.3e}");
}

/// Scales from 1 to 300 samples, integer and not, so kernels run from 17 to 4801 taps.
const SCALES: [f64; 10] = [1.0, 1.5, 2.0, 3.7, 8.0, 16.0, 40.5, 100.0, 250.0, 300.0];

#[test]
fn transform_matches_cpu_with_chunking() {
    let Some(mut gpu) = gpu_or_skip("transform_matches_cpu_with_chunking") else {
        return;
    };
    let kernels: Arc<DiffKernels> = gpu.kernels_for_scales(&SCALES).unwrap();
    let s = SCALES.len();
    // Lengths: shorter than the largest kernel, not multiples of 64 or 256, one exact tile.
    for (n, batch) in [(37usize, 7usize), (257, 5), (256, 3), (1000, 3)] {
        let signals = random_signals(n as u64, batch, n);
        let want = reference_transform(&signals, n, &SCALES, true);
        // Whole-signal chunks of 2 signals, then scale chunks of 3 rows (a map exceeds the limit).
        for limit in [(2 * s * n * 4) as u64, (3 * n * 4) as u64, u64::MAX] {
            gpu.set_chunk_limit(Some(limit));
            gpu.reset_timings();
            let mut out = vec![f32::NAN; batch * s * n];
            gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
                .unwrap();
            let chunks = gpu.timings().chunks;
            if limit != u64::MAX {
                assert!(chunks > 1, "limit {limit} should force chunking (n {n})");
            }
            compare_maps(&out, &want, s * n).assert_within(&format!(
                "transform n={n} batch={batch} limit={limit} chunks={chunks}"
            ));
        }
    }
    assert_no_fallback(&gpu, "transform_matches_cpu_with_chunking");
}

#[test]
fn transform_without_normalisation_matches_cpu() {
    let Some(mut gpu) = gpu_or_skip("transform_without_normalisation_matches_cpu") else {
        return;
    };
    let scales = [1.0, 5.0, 64.0];
    let kernels = gpu.kernels_for_scales(&scales).unwrap();
    let n = 129;
    let signals: Vec<f32> = random_signals(9, 2, n)
        .iter()
        .map(|v| 3.0 * v + 1.0)
        .collect();
    let want = reference_transform(&signals, n, &scales, false);
    let mut out = vec![0.0; 2 * scales.len() * n];
    gpu.transform_kernels_f32(&kernels, n, &signals, false, &mut out)
        .unwrap();
    compare_maps(&out, &want, scales.len() * n).assert_within("transform, no normalisation");
    assert_no_fallback(&gpu, "transform_without_normalisation_matches_cpu");
}

#[test]
fn device_maps_equal_cpu_maps_on_the_same_transforms() {
    let Some(mut gpu) = gpu_or_skip("device_maps_equal_cpu_maps_on_the_same_transforms") else {
        return;
    };
    let shape = MapShape {
        n_scales: 7,
        n: 301,
    };
    let len = shape.len();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let others: Vec<f32> = (0..9 * len)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    let pair_refs: Vec<f32> = (0..9 * len)
        .map(|_| rng.random_range(-1.0f32..1.0))
        .collect();
    let one_ref = &pair_refs[..len];
    for (refs, label) in [(one_ref, "one reference"), (&pair_refs[..], "pairwise")] {
        for band in [0..7, 2..5, 6..7] {
            let mut want_maps = vec![0.0; others.len()];
            let want = maps::diff_reduce(refs, &others, shape, band.clone(), Some(&mut want_maps))
                .unwrap();
            // 2 maps per chunk.
            gpu.set_chunk_limit(Some((2 * len * 4) as u64));
            let mut got_maps = vec![f32::NAN; others.len()];
            let got = gpu
                .diff_reduce_transforms(refs, &others, shape, band.clone(), Some(&mut got_maps))
                .unwrap();
            assert_eq!(got, want, "{label}, band {band:?}");
            assert_eq!(got_maps, want_maps, "{label}, band {band:?}: maps differ");
            let only = gpu
                .diff_reduce_transforms(refs, &others, shape, band.clone(), None)
                .unwrap();
            assert_eq!(only, want, "{label}, band {band:?}: reductions only");
        }
    }
    // A map of zeros: the peak is (0, 0) and the band peak the band's first element.
    let zeros = vec![0.5f32; len];
    let got = gpu
        .diff_reduce_transforms(&zeros, &zeros, shape, 3..5, None)
        .unwrap();
    assert_eq!(
        got,
        maps::diff_reduce(&zeros, &zeros, shape, 3..5, None).unwrap()
    );
    eprintln!("device maps on identical transforms: bit-identical to the CPU");
    assert_no_fallback(&gpu, "device_maps_equal_cpu_maps_on_the_same_transforms");
}

#[test]
fn maps_from_signals_match_cpu() {
    let Some(mut gpu) = gpu_or_skip("maps_from_signals_match_cpu") else {
        return;
    };
    let kernels = gpu.kernels_for_scales(&SCALES).unwrap();
    let n = 200;
    let shape = MapShape {
        n_scales: SCALES.len(),
        n,
    };
    let band = 3..7;
    let healthy = random_signals(21, 1, n);
    let damaged: Vec<f32> = random_signals(22, 6, n);
    let w_ref = reference_transform(&healthy, n, &SCALES, true);
    let w_oth = reference_transform(&damaged, n, &SCALES, true);
    for (refs, w_refs, label) in [
        (healthy.clone(), w_ref.clone(), "one reference"),
        (
            random_signals(23, 6, n),
            reference_transform(&random_signals(23, 6, n), n, &SCALES, true),
            "pairwise",
        ),
    ] {
        let mut cpu_maps = vec![0.0; w_oth.len()];
        let want =
            maps::diff_reduce(&w_refs, &w_oth, shape, band.clone(), Some(&mut cpu_maps)).unwrap();
        gpu.set_chunk_limit(Some((2 * shape.len() * 4) as u64));
        gpu.reset_timings();
        let mut got_maps = vec![0.0; w_oth.len()];
        let got = gpu
            .diff_reduce_signals(
                &kernels,
                n,
                &refs,
                &damaged,
                true,
                band.clone(),
                Some(&mut got_maps),
            )
            .unwrap();
        assert!(gpu.timings().chunks >= 3, "{label}: chunking not forced");
        compare_maps(&got_maps, &cpu_maps, shape.len())
            .assert_within(&format!("difference maps ({label})"));
        check_reductions(&got, &want, &cpu_maps, shape);
        let only = gpu
            .diff_reduce_signals(&kernels, n, &refs, &damaged, true, band.clone(), None)
            .unwrap();
        assert_eq!(
            only, got,
            "{label}: reductions without maps differ from with maps"
        );
    }
    assert_no_fallback(&gpu, "maps_from_signals_match_cpu");
}

#[test]
fn device_loss_falls_back_to_cpu_without_losing_results() {
    let Some(mut gpu) = gpu_or_skip("device_loss_falls_back_to_cpu_without_losing_results") else {
        return;
    };
    let scales = [1.0, 4.0, 30.0, 250.0];
    let kernels = gpu.kernels_for_scales(&scales).unwrap();
    let (n, batch) = (150, 6);
    let signals = random_signals(5, batch, n);
    let want = reference_transform(&signals, n, &scales, true);
    gpu.set_chunk_limit(Some((scales.len() * n * 4) as u64)); // one signal per chunk
    gpu.inject_device_loss_after(2);
    let mut out = vec![f32::NAN; batch * scales.len() * n];
    gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
        .unwrap();
    assert!(
        gpu.fallback_reason().is_some(),
        "the device loss went unnoticed"
    );
    assert_eq!(
        gpu.timings().chunks,
        2,
        "chunks before the loss ran on the device"
    );
    compare_maps(&out, &want, scales.len() * n).assert_within("transform across a device loss");
    // The backend stays on the CPU afterwards, maps included.
    let shape = MapShape {
        n_scales: scales.len(),
        n,
    };
    let got = gpu
        .diff_reduce_signals(&kernels, n, &signals[..n], &signals, true, 0..2, None)
        .unwrap();
    let w_ref = &want[..shape.len()];
    let cpu = maps::diff_reduce(w_ref, &want, shape, 0..2, None).unwrap();
    assert_eq!(got.len(), cpu.len());
    assert_eq!(got[0].peak.value, 0.0);
    for (g, c) in got.iter().zip(&cpu) {
        assert!((g.peak.value - c.peak.value).abs() <= 1e-4 * c.peak.value.max(1e-6));
    }
    // Still on the CPU at the end, for the reason the loss gave.
    let reason = gpu.fallback_reason();
    assert!(
        reason.is_some(),
        "the backend left the CPU fallback after the device loss"
    );
    eprintln!("device loss: fell back to the CPU ({})", reason.unwrap());
}

/// The GPU through the shared `CwtBackend` trait (what `driveby cwt --backend
/// gpu` runs) against PyWavelets itself: the committed `pywt.cwt(x, scales,
/// 'morl')` float64 fixtures, raw and normalised, within 1e-4 of each row's
/// maximum (f32 arithmetic on the device).
#[test]
fn gpu_matches_pywavelets_fixtures() {
    use driveby::cwt::{CwtBackend, CwtPlanner};
    // Every listed fixture present and nothing unlisted, with or without a GPU.
    common::check_fixture_set();
    let Some(mut gpu) = gpu_or_skip("gpu_matches_pywavelets_fixtures") else {
        return;
    };
    let mut worst = 0.0f64;
    for case in common::CASES {
        let (xs, x) = common::load(&format!("{}.x.npy", case.name));
        let (_, scales) = common::load(&format!("{}.scales.npy", case.name));
        for (suffix, normalize) in case.variants() {
            let name = format!("{}.{suffix}", case.name);
            let (_, want) = common::load(&format!("{name}.npy"));
            let n = xs[1];
            let plan = CwtPlanner::new().plan(n, &scales).unwrap();
            let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
            let mut out = vec![0.0f32; want.len()];
            gpu.transform_f32(&plan, &x32, normalize, &mut out).unwrap();
            for (r, row) in want.chunks(n).enumerate() {
                let peak = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let err = row.iter().enumerate().fold(0.0f64, |m, (b, &w)| {
                    m.max((out[r * n + b] as f64 - w).abs())
                });
                let rel = if peak > 0.0 { err / peak } else { err };
                assert!(rel < 1e-4, "{name} row {r}: {rel:e}");
                worst = worst.max(rel);
            }
        }
    }
    // Every real wavelet and precision: the GPU consumes the plan's taps
    // whatever the wavelet (shaders/cwt.wgsl reads only taps).
    for r in common::wavelet_refs() {
        let plan = CwtPlanner::new().plan_for(r.spec, r.n, &r.scales).unwrap();
        let x32: Vec<f32> = r.x.iter().map(|&v| v as f32).collect();
        let mut out = vec![0.0f32; r.want.len()];
        gpu.transform_f32(&plan, &x32, false, &mut out).unwrap();
        for (row, want) in r.want.chunks(r.n).enumerate() {
            let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = want.iter().enumerate().fold(0.0f64, |m, (b, &w)| {
                m.max((out[row * r.n + b] as f64 - w).abs())
            });
            let rel = if peak > 0.0 { err / peak } else { err };
            assert!(rel < 1e-4, "{} row {row}: {rel:e}", r.spec);
            worst = worst.max(rel);
        }
    }
    // The complex wavelets: two real parts of conj(int_psi), each through
    // the same taps-only shader, interleaved on the host.
    let planner = CwtPlanner::new();
    for r in common::complex_refs() {
        use rustfft::num_complex::Complex;
        let x32: Vec<f32> = r.x.iter().map(|&v| v as f32).collect();
        let mut out = vec![Complex::new(0.0f32, 0.0); r.want.len()];
        driveby::cwt::transform_complex_f32(
            &mut gpu,
            &planner,
            r.spec,
            r.n,
            &r.scales,
            &x32,
            false,
            driveby::cwt::RowOrder::SignalMajor,
            &mut out,
        )
        .unwrap();
        for (row, want) in r.want.chunks(r.n).enumerate() {
            let peak = want.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let err = want.iter().enumerate().fold(0.0f64, |m, (b, w)| {
                let g = out[row * r.n + b];
                m.max((Complex::new(f64::from(g.re), f64::from(g.im)) - w).norm())
            });
            let rel = err / peak;
            assert!(rel < 1e-4, "{} row {row}: {rel:e}", r.spec);
            worst = worst.max(rel);
        }
    }
    eprintln!("GPU vs PyWavelets fixtures: worst row-relative error {worst:.2e}");
    assert_no_fallback(&gpu, "gpu_matches_pywavelets_fixtures");
}

/// A study through the GPU backend against the same study on the CPU: two
/// scenarios (smooth and class A, 4 Monte-Carlo runs each, two channels,
/// `maps = false`). Magnitudes agree within 1e-5 absolute (normalised
/// coefficients reach |W| > 1, so this is within 1e-5 of each map's max |W|),
/// peak times within one sample, onsets within one sample; Monte-Carlo
/// statistics follow; and with `maps = false` the device reads back no more
/// than 5 % of the coefficient bytes it computed.
/// Options of a plain study run into `dir` on `backend`: one thread, no
/// progress bar, no shard, no calibration.
fn study_options(
    dir: &std::path::Path,
    backend: driveby::study::transform::BackendChoice,
) -> driveby::study::runner::RunOptions {
    driveby::study::runner::RunOptions {
        jobs: Some(1),
        ..driveby::study::runner::RunOptions::new(dir, backend)
    }
}

#[test]
fn study_through_the_gpu_backend_matches_the_cpu() {
    use driveby::study::runner::{run, RunOptions};
    use driveby::study::spec::Study;
    use driveby::study::transform::BackendChoice;
    let Some(probe) = gpu_or_skip("study_through_the_gpu_backend_matches_the_cpu") else {
        return;
    };
    drop(probe);
    let text = r#"
name = "gpu-study"
[base]
bridge = "15"
speed = 10.0
severity = 0.4
[sweep]
road = ["A", "B"]
[montecarlo]
runs = 4
seed = 3
snr-db = 40.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 24 }
[output]
channels = ["axle1", "midspan"]
maps = false
pictures = false
"#;
    let study = Study::parse(text, "gpu-study").unwrap();
    let dirs = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let opts = |dir: &std::path::Path, backend| RunOptions {
        jobs: Some(2),
        ..study_options(dir, backend)
    };
    let cpu = run(&study, &opts(dirs.0.path(), BackendChoice::Cpu)).unwrap();
    let gpu = run(&study, &opts(dirs.1.path(), BackendChoice::Gpu)).unwrap();
    assert!(gpu.backend.starts_with("gpu"), "{}", gpu.backend);
    assert!(
        gpu.backend_fallback.is_none(),
        "the study fell back to the CPU: {:?}",
        gpu.backend_fallback
    );
    assert_eq!(cpu.bytes_read_back, 0);
    let share = gpu.bytes_read_back as f64 / gpu.coefficient_bytes as f64;
    eprintln!(
        "study on {}: {} of {} coefficient bytes read back ({:.2} %)",
        gpu.adapter,
        gpu.bytes_read_back,
        gpu.coefficient_bytes,
        100.0 * share
    );
    assert!(
        gpu.bytes_read_back > 0 && share <= 0.05,
        "read back {share}"
    );
    let table = |d: &std::path::Path| -> Vec<std::collections::HashMap<String, String>> {
        let text = std::fs::read_to_string(d.join("summary.csv")).unwrap();
        let mut lines = text.lines();
        let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        lines
            .map(|l| {
                head.iter()
                    .cloned()
                    .zip(l.split(',').map(String::from))
                    .collect()
            })
            .collect()
    };
    let (a, b) = (table(dirs.0.path()), table(dirs.1.path()));
    assert_eq!(a.len(), 4);
    let num = |r: &std::collections::HashMap<String, String>, k: &str| -> f64 {
        r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
    };
    let (mut worst_mag, mut worst_t) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(&b) {
        for k in ["peak_abs_diff", "band_peak_abs_diff", "h0_mean", "h1_mean"] {
            let d = (num(x, k) - num(y, k)).abs();
            worst_mag = worst_mag.max(d);
            assert!(d <= 1e-5, "{} {k}: cpu {} gpu {}", x["id"], x[k], y[k]);
        }
        for k in ["peak_time_s", "band_peak_time_s", "onset_time_s"] {
            let d = (num(x, k) - num(y, k)).abs();
            worst_t = worst_t.max(d);
            assert!(
                d <= 0.01 + 1e-9,
                "{} {k}: cpu {} gpu {}",
                x["id"],
                x[k],
                y[k]
            );
        }
        assert_eq!(x["peak_freq_hz"], y["peak_freq_hz"], "{} peak row", x["id"]);
    }
    eprintln!("study GPU vs CPU: magnitudes within {worst_mag:.2e}, times within {worst_t:.2e} s");
}

// ---------------------------------------------------------------------------
// The FFT path (issue 14): shaders/fft.wgsl against the f64 reference, the
// CPU mirror of its own algorithm, and the PyWavelets fixtures.

/// Relative L2 bound per map of the FFT path (issue 14's target). An f32 FFT
/// of size M = 2^k has a relative L2 error of about (k/2)·2^-24·(a few)
/// ≈ 1e-6 at k = 12: 1e-5 leaves room for the products and the f32 output.
const FFT_REL_L2: f64 = 1e-5;

/// Relative L2 of `got` against `want` (f64).
fn rel_l2(got: &[f32], want: &[f64]) -> f64 {
    let (num, den) = got.iter().zip(want).fold((0.0, 0.0), |(n, d), (&g, &w)| {
        (n + (g as f64 - w).powi(2), d + w * w)
    });
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// The f64 reference per signal: the naive §8 transform of the normalised
/// signal (no f32 rounding of the result).
fn reference_f64(signals: &[f32], n: usize, scales: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(signals.len() * scales.len());
    for x in signals.chunks_exact(n) {
        let v = driveby::cwt::prepare_signal(0, x, true).unwrap();
        for &a in scales {
            out.extend(kernel::naive_cwt_row(&v, a).unwrap());
        }
    }
    out
}

/// Scales with filters from 17 to 2601 taps (the benchmark's 0.5–20 Hz
/// range at 100 Hz spans 66 … 2601).
const FFT_SCALES: [f64; 11] = [
    1.0, 2.0, 4.1, 8.0, 16.0, 40.5, 80.0, 120.0, 162.5, 200.0, 250.0,
];

/// Powers of two, primes and odd lengths; FFT sizes from the adapter's
/// largest down to 256 points (overlap-save with several blocks) and 64
/// (everything direct); whole-signal
/// and per-scale chunks. At the adapter's size every case must run its
/// long scales by FFT, at 256 points the long signals by overlap-save; and
/// the device must agree with the f64 reference and with the CPU mirror of
/// the FFT kernels within [`FFT_REL_L2`] per map.
#[test]
fn fft_path_matches_the_f64_reference_and_its_mirror() {
    let Some(mut gpu) = gpu_or_skip("fft_path_matches_the_f64_reference_and_its_mirror") else {
        return;
    };
    let kernels = gpu.kernels_for_scales(&FFT_SCALES).unwrap();
    let s = FFT_SCALES.len();
    let adapter_max = gpu.max_fft();
    assert!(
        adapter_max >= 2048,
        "the adapter's workgroup FFT: {adapter_max}"
    );
    let mut worst_ref = 0.0f64;
    let mut worst_mirror = 0.0f64;
    for (n, batch) in [
        (1024usize, 3usize),
        (256, 2),
        (997, 3),
        (127, 2),
        (1001, 2),
        (37, 2),
    ] {
        let signals = random_signals(7 * n as u64, batch, n);
        let want = reference_f64(&signals, n, &FFT_SCALES);
        for max_fft in [adapter_max, 256, 64] {
            gpu.set_max_fft(Some(max_fft));
            let plan = gpu.device_plan(&kernels, n).unwrap();
            // Smaller blocks fit only shorter filters, which the model may
            // run directly (64 points: everything direct).
            assert!(
                max_fft < adapter_max || !plan.groups.is_empty(),
                "n {n} max_fft {max_fft}: no FFT group ({:?})",
                plan.methods(&kernels)
            );
            if max_fft == 256 && n >= 997 {
                assert!(
                    plan.groups.iter().any(|g| g.group.blocks > 1),
                    "n {n}: 256-point blocks must run overlap-save"
                );
            }
            let mut mirror = vec![0.0f32; batch * s * n];
            for (i, x) in signals.chunks_exact(n).enumerate() {
                let v = driveby::cwt::prepare_signal(0, x, true).unwrap();
                plan.mirror_transform(&kernels, &v, &mut mirror[i * s * n..(i + 1) * s * n]);
            }
            let mut case_worst = 0.0f64;
            for limit in [(s * n * 4) as u64, (3 * n * 4) as u64, u64::MAX] {
                gpu.set_chunk_limit(Some(limit));
                gpu.reset_timings();
                let mut out = vec![f32::NAN; batch * s * n];
                gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
                    .unwrap();
                if limit != u64::MAX {
                    assert!(gpu.timings().chunks > 1, "limit {limit} must chunk");
                }
                for m in 0..batch {
                    let r = m * s * n..(m + 1) * s * n;
                    let e_ref = rel_l2(&out[r.clone()], &want[r.clone()]);
                    let mirror64: Vec<f64> = mirror[r.clone()].iter().map(|&v| v as f64).collect();
                    let e_mir = rel_l2(&out[r], &mirror64);
                    assert!(
                        e_ref <= FFT_REL_L2 && e_mir <= FFT_REL_L2,
                        "n {n} max_fft {max_fft} limit {limit} signal {m}: rel L2 {e_ref:e} vs f64, {e_mir:e} vs mirror"
                    );
                    worst_ref = worst_ref.max(e_ref);
                    worst_mirror = worst_mirror.max(e_mir);
                    case_worst = case_worst.max(e_ref);
                }
            }
            eprintln!(
                "fft n={n} max_fft={max_fft}: worst rel L2 {case_worst:.2e}, methods {:?}",
                plan.methods(&kernels)
                    .iter()
                    .map(|g| format!("{} x{} M={} B={}", g.method, g.scales, g.fft_size, g.blocks))
                    .collect::<Vec<_>>()
            );
        }
        // The mirror itself is the f64 algorithm: it matches the reference to f32 rounding.
        let plan = gpu.device_plan(&kernels, n).unwrap();
        let mut mirror = vec![0.0f32; s * n];
        let v = driveby::cwt::prepare_signal(0, &signals[..n], true).unwrap();
        plan.mirror_transform(&kernels, &v, &mut mirror);
        assert!(rel_l2(&mirror, &want[..s * n]) <= 1e-7, "mirror n {n}");
    }
    gpu.set_max_fft(None);
    gpu.set_chunk_limit(None);
    eprintln!(
        "fft path: worst rel L2 {worst_ref:.3e} vs the f64 reference, {worst_mirror:.3e} vs the CPU mirror"
    );
    assert_no_fallback(&gpu, "fft_path_matches_the_f64_reference_and_its_mirror");
}

/// The FFT path against PyWavelets itself (`pywt.cwt(x, scales, 'morl')`,
/// float64 fixtures), raw and normalised, per fixture rel L2 ≤
/// [`FFT_REL_L2`], at the adapter's FFT size and with 64-point blocks.
#[test]
fn fft_path_matches_pywavelets_fixtures() {
    use driveby::cwt::{CwtBackend, CwtPlanner};
    common::check_fixture_set();
    let Some(mut gpu) = gpu_or_skip("fft_path_matches_pywavelets_fixtures") else {
        return;
    };
    let mut ffts = 0;
    for max_fft in [gpu.max_fft(), 64] {
        gpu.set_max_fft(Some(max_fft));
        for case in common::CASES {
            let (xs, x) = common::load(&format!("{}.x.npy", case.name));
            let (_, scales) = common::load(&format!("{}.scales.npy", case.name));
            let n = xs[1];
            let plan = CwtPlanner::new().plan(n, &scales).unwrap();
            let kernels = gpu.kernels_for_plan(&plan).unwrap();
            ffts += gpu.device_plan(&kernels, n).unwrap().groups.len();
            for (suffix, normalize) in case.variants() {
                let name = format!("{}.{suffix}", case.name);
                let (_, want) = common::load(&format!("{name}.npy"));
                let x32: Vec<f32> = x.iter().map(|&v| v as f32).collect();
                let mut out = vec![0.0f32; want.len()];
                gpu.transform_f32(&plan, &x32, normalize, &mut out).unwrap();
                let e = rel_l2(&out, &want);
                eprintln!("fixture {name} (n {n}, max_fft {max_fft}): rel L2 {e:.3e}");
                assert!(e <= FFT_REL_L2, "{name} max_fft {max_fft}: rel L2 {e:e}");
            }
        }
    }
    assert!(ffts > 0, "no fixture ran through an FFT group");
    gpu.set_max_fft(None);
    assert_no_fallback(&gpu, "fft_path_matches_pywavelets_fixtures");
}

/// Every FFT size the adapter allows, 16 points up (each its own generated
/// schedule of stages, `src/cwt/gpu/fft_stages.rs`): with the FFT made cheap
/// and the size capped at M, two scales whose filters are about M/5 long runs by
/// M-point overlap-save blocks on a signal of 3M + 5 samples, within
/// [`FFT_REL_L2`] of the f64 reference.
#[test]
fn fft_every_size_matches_the_f64_reference() {
    let test = "fft_every_size_matches_the_f64_reference";
    let Some(mut gpu) = gpu_or_skip(test) else {
        return;
    };
    let adapter_max = gpu.max_fft();
    gpu.set_cost(FFT_CHEAP).unwrap();
    let mut m = 16;
    while m <= adapter_max {
        gpu.set_max_fft(Some(m));
        // Morlet filters span about 16·a + 1 taps; overlap-save blocks must
        // be at least twice the filter.
        let grid = [m as f64 / 100.0, m as f64 / 80.0];
        let kernels = gpu.kernels_for_scales(&grid).unwrap();
        let (n, batch) = (3 * m + 5, 2);
        let plan = gpu.device_plan(&kernels, n).unwrap();
        assert!(
            plan.groups
                .iter()
                .any(|g| g.group.size == m && g.group.blocks > 1),
            "M {m}: {:?}",
            plan.methods(&kernels)
        );
        let signals = random_signals(m as u64, batch, n);
        let want = reference_f64(&signals, n, &grid);
        let mut out = vec![f32::NAN; batch * grid.len() * n];
        gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
            .unwrap();
        let worst = (0..batch * grid.len())
            .map(|r| rel_l2(&out[r * n..(r + 1) * n], &want[r * n..(r + 1) * n]))
            .fold(0.0, f64::max);
        eprintln!("{test}: M {m}, n {n}: worst rel L2 {worst:.3e}");
        assert!(worst <= FFT_REL_L2, "M {m}: rel L2 {worst:e}");
        m *= 2;
    }
    gpu.set_max_fft(None);
    gpu.set_cost(STATED_COST).unwrap();
    assert_no_fallback(&gpu, test);
}

/// The per-scale choice is a pure function of (filter lengths, n, largest
/// FFT size): the same plan twice, short filters direct, long ones by FFT,
/// and `set_max_fft(Some(0))` (or a size below 16) makes everything direct.
#[test]
fn per_scale_choice_is_deterministic() {
    let Some(mut gpu) = gpu_or_skip("per_scale_choice_is_deterministic") else {
        return;
    };
    let grid = driveby::cwt::gpu::bench::log_frequency_scales(0.5, 20.0, 64, 100.0);
    let kernels = gpu.kernels_for_scales(&grid).unwrap();
    let a = gpu.device_plan(&kernels, 1024).unwrap();
    let b = gpu.device_plan(&kernels, 1024).unwrap();
    assert_eq!(a.methods(&kernels), b.methods(&kernels));
    assert_eq!(a.direct, b.direct);
    let in_fft: usize = a.groups.iter().map(|g| g.group.members.len()).sum();
    assert_eq!(in_fft + a.direct.len(), 64);
    // The longest filter (0.5 Hz, 2601 taps) goes by FFT.
    assert!(a.groups.iter().any(|g| g.group.members.contains(&63)));
    gpu.set_max_fft(Some(0));
    let d = gpu.device_plan(&kernels, 1024).unwrap();
    assert!(d.groups.is_empty() && d.direct.len() == 64);
    gpu.set_max_fft(None);
}

/// An odd FFT group: three long scales (all by FFT), so the last pair holds
/// one scale (`row_b = NO_ROW` in `fft.wgsl`), within [`FFT_REL_L2`] of the
/// f64 reference.
#[test]
fn fft_odd_group_matches_the_f64_reference() {
    let Some(mut gpu) = gpu_or_skip("fft_odd_group_matches_the_f64_reference") else {
        return;
    };
    let scales = [40.5, 80.0, 162.5];
    let kernels = gpu.kernels_for_scales(&scales).unwrap();
    let n = 301;
    let signals = random_signals(11, 2, n);
    let want = reference_f64(&signals, n, &scales);
    {
        let max_fft = gpu.max_fft();
        let plan = gpu.device_plan(&kernels, n).unwrap();
        assert!(
            plan.groups
                .iter()
                .any(|g| g.pairs.iter().any(|p| p.1.is_none())),
            "expected a pair with one scale: {:?}",
            plan.methods(&kernels)
        );
        let mut out = vec![f32::NAN; 2 * scales.len() * n];
        gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
            .unwrap();
        let e = rel_l2(&out, &want);
        eprintln!(
            "odd group, max_fft {max_fft}: rel L2 {e:.3e} ({:?})",
            plan.methods(&kernels)
        );
        assert!(e <= FFT_REL_L2, "odd group max_fft {max_fft}: rel L2 {e:e}");
    }
    assert_no_fallback(&gpu, "fft_odd_group_matches_the_f64_reference");
}

/// `driveby bench cwt --backend gpu` reports how every scale ran: the
/// method lines cover each scale once, direct-only mode has no FFT line,
/// and `vs_cpu` gives a positive ratio.
#[test]
fn bench_reports_the_method_per_scale_group() {
    use driveby::cwt::gpu::bench::{run_gpu_bench, GpuBenchMode, GpuBenchOptions};
    let Some(mut gpu) = gpu_or_skip("bench_reports_the_method_per_scale_group") else {
        return;
    };
    for direct_only in [false, true] {
        let opts = GpuBenchOptions {
            mode: GpuBenchMode::Transform,
            repeats: 1,
            direct_only,
            vs_cpu: true,
            readback_probe: true,
            timestamps: true,
        };
        let spec = driveby::cwt::KernelSpec::default();
        let r = run_gpu_bench(&mut gpu, spec, 2, 512, 8, opts).unwrap();
        let covered: usize = r.methods.iter().map(|g| g.scales).sum();
        assert_eq!(covered, 8, "{:?}", r.methods);
        assert_eq!(
            r.methods.iter().any(|g| g.method == "fft"),
            !direct_only,
            "{:?}",
            r.methods
        );
        assert!(r.gpu_over_cpu.unwrap() > 0.0);
        assert!(r.readback_bandwidth_bytes_per_second.unwrap() > 0.0);
        // The device figure is there exactly when the adapter offers timestamps.
        assert_eq!(r.device_compute_s.is_some(), r.timestamps_supported);
    }
    gpu.set_max_fft(None);
    assert_no_fallback(&gpu, "bench_reports_the_method_per_scale_group");
}

/// Issue 14: the dispatch parameters and bind groups are made once and
/// reused. A second call of the same shape creates no bind group; a batch
/// whose buffers must grow creates new ones (the old ones, bound to the
/// replaced buffers, are dropped) and still matches the reference, so a
/// stale group is never bound. Tolerance: the golden bounds of
/// [`compare_maps`] (rel L2 and max-abs 1e-4, f32 on the device).
#[test]
fn bind_groups_are_reused_and_invalidated_when_buffers_grow() {
    let test = "bind_groups_are_reused_and_invalidated_when_buffers_grow";
    let Some(mut gpu) = gpu_or_skip(test) else {
        return;
    };
    // Short and long filters: direct scales and FFT groups in one plan.
    let scales = [1.0, 4.0, 30.0, 250.0];
    let kernels = gpu.kernels_for_scales(&scales).unwrap();
    let n = 300;
    let s = scales.len();
    gpu.set_chunk_limit(Some((2 * s * n * 4) as u64)); // 2 signals per chunk
    let run = |gpu: &mut GpuBackend, batch: usize, seed: u64| {
        let signals = random_signals(seed, batch, n);
        let want = reference_transform(&signals, n, &scales, true);
        let mut out = vec![f32::NAN; batch * s * n];
        gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
            .unwrap();
        compare_maps(&out, &want, s * n).assert_within(&format!("{test}: batch {batch}"));
    };
    run(&mut gpu, 5, 1);
    let (made, held) = gpu.bind_groups();
    assert!(made > 0, "no bind group was made");
    run(&mut gpu, 5, 2);
    assert_eq!(
        gpu.bind_groups(),
        (made, held),
        "the same shape made new bind groups"
    );
    // Larger chunks: the signal and coefficient buffers grow.
    gpu.set_chunk_limit(Some((4 * s * n * 4) as u64));
    run(&mut gpu, 8, 3);
    let (made2, held2) = gpu.bind_groups();
    assert!(made2 > made, "grown buffers reused stale bind groups");
    assert!(
        held2 <= held,
        "bind groups of replaced buffers are still held ({held2} > {held})"
    );
    // Maps on the device share the cache too.
    let signals = random_signals(4, 3, n);
    gpu.diff_reduce_signals(&kernels, n, &signals[..n], &signals, true, 0..s, None)
        .unwrap();
    let (made3, _) = gpu.bind_groups();
    gpu.diff_reduce_signals(&kernels, n, &signals[..n], &signals, true, 0..s, None)
        .unwrap();
    assert_eq!(gpu.bind_groups().0, made3, "maps made new bind groups");
    assert_no_fallback(&gpu, test);
}

/// Timestamp ticks to seconds: ticks × period (ns) × 1e-9, and a chunk's
/// passes summed end − begin (a reset pair counts 0). Exact values.
#[test]
fn timestamp_ticks_convert_with_the_period() {
    use driveby::cwt::gpu::timestamps::{passes_seconds, ticks_to_seconds};
    assert_eq!(ticks_to_seconds(1_000_000_000, 1.0), 1.0);
    assert!((ticks_to_seconds(4_000, 2.5) - 1e-5).abs() < 1e-18);
    assert_eq!(ticks_to_seconds(0, 83.3), 0.0);
    // Two passes of 100 and 50 ticks, one reset pair (end < begin), 2 ns per tick.
    let stamps = [1_000, 1_100, 2_000, 2_050, 9_000, 10];
    assert!((passes_seconds(&stamps, 2.0) - 300e-9).abs() < 1e-20);
}

/// Issue 14: device time from timestamp queries. Where the adapter offers
/// them, a transform's device compute time is > 0 and at most the host's
/// compute time of the same chunks (the passes are part of it); on a
/// software adapter (lavapipe: the passes are the host's own work) it is
/// also at least a tenth of it, which catches a unit slip of 10³. Switched
/// off, or on an adapter without them, it is `None`.
#[test]
fn device_time_from_timestamps_is_within_host_compute_time() {
    let test = "device_time_from_timestamps_is_within_host_compute_time";
    let Some(mut gpu) = gpu_or_skip(test) else {
        return;
    };
    let scales = driveby::cwt::gpu::bench::log_frequency_scales(0.5, 20.0, 16, 100.0);
    let kernels = gpu.kernels_for_scales(&scales).unwrap();
    let (n, batch) = (1024, 16);
    let signals = random_signals(9, batch, n);
    let mut out = vec![0.0f32; batch * scales.len() * n];
    gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
        .unwrap(); // warm-up: pipelines
    gpu.reset_timings();
    gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
        .unwrap();
    let t = gpu.timings();
    if gpu.timestamps_supported() {
        let d = t
            .device_compute_s
            .expect("timestamps supported but no device time");
        eprintln!("{test}: device {d:.6} s, host compute {:.6} s", t.compute_s);
        assert!(d > 0.0, "device time {d} s is not positive");
        assert!(
            d <= t.compute_s,
            "device time {d} s exceeds the host's compute time {} s",
            t.compute_s
        );
        if gpu.adapter().software {
            assert!(
                d >= 0.1 * t.compute_s,
                "device time {d} s is under a tenth of the host's {} s on a software adapter",
                t.compute_s
            );
        }
    } else {
        let _ = writeln!(
            std::io::stderr(),
            "\n{bar}\n{test}: TIMESTAMPS UNSUPPORTED by adapter {}: only the None path is checked\n{bar}",
            gpu.adapter(),
            bar = "*".repeat(60)
        );
        assert_eq!(t.device_compute_s, None);
    }
    gpu.set_timestamps(false);
    gpu.reset_timings();
    gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
        .unwrap();
    assert_eq!(gpu.timings().device_compute_s, None, "timestamps off");
    assert_no_fallback(&gpu, test);
}

// ---------------------------------------------------------------------------
// Opt-in calibration of the GPU cost model (issue 14).

use driveby::cwt::gpu::calibration::{
    CalibratedAdapter, Calibration, CalibrationFile, Measured, FORMAT,
};
use driveby::cwt::gpu::fft::{DevicePlan, GpuCost, STATED_COST};

/// A calibration file for `gpu`'s adapter with `constants`, written to `path`.
fn write_calibration(gpu: &GpuBackend, constants: GpuCost, path: &std::path::Path) {
    let a = gpu.adapter();
    let file = CalibrationFile {
        format: FORMAT.into(),
        adapter: CalibratedAdapter {
            name: a.name.clone(),
            driver: a.driver.clone(),
            backend: a.backend.clone(),
        },
        wgpu_version: "test".into(),
        constants,
        measured: Measured {
            direct_ns_per_unit: 1.0,
            fft_ns_per_unit: 1.0,
            clock: "test".into(),
            shape: (1, 1, 1),
        },
        date_utc: "2026-01-01".into(),
        unix_s: 0,
        command: "test".into(),
    };
    std::fs::write(path, serde_json::to_string_pretty(&file).unwrap()).unwrap();
}

/// FFT made as dear as allowed (every scale direct), or as cheap.
const FFT_DEAR: GpuCost = GpuCost {
    direct_per_mac: 1e-3,
    direct_per_output: 1e-3,
    fft_per_nlogn: 1e6,
    fft_per_sample: 1e6,
    fft_per_call: 1e6,
};
const FFT_CHEAP: GpuCost = GpuCost {
    direct_per_mac: 1e3,
    direct_per_output: 1e3,
    fft_per_nlogn: 1e-3,
    fft_per_sample: 1e-3,
    fft_per_call: 1e-3,
};

/// Without a calibration the choice is today's (the stated constants,
/// [`DevicePlan::new`]) and recorded as "stated constants"; a calibration
/// that makes the FFT very dear gives every scale to the direct kernel, one
/// that makes it very cheap every scale to FFT groups, and the transform
/// stays within the golden bounds of [`compare_maps`] either way (the
/// choice changes the method, not the result beyond f32 rounding).
#[test]
fn calibration_constants_drive_the_per_scale_choice() {
    let test = "calibration_constants_drive_the_per_scale_choice";
    let Some(mut gpu) = gpu_or_skip(test) else {
        return;
    };
    // Short filters (direct under the stated constants) and long ones (FFT).
    let grid = [1.0, 2.0, 4.0, 8.0, 30.0, 120.0, 250.0];
    let kernels = gpu.kernels_for_scales(&grid).unwrap();
    let (n, batch, s) = (1024, 2, grid.len());
    let stated = gpu.device_plan(&kernels, n).unwrap();
    assert!(
        !stated.direct.is_empty() && !stated.groups.is_empty(),
        "the stated choice should mix methods here: {:?}",
        stated.methods(&kernels)
    );
    let today = DevicePlan::new(&kernels, n, gpu.max_fft()).unwrap();
    assert_eq!(stated.methods(&kernels), today.methods(&kernels));
    assert_eq!(stated.direct, today.direct);
    assert_eq!(gpu.cost(), STATED_COST);
    assert_eq!(gpu.cost_record()["source"], "stated constants");
    let dir = tempfile::tempdir().unwrap();
    let signals = random_signals(21, batch, n);
    let want = reference_transform(&signals, n, &grid, true);
    for (name, constants, all_direct) in [("dear", FFT_DEAR, true), ("cheap", FFT_CHEAP, false)] {
        let path = dir.path().join(format!("{name}.json"));
        write_calibration(&gpu, constants, &path);
        gpu.set_calibration(Some(Calibration::load(&path).unwrap()))
            .unwrap();
        let plan = gpu.device_plan(&kernels, n).unwrap();
        if all_direct {
            assert!(
                plan.groups.is_empty(),
                "{name}: {:?}",
                plan.methods(&kernels)
            );
            assert_eq!(plan.direct.len(), s);
        } else {
            assert!(
                plan.direct.is_empty(),
                "{name}: {:?}",
                plan.methods(&kernels)
            );
        }
        assert_ne!(plan.methods(&kernels), stated.methods(&kernels), "{name}");
        let record = gpu.cost_record();
        assert_eq!(record["source"], "calibration");
        assert_eq!(record["file"], path.display().to_string());
        assert_eq!(
            record["constants_ns"]["fft_per_call"],
            constants.fft_per_call
        );
        let mut out = vec![f32::NAN; batch * s * n];
        gpu.transform_kernels_f32(&kernels, n, &signals, true, &mut out)
            .unwrap();
        compare_maps(&out, &want, s * n).assert_within(&format!("{test}: {name}"));
    }
    gpu.set_calibration(None).unwrap();
    assert_eq!(gpu.device_plan(&kernels, n).unwrap().direct, stated.direct);
    assert_no_fallback(&gpu, test);
}

/// A calibration from another adapter is refused with both adapters named;
/// a constant that is zero, negative or above the bound is refused with
/// its field, value and range; a wrong format likewise. No panic, and the
/// backend keeps its constants.
#[test]
fn calibration_of_another_adapter_or_with_bad_constants_is_refused() {
    let test = "calibration_of_another_adapter_or_with_bad_constants_is_refused";
    let Some(mut gpu) = gpu_or_skip(test) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cal.json");
    write_calibration(&gpu, FFT_DEAR, &path);
    let text = std::fs::read_to_string(&path).unwrap();
    let other = text.replace(
        &format!("\"name\": {:?}", gpu.adapter().name),
        "\"name\": \"Imaginary GPU 9000\"",
    );
    assert_ne!(other, text);
    std::fs::write(&path, &other).unwrap();
    let err = gpu
        .set_calibration(Some(Calibration::load(&path).unwrap()))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("Imaginary GPU 9000") && err.contains(&gpu.adapter().name),
        "{err}"
    );
    assert_eq!(gpu.cost(), STATED_COST, "a refused calibration was applied");
    for field in [
        "direct_per_mac",
        "direct_per_output",
        "fft_per_nlogn",
        "fft_per_sample",
        "fft_per_call",
    ] {
        for bad in ["0.0", "-1.0", "2000000.0"] {
            let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
            v["constants"][field] = serde_json::from_str(bad).unwrap();
            std::fs::write(&path, v.to_string()).unwrap();
            let err = Calibration::load(&path).unwrap_err().to_string();
            assert!(
                err.contains(&format!("constants.{field}"))
                    && err.contains(&bad.parse::<f64>().unwrap().to_string())
                    && err.contains("(0, 1e6]"),
                "{field} = {bad}: {err}"
            );
        }
    }
    std::fs::write(&path, text.replace(FORMAT, "something-else/1")).unwrap();
    let err = Calibration::load(&path).unwrap_err().to_string();
    assert!(err.contains("calibration format"), "{err}");
    assert_no_fallback(&gpu, test);
}

/// `driveby run --gpu-calibration FILE` (RunOptions::gpu_calibration): the
/// manifest records "stated constants" without it, and the file's path,
/// SHA-256 and constants with it; the CPU backend refuses it.
#[test]
fn study_manifest_records_the_gpu_cost_model() {
    use driveby::study::runner::{run, RunOptions};
    use driveby::study::spec::Study;
    use driveby::study::transform::BackendChoice;
    use sha2::Digest;
    let test = "study_manifest_records_the_gpu_cost_model";
    let Some(gpu) = gpu_or_skip(test) else {
        return;
    };
    let text = r#"
name = "gpu-cal"
[base]
bridge = "15"
speed = 10.0
severity = 0.4
[transform]
frequencies = { min = 1.0, max = 10.0, count = 8 }
[output]
channels = ["axle1"]
maps = false
pictures = false
"#;
    let study = Study::parse(text, "gpu-cal").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("cal.json");
    write_calibration(&gpu, FFT_CHEAP, &cal);
    drop(gpu);
    let opts = |out: &str, backend, cal: Option<&std::path::Path>| RunOptions {
        gpu_calibration: cal.map(|p| p.to_path_buf()),
        ..study_options(&dir.path().join(out), backend)
    };
    let manifest = |out: &str| -> serde_json::Value {
        let t = std::fs::read_to_string(dir.path().join(out).join("manifest.json")).unwrap();
        serde_json::from_str(&t).unwrap()
    };
    run(&study, &opts("stated", BackendChoice::Gpu, None)).unwrap();
    assert_eq!(
        manifest("stated")["gpu_cost_model"]["source"],
        "stated constants"
    );
    run(&study, &opts("calibrated", BackendChoice::Gpu, Some(&cal))).unwrap();
    let m = manifest("calibrated")["gpu_cost_model"].clone();
    assert_eq!(m["source"], "calibration", "{m}");
    assert_eq!(m["file"], cal.display().to_string());
    let sha = format!("{:x}", sha2::Sha256::digest(std::fs::read(&cal).unwrap()));
    assert_eq!(m["sha256"], sha);
    assert_eq!(
        m["constants_ns"]["direct_per_mac"],
        FFT_CHEAP.direct_per_mac
    );
    let err = run(&study, &opts("cpu", BackendChoice::Cpu, Some(&cal)))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("--gpu-calibration") && err.contains("GPU backend only"),
        "{err}"
    );
    // Another adapter's file: refused by the run, naming it.
    let other = dir.path().join("other.json");
    let text = std::fs::read_to_string(&cal).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["adapter"]["name"] = "Imaginary GPU 9000".into();
    std::fs::write(&other, v.to_string()).unwrap();
    let err = run(&study, &opts("other", BackendChoice::Gpu, Some(&other)))
        .unwrap_err()
        .to_string();
    assert!(err.contains("Imaginary GPU 9000"), "{err}");
    // Results of the stated constants are not resumed under a calibration
    // (the per-scale choice differs, so the results differ at rounding
    // level): refused as another backend's, naming the calibration.
    let err = run(&study, &opts("stated", BackendChoice::Gpu, Some(&cal)))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cost model: calibration") && err.contains(&sha[..12]),
        "{err}"
    );
    let m = manifest("calibrated");
    assert!(
        m["backend"].as_str().unwrap().contains(&sha[..12]),
        "{}",
        m["backend"]
    );
    // Sharded under the calibration and merged: the merged manifest
    // records the shards' cost model.
    for k in 0..2 {
        let o = RunOptions {
            shard: Some(driveby::study::shard::Shard { index: k, count: 2 }),
            ..opts("sharded", BackendChoice::Gpu, Some(&cal))
        };
        run(&study, &o).unwrap();
    }
    driveby::study::merge::merge(
        &study,
        &driveby::study::merge::MergeOptions {
            out_dir: dir.path().join("sharded"),
            count: None,
            allow_mixed: false,
            force: false,
        },
    )
    .unwrap();
    let m = manifest("sharded")["gpu_cost_model"].clone();
    assert_eq!(m["source"], "calibration", "{m}");
    assert_eq!(m["sha256"], sha);
}

/// `driveby bench cwt --backend gpu --calibrate`: the measurement gives
/// constants that pass the checks, a file for this adapter that loads and
/// is accepted, and leaves the backend on the stated constants.
#[test]
fn calibrate_measures_usable_constants_on_this_adapter() {
    let test = "calibrate_measures_usable_constants_on_this_adapter";
    let Some(mut gpu) = gpu_or_skip(test) else {
        return;
    };
    let file = driveby::cwt::gpu::calibration::calibrate(
        &mut gpu,
        driveby::cwt::KernelSpec::default(),
        "test",
    )
    .unwrap();
    eprintln!("{test}: {:?} ({})", file.constants, file.measured.clock);
    assert_eq!(
        gpu.cost(),
        STATED_COST,
        "calibration left its constants behind"
    );
    assert_eq!(file.adapter.name, gpu.adapter().name);
    assert!(
        file.wgpu_version.starts_with("30."),
        "{}",
        file.wgpu_version
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cal.json");
    std::fs::write(&path, serde_json::to_string(&file).unwrap()).unwrap();
    gpu.set_calibration(Some(Calibration::load(&path).unwrap()))
        .unwrap();
    assert_eq!(gpu.cost(), file.constants);
    assert_no_fallback(&gpu, test);
}

/// `driveby cwt --gpu-calibration FILE`: the transform's per-scale choice
/// under a calibration of this adapter, recorded in the sidecar (cost model
/// and backend name); the same coefficients as the stated choice within
/// the golden bound (both methods are within it); refused on the CPU backend.
#[test]
fn cwt_command_takes_a_gpu_calibration() {
    let test = "cwt_command_takes_a_gpu_calibration";
    let Some(gpu) = gpu_or_skip(test) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("calibration.json");
    write_calibration(&gpu, FFT_DEAR, &cal);
    drop(gpu);
    let csv = dir.path().join("s.csv");
    let mut text = String::from("a\n");
    for k in 0..700 {
        text += &format!(
            "{}\n",
            (k as f64 * 0.113).sin() + 0.2 * (k as f64 * 0.71).cos()
        );
    }
    std::fs::write(&csv, text).unwrap();
    let cwt = |out: &str, backend: &str, cal: Option<&std::path::Path>| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_driveby"));
        c.args(["cwt", "--input"]).arg(&csv);
        c.args([
            "--freqs",
            "0.5:20:24",
            "--fs",
            "100",
            "--backend",
            backend,
            "--out",
        ]);
        c.arg(dir.path().join(out));
        if let Some(p) = cal {
            c.arg("--gpu-calibration").arg(p);
        }
        c.output().unwrap()
    };
    let read = |out: &str| -> Vec<f32> {
        let bytes = std::fs::read(dir.path().join(out)).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        npy.into_vec::<f32>().unwrap()
    };
    let o = cwt("stated.npy", "gpu", None);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = cwt("with-cal.npy", "gpu", Some(&cal));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let meta: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("with-cal.json")).unwrap()).unwrap();
    assert_eq!(meta["gpu_cost_model"]["source"], "calibration", "{meta}");
    assert!(meta["backend"]
        .as_str()
        .unwrap()
        .contains("cost model: calibration"));
    let (a, b) = (read("stated.npy"), read("with-cal.npy"));
    let num: f64 = a
        .iter()
        .zip(&b)
        .map(|(x, y)| ((x - y) as f64).powi(2))
        .sum();
    let den: f64 = a.iter().map(|x| (*x as f64).powi(2)).sum();
    let rel = (num / den).sqrt();
    eprintln!("{test}: stated vs all-direct choice rel L2 {rel:.2e}");
    assert!(rel < 1e-5, "{rel}");
    let o = cwt("cpu.npy", "cpu", Some(&cal));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--gpu-calibration"));
}
