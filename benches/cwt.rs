//! Criterion benchmarks of the CPU Morlet CWT (issue 3): throughput in
//! coefficients (signals × scales × samples) for the two reference cases,
//! scales from log-spaced 0.5–20 Hz at fs = 100 Hz. Run with
//! `cargo bench --bench cwt`; see BENCHMARKS.md for figures.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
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

criterion_group!(benches, cwt_cpu);
criterion_main!(benches);
