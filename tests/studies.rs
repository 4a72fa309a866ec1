//! Studies end to end: a small study, resume after an interruption, bad
//! study files, and the damage-location estimate.

use std::path::Path;

use driveby::study::runner::{run, RunOptions};
use driveby::study::spec::Study;
use driveby::study::transform::BackendChoice;

fn opts(dir: &Path) -> RunOptions {
    RunOptions {
        jobs: Some(2),
        ..RunOptions::new(dir, BackendChoice::Cpu)
    }
}

const SMALL: &str = r#"
name = "small"
[base]
bridge = "15"
severity = 0.1
[sweep]
speed = [10.0, 20.0]
damage-at = ["L/2", "5L/8"]
[transform]
frequencies = { min = 0.5, max = 10.0, count = 24 }
[output]
channels = ["axle1", "midspan"]
[[output.heatmap]]
x = "speed"
y = "damage-at"
indicator = "peak_abs_diff"
"#;

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn same_file(a: &Path, b: &Path) {
    let (x, y) = (read(a), read(b));
    if x != y {
        panic!(
            "{} and {} differ:\n{}\n---\n{}",
            a.display(),
            b.display(),
            String::from_utf8_lossy(&x[..x.len().min(3000)]),
            String::from_utf8_lossy(&y[..y.len().min(3000)])
        );
    }
}

#[test]
fn small_study_end_to_end_and_deterministic() {
    let study = Study::parse(SMALL, "small").unwrap();
    assert_eq!(study.scenarios.len(), 4);
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let ra = run(&study, &opts(a.path())).unwrap();
    assert_eq!(ra.computed.len(), 4);
    assert_eq!(ra.crossings, 8);
    let summary = String::from_utf8(read(&a.path().join("summary.csv"))).unwrap();
    let head = summary.lines().next().unwrap();
    for col in [
        "damage-at",
        "speed",
        "channel",
        "peak_abs_diff",
        "peak_time_s",
        "peak_freq_hz",
        "peak_position_m",
        "band_peak_abs_diff",
        "band_peak_time_s",
        "band_peak_position_m",
        "location_m",
    ] {
        assert!(
            head.split(',').any(|c| c == col),
            "summary.csv lacks {col}: {head}"
        );
    }
    assert_eq!(summary.lines().count(), 1 + 4 * 2);
    let npy = read(&a.path().join("scenarios/s0000/dw-axle1.npy"));
    let arr = npyz::NpyFile::new(&npy[..]).unwrap();
    assert_eq!(arr.shape()[0], 24);
    for f in [
        "scenarios/s0000/dw-axle1.png",
        "scenarios/s0003/dw-midspan.png",
        "heatmap-peak_abs_diff-axle1.csv",
        "heatmap-peak_abs_diff-axle1.png",
        "manifest.json",
    ] {
        assert!(a.path().join(f).exists(), "missing {f}");
    }
    let manifest: serde_json::Value =
        serde_json::from_slice(&read(&a.path().join("manifest.json"))).unwrap();
    assert_eq!(manifest["study_sha256"].as_str().unwrap(), study.hash);
    assert!(manifest["program"]
        .as_str()
        .unwrap()
        .starts_with("driveby "));
    // The sources' digest is recorded (scenario hashes include it, so a
    // build from other sources recomputes instead of resuming).
    let digest = driveby::SOURCE_DIGEST;
    assert!(digest.len() == 16 && digest.chars().all(|c| c.is_ascii_hexdigit()));
    assert!(
        manifest["program"].as_str().unwrap().contains(digest),
        "{}",
        manifest["program"]
    );
    assert!(manifest["timings_s"]["wall"].as_f64().unwrap() > 0.0);
    // Same study, fresh directory: bit-identical results.
    run(&study, &opts(b.path())).unwrap();
    same_file(&a.path().join("summary.csv"), &b.path().join("summary.csv"));
    for s in ["s0000", "s0003"] {
        for f in ["dw-axle1.npy", "dw-midspan.npy"] {
            let p = format!("scenarios/{s}/{f}");
            same_file(&a.path().join(&p), &b.path().join(&p));
        }
    }
}

#[test]
fn resume_after_interruption_recomputes_nothing_finished() {
    let study = Study::parse(SMALL, "small").unwrap();
    let full = tempfile::tempdir().unwrap();
    run(&study, &opts(full.path())).unwrap();

    let dir = tempfile::tempdir().unwrap();
    let mut o = opts(dir.path());
    o.stop_after = Some(1);
    let first = run(&study, &o).unwrap();
    assert!(first.interrupted);
    assert_eq!(first.computed, vec!["s0000".to_string()]);
    // Interrupted: the finished scenario is staged, the visible folder
    // holds nothing yet (no summary, no manifest).
    let staged = dir.path().join(".driveby-partial");
    let (t_res, t_npy) = (
        std::fs::metadata(staged.join("scenarios/s0000/result.json"))
            .unwrap()
            .modified()
            .unwrap(),
        std::fs::metadata(staged.join("scenarios/s0000/dw-axle1.npy"))
            .unwrap()
            .modified()
            .unwrap(),
    );
    assert!(!staged.join("scenarios/s0003/result.json").exists());
    let visible: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(visible, vec![std::ffi::OsString::from(".driveby-partial")]);
    let done = dir.path().join("scenarios/s0000/result.json");
    let npy = dir.path().join("scenarios/s0000/dw-axle1.npy");

    std::thread::sleep(std::time::Duration::from_millis(20));
    let second = run(&study, &opts(dir.path())).unwrap();
    assert_eq!(second.reused, vec!["s0000".to_string()]);
    assert_eq!(second.computed.len(), 3);
    assert_eq!(second.crossings, 6);
    assert_eq!(std::fs::metadata(&done).unwrap().modified().unwrap(), t_res);
    assert_eq!(std::fs::metadata(&npy).unwrap().modified().unwrap(), t_npy);
    let manifest: serde_json::Value =
        serde_json::from_slice(&read(&dir.path().join("manifest.json"))).unwrap();
    assert_eq!(manifest["reused"], 1);
    assert_eq!(manifest["computed"], 3);
    // Identical results to the uninterrupted run.
    same_file(
        &dir.path().join("summary.csv"),
        &full.path().join("summary.csv"),
    );
    same_file(
        &dir.path().join("scenarios/s0002/dw-midspan.npy"),
        &full.path().join("scenarios/s0002/dw-midspan.npy"),
    );
    // A third run reuses everything.
    let third = run(&study, &opts(dir.path())).unwrap();
    assert_eq!(third.reused.len(), 4);
    assert_eq!(third.crossings, 0);
}

fn error_of(text: &str) -> String {
    match Study::parse(text, "bad") {
        Ok(_) => panic!("accepted a bad study:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_study_files_name_the_key() {
    let cases: &[(&str, &[&str])] = &[
        ("[base]\nsped = 2.0\n", &["base", "sped"]),
        ("colour = \"red\"\n", &["colour"]),
        ("[base]\nspeed = \"fast\"\n", &["base", "speed"]),
        ("[sweep]\nspeed = []\n", &["sweep.speed", "empty"]),
        ("[sweep]\nspeed = { start = 5, stop = 2, step = 1 }\n", &["sweep.speed"]),
        ("[sweep]\nspeedd = [1.0]\n", &["sweep.speedd", "speedd"]),
        ("[base]\nbridge = \"15\"\nseverity = 0.1\ndamage-at = 20.0\n", &["base.damage-at", "20", "[0, 15]"]),
        ("[base]\nseverity = 0.1\n[sweep]\ndamage-at = [\"L/2\", \"3L/2\"]\n", &["sweep.damage-at", "22.5"]),
        ("[base]\nseverity = 1.5\n", &["base.severity", "1.5"]),
        ("[base]\nspeed = -1.0\n", &["base.speed", "-1"]),
        ("[base]\nbridge = \"16\"\n", &["base.bridge", "16"]),
        ("[base]\nroad = \"Z\"\n", &["base.road", "Z"]),
        ("[montecarlo]\nruns = 10\nseed = 1\npairing = \"independent\"\n", &["base.road", "smooth", "road class"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\nnoise-rms = 0.01\n", &["montecarlo.noise-rms", "not both"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nnoise-rms = -1.0\n", &["montecarlo.noise-rms", "-1"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\npasses = [1, 0]\n", &["montecarlo.passes", "[1, 64]"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\npasses = 65\n", &["montecarlo.passes", "65"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\nspeed-jitter = -0.1\n", &["montecarlo.speed-jitter", "-0.1"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\nbootstrap = 5\n", &["montecarlo.bootstrap", "5"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\nindicator = []\n", &["montecarlo.indicator"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\n", &["montecarlo.snr-db"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\npairing = \"twin\"\nsnr-db = 3.0\n", &["montecarlo.pairing", "twin"]),
        ("[transform]\nwavelet = \"cmor\"\n", &["transform.wavelet", "cmor"]),
        ("[transform]\nband-hz = [3.0, 1.0]\n", &["transform.band-hz"]),
        ("[output]\nchannels = [\"axle3\"]\n", &["output.channels[0]", "axle3"]),
        ("[output]\nheatmap = [{ x = \"speed\", y = \"span\" }]\n", &["output.heatmap.x", "speed"]),
        ("[reference]\ndampin = 0.03\n", &["reference", "dampin"]),
        ("[[case]]\nlabel = \"x\"\nstifness = 1.0\n", &["case", "stifness"]),
        ("[sweep]\nspeed = [2.0, 5.0]\nbridge = [\"15\", \"25\"]\n[[output.heatmap]]\nx = \"speed\"\ny = \"bridge\"\nindicator = \"nope\"\n", &["output.heatmap.indicator", "nope", "location_error_m"]),
        ("[base]\nroad = \"A\"\n[montecarlo]\nruns = 10\nseed = 1\nsnr-db = 30.0\nindicator = \"auc\"\n", &["montecarlo.indicator", "auc"]),
    ];
    for (text, needles) in cases {
        let e = error_of(text);
        for n in *needles {
            assert!(
                e.contains(n),
                "error for\n{text}\nis `{e}`, which does not mention `{n}`"
            );
        }
    }
}

#[test]
fn a_band_outside_the_transform_is_refused_before_any_crossing() {
    let text = "[base]\nstiffness = 1.42e8\nseverity = 0.1\n[output]\npictures = false\n";
    let study = Study::parse(text, "band").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let e = run(&study, &opts(dir.path())).unwrap_err().to_string();
    assert!(e.contains("transform.band-hz"), "{e}");
    assert!(!dir.path().join("scenarios/s0000").exists());
}

#[test]
fn location_within_half_a_metre_on_15_m_at_2_and_5_m_per_s() {
    let text = r#"
[base]
bridge = "15"
road = "smooth"
damage-at = "L/2"
severity = 0.10
[sweep]
speed = [2.0, 5.0]
[output]
pictures = false
maps = false
"#;
    let study = Study::parse(text, "loc").unwrap();
    let dir = tempfile::tempdir().unwrap();
    run(&study, &opts(dir.path())).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    let mut lines = summary.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |k: &str| head.iter().position(|c| *c == k).unwrap();
    let mut n = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let loc: f64 = f[col("onset_location_m")].parse().unwrap();
        let a: f64 = f[col("element_start_m")].parse().unwrap();
        let b: f64 = f[col("element_end_m")].parse().unwrap();
        let peak: f64 = f[col("peak_position_m")].parse().unwrap();
        assert_eq!((a, b), (7.5, 8.0));
        let centre = 0.5 * (a + b);
        assert!(
            (loc - centre).abs() <= 0.5,
            "speed {}: location {loc} m, element centre {centre} m",
            f[col("speed")]
        );
        assert!(
            (loc - centre).abs() < (peak - centre).abs(),
            "location must beat the raw peak"
        );
        n += 1;
    }
    assert_eq!(n, 2);
}

#[test]
fn small_monte_carlo_writes_statistics() {
    let text = r#"
[base]
bridge = "15"
speed = 10.0
road = "A"
severity = 0.4
[montecarlo]
runs = 6
seed = 3
pairing = "independent"
[transform]
frequencies = { min = 0.5, max = 10.0, count = 16 }
"#;
    let study = Study::parse(text, "mc").unwrap();
    assert_eq!(study.crossings(), 24);
    let dir = tempfile::tempdir().unwrap();
    let r = run(&study, &opts(dir.path())).unwrap();
    assert_eq!(r.crossings, 24);
    let j: serde_json::Value =
        serde_json::from_slice(&read(&dir.path().join("montecarlo.json"))).unwrap();
    let st = &j["scenarios"][0]["stats"];
    let auc = st["auc"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&auc));
    assert!(
        st["h0_mean"].as_f64().unwrap() > 0.0,
        "reference distribution must not be trivially zero"
    );
    assert!(dir.path().join("scenarios/s0000/runs.csv").exists());
    assert!(dir
        .path()
        .join("scenarios/s0000/histogram-axle1.png")
        .exists());
    let runs = std::fs::read_to_string(dir.path().join("scenarios/s0000/runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 7);
}

#[test]
fn cli_runs_a_study_and_rejects_a_bad_one_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("tiny.toml");
    std::fs::write(
        &study,
        "[base]\nspeed = 20.0\nseverity = 0.1\n[transform]\nfrequencies = { min = 0.5, max = 10.0, count = 8 }\n[output]\npictures = false\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args([
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--jobs",
            "1",
        ])
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(out.join("summary.csv").exists());
    assert!(out.join("scenarios/s0000/dw-axle1.npy").exists());

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[base]\nspeed = 2.0\n[sweep]\nseverity = []\n").unwrap();
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args(["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(err.contains("sweep.severity"), "{err}");
}

#[test]
fn every_shipped_study_is_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut names = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) == Some("toml") {
            let s = Study::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            assert_eq!(
                Some(s.name.as_str()),
                p.file_stem().and_then(|x| x.to_str())
            );
            names.push(s.name.clone());
            if s.name == "montecarlo-roughness" {
                assert!(s.crossings() >= 1000);
            }
        }
    }
    names.sort();
    for want in [
        "detection-variability",
        "fig03-span",
        "fig04-speed",
        "fig05-severity-location",
        "fig06-vehicle-frequency",
        "fig07-damping-span",
        "fig08-damping-speed",
        "fig09-damping-level",
        "fig10-damping-roughness",
        "lab-figs12-14",
        "montecarlo-roughness",
        "pod-roughness",
        "sensitivity-speed-span",
    ] {
        assert!(
            names.iter().any(|n| n == want),
            "studies/{want}.toml missing"
        );
    }
}

/// An interrupted Monte-Carlo scenario resumes after its last finished chunk
/// of runs (its `partial.json`), not from run 0, and ends byte-identical to
/// an uninterrupted run.
#[test]
fn monte_carlo_resumes_inside_a_scenario() {
    let text = r#"
[base]
bridge = "15"
speed = 20.0
road = "A"
severity = 0.4
[sweep]
damage-at = ["L/2", "5L/8"]
[montecarlo]
runs = 20
seed = 9
snr-db = 40.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 12 }
[output]
pictures = false
"#;
    let study = Study::parse(text, "mcresume").unwrap();
    let clean = tempfile::tempdir().unwrap();
    let full = run(&study, &opts(clean.path())).unwrap();
    assert_eq!(full.crossings, 2 * 20 * 4);
    let dir = tempfile::tempdir().unwrap();
    // With 2 threads a chunk holds 16 runs: stop after the first chunk, with
    // scenario s0000 unfinished (16 of 20 runs).
    let mut o = opts(dir.path());
    o.stop_after_runs = Some(16);
    let first = run(&study, &o).unwrap();
    assert!(first.interrupted);
    assert_eq!(first.crossings, 16 * 4);
    // The resume state is staged; nothing visible is written.
    let staged = dir.path().join(".driveby-partial");
    assert!(staged.join("scenarios/s0000/partial.json").exists());
    assert!(!staged.join("scenarios/s0000/result.json").exists());
    assert!(!dir.path().join("scenarios").exists());
    let second = run(&study, &opts(dir.path())).unwrap();
    assert_eq!(
        second.crossings,
        (40 - 16) * 4,
        "resumed runs were recomputed"
    );
    assert!(!dir.path().join("scenarios/s0000/partial.json").exists());
    assert!(!staged.exists());
    for f in [
        "summary.csv",
        "montecarlo.csv",
        "montecarlo.json",
        "scenarios/s0000/runs.csv",
        "scenarios/s0000/result.json",
        "scenarios/s0000/dw-axle1.npy",
        "scenarios/s0001/runs.csv",
    ] {
        same_file(&clean.path().join(f), &dir.path().join(f));
    }
}

/// `road-file` in a study: resolved against the study file's folder, read
/// once, driven over (the crossing's road is the file's, so two scenarios
/// differing only in speed see the same road); a missing file or one that
/// does not cover the travel is an error naming the key or the file.
#[test]
fn study_reads_a_road_file_relative_to_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let mut prof = String::from("x_m,r_m\n");
    for k in 0..=8000 {
        let x = -40.0 + k as f64 * 0.01;
        prof += &format!(
            "{x},{:e}\n",
            2e-3 * (2.0 * std::f64::consts::PI * x / 3.1).sin()
        );
    }
    std::fs::create_dir_all(dir.path().join("roads")).unwrap();
    std::fs::write(dir.path().join("roads/sine.csv"), prof).unwrap();
    let study_text = r#"
name = "roadfile"
[base]
bridge = "15"
severity = 0.1
road-file = "roads/sine.csv"
approach = 10.0
[sweep]
speed = [5.0, 10.0]
[transform]
frequencies = { min = 0.5, max = 10.0, count = 12 }
[output]
pictures = false
"#;
    let path = dir.path().join("study.toml");
    std::fs::write(&path, study_text).unwrap();
    let study = Study::load(&path).unwrap();
    let road = &study.scenarios[0].test.crossing.road;
    let file = road.file.as_ref().expect("the road file is read");
    assert!(file.name.ends_with("roads/sine.csv"), "{}", file.name);
    assert!(road.is_rough());
    let out = dir.path().join("out");
    let r = run(&study, &opts(&out)).unwrap();
    assert_eq!(r.crossings, 4);
    // The scenario hash covers the file's content, not only its name.
    let h = driveby::study::runner::scenario_hash(&study, &study.scenarios[0]);
    assert!(format!("{:?}", study.scenarios[0].test).contains(&file.sha256));
    assert_eq!(h.len(), 64);
    // Not covered: a 40 m approach starts before the file's first sample.
    let short = study_text.replace("approach = 10.0", "approach = 40.0");
    std::fs::write(&path, short).unwrap();
    let study = Study::load(&path).unwrap();
    let out2 = dir.path().join("out2");
    let e = run(&study, &opts(&out2)).unwrap_err().to_string();
    assert!(
        e.contains("s0000") && e.contains("sine.csv") && e.contains("missing"),
        "{e}"
    );
    assert!(!out2.exists(), "refused before anything was written");
    // Missing file: the key is named.
    let missing = study_text.replace("roads/sine.csv", "roads/none.csv");
    std::fs::write(&path, missing).unwrap();
    let e = Study::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("base.road-file") && e.contains("none.csv"),
        "{e}"
    );
}

#[test]
fn a_folder_of_another_study_or_backend_is_refused_unless_forced() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let a = Study::parse(SMALL, "small").unwrap();
    run(&a, &opts(&dir)).unwrap();
    // Another study file into the same folder: refused, naming both.
    let b = Study::parse(&SMALL.replace("20.0]", "20.0, 25.0]"), "small").unwrap();
    let e = run(&b, &opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("holds results of study small") && e.contains("--force"),
        "{e}"
    );
    assert!(
        e.contains(&a.hash[..12]) && e.contains(&b.hash[..12]),
        "{e}"
    );
    // Forced: the scenarios whose id and inputs did not change are reused
    // (ids follow the expansion order, so the new speed shifts some).
    let mut o = opts(&dir);
    o.force = true;
    let r = run(&b, &o).unwrap();
    assert!(
        !r.reused.is_empty() && r.reused.len() + r.computed.len() == 6,
        "{r:?}"
    );
    // Results of another backend: refused; forced, every scenario is recomputed.
    let m = dir.join("manifest.json");
    let text = std::fs::read_to_string(&m).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["backend"] = serde_json::Value::String("gpu (some card)".into());
    std::fs::write(&m, v.to_string()).unwrap();
    let e = run(&b, &opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("backend gpu (some card)") && e.contains("cpu ("),
        "{e}"
    );
    let r = run(&b, &o).unwrap();
    assert_eq!((r.reused.len(), r.computed.len()), (0, 6));
    // The manifest is staged when a run starts: an interrupted run leaves
    // it in the staging area, and commits nothing.
    let dir2 = tmp.path().join("out2");
    let mut o2 = opts(&dir2);
    o2.stop_after = Some(1);
    run(&a, &o2).unwrap();
    assert!(!dir2.join("manifest.json").exists());
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir2.join(".driveby-partial/manifest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(v["interrupted"], true);
    assert_eq!(v["study_sha256"], a.hash.as_str());
}

#[test]
fn study_size_and_memory_are_bounded_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    // 50 000 scenarios × 10⁶ runs: refused at once, naming the product.
    let huge = r#"
[base]
road = "A"
[sweep]
speed = { start = 1.0, stop = 50.999, step = 0.001 }
[montecarlo]
runs = 1000000
seed = 1
snr-db = 40.0
"#;
    let study = Study::parse(huge, "huge").unwrap();
    assert_eq!(study.scenarios.len(), 50_000);
    let t0 = std::time::Instant::now();
    let e = run(&study, &opts(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("study size") && e.contains("50000 scenarios × 1000000 runs"),
        "{e}"
    );
    assert!(
        t0.elapsed().as_secs_f64() < 5.0,
        "the refusal took {:?}",
        t0.elapsed()
    );
    assert!(!dir.exists(), "a refused run created its folder");
    // A memory budget below the estimate: refused, saying how much it needs.
    let small = Study::parse(SMALL, "small").unwrap();
    let mut o = opts(&dir);
    o.memory_budget = Some(2 << 20);
    let e = run(&small, &o).unwrap_err().to_string();
    assert!(
        e.contains("--memory-budget") && e.contains("needs about"),
        "{e}"
    );
    assert!(!dir.exists(), "a refused run created its folder");
    // --check: the study's size, within budget, and nothing written.
    let c = driveby::study::runner::check(&small, &opts(&dir)).unwrap();
    assert_eq!(c.estimate.crossings as usize, small.crossings());
    assert_eq!(c.estimate.scales, 24);
    assert!(c.estimate.memory_bytes < c.budget && c.eta_s > 0.0);
    assert!(!dir.exists());
    // Worker threads are bounded.
    let mut o = opts(&dir);
    o.jobs = Some(100_000);
    let e = run(&small, &o).unwrap_err().to_string();
    assert!(e.contains("--jobs") && e.contains("1024"), "{e}");
}

/// `transform.wavelet` and `transform.precision` reach the transform and
/// the frequency axis: with `mexh` (centre frequency 0.25, not morl's
/// 0.8125) every reported peak frequency is one of the study's requested
/// frequencies, which holds only if the scales were made with mexh's
/// centre frequency and turned back with it; the maps differ from morl's
/// and from mexh at precision 10. Bad values are one-line errors naming the key.
#[test]
fn study_wavelet_and_precision_keys() {
    let base = |transform: &str| {
        format!(
            "name = \"w\"\n[base]\nbridge = \"15\"\nseverity = 0.3\nspeed = 10.0\n[transform]\n\
             frequencies = [0.8, 1.2, 1.8, 2.7, 4.0, 6.0]\n{transform}\n[output]\nchannels = [\"axle1\"]\npictures = false\n"
        )
    };
    let summary = |text: &str| {
        let study = Study::parse(text, "w").unwrap();
        let dir = tempfile::tempdir().unwrap();
        run(&study, &opts(dir.path())).unwrap();
        String::from_utf8(read(&dir.path().join("summary.csv"))).unwrap()
    };
    let column = |csv: &str, name: &str| -> f64 {
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let j = head.iter().position(|c| *c == name).unwrap();
        lines
            .next()
            .unwrap()
            .split(',')
            .nth(j)
            .unwrap()
            .parse()
            .unwrap()
    };
    let mexh = summary(&base("wavelet = \"mexh\""));
    let requested = [0.8, 1.2, 1.8, 2.7, 4.0, 6.0];
    for col in ["peak_freq_hz", "band_peak_freq_hz"] {
        let f = column(&mexh, col);
        assert!(
            requested.iter().any(|&r| (r - f).abs() <= 1e-12 * r),
            "{col} = {f} Hz is not a requested frequency"
        );
    }
    let morl = summary(&base(""));
    let mexh10 = summary(&base("wavelet = \"mexh\"\nprecision = 10"));
    let peak = |csv: &str| column(csv, "peak_abs_diff");
    assert_ne!(peak(&mexh), peak(&morl));
    assert_ne!(peak(&mexh), peak(&mexh10));
    for (bad, needle) in [
        ("wavelet = \"cmor\"", "transform.wavelet"),
        ("precision = 0", "transform.precision"),
        ("precision = 30", "transform.precision"),
    ] {
        let e = Study::parse(&base(bad), "w").unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{bad}: {e}");
    }
}

#[test]
fn frequencies_above_nyquist_are_refused_as_on_the_command_line() {
    let text = SMALL.replace(
        "frequencies = { min = 0.5, max = 10.0, count = 24 }",
        "frequencies = { min = 0.5, max = 60.0, count = 24 }",
    );
    let study = Study::parse(&text, "small").unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let e = run(&study, &opts(&tmp.path().join("o")))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("transform.frequencies") && e.contains("Nyquist") && e.contains("fs = 100 Hz"),
        "{e}"
    );
    assert!(!tmp.path().join("o").exists());
}

/// The two-wheel contact-point location (issue 9): on a smooth road without
/// noise, 10 % at L/2, within 0.5 m of the damaged element's centre on the
/// 15 m span at 2 and 10 m/s and on 25 m at 2 m/s (1 m at 20 m/s) (where the raw
/// axle's half-maximum onset is 0.86 m off), its half-maximum interval
/// contains the element centre, and everything lies on the bridge.
#[test]
fn contact_point_location_within_half_a_metre() {
    let text = r#"
[base]
severity = 0.1
damage-at = "L/2"
[[case]]
label = "15 m at 2 m/s"
bridge = "15"
speed = 2.0
[[case]]
label = "15 m at 10 m/s"
bridge = "15"
speed = 10.0
[[case]]
label = "15 m at 20 m/s"
bridge = "15"
speed = 20.0
[[case]]
label = "25 m at 2 m/s"
bridge = "25"
speed = 2.0
[reference]
severity = 0.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 48 }
[output]
channels = ["contact1", "contact2"]
maps = false
"#;
    let study = Study::parse(text, "cploc").unwrap();
    let dir = tempfile::tempdir().unwrap();
    run(&study, &opts(dir.path())).unwrap();
    let summary = std::fs::read_to_string(dir.path().join("summary.csv")).unwrap();
    let mut lines = summary.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |k: &str| head.iter().position(|c| *c == k).unwrap();
    let mut n = 0;
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let num = |k: &str| -> f64 { f[col(k)].parse().unwrap() };
        let centre = 0.5 * (num("element_start_m") + num("element_end_m"));
        let span: f64 = if f[col("case")].starts_with("25") {
            25.0
        } else {
            15.0
        };
        let (lo, loc, hi) = (
            num("location_lo_m"),
            num("location_m"),
            num("location_hi_m"),
        );
        // 20 m/s: ≤ 1 m (a 0.9 s crossing and a wavelet ≈ 8 m of travel
        // wide; 0.36 m with the study's 64 frequencies, 0.55 m with 48).
        let tol = if f[col("case")].contains("20 m/s") {
            1.0
        } else {
            0.5
        };
        assert!(
            (loc - centre).abs() <= tol,
            "{} {}: location {loc} m, centre {centre} m",
            f[col("case")],
            f[col("channel")]
        );
        assert!(lo <= centre && centre <= hi, "{lo} {centre} {hi}");
        assert!(
            0.0 <= lo && hi <= span,
            "{lo}..{hi} off the {span} m bridge"
        );
        n += 1;
    }
    assert_eq!(n, 8);
}

/// Repeat passes with speed jitter and absolute sensor noise: the crossing
/// count is 4 groups × K_max passes per run, and the results are bit
/// identical on one thread and on two (seeds by run, bootstrap seeded).
#[test]
fn repeat_passes_are_reproducible_across_threads() {
    let text = r#"
[base]
bridge = "15"
speed = 5.0
road = "A"
severity = 0.4
[montecarlo]
runs = 4
seed = 77
noise-rms = 0.001
passes = [2, 1]
speed-jitter = 0.02
indicator = ["band_peak_abs_diff", "band_rms_diff"]
bootstrap = 200
[transform]
frequencies = { min = 0.5, max = 10.0, count = 12 }
[output]
channels = ["axle1", "contact1", "residual"]
pictures = false
"#;
    let study = Study::parse(text, "passes").unwrap();
    assert_eq!(study.crossings(), 4 * 2 * 4);
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let mut o1 = opts(a.path());
    o1.jobs = Some(1);
    let r = run(&study, &o1).unwrap();
    assert_eq!(r.crossings, 32);
    let mut o2 = opts(b.path());
    o2.jobs = Some(2);
    run(&study, &o2).unwrap();
    for f in [
        "montecarlo.csv",
        "montecarlo.json",
        "scenarios/s0000/runs.csv",
        "summary.csv",
    ] {
        same_file(&a.path().join(f), &b.path().join(f));
    }
    // 2 K × 3 channels × 2 indicators tests, each with ordered intervals.
    let mc = std::fs::read_to_string(a.path().join("montecarlo.csv")).unwrap();
    let mut lines = mc.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |k: &str| head.iter().position(|c| *c == k).unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 12);
    for r in &rows {
        let v = |k: &str| -> f64 { r[col(k)].parse().unwrap() };
        assert!(v("auc_lo") <= v("auc") && v("auc") <= v("auc_hi"), "{r:?}");
        assert!(v("pd_lo") <= v("pd_hi"), "{r:?}");
    }
    assert_eq!(rows[0][col("passes")], "1", "K ascending");
}

/// The issue-9 shipped studies run from the checkout, small (`--runs 2`:
/// 512 + 96 crossings), and write their tables and pictures; `--runs` is
/// refused on a study without a Monte-Carlo block.
#[test]
fn shipped_detection_and_location_studies_run_small() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    for (name, files) in [
        (
            "detection-roughness",
            &[
                "montecarlo.csv",
                "detection-s0000.png",
                "heatmap-auc-axle1.png",
            ][..],
        ),
        (
            "location-span-speed",
            &["montecarlo.csv", "heatmap-location_error_m-contact1.png"][..],
        ),
        (
            "pod-roughness",
            &["montecarlo.csv", "pod.csv", "pod.json", "passes.csv"][..],
        ),
    ] {
        let out = tmp.path().join(name);
        let st = std::process::Command::new(env!("CARGO_BIN_EXE_driveby"))
            .args([
                "run",
                &format!("studies/{name}.toml"),
                "--runs",
                "2",
                "--out",
            ])
            .arg(&out)
            .current_dir(root)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&st.stderr)
        );
        for f in files {
            assert!(out.join(f).exists(), "{name}: {f} missing");
        }
    }
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args(["run", "studies/fig03-span.toml", "--runs", "2", "--out"])
        .arg(tmp.path().join("x"))
        .current_dir(root)
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("--runs"));
}
