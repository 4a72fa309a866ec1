//! The `[sweep]` axes and `[[case]]` groups of a study file, expanded
//! (issue 29, for cargo-mutants over `src/study/spec/sweep.rs`): ranges by
//! step and by count against values written here, integer ranges staying
//! integers, the scenario order, the bound on the expansion at its edge,
//! and every refusal naming its key.

use driveby::study::spec::{Study, MAX_SCENARIOS};

/// A study on the 15 m bridge at 2 m/s, then `rest` (a `[sweep]`, cases …).
fn study(rest: &str) -> Result<Study, String> {
    let text = format!("[base]\nbridge = \"15\"\nspeed = 2.0\n{rest}");
    Study::parse(&text, "sweep").map_err(|e| e.to_string())
}

/// The swept values, per scenario, as the file prints them.
fn swept(s: &Study) -> Vec<Vec<(String, String)>> {
    s.scenarios.iter().map(|c| c.swept.clone()).collect()
}

/// The first axis's printed values.
fn printed(s: &Study) -> Vec<String> {
    s.scenarios.iter().map(|c| c.swept[0].1.clone()).collect()
}

/// One axis's printed values.
fn axis(rest: &str) -> Vec<String> {
    printed(&study(rest).unwrap_or_else(|e| panic!("{rest}: {e}")))
}

/// `rest` is refused with an error containing every one of `words`.
fn refused(rest: &str, words: &[&str]) {
    match study(rest) {
        Ok(s) => panic!("{rest}: accepted ({} scenarios)", s.scenarios.len()),
        Err(e) => {
            for w in words {
                assert!(e.contains(w), "{rest}: `{e}` lacks `{w}`");
            }
        }
    }
}

/// A range by step includes its stop despite rounding (0.1 + 2 × 0.1 is
/// past 0.3 in binary), each value is start + i·step (not a running sum),
/// and the values reach the crossings.
#[test]
fn step_ranges() {
    let s = study("[sweep]\nspeed = { start = 0.1, stop = 0.3, step = 0.1 }\n").unwrap();
    let want = [0.1, 0.1 + 0.1, 0.1 + 2.0 * 0.1];
    let got: Vec<f64> = s
        .scenarios
        .iter()
        .map(|c| c.swept_num[0].unwrap())
        .collect();
    assert_eq!(got, want);
    for (c, v) in s.scenarios.iter().zip(want) {
        assert_eq!(c.test.crossing.speed, v, "{}", c.label());
    }
    assert_eq!(
        axis("[sweep]\nspeed = { start = 1.0, stop = 2.2, step = 0.5 }\n"),
        ["1", "1.5", "2"]
    );
    // A stop below the start gives no value, which is refused.
    refused(
        "[sweep]\nspeed = { start = 2.0, stop = 1.0, step = 0.5 }\n",
        &["sweep.speed", "at least one value"],
    );
    // A single value when stop = start.
    assert_eq!(
        axis("[sweep]\nspeed = { start = 3.0, stop = 3.0, step = 0.5 }\n"),
        ["3"]
    );
    for bad in ["0", "-0.5", "nan", "inf"] {
        refused(
            &format!("[sweep]\nspeed = {{ start = 1.0, stop = 2.0, step = {bad} }}\n"),
            &["sweep.speed.step", "> 0"],
        );
    }
}

/// Integers in, integers out: a range of integers over an integer key
/// (`road-seed`) gives integers; one float makes every value a float,
/// which an integer key refuses; `count` always gives floats.
#[test]
fn integer_ranges_stay_integers() {
    let s =
        study("road = \"A\"\n[sweep]\nroad-seed = { start = 1, stop = 7, step = 3 }\n").unwrap();
    assert_eq!(
        swept(&s),
        [1, 4, 7].map(|v| vec![("road-seed".to_string(), v.to_string())])
    );
    for (c, seed) in s.scenarios.iter().zip([1, 4, 7]) {
        assert_eq!(c.params.road_seed, Some(seed));
        // The heatmaps' number for an integer value.
        assert_eq!(c.swept_num, [Some(seed as f64)]);
    }
    refused(
        "road = \"A\"\n[sweep]\nroad-seed = { start = 1, stop = 7, step = 3.0 }\n",
        &["sweep.road-seed"],
    );
    refused(
        "road = \"A\"\n[sweep]\nroad-seed = { start = 1, stop = 7, count = 3 }\n",
        &["sweep.road-seed"],
    );
    // Integer start and stop over a float key with a float step.
    assert_eq!(
        axis("[sweep]\nspeed = { start = 1, stop = 2, step = 0.5 }\n"),
        ["1", "1.5", "2"]
    );
    // All-integer over a float key: the values are integers, taken as speeds.
    let s = study("[sweep]\nspeed = { start = 1, stop = 3, step = 2 }\n").unwrap();
    assert_eq!(printed(&s), ["1", "3"]);
    assert_eq!(s.scenarios[1].test.crossing.speed, 3.0);
}

/// A range by count: `count` values from start to stop, evenly spaced,
/// both ends included; `count = 1` is the start.
#[test]
fn count_ranges() {
    let s = study("[sweep]\nspeed = { start = 1.0, stop = 2.0, count = 5 }\n").unwrap();
    let got: Vec<f64> = s
        .scenarios
        .iter()
        .map(|c| c.swept_num[0].unwrap())
        .collect();
    let want: Vec<f64> = (0..5).map(|i| 1.0 + (2.0 - 1.0) * i as f64 / 4.0).collect();
    assert_eq!(got, want);
    assert_eq!(got, [1.0, 1.25, 1.5, 1.75, 2.0]);
    assert_eq!(
        axis("[sweep]\nspeed = { start = 4.0, stop = 9.0, count = 1 }\n"),
        ["4"]
    );
    // Decreasing ranges by count are allowed.
    assert_eq!(
        axis("[sweep]\nspeed = { start = 3.0, stop = 1.0, count = 3 }\n"),
        ["3", "2", "1"]
    );
    for bad in ["0", "-1", "1.5", "nan", &(MAX_SCENARIOS + 1).to_string()] {
        refused(
            &format!("[sweep]\nspeed = {{ start = 1.0, stop = 2.0, count = {bad} }}\n"),
            &[
                "sweep.speed.count",
                &format!("integer in [1, {MAX_SCENARIOS}]"),
            ],
        );
    }
}

/// Text values are numbers for the heatmaps where they read as one (a
/// bridge preset "15"), none otherwise ("lab").
#[test]
fn text_values_are_heatmap_numbers_where_they_read_as_one() {
    let s = study("[sweep]\nbridge = [\"15\", \"25\", \"lab\"]\n").unwrap();
    let nums: Vec<Option<f64>> = s.scenarios.iter().map(|c| c.swept_num[0]).collect();
    assert_eq!(nums, [Some(15.0), Some(25.0), None]);
    assert_eq!(printed(&s), ["15", "25", "lab"]);
}

/// Range tables: only start, stop and one of step or count, all numbers.
#[test]
fn malformed_ranges_name_the_key() {
    for (rest, words) in [
        (
            "speed = { start = 1.0, stop = 2.0, stepp = 0.5 }",
            &["sweep.speed.stepp", "unknown range key"][..],
        ),
        (
            "speed = { stop = 2.0, step = 0.5 }",
            &["sweep.speed.start", "missing"],
        ),
        (
            "speed = { start = 1.0, step = 0.5 }",
            &["sweep.speed.stop", "missing"],
        ),
        (
            "speed = { start = \"1\", stop = 2.0, step = 0.5 }",
            &["sweep.speed.start", "must be a number"],
        ),
        (
            "speed = { start = 1.0, stop = 2.0, step = \"x\" }",
            &["sweep.speed.step", "must be a number"],
        ),
        (
            "speed = { start = 1.0, stop = 2.0, step = 0.5, count = 3 }",
            &["sweep.speed", "exactly one of step or count"],
        ),
        (
            "speed = { start = 1.0, stop = 2.0 }",
            &["sweep.speed", "exactly one of step or count"],
        ),
        ("speed = [[1.0, 2.0]]", &["sweep.speed", "scalars"]),
        ("speed = [{ a = 1 }]", &["sweep.speed", "scalars"]),
        ("speed = []", &["sweep.speed", "at least one value"]),
        ("speed = [2.0, -1.0]", &["sweep.speed"]),
    ] {
        refused(&format!("[sweep]\n{rest}\n"), words);
    }
    // A scalar is an axis of one value.
    assert_eq!(axis("[sweep]\nspeed = 3.5\n"), ["3.5"]);
}

/// Axes in alphabetical order, the last varying fastest; cases slowest,
/// labelled by `label` or `caseN`, overriding `[base]`.
#[test]
fn scenario_order_cases_and_labels() {
    let s = study(
        "[sweep]\nspeed = [1.0, 3.0]\nseverity = [0.1, 0.2, 0.3]\n\
         [[case]]\nlabel = \"light\"\nmass = 10.0\n[[case]]\nmass = 30.0\n",
    )
    .unwrap();
    assert_eq!(s.scenarios.len(), 12);
    let mut want = Vec::new();
    for (case, mass) in [("light", 10.0), ("case1", 30.0)] {
        for sev in ["0.1", "0.2", "0.3"] {
            for speed in ["1", "3"] {
                want.push((case.to_string(), mass, sev.to_string(), speed.to_string()));
            }
        }
    }
    for (i, (c, w)) in s.scenarios.iter().zip(&want).enumerate() {
        assert_eq!(c.index, i);
        assert_eq!(c.id, format!("s{i:04}"));
        assert_eq!(c.case, w.0);
        assert_eq!(c.params.mass, Some(w.1));
        let keys: Vec<&str> = c.swept.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["severity", "speed"]);
        assert_eq!(
            (c.swept[0].1.as_str(), c.swept[1].1.as_str()),
            (&*w.2, &*w.3)
        );
        assert_eq!(
            c.label(),
            format!("{}, severity={}, speed={}", w.0, w.2, w.3)
        );
    }
    // Without cases or axes: one scenario, labelled "base".
    let s = study("").unwrap();
    assert_eq!(
        (s.scenarios.len(), s.scenarios[0].label().as_str()),
        (1, "base")
    );
    assert_eq!(s.scenarios[0].case, "");
    // A case alone: its label.
    let s = study("[[case]]\nlabel = \"only\"\nspeed = 4.0\n").unwrap();
    assert_eq!(s.scenarios[0].label(), "only");
    assert_eq!(s.scenarios[0].test.crossing.speed, 4.0);
    refused("[[case]]\nlabel = 3\n", &["case[0].label", "string"]);
    refused(
        "[sweep]\nspeed = [1.0, 2.0]\n[[case]]\nspeed = 3.0\n",
        &["case[0].speed", "also swept"],
    );
    refused(
        "[[case]]\nlabel = \"x\"\nspeedd = 3.0\n",
        &["case[0]", "speedd"],
    );
}

/// The expansion may reach [`MAX_SCENARIOS`] and no further, by one axis or
/// by a product; a step range that would pass it is refused naming the sweep.
#[test]
fn the_expansion_is_bounded_at_its_edge() {
    assert_eq!(MAX_SCENARIOS, 100_000, "docs/studies.md's bound");
    let half = MAX_SCENARIOS / 2;
    let s = study(&format!(
        "[sweep]\nspeed = {{ start = 1.0, stop = 50.0, count = {half} }}\nseverity = [0.1, 0.2]\n"
    ))
    .unwrap();
    assert_eq!(s.scenarios.len(), MAX_SCENARIOS);
    refused(
        &format!(
            "[sweep]\nspeed = {{ start = 1.0, stop = 50.0, count = {half} }}\nseverity = [0.1, 0.2]\n\
             [[case]]\nmass = 10.0\n[[case]]\nmass = 20.0\n"
        ),
        &["sweep", "too many scenarios"],
    );
    refused(
        &format!(
            "[sweep]\nspeed = {{ start = 1.0, stop = 50.0, count = {} }}\nseverity = [0.1, 0.2]\n",
            half + 1
        ),
        &["sweep", "too many scenarios"],
    );
    // A step range of MAX_SCENARIOS + 1 values, or far more (refused
    // before a value is made), or an endless one: the axis named, and why.
    for stop in [MAX_SCENARIOS.to_string(), "1_000_000_000_000".into()] {
        refused(
            &format!(
                "road = \"A\"\n[sweep]\nroad-seed = {{ start = 0, stop = {stop}, step = 1 }}\n"
            ),
            &[
                "sweep.road-seed",
                &format!("more than {MAX_SCENARIOS} values"),
            ],
        );
    }
    refused(
        "[sweep]\nspeed = { start = 1.0, stop = inf, step = 0.5 }\n",
        &["sweep.speed", &format!("more than {MAX_SCENARIOS} values")],
    );
    // MAX_SCENARIOS values by step: accepted.
    let s = study(&format!(
        "road = \"A\"\n[sweep]\nroad-seed = {{ start = 1, stop = {MAX_SCENARIOS}, step = 1 }}\n"
    ))
    .unwrap();
    assert_eq!(s.scenarios.len(), MAX_SCENARIOS);
}
