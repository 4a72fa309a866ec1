//! `driveby cwt`: CWT (MODEL.md §8; `morl` by default, any PyWavelets
//! wavelet driveby has with `--wavelet`) of CSV columns to `.npy`.
//!
//! Output: `OUT` holds float32 (or float64 with `--f64`; complex64 or
//! complex128 for the complex wavelets `cmor`, `shan`, `fbsp`) of shape
//! (signals, scales, samples), one signal per selected column in the order
//! given; beside it `STEM.scales.csv` (`index,scale_samples,frequency_hz`)
//! and `STEM.json` (shape, dtype, columns, fs, scales, frequencies, …), where
//! `STEM` is `OUT` without its `.npy` extension. Every input is validated
//! before anything is written, and every file is written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::csv::parse_csv;
use crate::cwt::{
    log_frequencies, select_backend, BackendKind, CwtPlanner, KernelSpec, Precision, Wavelet,
};
use crate::error::{Error, Result};
use crate::io::{stage_npy, OutputSet};
use rustfft::num_complex::Complex;

/// Options of `driveby cwt`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input CSV with a header row; each selected column is one signal.
    #[arg(long, value_name = "FILE.csv")]
    input: PathBuf,
    /// Column to transform (repeatable; default: every column).
    #[arg(long = "column", value_name = "NAME")]
    columns: Vec<String>,
    /// Scales in samples, comma-separated (e.g. 1,2.5,10).
    #[arg(
        long,
        value_name = "A1,A2,...",
        conflicts_with = "freqs",
        required_unless_present = "freqs"
    )]
    scales: Option<String>,
    /// Log-spaced pseudo-frequencies FMIN:FMAX:COUNT in Hz (needs --fs);
    /// scale = cf·fs/f (cf the wavelet's centre frequency, 0.8125 for
    /// morl), rows in the order FMIN → FMAX.
    #[arg(long, value_name = "FMIN:FMAX:COUNT")]
    freqs: Option<String>,
    /// Sampling rate in Hz (default 1: frequencies then in cycles per sample).
    #[arg(long, value_name = "HZ")]
    fs: Option<String>,
    /// Do not divide each signal by its standard deviation.
    #[arg(long)]
    no_normalize: bool,
    /// Write float64 instead of float32 (and compute in double precision).
    #[arg(long)]
    f64: bool,
    /// Compute backend: cpu, gpu or auto.
    #[arg(long, default_value = "auto", value_name = "cpu|gpu|auto")]
    backend: String,
    /// GPU only: choose direct or FFT per scale with the constants of this
    /// calibration file (`driveby bench cwt --backend gpu --calibrate FILE`),
    /// recorded in the .json sidecar; default: the stated constants.
    #[arg(long = "gpu-calibration", value_name = "FILE")]
    gpu_calibration: Option<PathBuf>,
    #[command(flatten)]
    kernel: KernelArgs,
    /// Output .npy file.
    #[arg(long, value_name = "FILE.npy")]
    out: PathBuf,
}

/// `--wavelet` and `--precision`, shared by `cwt` and `bench cwt`.
#[derive(Debug, Clone, clap::Args)]
pub struct KernelArgs {
    /// Wavelet (PyWavelets' name): morl, mexh, gaus1 … gaus8, or the
    /// complex cmorB-C, shanB-C, fbspM-B-C (e.g. cmor1.5-1.0; `cwt` only:
    /// complex output).
    #[arg(long, default_value = "morl", value_name = "NAME")]
    wavelet: String,
    /// PyWavelets' `precision`: integrated-wavelet table of 2^P points.
    /// 12 = PyWavelets >= 1.9 (default); 10 = PyWavelets <= 1.8 and MATLAB's
    /// legacy cwt. 1 … 20.
    #[arg(
        long,
        default_value_t = 12,
        value_name = "P",
        allow_negative_numbers = true
    )]
    precision: i64,
}

impl KernelArgs {
    /// The validated [`KernelSpec`] (errors name `--wavelet` / `--precision`).
    pub fn spec(&self) -> Result<KernelSpec> {
        let wavelet: Wavelet = self.wavelet.parse().map_err(|e| match e {
            Error::Invalid { value, allowed, .. } => Error::Invalid {
                name: "--wavelet".into(),
                value,
                allowed,
            },
            other => other,
        })?;
        Ok(KernelSpec::new(
            wavelet,
            Precision::new("--precision", self.precision)?,
        ))
    }

    /// [`KernelArgs::spec`], refusing a complex wavelet: `command`'s
    /// outputs (ΔW maps, throughput of one real transform) are real.
    pub fn real_spec(&self, command: &str) -> Result<KernelSpec> {
        let spec = self.spec()?;
        if spec.wavelet.is_complex() {
            return Err(Error::invalid(
                "--wavelet",
                &self.wavelet,
                format!(
                    "{command} needs a real wavelet (morl, mexh, gaus1 … gaus8): complex wavelets \
                     run in `driveby cwt` and `driveby.cwt`"
                ),
            ));
        }
        Ok(spec)
    }
}

fn parse_number(name: &str, raw: &str, what: &str) -> Result<f64> {
    raw.trim()
        .parse::<f64>()
        .map_err(|_| Error::invalid(name, raw, format!("must be {what}")))
}

/// The scales (samples) and their pseudo-frequencies (Hz) from `--scales` or `--freqs`.
fn scales_and_freqs(args: &Args, kernel: &KernelSpec, fs: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    if let Some(spec) = &args.freqs {
        if args.fs.is_none() {
            return Err(Error::invalid(
                "--freqs",
                spec,
                "needs --fs HZ (the sampling rate)",
            ));
        }
        let parts: Vec<&str> = spec.split(':').collect();
        let bad = || Error::invalid("--freqs", spec, "must be FMIN:FMAX:COUNT, e.g. 0.5:20:64");
        if parts.len() != 3 {
            return Err(bad());
        }
        let fmin = parts[0].trim().parse::<f64>().map_err(|_| bad())?;
        let fmax = parts[1].trim().parse::<f64>().map_err(|_| bad())?;
        let count = parts[2].trim().parse::<usize>().map_err(|_| bad())?;
        for (what, f) in [("FMIN", fmin), ("FMAX", fmax)] {
            if !(f.is_finite() && f > 0.0) {
                return Err(Error::invalid(
                    "--freqs",
                    spec,
                    format!("{what} must be a finite frequency > 0 Hz"),
                ));
            }
            crate::cwt::check_nyquist("--freqs", spec, f, fs)?;
        }
        if count == 0 || count > crate::cwt::MAX_SCALES {
            return Err(Error::invalid(
                "--freqs",
                spec,
                format!("COUNT must be 1 to {}", crate::cwt::MAX_SCALES),
            ));
        }
        let freqs = log_frequencies(fmin, fmax, count)?;
        let scales = freqs
            .iter()
            .map(|&f| kernel.frequency_to_scale(f, fs))
            .collect();
        Ok((scales, freqs))
    } else {
        let spec = args.scales.as_deref().unwrap_or_default();
        let scales: Vec<f64> = spec
            .split(',')
            .map(|s| parse_number("--scales", s, "comma-separated numbers (samples)"))
            .collect::<Result<_>>()?;
        if scales.len() > crate::cwt::MAX_SCALES {
            return Err(Error::invalid(
                "--scales",
                format!("{} scales", scales.len()),
                format!("at most {}", crate::cwt::MAX_SCALES),
            ));
        }
        for &a in &scales {
            if !(a.is_finite() && a > 0.0) {
                return Err(Error::invalid(
                    "--scales",
                    a,
                    "every scale must be a finite number > 0 (samples)",
                ));
            }
        }
        let freqs = scales
            .iter()
            .map(|&a| kernel.scale_to_frequency(a, fs))
            .collect();
        Ok((scales, freqs))
    }
}

/// `OUT` without a trailing `.npy`: the stem of the sidecar files.
fn sidecar(out: &Path, suffix: &str) -> PathBuf {
    let s = out.as_os_str().to_string_lossy();
    let stem = s.strip_suffix(".npy").unwrap_or(&s);
    PathBuf::from(format!("{stem}{suffix}"))
}

/// Runs `driveby cwt`.
pub fn run(args: Args) -> Result<()> {
    let kind: BackendKind = args.backend.parse()?;
    let spec = args.kernel.spec()?;
    let fs = match &args.fs {
        Some(raw) => {
            let v = parse_number("--fs", raw, "a sampling rate in Hz")?;
            crate::error::positive("--fs", v, "Hz")?
        }
        None => 1.0,
    };
    let (scales, freqs) = scales_and_freqs(&args, &spec, fs)?;
    crate::io::check_outputs_spare_inputs(
        &[("--input", &args.input)],
        &[
            &args.out,
            &sidecar(&args.out, ".scales.csv"),
            &sidecar(&args.out, ".json"),
        ],
    )?;
    let source = args.input.display().to_string();
    let text = crate::io::read_input_text(&args.input, "--input signal file", 1 << 30)?;
    let data = parse_csv(&text, &source, &args.columns)?;
    let normalize = !args.no_normalize;
    if normalize {
        for (name, col) in data.names.iter().zip(&data.columns) {
            if col.iter().all(|&v| v == col[0]) {
                return Err(Error::Input(format!(
                    "{source}: column '{name}' is constant ({}): it cannot be normalised by its \
                     standard deviation (use --no-normalize)",
                    col[0]
                )));
            }
        }
    }
    let n = data.columns[0].len();
    let planner = CwtPlanner::new();
    let plan = planner.plan_for(spec, n, &scales)?;
    let mut backend = select_backend(kind)?;
    if let Some(path) = &args.gpu_calibration {
        backend.set_gpu_calibration(crate::cwt::gpu::calibration::Calibration::load(path)?)?;
    }
    let name = backend.name();
    if name.starts_with("gpu") {
        // Every command that used a GPU names the adapter.
        eprintln!("driveby cwt: backend {name}");
    }
    let shape = [data.columns.len(), scales.len(), n];
    let total = shape.iter().product::<usize>();
    if total > crate::cwt::MAX_COEFFICIENTS {
        return Err(Error::invalid(
            "--scales",
            format!("{} scales", scales.len()),
            format!(
                "with {} signals of {n} samples gives {total} coefficients; at most {} (1 GiB of f32) per command",
                data.columns.len(),
                crate::cwt::MAX_COEFFICIENTS
            ),
        ));
    }
    let mut set = OutputSet::default();
    let complex = spec.wavelet.is_complex();
    let order = crate::cwt::RowOrder::SignalMajor;
    let b = backend.as_mut();
    if args.f64 {
        let x: Vec<f64> = data.columns.concat();
        if complex {
            let mut out = vec![Complex::new(0.0, 0.0); total];
            crate::cwt::transform_complex_f64(
                b, &planner, spec, n, &scales, &x, normalize, order, &mut out,
            )?;
            stage_npy(&mut set, &args.out, &shape, &out)?;
        } else {
            let mut out = vec![0.0f64; total];
            b.transform_f64(&plan, &x, normalize, &mut out)?;
            stage_npy(&mut set, &args.out, &shape, &out)?;
        }
    } else {
        let x: Vec<f32> = data.columns.iter().flatten().map(|&v| v as f32).collect();
        if complex {
            let mut out = vec![Complex::new(0.0f32, 0.0); total];
            crate::cwt::transform_complex_f32(
                b, &planner, spec, n, &scales, &x, normalize, order, &mut out,
            )?;
            stage_npy(&mut set, &args.out, &shape, &out)?;
        } else {
            let mut out = vec![0.0f32; total];
            b.transform_f32(&plan, &x, normalize, &mut out)?;
            stage_npy(&mut set, &args.out, &shape, &out)?;
        }
    }
    set.stage(&sidecar(&args.out, ".scales.csv"), |w| {
        writeln!(w, "index,scale_samples,frequency_hz")?;
        for (i, (a, f)) in scales.iter().zip(&freqs).enumerate() {
            writeln!(w, "{i},{a},{f}")?;
        }
        Ok(())
    })?;
    let meta = serde_json::json!({
        "input": source,
        "output": args.out.display().to_string(),
        "shape": shape,
        "dtype": match (args.f64, complex) {
            (false, false) => "float32",
            (true, false) => "float64",
            (false, true) => "complex64",
            (true, true) => "complex128",
        },
        "axes": ["signal", "scale", "sample"],
        "columns": data.names,
        "fs_hz": fs,
        "normalized": normalize,
        "wavelet": spec.wavelet.name(),
        "precision": spec.precision.get(),
        "center_frequency": spec.center_frequency(),
        "discretisation": "PyWavelets' pywt.cwt (MODEL.md §8)",
        "scales_samples": scales,
        "frequencies_hz": freqs,
        "backend": backend.name(),
        "gpu_cost_model": backend.gpu_cost_model(),
    });
    set.stage(&sidecar(&args.out, ".json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &meta)?;
        writeln!(w)
    })?;
    // The three files appear together or not at all.
    set.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidecar_names() {
        assert_eq!(
            sidecar(Path::new("a/b.npy"), ".json"),
            PathBuf::from("a/b.json")
        );
        assert_eq!(
            sidecar(Path::new("b.out"), ".json"),
            PathBuf::from("b.out.json")
        );
    }
}
