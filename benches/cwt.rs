//! Criterion benchmarks of the Morlet CWT, CPU (issue 3) and GPU (issue 4): throughput in
//! coefficients (signals × scales × samples) for the two reference cases,
//! scales from log-spaced 0.5–20 Hz at fs = 100 Hz. Run with
//! `cargo bench --bench cwt`; see BENCHMARKS.md for figures.

use std::io::Write;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use driveby::cwt::gpu::bench::log_frequency_scales;
use driveby::cwt::gpu::GpuBackend;
use driveby::cwt::{bench_scales, CpuBackend, CwtBackend, CwtPlanner};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cwt_cpu(c: &mut Criterion) {
    let planner = CwtPlanner::new();
    let mut be = CpuBackend::new();
    let mut g = c.benchmark_group("cwt_cpu");
    g.sample_size(20);
    for (batch, n, s) in [(64usize, 1024usize, 64usize), (8, 8192, 128)] {
        let plan = planner.plan(n, &bench_scales(s).unwrap()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let x64: Vec<f64> = (0..batch * n)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let x32: Vec<f32> = x64.iter().map(|&v| v as f32).collect();
        let coefs = batch * s * n;
        let id = format!("{batch}x{n}x{s}");
        g.throughput(Throughput::Elements(coefs as u64));
        let mut out32 = vec![0.0f32; coefs];
        g.bench_function(BenchmarkId::new("f32_reused_output", &id), |b| {
            b.iter(|| be.transform_f32(&plan, &x32, true, &mut out32).unwrap())
        });
        g.bench_function(BenchmarkId::new("f32_fresh_output", &id), |b| {
            b.iter(|| {
                let mut o = vec![0.0f32; coefs];
                be.transform_f32(&plan, &x32, true, &mut o).unwrap();
                o
            })
        });
        let mut out64 = vec![0.0f64; coefs];
        g.bench_function(BenchmarkId::new("f64_reused_output", &id), |b| {
            b.iter(|| be.transform_f64(&plan, &x64, true, &mut out64).unwrap())
        });
    }
    g.finish();
}

/// The GPU case (issue 4): the same grid on the preferred adapter, full
/// transform read back and maps reduced on the device. Without an adapter it
/// prints SKIPPED and measures nothing; on a software adapter only the small
/// case runs unless `DRIVEBY_BENCH_LARGE=1` (adds 4096 × 1024 × 64, the
/// issue's GPU target).
fn gpu_cases(c: &mut Criterion) {
    let mut gpu = match GpuBackend::try_new() {
        Ok(Some(g)) => g,
        _ => {
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED: no GPU adapter (benches/cwt.rs, GPU group)"
            );
            return;
        }
    };
    let _ = writeln!(std::io::stderr(), "GPU adapter: {}", gpu.adapter());
    let mut cases = vec![(64usize, 1024usize, 64usize)];
    if std::env::var("DRIVEBY_BENCH_LARGE").is_ok_and(|v| v == "1") {
        cases.push((4096, 1024, 64));
    }
    let mut group = c.benchmark_group(format!("cwt_gpu/{}", gpu.adapter().name));
    group.sample_size(10);
    for (b, n, s) in cases {
        let scales = log_frequency_scales(0.5, 20.0, s, 100.0);
        let kernels = gpu.kernels_for_scales(&scales).expect("kernels");
        let x: Vec<f32> = (0..b * n)
            .map(|i| ((i * 7919) % 2003) as f32 / 1001.0 - 1.0)
            .collect();
        let mut out = vec![0.0f32; b * s * n];
        group.throughput(Throughput::Elements((b * s * n) as u64));
        group.bench_function(format!("transform_{b}x{n}x{s}"), |bench| {
            bench.iter(|| {
                gpu.transform_kernels_f32(&kernels, n, &x, true, &mut out)
                    .expect("transform")
            })
        });
        group.bench_function(format!("maps_on_device_{b}x{n}x{s}"), |bench| {
            bench.iter(|| {
                gpu.diff_reduce_signals(&kernels, n, &x[..n], &x, true, 0..s, None)
                    .expect("maps")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, cwt_cpu, gpu_cases);
criterion_main!(benches);
