//! Every bounded `[montecarlo]` key of a study file at its bounds (issue
//! 29, from cargo-mutants' survivors in `src/study/spec/montecarlo.rs`):
//! each end of its allowed range is accepted and the value one step
//! outside is refused with an error that names the key, so a bound that
//! moves, or a check that is dropped, fails here; and `[output]`'s
//! bounded keys (from the survivors in `spec/output.rs`). The ranges are
//! the ones docs/studies.md gives.

use driveby::study::spec::{Study, BOOTSTRAP_RANGE, MAX_PASSES, RUNS_RANGE};

/// A Monte-Carlo study whose `[montecarlo]` table is `runs = 2`,
/// `seed = 1`, `snr-db = 40.0` and `lines` (a key given in `lines`
/// replaces its default; a noise-rms replaces the snr-db).
fn study(lines: &[&str]) -> Result<Study, String> {
    study_with(lines, &[])
}

/// [`study`] with an `[output]` table of `output` lines.
fn study_with(lines: &[&str], output: &[&str]) -> Result<Study, String> {
    let given = |k: &str| {
        lines
            .iter()
            .any(|l| l.split('=').next().unwrap().trim() == k)
    };
    let mut mc: Vec<String> = Vec::new();
    for (k, v) in [("runs", "2"), ("seed", "1")] {
        if !given(k) {
            mc.push(format!("{k} = {v}"));
        }
    }
    // A paired study needs noise: 40 dB unless the lines give a level.
    if !given("snr-db") && !given("noise-rms") {
        mc.push("snr-db = 40.0".into());
    }
    mc.extend(lines.iter().map(|l| l.to_string()));
    let mut text = format!(
        "[base]\nbridge = \"15\"\nspeed = 2.0\nroad = \"A\"\n[montecarlo]\n{}\n\
         [transform]\nfrequencies = {{ min = 0.5, max = 10.0, count = 8 }}\n",
        mc.join("\n")
    );
    if !output.is_empty() {
        text.push_str(&format!("[output]\n{}\n", output.join("\n")));
    }
    Study::parse(&text, "bounds").map_err(|e| e.to_string())
}

/// `lines` parse.
fn accepted(lines: &[&str]) {
    if let Err(e) = study(lines) {
        panic!("{lines:?} refused: {e}");
    }
}

/// `lines` are refused with an error naming `key`.
fn refused(lines: &[&str], key: &str) {
    match study(lines) {
        Ok(_) => panic!("{lines:?} accepted"),
        Err(e) => assert!(e.contains(key), "{lines:?}: `{e}` does not name {key}"),
    }
}

#[test]
fn runs_seed_and_pairing() {
    let (lo, hi) = (*RUNS_RANGE.start(), *RUNS_RANGE.end());
    assert_eq!((lo, hi), (2, 1_000_000), "docs/studies.md's range");
    accepted(&[&format!("runs = {lo}")]);
    accepted(&[&format!("runs = {hi}")]);
    refused(&[&format!("runs = {}", lo - 1)], "montecarlo.runs");
    refused(&[&format!("runs = {}", hi + 1)], "montecarlo.runs");
    accepted(&["seed = 0"]);
    refused(&["seed = -1"], "montecarlo.seed");
    accepted(&["pairing = \"paired\""]);
    accepted(&["pairing = \"independent\""]);
    refused(&["pairing = \"pairs\""], "montecarlo.pairing");
}

#[test]
fn noise_levels() {
    accepted(&["snr-db = -20.0"]);
    accepted(&["snr-db = 200.0"]);
    refused(&["snr-db = -20.5"], "montecarlo.snr-db");
    refused(&["snr-db = 200.5"], "montecarlo.snr-db");
    refused(&["snr-db = nan"], "montecarlo.snr-db");
    accepted(&["noise-rms = 100.0"]);
    accepted(&["noise-rms = 1e-9"]);
    refused(&["noise-rms = 0.0"], "montecarlo.noise-rms");
    refused(&["noise-rms = 100.5"], "montecarlo.noise-rms");
    refused(&["noise-rms = inf"], "montecarlo.noise-rms");
    refused(
        &["noise-rms = 0.1", "snr-db = 40.0"],
        "montecarlo.noise-rms",
    );
}

#[test]
fn speed_jitter_passes_bootstrap_and_false_alarm() {
    accepted(&["speed-jitter = 0.0"]);
    accepted(&["speed-jitter = 5.0"]);
    refused(&["speed-jitter = -0.01"], "montecarlo.speed-jitter");
    refused(&["speed-jitter = 5.01"], "montecarlo.speed-jitter");
    accepted(&["passes = [1]"]);
    accepted(&[&format!("passes = [1, {MAX_PASSES}]")]);
    refused(&["passes = [0, 4]"], "montecarlo.passes");
    refused(
        &[&format!("passes = [4, {}]", MAX_PASSES + 1)],
        "montecarlo.passes",
    );
    refused(&["passes = []"], "montecarlo.passes");
    let (lo, hi) = (*BOOTSTRAP_RANGE.start(), *BOOTSTRAP_RANGE.end());
    accepted(&[&format!("bootstrap = {lo}")]);
    accepted(&[&format!("bootstrap = {hi}")]);
    refused(
        &[&format!("bootstrap = {}", lo - 1)],
        "montecarlo.bootstrap",
    );
    refused(
        &[&format!("bootstrap = {}", hi + 1)],
        "montecarlo.bootstrap",
    );
    accepted(&["false-alarm = 1e-6"]);
    accepted(&["false-alarm = 0.999"]);
    refused(&["false-alarm = 0.0"], "montecarlo.false-alarm");
    refused(&["false-alarm = 1.0"], "montecarlo.false-alarm");
}

#[test]
fn indicators() {
    accepted(&["indicator = [\"band_rms_diff\", \"band_rms_diff\"]"]);
    refused(&["indicator = []"], "montecarlo.indicator");
    refused(&["indicator = \"peak_time_s\""], "montecarlo.indicator");
    refused(&["indicator = \"no_such\""], "montecarlo.indicator");
}

/// `[output]`'s bounded keys: `profile-highpass` in (0, 100] cycles/m,
/// `x-axis` time or position, at least one channel.
#[test]
fn output_keys() {
    let out = |lines: &[&str]| study_with(&[], lines);
    for ok in ["profile-highpass = 100.0", "profile-highpass = 1e-6"] {
        if let Err(e) = out(&["channels = [\"profile1\"]", ok]) {
            panic!("{ok} refused: {e}");
        }
    }
    for bad in [
        "profile-highpass = 0.0",
        "profile-highpass = -1.0",
        "profile-highpass = 100.5",
        "profile-highpass = inf",
        "profile-highpass = nan",
    ] {
        match out(&["channels = [\"profile1\"]", bad]) {
            Ok(_) => panic!("{bad} accepted"),
            Err(e) => assert!(e.contains("output.profile-highpass"), "{bad}: {e}"),
        }
    }
    assert!(out(&["x-axis = \"position\""]).is_ok());
    assert!(out(&["x-axis = \"time\""]).is_ok());
    let e = out(&["x-axis = \"distance\""]).unwrap_err();
    assert!(e.contains("output.x-axis"), "{e}");
    let e = out(&["channels = []"]).unwrap_err();
    assert!(e.contains("output.channels"), "{e}");
}
