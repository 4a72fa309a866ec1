//! Criterion benchmarks of the GPU CWT (kept apart from the CPU's
//! `benches/cwt.rs` until both are merged): throughput in coefficients
//! (signals × scales × samples), scales from log-spaced frequencies
//! 0.5–20 Hz at fs = 100 Hz, for the full transform read back and for maps
//! reduced on the device. Without an adapter it prints SKIPPED and exits.
//!
//! `cargo bench --bench cwt_gpu`; on a software adapter keep to the small case
//! (`DRIVEBY_BENCH_LARGE=1` adds 4096 × 1024 × 64, the GPU target).

use std::io::Write;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use driveby::cwt::gpu::bench::log_frequency_scales;
use driveby::cwt::gpu::GpuBackend;

fn gpu_cases(c: &mut Criterion) {
    let mut gpu = match GpuBackend::try_new() {
        Ok(Some(g)) => g,
        _ => {
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED: no GPU adapter (benches/cwt_gpu.rs)"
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

criterion_group!(benches, gpu_cases);
criterion_main!(benches);
