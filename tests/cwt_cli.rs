//! `driveby cwt` and `driveby bench cwt` through the binary: outputs, and
//! bad input answered by one line on stderr, exit code 2 and no output file.

use std::path::Path;
use std::process::{Command, Output};

fn driveby(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args(args)
        .output()
        .expect("run driveby")
}

fn write_csv(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A two-column CSV of `n` rows: a 5 Hz and a 12 Hz sine at 100 Hz.
fn signal_csv(n: usize) -> String {
    let mut s = String::from("time,front,rear\n");
    for i in 0..n {
        let t = i as f64 / 100.0;
        s += &format!(
            "{t},{},{}\n",
            (2.0 * std::f64::consts::PI * 5.0 * t).sin(),
            0.5 * (2.0 * std::f64::consts::PI * 12.0 * t).cos() + 0.1 * t
        );
    }
    s
}

fn read_npy_f32(p: &Path) -> (Vec<u64>, Vec<f32>) {
    let bytes = std::fs::read(p).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().to_vec();
    (shape, npy.into_vec().unwrap())
}

#[test]
fn writes_npy_scales_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", &signal_csv(300));
    let out = dir.path().join("map.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &input,
        "--column",
        "rear",
        "--column",
        "front",
        "--freqs",
        "0.5:20:8",
        "--fs",
        "100",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (shape, data) = read_npy_f32(&out);
    assert_eq!(shape, vec![2, 8, 300]);
    // Same as the library on the same (f32) input.
    let csv = std::fs::read_to_string(&input).unwrap();
    let cols = driveby::csv::parse_csv(&csv, "in.csv", &["rear".into(), "front".into()]).unwrap();
    let freqs = driveby::cwt::log_frequencies(0.5, 20.0, 8).unwrap();
    let scales = driveby::cwt::scales_for_frequencies(&freqs, 100.0);
    let x: Vec<f64> = cols
        .columns
        .concat()
        .iter()
        .map(|&v| v as f32 as f64)
        .collect();
    let want = driveby::cwt::cwt_f64(&x, 300, &scales, true).unwrap();
    let peak = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (w, g) in want.iter().zip(&data) {
        assert!((w - *g as f64).abs() <= 1e-5 * peak);
    }
    let sc = std::fs::read_to_string(dir.path().join("map.scales.csv")).unwrap();
    let lines: Vec<&str> = sc.lines().collect();
    assert_eq!(lines[0], "index,scale_samples,frequency_hz");
    assert_eq!(lines.len(), 9);
    assert!(lines[1].starts_with("0,162.5,0.5"), "{}", lines[1]);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("map.json")).unwrap())
            .unwrap();
    assert_eq!(meta["shape"], serde_json::json!([2, 8, 300]));
    assert_eq!(meta["columns"], serde_json::json!(["rear", "front"]));
    assert_eq!(meta["dtype"], "float32");
}

#[test]
fn f64_output_and_all_columns() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", &signal_csv(50));
    let out = dir.path().join("m64.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &input,
        "--scales",
        "1,2.5,10",
        "--no-normalize",
        "--f64",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[3, 3, 50]);
    let v: Vec<f64> = npy.into_vec().unwrap();
    assert_eq!(v.len(), 450);
}

/// Runs `driveby cwt` on `csv` with `extra` options; asserts exit code 2, a
/// one-line message containing `needle`, and an empty output folder.
fn rejects(csv: &str, extra: &[&str], needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let input_dir = tempfile::tempdir().unwrap();
    let input = write_csv(input_dir.path(), "in.csv", csv);
    let out = dir.path().join("out.npy");
    let mut args = vec!["cwt", "--input", &input, "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = driveby(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "{args:?}: '{err}' lacks '{needle}'");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "output written despite error"
    );
}

#[test]
fn bad_input_is_one_line_exit_2_no_output() {
    let good = signal_csv(64);
    let s = ["--scales", "1,4"];
    rejects(
        "a,b\n1,2\n3,NaN\n",
        &s,
        "in.csv:3: column 2 'b': NaN is not a finite number",
    );
    rejects("a,b\n1,2\n3,inf\n", &s, "not a finite number");
    rejects("a,b\n", &s, "empty signal");
    rejects("a,b\n1,2\n1,3\n", &s, "column 'a' is constant");
    rejects(
        "a,b\n1,2\n3,x\n",
        &s,
        "in.csv:3: column 2 'b': 'x' is not a number",
    );
    rejects(
        "a,b\n1,2\n3,4,5\n",
        &s,
        "in.csv:3: expected 2 fields, found 3",
    );
    rejects(&good, &["--scales", "1,-2"], "--scales");
    rejects(&good, &["--scales", "0,2"], "--scales");
    rejects(&good, &["--scales", "1,abc"], "--scales");
    rejects(&good, &["--scales", "0.05"], "too small");
    rejects(
        &good,
        &["--freqs", "1:60:4", "--fs", "100"],
        "above the Nyquist frequency",
    );
    rejects(&good, &["--freqs", "1:20:4"], "needs --fs");
    rejects(
        &good,
        &["--freqs", "1:20", "--fs", "100"],
        "FMIN:FMAX:COUNT",
    );
    rejects(
        &good,
        &["--scales", "2", "--column", "middle"],
        "unknown column 'middle'",
    );
    rejects(&good, &["--scales", "2", "--backend", "tpu"], "--backend");
    rejects(&good, &["--scales", "2", "--fs=-1"], "--fs");
    rejects(&good, &["--scales", "2", "--wavelet", "cgau1"], "--wavelet");
    rejects(&good, &["--scales", "2", "--wavelet", "gaus9"], "gaus8");
    rejects(&good, &["--scales", "2", "--precision", "0"], "--precision");
    rejects(&good, &["--scales", "2", "--precision", "21"], "1 … 20");
    rejects(
        &good,
        &["--scales", "2", "--precision", "-3"],
        "--precision",
    );
    // gausN's support is [-5, 5]: scale 0.08 gives one tap (PyWavelets too).
    rejects(
        &good,
        &["--scales", "0.08", "--wavelet", "gaus2"],
        "too small",
    );
}

/// `--wavelet` and `--precision` through the binary against PyWavelets
/// 1.9.0 itself (`tests/fixtures/cwt/wavelets.p14.npy`: gaus3 at precision
/// 14, float64, no normalisation): within 1e-12 of each row's maximum, and
/// the sidecar frequencies follow the wavelet's centre frequency (0.4 for
/// gaus3) to 2 ulp of `pywt.cwt`'s own.
#[test]
fn wavelet_and_precision_options_match_pywavelets() {
    let fx = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cwt");
    let load = |name: &str| {
        let bytes = std::fs::read(fx.join(name)).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        let shape = npy.shape().to_vec();
        (shape, npy.into_vec::<f64>().unwrap())
    };
    let (xs, x) = load("wavelets.x.npy");
    let (_, scales) = load("wavelets.scales.npy");
    let (ws, want) = load("wavelets.p14.npy");
    let (b, n) = (xs[0] as usize, xs[1] as usize);
    let mut csv = String::from("s0,s1\n");
    for k in 0..n {
        // Shortest round-trip formatting: the CSV holds the exact f64 values.
        csv += &format!("{:?},{:?}\n", x[k], x[n + k]);
    }
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", &csv);
    let out = dir.path().join("w.npy");
    let list: Vec<String> = scales.iter().map(|a| format!("{a:?}")).collect();
    let o = driveby(&[
        "cwt",
        "--input",
        &input,
        "--scales",
        &list.join(","),
        "--fs",
        "100",
        "--wavelet",
        "gaus3",
        "--precision",
        "14",
        "--no-normalize",
        "--f64",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    let got: Vec<f64> = npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap();
    let per = (ws[1] * ws[2] * ws[3]) as usize;
    let gaus3 = &want[4 * per..5 * per]; // order: morl, mexh, gaus1, gaus2, gaus3, …
    assert_eq!(got.len(), b * scales.len() * n);
    for (r, row) in gaus3.chunks(n).enumerate() {
        let peak = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, &w) in row.iter().enumerate() {
            assert!(
                (got[r * n + k] - w).abs() <= 1e-12 * peak,
                "row {r} sample {k}: {} vs {w}",
                got[r * n + k]
            );
        }
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("w.json")).unwrap()).unwrap();
    assert_eq!(meta["wavelet"], "gaus3");
    assert_eq!(meta["precision"], 14);
    assert_eq!(meta["center_frequency"], 0.4);
    let fx_json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fx.join("wavelets.json")).unwrap()).unwrap();
    let want_f = fx_json["central"]["gaus3/14"]["frequencies_hz"]
        .as_array()
        .unwrap();
    for (g, w) in meta["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .zip(want_f)
    {
        let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
        assert!((g - w).abs() <= 2.0 * f64::EPSILON * w, "{g} Hz vs {w} Hz");
    }
}

#[test]
fn constant_signal_is_fine_without_normalisation() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", "a\n1\n1\n1\n");
    let out = dir.path().join("c.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &input,
        "--scales",
        "1",
        "--no-normalize",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn bench_cwt_json() {
    let o = driveby(&[
        "bench",
        "cwt",
        "--signals",
        "2",
        "--samples",
        "128",
        "--scales",
        "4",
        "--min-time",
        "0.01",
        "--backend",
        "cpu",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["coefficients_per_second"].as_f64().unwrap() > 0.0);
    assert_eq!(v["coefficients"], 2 * 128 * 4);
    assert!(v["backend"].as_str().unwrap().starts_with("cpu"));
    assert_eq!(v["wavelet"], "morl");
    assert_eq!(v["table_precision"], 12);
    let o = driveby(&[
        "bench",
        "cwt",
        "--signals",
        "1",
        "--samples",
        "64",
        "--scales",
        "2",
        "--min-time",
        "0.01",
        "--backend",
        "cpu",
        "--wavelet",
        "mexh",
        "--precision",
        "10",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["wavelet"], "mexh");
    assert_eq!(v["table_precision"], 10);
    let o = driveby(&["bench", "cwt", "--precision", "99", "--backend", "cpu"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--precision"));
}

/// An output never overwrites the input: `--out` (or a sidecar) naming the
/// input file is refused with exit 2, and the input is left as it was.
#[test]
fn output_naming_the_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", &signal_csv(64));
    let before = std::fs::read(&input).unwrap();
    for out in [
        input.clone(),
        dir.path().join("in.csv.json").display().to_string(),
    ] {
        let target = if out.ends_with(".json") {
            // The sidecar of `in.csv` is `in.csv.json`: make the input that name.
            std::fs::copy(&input, &out).unwrap();
            dir.path().join("in.csv").display().to_string()
        } else {
            out.clone()
        };
        let input_arg = if out.ends_with(".json") {
            out.clone()
        } else {
            input.clone()
        };
        let o = driveby(&[
            "cwt",
            "--input",
            &input_arg,
            "--column",
            "front",
            "--scales",
            "2,4",
            "--backend",
            "cpu",
            "--out",
            &target,
        ]);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("--input") && err.contains("never overwrites"),
            "{err}"
        );
    }
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

/// Files written by `cwt` are world-readable (0644), as `run`'s are.
#[cfg(unix)]
#[test]
fn cwt_outputs_are_world_readable() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", &signal_csv(64));
    let out = dir.path().join("o.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &input,
        "--column",
        "front",
        "--scales",
        "2,4",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["o.npy", "o.scales.csv", "o.json"] {
        let mode = std::fs::metadata(dir.path().join(f))
            .unwrap()
            .permissions()
            .mode()
            & 0o777;
        assert_eq!(mode, 0o644, "{f}");
    }
}

/// `bench cwt` sizes are bounded before anything is allocated (issue 13:
/// 2^64 − 1 signals overflowed, 10^9 aborted on allocation).
#[test]
fn bench_sizes_are_bounded() {
    for (args, field) in [
        (&["--signals", "18446744073709551615"][..], "--signals"),
        (&["--signals", "1000000000"][..], "--signals"),
        (
            &["--signals", "60000", "--samples", "100000"][..],
            "--signals",
        ),
        (&["--scales", "100000"][..], "--scales"),
    ] {
        let mut all = vec!["bench", "cwt", "--backend", "cpu"];
        all.extend_from_slice(args);
        let o = driveby(&all);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(field) && err.trim().lines().count() == 1,
            "{args:?}: {err}"
        );
    }
}

#[test]
fn an_output_set_appears_whole_or_not_at_all_and_sizes_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    let input = write_csv(dir.path(), "in.csv", &signal_csv(64));
    // The third file of the set cannot be written (a folder has its name):
    // neither the .npy nor the scales sidecar is left behind.
    std::fs::create_dir(dir.path().join("o.json")).unwrap();
    let out = dir.path().join("o.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &input,
        "--scales",
        "1,4",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["in.csv", "o.json"], "a partial output set was left");
    // Too many scales or coefficients are refused before any work.
    let many: Vec<String> = (1..=5000).map(|i| i.to_string()).collect();
    rejects(
        &signal_csv(64),
        &["--scales", &many.join(",")],
        "at most 4096",
    );
    rejects(
        &signal_csv(64),
        &["--freqs", "0.5:10:100000", "--fs", "100"],
        "COUNT must be 1 to 4096",
    );
    rejects(
        &signal_csv(64),
        &["--freqs", "0.5:60:8", "--fs", "100"],
        "Nyquist",
    );
}

/// A complex wavelet writes complex64 (complex128 with `--f64`) of the
/// usual shape, equal to the library's complex transform of the same
/// columns, and the sidecar says so; the commands whose outputs are real
/// (a study's ΔW maps, `compare`, `bench cwt`) refuse a complex wavelet
/// in one line, exit 2, naming the key.
#[test]
fn complex_wavelets_write_complex_npy_and_real_only_commands_refuse_them() {
    use driveby::cwt::{transform_complex_f64, CpuBackend, CwtPlanner, KernelSpec, Precision};
    use rustfft::num_complex::Complex;
    let dir = tempfile::tempdir().unwrap();
    let csv = write_csv(dir.path(), "s.csv", &signal_csv(300));
    let out = dir.path().join("c.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &csv,
        "--column",
        "front",
        "--column",
        "rear",
        "--scales",
        "1,4.5,20",
        "--wavelet",
        "cmor1.5-1.0",
        "--f64",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.shape(), &[2, 3, 300]);
    assert_eq!(npy.dtype().descr(), "'<c16'");
    let got: Vec<Complex<f64>> = npy.into_vec().unwrap();
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("c.json")).unwrap()).unwrap();
    assert_eq!(meta["dtype"], "complex128");
    assert_eq!(meta["wavelet"], "cmor1.5-1");
    assert_eq!(meta["center_frequency"], 1.0);
    let text = signal_csv(300);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let x: Vec<f64> = [1, 2]
        .iter()
        .flat_map(|&c| rows.iter().map(move |r| r[c]))
        .collect();
    let mut want = vec![Complex::new(0.0, 0.0); got.len()];
    transform_complex_f64(
        &mut CpuBackend::new(),
        &CwtPlanner::new(),
        KernelSpec::new("cmor1.5-1.0".parse().unwrap(), Precision::DEFAULT),
        300,
        &[1.0, 4.5, 20.0],
        &x,
        true,
        driveby::cwt::RowOrder::SignalMajor,
        &mut want,
    )
    .unwrap();
    assert_eq!(got, want);
    let out32 = dir.path().join("c32.npy");
    let o = driveby(&[
        "cwt",
        "--input",
        &csv,
        "--scales",
        "2,9",
        "--wavelet",
        "fbsp2-1.0-0.5",
        "--backend",
        "cpu",
        "--out",
        out32.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out32).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    assert_eq!(npy.dtype().descr(), "'<c8'");
    assert_eq!(npy.shape(), &[3, 2, 300]);

    rejects(
        &signal_csv(50),
        &["--scales", "2", "--wavelet", "cmor1.5"],
        "cmorB-C",
    );
    let o = driveby(&[
        "bench",
        "cwt",
        "--wavelet",
        "cmor1.5-1.0",
        "--backend",
        "cpu",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--wavelet") && err.contains("real wavelet"),
        "{err}"
    );
    let study = dir.path().join("s.toml");
    std::fs::write(
        &study,
        "[base]\nspan = 15.0\n[transform]\nwavelet = \"shan1.5-1.0\"\nfrequencies = { min = 0.5, max = 20.0, count = 8 }\n",
    )
    .unwrap();
    let o = driveby(&["run", study.to_str().unwrap(), "--check"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("transform.wavelet") && err.contains("real wavelet"),
        "{err}"
    );
}
