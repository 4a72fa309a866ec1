//! Issue 27's adversarial cases at the edge of the command line, each as
//! the real binary meets them: the three panics (compare's entry/exit
//! times, a merge of a shard.json with a non-ASCII digest, a merge of a
//! part.json whose per-run lists are short) and the accepted nonsense and
//! misleading messages. Every case must exit 2 with one error line that
//! names the option, key or file the user gave and the value, and leave
//! no output behind.

#[path = "common/sealed.rs"]
mod sealed;
use sealed::edit_sealed;
use std::path::{Path, PathBuf};
use std::process::Command;

fn driveby(args: &[&str], cwd: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Runs `args` in `cwd`: exit 2, one line, no panic, every needle in it,
/// none of the `absent` ones, and `cwd` listed the same before and after.
fn refused(args: &[&str], cwd: &Path, needles: &[&str], absent: &[&str]) {
    let before = listing(cwd);
    let (code, err) = driveby(args, cwd);
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(code, 2, "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{err}` does not mention `{n}`");
    }
    for n in absent {
        assert!(!err.contains(n), "{args:?}: `{err}` mentions `{n}`");
    }
    assert_eq!(listing(cwd), before, "{args:?} left files behind");
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A record at 100 Hz over 10 s: time, front-axle position (5 m/s from
/// −2 m), one channel and a speed column (5 m/s, or `fast` at row 500).
fn write_record(path: &Path, fast: Option<&str>) {
    let mut s = String::from("t,x,a1,v\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        let v = match fast {
            Some(f) if k == 500 => f.to_string(),
            _ => "5".into(),
        };
        s += &format!(
            "{t},{},{},{v}\n",
            -2.0 + 5.0 * t,
            (7.0 * t).sin() + 0.01 * (k as f64).cos()
        );
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn compare_refuses_times_speeds_offsets_and_rates_that_make_no_crossing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write_record(&d.join("c1.csv"), None);
    write_record(&d.join("fast.csv"), Some("1e308"));
    let by_x = [
        "--time-column",
        "t",
        "--position-column",
        "x",
        "--span",
        "10",
    ];
    let base = |current: &str, extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = [
            "compare",
            "--baseline",
            "c1.csv",
            "c1.csv",
            "--current",
            current,
            "--out",
            "out",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let entry_exit: &[&str] = &["--time-column", "t", "--channel", "a1", "--span", "10"];
    let mut cases: Vec<(Vec<String>, Vec<&str>)> = Vec::new();
    // The panic: entry and exit times that put every position at -inf.
    let mut a = base("c1.csv@1e308:1.7e308", entry_exit);
    a[2] = "c1.csv@1:3".into();
    a[3] = "c1.csv@1:3".into();
    cases.push((a, vec!["c1.csv@ENTRY:EXIT", "1e308", "m/s"]));
    // A nanosecond's crossing: 1e10 m/s, named by file, not a grid size.
    let mut a = base("c1.csv@1:1.000000001", entry_exit);
    a[2] = "c1.csv@1:3".into();
    a[3] = "c1.csv@1:3".into();
    cases.push((a, vec!["c1.csv@ENTRY:EXIT", "1.000000001", "100 m/s"]));
    // Entry and exit far off the record's clock.
    let mut a = base("c1.csv@1e6:1e6", entry_exit);
    a[5] = "c1.csv@1000000:1000002".into();
    a[2] = "c1.csv@1:3".into();
    a[3] = "c1.csv@1:3".into();
    cases.push((a, vec!["c1.csv@ENTRY:EXIT", "clock"]));
    let mut with_x: Vec<&'static str> = by_x.to_vec();
    with_x.extend(["--channel", "a1:1e308"]);
    cases.push((
        base("c1.csv", &with_x),
        vec!["--channel", "a1:1e308", "--vehicle-length = 0"],
    ));
    let mut with_x: Vec<&'static str> = by_x.to_vec();
    with_x.extend(["--channel", "a1:5", "--vehicle-length", "2"]);
    cases.push((
        base("c1.csv", &with_x),
        vec!["--channel", "a1:5", "--vehicle-length = 2"],
    ));
    // A speed column reaching 1e308 m/s.
    let mut a = base(
        "fast.csv@0.4",
        &[
            "--time-column",
            "t",
            "--speed-column",
            "v",
            "--channel",
            "a1",
            "--span",
            "10",
        ],
    );
    a[2] = "c1.csv@0.4".into();
    a[3] = "c1.csv@0.4".into();
    cases.push((a, vec!["fast.csv", "row 501", "'v'", "1e308", "100 m/s"]));
    cases.push((
        base(
            "c1.csv",
            &[
                "--sample-rate",
                "1e308",
                "--position-column",
                "x",
                "--channel",
                "a1",
                "--span",
                "10",
            ],
        ),
        vec!["--sample-rate", "1e308"],
    ));
    // A plausible rate, implausible with these positions: 5 km/s.
    cases.push((
        base(
            "c1.csv",
            &[
                "--sample-rate",
                "1e5",
                "--position-column",
                "x",
                "--channel",
                "a1",
                "--span",
                "10",
            ],
        ),
        vec!["c1.csv", "m/s", "--sample-rate"],
    ));
    // Negative values reach the option's check (not clap's "unexpected argument").
    let mut with_x: Vec<&'static str> = by_x.to_vec();
    with_x.extend(["--channel", "a1", "--band-hz", "-1:2"]);
    cases.push((base("c1.csv", &with_x), vec!["--band-hz", "-1"]));
    let mut with_x: Vec<&'static str> = by_x.to_vec();
    with_x.extend(["--channel", "a1", "--margin", "-1e-3"]);
    cases.push((base("c1.csv", &with_x), vec!["--margin", "-0.001"]));
    for (args, needles) in &cases {
        let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        refused(&a, d, needles, &["unexpected argument", "position grid"]);
    }
}

#[test]
fn numeric_options_name_what_the_user_gave() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("in.csv"), "a\n".to_string() + &"1\n2\n".repeat(40)).unwrap();
    type Case<'a> = (&'a [&'a str], &'a [&'a str], &'a [&'a str]);
    let cases: &[Case] = &[
        (
            &["modes", "--midspan-mass", "1e300"],
            &["--midspan-mass", "1e300", "1000 × the beam's mass"],
            &[],
        ),
        (
            &["modes", "--spans", "300,300"],
            &["--spans", "300,300", "600 m"],
            &["--span ="],
        ),
        (
            &["simulate", "--dt", "-1e-3", "--out", "s.csv"],
            &["--dt", "-0.001"],
            &["unexpected argument"],
        ),
        (
            &["simulate", "--speed", "-inf", "--out", "s.csv"],
            &["--speed", "-inf"],
            &["unexpected argument"],
        ),
        // The default step follows --fs: the error names --fs, the option given.
        (
            &[
                "simulate", "--fs", "10000", "--speed", "0.01", "--out", "s.csv",
            ],
            &["--fs", "10000", "default step"],
            &["invalid --dt"],
        ),
        (
            &[
                "cwt", "--input", "in.csv", "--column", "a", "--scales", "-1", "--out", "w.npy",
            ],
            &["--scales", "-1"],
            &["unexpected argument"],
        ),
        (
            &[
                "cwt", "--input", "in.csv", "--column", "a", "--scales", "-1,2", "--out", "w.npy",
            ],
            &["--scales", "-1"],
            &["unexpected argument"],
        ),
        (
            &[
                "bench",
                "cwt",
                "--backend",
                "cpu",
                "--calibrate",
                "cal.json",
            ],
            &["--calibrate", "cal.json", "--backend gpu"],
            &[],
        ),
        (
            &["bench", "cwt", "--backend", "cpu", "--maps"],
            &["--maps", "--backend gpu"],
            &[],
        ),
    ];
    for (args, needles, absent) in cases {
        refused(args, d, needles, absent);
    }
}

const STUDY: &str =
    "[base]\nbridge = \"15\"\nspeed = 10.0\n{extra}\n[transform]\n{transform}\n[output]\n";

#[test]
fn study_files_name_the_key_the_user_gave() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let freqs = "frequencies = { min = 0.5, max = 10.0, count = 8 }";
    type Case<'a> = (&'a str, &'a str, &'a str, &'a [&'a str], &'a [&'a str]);
    let cases: &[Case] = &[
        (
            "name = \"s\"",
            "",
            "scales = [1e12]",
            &["transform.scales", "1000000000000"],
            &["invalid transform.band-hz"],
        ),
        (
            "name = \"s\"",
            "point-mass-at = \"3L\"",
            freqs,
            &["base.point-mass-at", "45"],
            &[],
        ),
        (
            "name = \"s\"",
            "point-mass-at = -0.1",
            freqs,
            &["base.point-mass-at", "-0.1"],
            &[],
        ),
        (
            "name = \"s\"",
            "point-mass = 1e300",
            freqs,
            &["base.point-mass", "1e300", "beam's mass"],
            &[],
        ),
        ("name = \"..\"", "", freqs, &["name", "'..'"], &[]),
        ("name = \".\"", "", freqs, &["name", "'.'"], &[]),
        (
            "name = \"a/b\"",
            "",
            freqs,
            &["name", "a/b", "separators"],
            &[],
        ),
        ("name = \"a\\\\b\"", "", freqs, &["name", "separators"], &[]),
        ("name = \"a\\nb\"", "", freqs, &["name", "a\\nb"], &[]),
        ("name = \"\"", "", freqs, &["name", "empty"], &[]),
    ];
    for (k, (head, extra, transform, needles, absent)) in cases.iter().enumerate() {
        let text = format!(
            "{head}\n{}",
            STUDY
                .replace("{extra}", extra)
                .replace("{transform}", transform)
        );
        let f = format!("s{k}.toml");
        std::fs::write(d.join(&f), text).unwrap();
        let before = listing(d);
        // Both the check and a real run refuse before writing anything.
        refused(&["run", &f, "--check"], d, needles, absent);
        if head.contains("name = \"s\"") {
            continue;
        }
        refused(&["run", &f], d, needles, absent);
        assert_eq!(listing(d), before);
    }
    let long = format!("name = \"{}\"\n", "a".repeat(101));
    std::fs::write(
        d.join("long.toml"),
        long + &STUDY.replace("{extra}", "").replace("{transform}", freqs),
    )
    .unwrap();
    refused(&["run", "long.toml"], d, &["name", "at most 100"], &[]);
    // A study file that is not UTF-8: exit 2, naming the file.
    std::fs::write(d.join("latin1.toml"), b"name = \"s\xe9\"\n[base]\n").unwrap();
    refused(
        &["run", "latin1.toml", "--check"],
        d,
        &["latin1.toml", "UTF-8"],
        &[],
    );
}

const MC: &str = r#"
name = "edge-mc"
[base]
bridge = "15"
speed = 10.0
damage-at = "L/2"
severity = 0.3
road = "A"
[reference]
severity = 0.0
[montecarlo]
runs = 4
seed = 3
snr-db = 40.0
[transform]
frequencies = { min = 0.5, max = 10.0, count = 8 }
[output]
channels = ["axle1"]
maps = false
pictures = false
"#;

/// Edits the JSON file at `path` with `f`; returns the original text.

#[test]
fn merges_of_damaged_shard_records_are_refused_not_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("mc.toml"), MC).unwrap();
    for k in ["0/2", "1/2"] {
        let (code, err) = driveby(
            &["run", "mc.toml", "--shard", k, "--out", "o", "--jobs", "2"],
            d,
        );
        assert_eq!(code, 0, "{err}");
    }
    let o: PathBuf = d.join("o");
    let merged = |needles: &[&str]| {
        let (code, err) = driveby(&["merge", "o"], d);
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        for n in needles {
            assert!(err.contains(n), "`{err}` does not mention `{n}`");
        }
        assert!(!o.join("summary.csv").exists());
    };
    // A shard.json whose digest holds non-ASCII text (sliced by bytes before).
    let rec = o.join("shards/0-of-2/shard.json");
    let text = edit_sealed(&rec, |v| {
        v["study_sha256"] = serde_json::Value::String("é".repeat(20));
    });
    merged(&["0/2 (computed from another study file", "éééééééééééé…"]);
    std::fs::write(&rec, &text).unwrap();
    // An edit that keeps the old digest: damaged, named as such.
    std::fs::write(&rec, text.replace("\"threads\": 2", "\"threads\": 3")).unwrap();
    merged(&[
        "0/2 (shard.json is damaged",
        "does not match its content_sha256",
    ]);
    std::fs::write(&rec, &text).unwrap();
    let part = o.join("shards/0-of-2/scenarios/s0000/part.json");
    let ptext = std::fs::read_to_string(&part).unwrap();
    std::fs::write(&part, ptext.replacen("\"seeds\":[", "\"seeds\":[1,", 1)).unwrap();
    merged(&[
        "shard 0/2",
        "s0000",
        "part.json is damaged",
        "does not match",
    ]);
    std::fs::write(&part, &ptext).unwrap();
    // A part whose per-run list is one short.
    let text = edit_sealed(&part, |v| {
        v["acc"]["h1"][0].as_array_mut().unwrap().pop();
    });
    merged(&["shard 0/2", "s0000", "h1 of test 0", "2 expected"]);
    std::fs::write(&part, &text).unwrap();
    // A part with fewer per-test lists than the next part (indexed past before).
    let text = edit_sealed(&part, |v| {
        v["acc"]["h0"] = serde_json::json!([]);
        v["acc"]["h1"] = serde_json::json!([]);
    });
    merged(&["shard 0/2", "s0000", "Monte-Carlo tests"]);
    std::fs::write(&part, &text).unwrap();
    // The next part's lists longer than its run count.
    let part1 = o.join("shards/1-of-2/scenarios/s0000/part.json");
    let text1 = edit_sealed(&part1, |v| {
        let l = v["acc"]["loc"][0].as_array_mut().unwrap();
        let x = l[0].clone();
        l.push(x);
    });
    merged(&["shard 1/2", "s0000", "loc of slot 0"]);
    std::fs::write(&part1, &text1).unwrap();
    // Untouched, the shards merge.
    let (code, err) = driveby(&["merge", "o"], d);
    assert_eq!(code, 0, "{err}");
    assert!(o.join("summary.csv").exists());
    // A rerun of the shard does not reuse a damaged part: it computes it
    // again, the same as before.
    let good = std::fs::read_to_string(&part).unwrap();
    edit_sealed(&part, |v| {
        v["acc"]["seeds"].as_array_mut().unwrap().pop();
    });
    let (code, err) = driveby(
        &[
            "run", "mc.toml", "--shard", "0/2", "--out", "o", "--jobs", "2",
        ],
        d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("1 computed"), "{err}");
    assert_eq!(std::fs::read_to_string(&part).unwrap(), good);
}

/// Issue 27 item 3 (part): `merge` applies `run`'s provenance rule (a
/// folder holding another study file's results needs `--force`), and a
/// damaged shard.json is named as damaged, not as a shard still running.
#[test]
fn merges_keep_the_provenance_rule_and_name_damaged_records() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let study = |desc: &str| {
        format!(
            "name = \"m\"\ndescription = \"{desc}\"\n[base]\nbridge = \"15\"\nspeed = 10.0\nseverity = 0.2\n[sweep]\ndamage-at = [\"L/2\", \"L/4\"]\n[transform]\nfrequencies = {{ min = 0.5, max = 10.0, count = 8 }}\n[output]\nchannels = [\"axle1\"]\npictures = false\n"
        )
    };
    std::fs::write(d.join("s.toml"), study("this one")).unwrap();
    std::fs::write(d.join("t.toml"), study("another")).unwrap();
    let ok = |args: &[&str]| {
        let (code, err) = driveby(args, d);
        assert_eq!(code, 0, "{args:?}: {err}");
    };
    ok(&["run", "t.toml", "--out", "o", "--backend", "cpu"]);
    ok(&[
        "run",
        "s.toml",
        "--shard",
        "0/1",
        "--out",
        "o",
        "--backend",
        "cpu",
    ]);
    let summary = std::fs::read(d.join("o/summary.csv")).unwrap();
    let (code, err) = driveby(&["merge", "o", "--study", "s.toml"], d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--force") && err.contains("holds results of study m"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(
        std::fs::read(d.join("o/summary.csv")).unwrap(),
        summary,
        "refused: nothing changed"
    );
    ok(&["merge", "o", "--study", "s.toml", "--force"]);
    // A truncated record is damaged, not "still running".
    let rec = d.join("o/shards/0-of-1/shard.json");
    let text = std::fs::read_to_string(&rec).unwrap();
    std::fs::write(&rec, &text[..text.len() / 2]).unwrap();
    let (code, err) = driveby(&["merge", "o", "--study", "s.toml"], d);
    assert_ne!(code, 0, "{err}");
    assert!(
        err.contains("damaged") && !err.contains("still running"),
        "{err}"
    );
}
