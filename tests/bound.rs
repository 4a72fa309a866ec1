//! The linear (matched-filter) bound of issue 24 in a study: written beside
//! every indicator's AUC in `montecarlo.csv`/`.json` and in each scenario's
//! `bound.json`; kept on resume; at least every indicator's AUC within the
//! intervals on a smooth road with sensor noise (where the damage signature
//! is the same in every run); absent with `montecarlo.bound = false`.
//! The statistics themselves are tested against closed forms in
//! `src/study/bound.rs`.

use std::path::Path;

use driveby::study::runner::{run, RunOptions};
use driveby::study::spec::Study;
use driveby::study::transform::BackendChoice;

fn study(extra: &str) -> Study {
    let text = format!(
        r#"
name = "bound"
[base]
bridge = "15"
speed = 10.0
road = "smooth"
damage-at = "L/2"
[sweep]
severity = [0.05, 0.3]
[reference]
severity = 0.0
[montecarlo]
runs = 24
seed = 9
snr-db = 20.0
indicator = ["band_peak_abs_diff", "peak_abs_diff"]
passes = [1, 2]
bootstrap = 200
{extra}
[transform]
frequencies = {{ min = 0.5, max = 10.0, count = 16 }}
[output]
channels = ["axle1", "contact1"]
pictures = false
"#
    );
    Study::parse(&text, "bound").unwrap()
}

fn rows(dir: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let text = std::fs::read_to_string(dir.join("montecarlo.csv")).unwrap();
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
}

fn num(r: &std::collections::HashMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
}

#[test]
fn the_bound_is_written_kept_on_resume_and_at_least_the_indicators() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("");
    run(&s, &RunOptions::new(dir.path(), BackendChoice::Cpu)).unwrap();
    let first = std::fs::read(dir.path().join("montecarlo.csv")).unwrap();
    let rs = rows(dir.path());
    assert_eq!(
        rs.len(),
        2 * 2 * 2 * 2,
        "scenarios × channels × indicators × K"
    );
    for r in &rs {
        // p = up to 3 rows × 4–16 positions; 12 even runs: d′ needs p ≤ 3.
        let p = num(r, "bound_features");
        assert!((12.0..=48.0).contains(&p), "{r:?}");
        assert!(r["bound_dprime"].is_empty(), "p/n = {p}/12 is past 1/4");
        let (b, lo, hi) = (
            num(r, "bound_auc"),
            num(r, "bound_auc_lo"),
            num(r, "bound_auc_hi"),
        );
        assert!(lo <= b && b <= hi, "{r:?}");
        assert!(
            hi >= num(r, "auc_lo"),
            "the bound below an indicator beyond both intervals: {r:?}"
        );
    }
    // The bound follows the damage: near-perfect at 30 %.
    let big: Vec<_> = rs.iter().filter(|r| r["severity"] == "0.3").collect();
    assert!(big.iter().all(|r| num(r, "bound_auc") >= 0.9), "{big:?}");
    for id in ["s0000", "s0001"] {
        let b: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("scenarios").join(id).join("bound.json"))
                .unwrap(),
        )
        .unwrap();
        assert_eq!(b["bounds"].as_array().unwrap().len(), 2 * 2, "channels × K");
    }
    let mc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("montecarlo.json")).unwrap())
            .unwrap();
    assert!(mc["scenarios"][0]["bound"]["auc"].is_number());
    assert!(mc["bound"].as_str().unwrap().contains("Ledoit-Wolf"));
    // A rerun reuses the finished scenarios and their bounds.
    let report = run(&s, &RunOptions::new(dir.path(), BackendChoice::Cpu)).unwrap();
    assert_eq!(report.reused.len(), 2);
    assert_eq!(
        std::fs::read(dir.path().join("montecarlo.csv")).unwrap(),
        first
    );
}

#[test]
fn no_bound_when_switched_off() {
    let dir = tempfile::tempdir().unwrap();
    run(
        &study("bound = false"),
        &RunOptions::new(dir.path(), BackendChoice::Cpu),
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.path().join("montecarlo.csv")).unwrap();
    assert!(!text.contains("bound_"), "{text}");
    assert!(!dir.path().join("scenarios/s0000/bound.json").exists());
}
