//! `driveby bench …`: throughput benchmarks, one subcommand per engine part.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cwt::{bench_scales, select_backend, BackendKind, CwtBackend, CwtPlanner};
use crate::error::{Error, Result};

/// Options of `driveby bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: BenchWhat,
}

/// What to benchmark.
#[derive(Debug, clap::Subcommand)]
pub enum BenchWhat {
    /// Morlet CWT throughput (coefficients = signals × scales × samples per second)
    /// on seeded random input; scales from log-spaced 0.5–20 Hz at fs = 100 Hz.
    Cwt(CwtArgs),
}

/// Options of `driveby bench cwt`.
#[derive(Debug, clap::Args)]
pub struct CwtArgs {
    /// Signals per batch.
    #[arg(long, default_value_t = 64)]
    signals: usize,
    /// Samples per signal.
    #[arg(long, default_value_t = 1024)]
    samples: usize,
    /// Number of scales (log-spaced pseudo-frequencies 0.5–20 Hz at fs = 100 Hz).
    #[arg(long, default_value_t = 64)]
    scales: usize,
    /// Backend to time.
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    backend: BackendKind,
    /// Time the double-precision path instead of single precision.
    #[arg(long)]
    f64: bool,
    /// Minimum measuring time per variant (seconds).
    #[arg(long, default_value_t = 1.0)]
    min_time: f64,
    /// Seed of the random input.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Skip the fresh-output timing (for profiling the reused-output case).
    #[arg(long)]
    skip_fresh: bool,
    /// GPU only: transform, difference against signal 0 and reduce on the
    /// device, reading back only the peaks (the study path), instead of
    /// reading every coefficient back.
    #[arg(long)]
    maps: bool,
    /// GPU only: timed repetitions (the best is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// GPU only: `auto` chooses direct or FFT per scale (the device plan's
    /// cost model); `direct` runs every scale by the direct kernel (the
    /// baseline before the FFT path).
    #[arg(long, value_enum, default_value_t = GpuMethod::Auto)]
    gpu_method: GpuMethod,
    /// GPU only, transform mode: also time the CPU backend on the same
    /// batch in the same run and report the GPU/CPU throughput ratio.
    #[arg(long)]
    vs_cpu: bool,
    /// GPU only: also measure the host–device read-back bandwidth for the
    /// batch's coefficient bytes (`readback_bandwidth_bytes_per_second`).
    #[arg(long)]
    readback_probe: bool,
    /// GPU only: do not time the compute passes with timestamp queries
    /// (the device-side figure is then not reported; for A/B of their cost).
    #[arg(long)]
    no_timestamps: bool,
    /// GPU only: instead of the benchmark, measure the cost model's
    /// constants on this adapter (two small fixed batches) and write them to
    /// FILE (JSON), for `driveby run --gpu-calibration FILE`.
    #[arg(long, value_name = "FILE")]
    calibrate: Option<std::path::PathBuf>,
    /// GPU only: choose direct or FFT per scale with the constants of this
    /// calibration file (made by `--calibrate` on this adapter).
    #[arg(long, value_name = "FILE", conflicts_with = "calibrate")]
    gpu_calibration: Option<std::path::PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// The wavelet and precision (the scales stay the morl grid above).
    #[command(flatten)]
    kernel: super::cwt::KernelArgs,
}

/// `--gpu-method` of `driveby bench cwt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GpuMethod {
    /// Direct or FFT per scale, from the device plan's cost model.
    Auto,
    /// Every scale by the direct kernel.
    Direct,
}

/// Runs `driveby bench …`.
pub fn run(args: Args) -> Result<()> {
    match args.what {
        BenchWhat::Cwt(a) => bench_cwt(a),
    }
}

/// `--backend gpu`: upload, compute and readback timed apart on the adapter.
fn bench_cwt_gpu(a: &CwtArgs) -> Result<()> {
    use crate::cwt::gpu::bench::{run_gpu_bench, GpuBenchMode, GpuBenchOptions};
    use crate::cwt::gpu::GpuBackend;
    if a.f64 {
        return Err(Error::invalid(
            "--f64",
            "true",
            "the GPU backend computes in f32 only",
        ));
    }
    if a.repeats == 0 {
        return Err(Error::invalid("--repeats", 0, "must be at least 1"));
    }
    let spec = a.kernel.real_spec("bench cwt")?;
    let mut backend = GpuBackend::new()?;
    if let Some(path) = &a.calibrate {
        return calibrate_gpu(&mut backend, spec, path, a);
    }
    if let Some(path) = &a.gpu_calibration {
        let cal = crate::cwt::gpu::calibration::Calibration::load(path)?;
        backend.set_calibration(Some(cal))?;
        eprintln!("driveby: GPU cost model from {}", path.display());
    }
    let mode = if a.maps {
        GpuBenchMode::Maps
    } else {
        GpuBenchMode::Transform
    };
    if a.vs_cpu && a.maps {
        return Err(Error::invalid(
            "--vs-cpu",
            "true",
            "compares the transform only; drop --maps",
        ));
    }
    let opts = GpuBenchOptions {
        mode,
        repeats: a.repeats,
        direct_only: a.gpu_method == GpuMethod::Direct,
        vs_cpu: a.vs_cpu,
        readback_probe: a.readback_probe,
        timestamps: !a.no_timestamps,
    };
    let r = run_gpu_bench(&mut backend, spec, a.signals, a.samples, a.scales, opts)?;
    if a.json {
        let text = serde_json::to_string(&r)
            .map_err(|e| Error::Backend(format!("cannot encode JSON: {e}")))?;
        println!("{text}");
    } else {
        eprintln!("driveby: GPU adapter: {}", r.adapter);
        println!(
            "cwt gpu {:?}: {} x {} x {} = {} coefficients in {:.4} s: {:.3e} coefficients/s \
             (host clock: upload {:.4} s, compute {:.4} s = {:.3e}/s, readback {:.4} s, {} chunk(s))",
            r.mode,
            r.signals,
            r.samples,
            r.scales,
            r.coefficients,
            r.seconds,
            r.coefficients_per_second,
            r.upload_s,
            r.compute_s,
            r.compute_coefficients_per_second,
            r.readback_s,
            r.chunks
        );
        match (r.device_compute_s, r.timestamps_supported) {
            (Some(d), _) => println!(
                "  device clock (timestamp queries, compute passes only): {d:.4} s = {:.3e} coefficients/s",
                r.coefficients as f64 / d
            ),
            (None, true) => println!("  device clock: timestamps switched off (--no-timestamps)"),
            (None, false) => println!("  device clock: timestamps unsupported by adapter"),
        }
        println!("  method {} (largest FFT {} points):", r.method, r.max_fft);
        for g in &r.methods {
            println!(
                "    {:6} {:3} scale(s), filters {}..{} taps{}",
                g.method,
                g.scales,
                g.filter_taps.0,
                g.filter_taps.1,
                if g.method == "fft" {
                    format!(", M = {}, {} block(s) per signal", g.fft_size, g.blocks)
                } else {
                    String::new()
                }
            );
        }
        if let Some(bw) = r.readback_bandwidth_bytes_per_second {
            println!(
                "  read-back bandwidth {bw:.3e} B/s; coefficient bytes end to end {:.3e} B/s",
                4.0 * r.coefficients_per_second
            );
        }
        if let (Some(c), Some(q)) = (r.cpu_coefficients_per_second, r.gpu_over_cpu) {
            println!(
                "  CPU backend, same batch, same run: {c:.3e} coefficients/s; GPU/CPU = {q:.4}"
            );
        }
    }
    Ok(())
}

/// `--calibrate FILE`: measures and writes the calibration, then prints
/// the per-scale choice it gives for the bench shape beside the stated one.
fn calibrate_gpu(
    backend: &mut crate::cwt::gpu::GpuBackend,
    spec: crate::cwt::KernelSpec,
    path: &std::path::Path,
    a: &CwtArgs,
) -> Result<()> {
    use crate::cwt::gpu::bench::log_frequency_scales;
    use crate::cwt::gpu::calibration::{calibrate, Calibration};
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let file = calibrate(backend, spec, &command)?;
    let text = serde_json::to_string_pretty(&file)
        .map_err(|e| Error::Backend(format!("cannot encode JSON: {e}")))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))?;
    let c = &file.constants;
    println!(
        "GPU calibration on {} ({} clock), written to {}:",
        file.adapter,
        file.measured.clock,
        path.display()
    );
    println!(
        "  direct: {:.4e} ns per tap and output ({:.4e} ns per stated unit); FFT: {:.4e} ns per M·log2 M ({:.4e} ns per stated unit)",
        c.direct_per_mac, file.measured.direct_ns_per_unit, c.fft_per_nlogn, file.measured.fft_ns_per_unit
    );
    let grid = log_frequency_scales(0.5, 20.0, a.scales, 100.0);
    let kernels = backend.kernels_for(spec, &grid)?;
    for (label, cal) in [
        ("stated", None),
        ("calibrated", Some(Calibration::load(path)?)),
    ] {
        backend.set_calibration(cal)?;
        let plan = backend.device_plan(&kernels, a.samples)?;
        let lines: Vec<String> = plan
            .methods(&kernels)
            .iter()
            .map(|g| format!("{} {} (M = {})", g.method, g.scales, g.fft_size))
            .collect();
        println!(
            "  {label:10} choice for {} samples x {} scales: {}",
            a.samples,
            a.scales,
            lines.join(", ")
        );
    }
    Ok(())
}

/// Median and best of repeated timings (seconds).
struct Timing {
    median: f64,
    best: f64,
    runs: usize,
}

fn time_repeated(min_time: f64, skip: bool, mut f: impl FnMut() -> Result<()>) -> Result<Timing> {
    let mut t = Vec::new();
    if skip {
        return Ok(Timing {
            median: f64::NAN,
            best: f64::NAN,
            runs: 0,
        });
    }
    let start = Instant::now();
    while t.len() < 3 || (start.elapsed().as_secs_f64() < min_time && t.len() < 100_000) {
        let t0 = Instant::now();
        f()?;
        t.push(t0.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    Ok(Timing {
        median: t[t.len() / 2],
        best: t[0],
        runs: t.len(),
    })
}

/// Most signals in one benchmark batch.
const MAX_SIGNALS: usize = 1 << 16;
/// Most samples per signal.
const MAX_SAMPLES: usize = 1 << 20;
use crate::cwt::{MAX_COEFFICIENTS, MAX_SCALES};

fn bench_cwt(a: CwtArgs) -> Result<()> {
    for (name, v, max) in [
        ("--signals", a.signals, MAX_SIGNALS),
        ("--samples", a.samples, MAX_SAMPLES),
        ("--scales", a.scales, MAX_SCALES),
    ] {
        if v == 0 || v > max {
            return Err(Error::invalid(name, v, format!("must be in [1, {max}]")));
        }
    }
    // Two f32 coefficient buffers (reused and fresh output) must fit; the
    // GPU bench holds one, so it allows twice as many (256 × 16384 × 128,
    // 2 GiB, is issue 14's long case).
    let coefficients = a.signals as u128 * a.samples as u128 * a.scales as u128;
    let max_coefficients = if a.backend == BackendKind::Gpu {
        2 * MAX_COEFFICIENTS as u128
    } else {
        MAX_COEFFICIENTS as u128
    };
    if coefficients > max_coefficients {
        return Err(Error::invalid(
            "--signals",
            a.signals,
            format!(
                "with --samples {} and --scales {} gives {coefficients} coefficients; at most \
                 {max_coefficients} ({} GiB of f32)",
                a.samples,
                a.scales,
                (max_coefficients * 4) >> 30
            ),
        ));
    }
    crate::error::positive("--min-time", a.min_time, "s")?;
    let spec = a.kernel.real_spec("bench cwt")?;
    if a.backend != BackendKind::Gpu {
        // The GPU-only options do nothing on another backend: refuse them
        // rather than run and (for --calibrate) write nothing, silently.
        let files = [
            ("--calibrate", a.calibrate.as_ref()),
            ("--gpu-calibration", a.gpu_calibration.as_ref()),
        ];
        if let Some((name, Some(path))) = files.iter().find(|(_, p)| p.is_some()) {
            return Err(Error::invalid(
                *name,
                path.display(),
                format!(
                    "measures or uses the GPU cost model: give --backend gpu (this is --backend {})",
                    format!("{:?}", a.backend).to_lowercase()
                ),
            ));
        }
        let flags = [
            ("--maps", a.maps),
            ("--vs-cpu", a.vs_cpu),
            ("--readback-probe", a.readback_probe),
            ("--no-timestamps", a.no_timestamps),
            ("--gpu-method", a.gpu_method != GpuMethod::Auto),
        ];
        if let Some((name, _)) = flags.iter().find(|(_, on)| *on) {
            return Err(Error::invalid(
                *name,
                "given",
                "is a GPU-only option: give --backend gpu",
            ));
        }
    }
    if a.backend == BackendKind::Gpu {
        return bench_cwt_gpu(&a);
    }
    let scales = bench_scales(a.scales)?;
    let mut backend = select_backend(a.backend)?;
    let t0 = Instant::now();
    let plan = CwtPlanner::new().plan_for(spec, a.samples, &scales)?;
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let total = a.signals * a.samples;
    let coefs = a.signals * plan.coefficients_per_signal();
    let x64: Vec<f64> = (0..total).map(|_| rng.random_range(-1.0..1.0)).collect();

    let (reused, fresh, plan_s) = if a.f64 {
        let mut out = vec![0.0f64; coefs];
        backend.transform_f64(&plan, &x64, true, &mut out)?; // builds the tables
        let plan_s = t0.elapsed().as_secs_f64();
        let reused = time_repeated(a.min_time, false, || {
            backend.transform_f64(&plan, &x64, true, &mut out)
        })?;
        drop(out);
        let fresh = time_repeated(a.min_time, a.skip_fresh, || {
            let mut o = vec![0.0f64; coefs];
            backend.transform_f64(&plan, &x64, true, &mut o)
        })?;
        (reused, fresh, plan_s)
    } else {
        let x: Vec<f32> = x64.iter().map(|&v| v as f32).collect();
        let mut out = vec![0.0f32; coefs];
        backend.transform_f32(&plan, &x, true, &mut out)?;
        let plan_s = t0.elapsed().as_secs_f64();
        let reused = time_repeated(a.min_time, false, || {
            backend.transform_f32(&plan, &x, true, &mut out)
        })?;
        drop(out);
        let fresh = time_repeated(a.min_time, a.skip_fresh, || {
            let mut o = vec![0.0f32; coefs];
            backend.transform_f32(&plan, &x, true, &mut o)
        })?;
        (reused, fresh, plan_s)
    };
    report(&a, backend.as_ref(), &plan, coefs, plan_s, &reused, &fresh);
    Ok(())
}

fn report(
    a: &CwtArgs,
    backend: &dyn CwtBackend,
    plan: &crate::cwt::CwtPlan,
    coefs: usize,
    plan_s: f64,
    reused: &Timing,
    fresh: &Timing,
) {
    let rate = coefs as f64 / reused.median;
    let fresh_rate = coefs as f64 / fresh.median;
    let precision = if a.f64 { "f64" } else { "f32" };
    if a.json {
        let v = serde_json::json!({
            "bench": "cwt",
            "backend": backend.name(),
            "precision": precision,
            "wavelet": plan.spec().wavelet.name(),
            "table_precision": plan.spec().precision.get(),
            "signals": a.signals,
            "samples": a.samples,
            "scales": a.scales,
            "coefficients": coefs,
            "threads": rayon::current_num_threads(),
            "fft_groups": plan.groups().len(),
            "direct_scales": plan.direct_scales().len(),
            "plan_seconds": plan_s,
            "seconds_median": reused.median,
            "seconds_best": reused.best,
            "runs": reused.runs,
            "coefficients_per_second": rate,
            "fresh_output_seconds_median": fresh.median,
            "fresh_output_coefficients_per_second": fresh_rate,
        });
        println!("{v}");
    } else {
        println!(
            "cwt on {}, {} threads: {} signals × {} samples × {} scales ({precision}, {}) = {:.2} M coefficients",
            backend.name(),
            rayon::current_num_threads(),
            a.signals,
            a.samples,
            a.scales,
            plan.spec(),
            coefs as f64 / 1e6
        );
        println!(
            "  plan: {} FFT group(s), {} direct scale(s), built in {:.1} ms",
            plan.groups().len(),
            plan.direct_scales().len(),
            plan_s * 1e3
        );
        println!(
            "  reused output: median {:.3} ms (best {:.3} ms, {} runs) → {:.1} M coefficients/s",
            reused.median * 1e3,
            reused.best * 1e3,
            reused.runs,
            rate / 1e6
        );
        println!(
            "  fresh output:  median {:.3} ms (best {:.3} ms, {} runs) → {:.1} M coefficients/s",
            fresh.median * 1e3,
            fresh.best * 1e3,
            fresh.runs,
            fresh_rate / 1e6
        );
    }
}
