//! `driveby._driveby`: the native half of the Python package. Thin: it
//! converts numpy arrays and keyword options into the library's types and
//! calls the library (the same code paths as the CLI); the Python half
//! (`driveby/__init__.py`) gives the functions pywt's and the CLI's
//! signatures.
//!
//! Every entry point runs its work with the GIL released and under
//! [`guarded`]: a library error becomes `ValueError` (bad input: the CLI's
//! "invalid NAME = VALUE: ALLOWED" message), `OSError` (files) or
//! `RuntimeError` (a backend), and a panic becomes `RuntimeError` instead
//! of reaching Python.

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use clap::Parser;
use numpy::ndarray::ArrayView3;
use numpy::{
    Element, PyArray1, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use driveby::cwt::{
    select_backend, BackendKind, CwtBackend, CwtPlan, KernelSpec, Part, Precision, RowOrder,
    Wavelet,
};
use driveby::Error;

/// Most coefficients one `cwt` call may produce (2^34: 64 GiB of f32).
const MAX_COEFFICIENTS: u128 = 1 << 34;
/// Most scales in one call.
const MAX_SCALES: usize = 1 << 16;
/// Plans kept between calls (most recently used first).
const PLAN_CACHE: usize = 16;

/// The Python exception of a library error.
fn to_py(e: Error) -> PyErr {
    let text = e.to_string();
    match e {
        Error::Invalid { .. } | Error::Input(_) | Error::Unsupported(_) => {
            PyValueError::new_err(text)
        }
        Error::Io { .. } => PyOSError::new_err(text),
        Error::Backend(_) => PyRuntimeError::new_err(text),
    }
}

/// Runs `f`, turning its error into the Python exception ([`to_py`]) and
/// a panic into `RuntimeError`, so that no panic reaches Python.
fn guarded<T>(f: impl FnOnce() -> driveby::Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(to_py),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| p.downcast_ref::<&str>().copied())
                .unwrap_or("(no message)");
            Err(PyRuntimeError::new_err(format!(
                "driveby internal error (a bug, please report it): {msg}"
            )))
        }
    }
}

/// A mutex whose poisoning (a caught panic while it was held) is ignored:
/// the guarded data are caches and scratch, valid after any panic.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Renames the field of an [`Error::Invalid`] (the library names CLI options).
fn named(e: Error, name: &str) -> Error {
    match e {
        Error::Invalid { value, allowed, .. } => Error::Invalid {
            name: name.into(),
            value,
            allowed,
        },
        other => other,
    }
}

/// The validated kernel spec of `wavelet` and `precision`.
fn kernel_spec(wavelet: &str, precision: i64) -> driveby::Result<KernelSpec> {
    let w: Wavelet = wavelet.parse()?;
    Ok(KernelSpec::new(w, Precision::new("precision", precision)?))
}

/// [`kernel_spec`] with the part of a complex wavelet's table: `"re"` or
/// `"im"` (a real wavelet has only `"re"`).
fn part_spec(wavelet: &str, precision: i64, part: &str) -> driveby::Result<KernelSpec> {
    let spec = kernel_spec(wavelet, precision)?;
    let part = match (part, spec.wavelet.is_complex()) {
        ("re", _) => Part::Re,
        ("im", true) => Part::Im,
        _ => {
            return Err(Error::invalid(
                "part",
                part,
                format!("must be 're' or 'im' ('re' only for the real wavelet {wavelet})"),
            ))
        }
    };
    Ok(KernelSpec { part, ..spec })
}

/// A backend shared between calls (and Python threads).
type SharedBackend = Arc<Mutex<Box<dyn CwtBackend>>>;

/// The backends, one per kind asked for, made on first use and kept.
fn backend(kind: BackendKind) -> driveby::Result<SharedBackend> {
    static BACKENDS: OnceLock<Mutex<HashMap<String, SharedBackend>>> = OnceLock::new();
    let all = BACKENDS.get_or_init(Default::default);
    let key = kind.to_string();
    if let Some(b) = lock(all).get(&key) {
        return Ok(b.clone());
    }
    let b = Arc::new(Mutex::new(select_backend(kind)?));
    Ok(lock(all).entry(key).or_insert(b).clone())
}

/// The plan of (spec, length, scales), from a small most-recently-used cache.
fn plan(spec: KernelSpec, n: usize, scales: &[f64]) -> driveby::Result<Arc<CwtPlan>> {
    static PLANS: OnceLock<Mutex<Vec<Arc<CwtPlan>>>> = OnceLock::new();
    let plans = PLANS.get_or_init(Default::default);
    let same = |p: &CwtPlan| {
        p.spec() == spec
            && p.len() == n
            && p.scales().len() == scales.len()
            && p.scales()
                .iter()
                .zip(scales)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    };
    {
        let mut v = lock(plans);
        if let Some(i) = v.iter().position(|p| same(p)) {
            let p = v.remove(i);
            v.insert(0, p.clone());
            return Ok(p);
        }
    }
    let p = Arc::new(CwtPlan::with_spec(spec, n, scales)?);
    let mut v = lock(plans);
    v.insert(0, p.clone());
    v.truncate(PLAN_CACHE);
    Ok(p)
}

/// Output buffers handed back by arrays Python has freed, reused by the next
/// `cwt` calls: a fresh 30 MB output costs more in page faults (the kernel
/// zeroing and mapping its pages) than the transform itself, and numpy's
/// allocator returns such blocks to the OS on every free. At most
/// [`POOL_BUFFERS`] buffers and [`POOL_BYTES`] bytes are kept.
struct Pool {
    f32: Vec<Vec<f32>>,
    f64: Vec<Vec<f64>>,
}
const POOL_BUFFERS: usize = 4;
const POOL_BYTES: usize = 1 << 30;

fn pool() -> &'static Mutex<Pool> {
    static POOL: OnceLock<Mutex<Pool>> = OnceLock::new();
    POOL.get_or_init(|| {
        Mutex::new(Pool {
            f32: Vec::new(),
            f64: Vec::new(),
        })
    })
}

/// Takes the smallest pooled buffer of at least `len` values, or makes one.
fn take<T: Copy + Default>(list: &mut Vec<Vec<T>>, len: usize) -> Vec<T> {
    let best = (0..list.len())
        .filter(|&i| list[i].len() >= len)
        .min_by_key(|&i| list[i].len());
    match best {
        Some(i) => list.swap_remove(i),
        None => vec![T::default(); len],
    }
}

/// Keeps `buf` for reuse within the pool's limits.
fn give<T>(list: &mut Vec<Vec<T>>, others_bytes: usize, buf: Vec<T>) {
    let bytes = |l: &Vec<Vec<T>>| {
        l.iter()
            .map(|b| b.len() * std::mem::size_of::<T>())
            .sum::<usize>()
    };
    if list.len() < POOL_BUFFERS
        && others_bytes + bytes(list) + buf.len() * std::mem::size_of::<T>() <= POOL_BYTES
    {
        list.push(buf);
    }
}

/// The owner of an output array's memory (the array's `base`): when Python
/// frees the array, its buffer goes back to the [`Pool`].
#[pyclass(frozen)]
struct OutputBuffer {
    data: Mutex<Option<Pooled>>,
}

enum Pooled {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Drop for OutputBuffer {
    fn drop(&mut self) {
        let data = self
            .data
            .get_mut()
            .unwrap_or_else(|p| p.into_inner())
            .take();
        let mut p = lock(pool());
        let bytes32: usize = p.f32.iter().map(|b| b.len() * 4).sum();
        let bytes64: usize = p.f64.iter().map(|b| b.len() * 8).sum();
        match data {
            Some(Pooled::F32(v)) => give(&mut p.f32, bytes64, v),
            Some(Pooled::F64(v)) => give(&mut p.f64, bytes32, v),
            None => {}
        }
    }
}

/// One precision of the transform: how a backend computes `[scales × batch × N]`.
trait CwtReal: Element + Copy + Send + Sync + Default {
    /// A buffer of at least `len` values from the pool.
    fn take(len: usize) -> Vec<Self>;
    /// Wraps a buffer for its [`OutputBuffer`].
    fn pooled(v: Vec<Self>) -> Pooled;
    fn run(
        b: &mut dyn CwtBackend,
        plan: &CwtPlan,
        x: &[Self],
        out: &mut [Self],
    ) -> driveby::Result<()>;
}
impl CwtReal for f32 {
    fn take(len: usize) -> Vec<f32> {
        take(&mut lock(pool()).f32, len)
    }
    fn pooled(v: Vec<f32>) -> Pooled {
        Pooled::F32(v)
    }
    fn run(
        b: &mut dyn CwtBackend,
        plan: &CwtPlan,
        x: &[f32],
        out: &mut [f32],
    ) -> driveby::Result<()> {
        b.transform_ordered_f32(plan, x, false, RowOrder::ScaleMajor, out)
    }
}
impl CwtReal for f64 {
    fn take(len: usize) -> Vec<f64> {
        take(&mut lock(pool()).f64, len)
    }
    fn pooled(v: Vec<f64>) -> Pooled {
        Pooled::F64(v)
    }
    fn run(
        b: &mut dyn CwtBackend,
        plan: &CwtPlan,
        x: &[f64],
        out: &mut [f64],
    ) -> driveby::Result<()> {
        b.transform_ordered_f64(plan, x, false, RowOrder::ScaleMajor, out)
    }
}

/// `pywt.cwt` of the rows of a C-contiguous `[batch × N]` array, returned
/// as `[scales × batch × N]` in the input's precision. The input is read in
/// place (no copy); the output is written in place by the backend, with the
/// GIL released.
fn cwt_impl<'py, T: CwtReal>(
    py: Python<'py>,
    data: PyReadonlyArray2<'py, T>,
    scales: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    precision: i64,
    backend_name: &str,
    part: &str,
) -> PyResult<Bound<'py, PyArray3<T>>> {
    let (batch, n) = (data.shape()[0], data.shape()[1]);
    let scales: Vec<f64> = scales.as_array().iter().copied().collect();
    let (spec, kind) = guarded(|| {
        let spec = part_spec(wavelet, precision, part)?;
        let kind: BackendKind = backend_name.parse().map_err(|e| named(e, "backend"))?;
        if scales.is_empty() || scales.len() > MAX_SCALES {
            return Err(Error::invalid(
                "scales",
                format!("{} scales", scales.len()),
                format!("must hold 1 … {MAX_SCALES} scales"),
            ));
        }
        let total = scales.len() as u128 * batch as u128 * n as u128;
        if total > MAX_COEFFICIENTS {
            return Err(Error::invalid(
                "data",
                format!("{batch} signals × {n} samples at {} scales", scales.len()),
                format!("the output may hold at most 2^34 coefficients ({total} asked for)"),
            ));
        }
        Ok((spec, kind))
    })?;
    let x = data.as_slice().map_err(|_| {
        PyValueError::new_err("invalid data: must be C-contiguous (the Python wrapper makes it so)")
    })?;
    let len = scales.len() * batch * n;
    let mut buf = py.detach(|| T::take(len));
    py.detach(|| {
        guarded(|| {
            let plan = plan(spec, n, &scales)?;
            let b = backend(kind)?;
            let mut b = lock(&b);
            T::run(b.as_mut(), &plan, x, &mut buf[..len])
        })
    })?;
    let ptr = buf.as_ptr();
    let owner = Bound::new(
        py,
        OutputBuffer {
            data: Mutex::new(Some(T::pooled(buf))),
        },
    )?;
    // SAFETY: `ptr` is the start of `buf`'s heap block of at least `len`
    // values, which moved into `owner` unchanged (moving a Vec does not move
    // its buffer) and lives as long as the array that borrows it.
    let view = unsafe { ArrayView3::from_shape_ptr((scales.len(), batch, n), ptr) };
    // SAFETY: `owner` keeps the memory alive and is never touched again but
    // by its Drop, which runs only when the array (its only holder) is freed.
    let out = unsafe { PyArray3::<T>::borrow_from_array(&view, owner.into_any()) };
    Ok(out)
}

/// float32 transform (see `driveby.cwt`).
#[pyfunction]
#[pyo3(signature = (data, scales, wavelet, precision, backend, part="re"))]
fn cwt_f32<'py>(
    py: Python<'py>,
    data: PyReadonlyArray2<'py, f32>,
    scales: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    precision: i64,
    backend: &str,
    part: &str,
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    cwt_impl(py, data, scales, wavelet, precision, backend, part)
}

/// float64 transform (see `driveby.cwt`).
#[pyfunction]
#[pyo3(signature = (data, scales, wavelet, precision, backend, part="re"))]
fn cwt_f64<'py>(
    py: Python<'py>,
    data: PyReadonlyArray2<'py, f64>,
    scales: PyReadonlyArray1<'py, f64>,
    wavelet: &str,
    precision: i64,
    backend: &str,
    part: &str,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    cwt_impl(py, data, scales, wavelet, precision, backend, part)
}

/// `pywt.central_frequency(wavelet, precision)`.
#[pyfunction]
fn central_frequency(py: Python<'_>, wavelet: &str, precision: i64) -> PyResult<f64> {
    py.detach(|| guarded(|| Ok(kernel_spec(wavelet, precision)?.center_frequency())))
}

/// Whether `wavelet` (a name `cwt` accepts) is complex.
#[pyfunction]
fn is_complex(wavelet: &str) -> PyResult<bool> {
    guarded(|| Ok(wavelet.parse::<Wavelet>()?.is_complex()))
}

/// The support `(lower, upper)` PyWavelets integrates `wavelet` over.
#[pyfunction]
fn support(wavelet: &str) -> PyResult<(f64, f64)> {
    guarded(|| Ok(wavelet.parse::<Wavelet>()?.support()))
}

/// The wavelet names `cwt` accepts.
#[pyfunction]
fn wavelists() -> Vec<String> {
    driveby::cwt::wavelet::ALL
        .iter()
        .map(|w| w.name())
        .collect()
}

/// A subcommand's options parsed exactly as the CLI parses them, so that
/// defaults, validation and messages are the CLI's.
#[derive(Parser)]
#[command(name = "driveby", no_binary_name = true)]
struct Opts<A: clap::Args> {
    #[command(flatten)]
    args: A,
}

/// Parses `argv` (options only, e.g. `["--bridge", "25"]`) as subcommand
/// `what`'s options; a clap error becomes `ValueError` with clap's message.
/// Negative values (`["--dt", "-1e-05"]`) are joined to their option as
/// the CLI joins them ([`driveby::cli::join_negative_values`]).
fn parse<A: clap::Args>(what: &str, argv: Vec<String>) -> PyResult<A> {
    let argv = driveby::cli::join_negative_values(argv.into_iter().map(std::ffi::OsString::from));
    Opts::<A>::try_parse_from(argv)
        .map(|o| o.args)
        .map_err(|e| {
            let text = e.render().to_string();
            let first = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid options")
                .trim_start_matches("error: ");
            PyValueError::new_err(format!("driveby {what}: {first}"))
        })
}

/// `driveby modes --json` of `argv`, as JSON text.
#[pyfunction]
fn modes_json(py: Python<'_>, argv: Vec<String>) -> PyResult<String> {
    let args: driveby::cli::modes::Args = parse("modes", argv)?;
    py.detach(|| guarded(|| Ok(driveby::cli::modes::report(&args)?.to_string())))
}

/// `driveby simulate` of `argv`: a dict of float64 arrays, the CSV's columns.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, argv: Vec<String>) -> PyResult<Bound<'py, PyDict>> {
    let args: driveby::cli::simulate::Args = parse("simulate", argv)?;
    let cols = py.detach(|| guarded(|| driveby::cli::simulate::simulate_columns(&args)))?;
    let d = PyDict::new(py);
    for (name, col) in cols {
        d.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(d)
}

/// `driveby run` of `argv` (the study path first, then options): what it
/// did, as a dict — `kind` ('check', 'vbi-only', 'run', 'merge'), and for a
/// check the study's size, memory estimate and ETA, for a VBI-only run its
/// crossings and rate, for a run its counts, timings and output folder.
/// `progress`, where given, is called as `progress(done, total)` with the
/// run's crossings every 50 ms while it works.
#[pyfunction]
#[pyo3(signature = (argv, progress=None))]
fn run<'py>(
    py: Python<'py>,
    argv: Vec<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let args: driveby::cli::run::Args = parse("run", argv)?;
    let outcome = interruptible(py, progress, move |watch| {
        let study = driveby::study::spec::Study::load_with_runs(&args.study, args.runs)?;
        let path = args.study.clone();
        driveby::cli::run::outcome_with(study, Some(path), args, watch)
    })?;
    outcome_dict(py, outcome)
}

/// Runs a study's work `f` on a thread of its own while this one, holding
/// the GIL only briefly every 50 ms, checks for Python signals and reports
/// progress: Ctrl-C (KeyboardInterrupt) in a live session sets the run's
/// cancel flag, waits for the run to stop after its current chunk (its state
/// staged for the rerun, its lock released), then raises; `progress` is
/// called with (crossings done, crossings to do) at each poll and once at
/// the end.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    f: impl FnOnce(driveby::cli::run::Watch) -> driveby::Result<T> + Send + 'static,
) -> PyResult<T> {
    let cancel = Arc::new(AtomicBool::new(false));
    let counters = Arc::new(driveby::study::runner::Counters::default());
    let watch = driveby::cli::run::Watch {
        cancel: Some(cancel.clone()),
        counters: Some(counters.clone()),
    };
    let worker = std::thread::spawn(move || guarded(move || f(watch)));
    let report = |py: Python<'_>| -> PyResult<()> {
        if let Some(cb) = &progress {
            let done = counters.done.load(Ordering::Relaxed);
            let total = counters.total.load(Ordering::Relaxed);
            cb.call1(py, (done, total))?;
        }
        Ok(())
    };
    loop {
        if worker.is_finished() {
            break;
        }
        if let Err(e) = py.check_signals().and_then(|_| report(py)) {
            cancel.store(true, Ordering::Relaxed);
            let _ = py.detach(|| worker.join());
            return Err(e);
        }
        py.detach(|| std::thread::sleep(std::time::Duration::from_millis(50)));
    }
    let out = worker.join().unwrap_or_else(|_| {
        Err(PyRuntimeError::new_err(
            "driveby internal error: the run's thread died",
        ))
    })?;
    report(py)?;
    Ok(out)
}

/// `driveby run` of a study given as TOML `text` (named `name` where it has
/// none; road and EJ files relative to `base_dir`) with the options `argv`
/// (without a study path): validated and run by the same code as a file.
#[pyfunction]
#[pyo3(signature = (text, name, base_dir, argv, progress=None))]
fn run_text<'py>(
    py: Python<'py>,
    text: String,
    name: String,
    base_dir: std::path::PathBuf,
    argv: Vec<String>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut full = vec!["<study built in Python>".to_string()];
    full.extend(argv);
    let args: driveby::cli::run::Args = parse("run", full)?;
    let outcome = interruptible(py, progress, move |watch| {
        let study =
            driveby::study::spec::Study::from_text_with_runs(text, &name, &base_dir, args.runs)?;
        driveby::cli::run::outcome_with(study, None, args, watch)
    })?;
    outcome_dict(py, outcome)
}

/// The name and SHA-256 a run records for a study given as TOML `text`
/// (validated: a bad study is a `ValueError` with the CLI's message).
#[pyfunction]
fn study_text_info(
    py: Python<'_>,
    text: String,
    name: String,
    base_dir: std::path::PathBuf,
) -> PyResult<(String, String)> {
    py.detach(|| {
        guarded(|| {
            let s = driveby::study::spec::Study::from_text_with_runs(text, &name, &base_dir, None)?;
            Ok((s.name, s.hash))
        })
    })
}

/// What a `driveby run` did, as the dict `run` and `run_text` return.
fn outcome_dict<'py>(
    py: Python<'py>,
    outcome: driveby::cli::run::Outcome,
) -> PyResult<Bound<'py, PyDict>> {
    use driveby::cli::run::Outcome;
    let d = PyDict::new(py);
    let report = |d: &Bound<'py, PyDict>, r: &driveby::study::results::RunReport| -> PyResult<()> {
        d.set_item("computed", r.computed.clone())?;
        d.set_item("reused", r.reused.clone())?;
        d.set_item("crossings", r.crossings)?;
        d.set_item("wall_s", r.wall_s)?;
        d.set_item("crossings_per_s", r.crossings as f64 / r.wall_s.max(1e-9))?;
        d.set_item("vbi_s", r.vbi_s)?;
        d.set_item("transform_s", r.transform_s)?;
        d.set_item("threads", r.threads)?;
        d.set_item("backend", r.backend.clone())?;
        d.set_item("interrupted", r.interrupted)
    };
    match outcome {
        Outcome::Checked { study, report: c } => {
            let e = &c.estimate;
            d.set_item("kind", "check")?;
            d.set_item("study", study)?;
            d.set_item("valid", true)?;
            d.set_item("scenarios", e.scenarios)?;
            d.set_item("jobs", e.jobs)?;
            d.set_item("crossings", e.crossings)?;
            d.set_item("steps", e.steps)?;
            d.set_item("memory_bytes", e.memory_bytes)?;
            d.set_item("budget_bytes", c.budget)?;
            d.set_item("eta_s", c.eta_s)?;
            d.set_item("threads", c.threads)?;
        }
        Outcome::VbiOnly(r) => {
            d.set_item("kind", "vbi-only")?;
            report(&d, &r)?;
        }
        Outcome::Ran { report: r, out } => {
            d.set_item("kind", "run")?;
            d.set_item("out", out)?;
            report(&d, &r)?;
        }
        Outcome::Merged { out } => {
            d.set_item("kind", "merge")?;
            d.set_item("out", out)?;
        }
    }
    Ok(d)
}

/// The `name` of a study file (its default output folder is `out/<name>`).
#[pyfunction]
fn study_name(py: Python<'_>, path: std::path::PathBuf) -> PyResult<String> {
    py.detach(|| guarded(|| Ok(driveby::study::spec::Study::load(&path)?.name)))
}

/// The SHA-256 a run records for a study file (`manifest.json`'s
/// `study_sha256`): of its text, or with `runs` of the text `--runs` rewrites.
#[pyfunction]
#[pyo3(signature = (path, runs=None))]
fn study_sha256(py: Python<'_>, path: std::path::PathBuf, runs: Option<i64>) -> PyResult<String> {
    py.detach(|| guarded(|| Ok(driveby::study::spec::Study::load_with_runs(&path, runs)?.hash)))
}

#[pymodule]
fn _driveby(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<OutputBuffer>()?;
    m.add_function(wrap_pyfunction!(cwt_f32, m)?)?;
    m.add_function(wrap_pyfunction!(cwt_f64, m)?)?;
    m.add_function(wrap_pyfunction!(central_frequency, m)?)?;
    m.add_function(wrap_pyfunction!(wavelists, m)?)?;
    m.add_function(wrap_pyfunction!(is_complex, m)?)?;
    m.add_function(wrap_pyfunction!(support, m)?)?;
    m.add_function(wrap_pyfunction!(modes_json, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(study_name, m)?)?;
    m.add_function(wrap_pyfunction!(study_sha256, m)?)?;
    m.add_function(wrap_pyfunction!(run_text, m)?)?;
    m.add_function(wrap_pyfunction!(study_text_info, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
