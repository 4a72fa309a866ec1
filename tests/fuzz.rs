//! A seeded fuzz test of the edge: random option sets for `modes`, `slurm`,
//! `compare`, damaged shard records for `merge`,
//! `simulate`, `cwt` and `bench cwt`, and random values for study-file keys
//! checked with `run --check`, each run through the real binary. Every case
//! must exit 0 or 2 (never a panic, an abort or a hang), an exit 2 must
//! print one error line naming an option or key, and a failed command must
//! leave no output behind. The seed is fixed, so a failure reproduces; the
//! case count is bounded so the test stays well under a minute.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Values that must be refused (or, for some options, accepted) cleanly.
const BAD: &[&str] = &[
    "-1",
    "0",
    "-0",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e300",
    "-1e300",
    "1e-300",
    "",
    " ",
    "x",
    "1,2",
    "0x10",
    "18446744073709551616",
    "1e9",
    "--",
    "∞",
];

/// One option of a command: its name and values that run quickly when valid.
struct Opt {
    name: &'static str,
    good: &'static [&'static str],
}

const MODES: &[Opt] = &[
    Opt {
        name: "--bridge",
        good: &["15", "25", "35", "lab"],
    },
    Opt {
        name: "--span",
        good: &["10", "15.5", "0.5", "500"],
    },
    Opt {
        name: "--ej",
        good: &["1e9", "1e2", "1e14"],
    },
    Opt {
        name: "--mu",
        good: &["1000", "1", "1e6"],
    },
    Opt {
        name: "--elements",
        good: &["2", "10", "30", "60"],
    },
    Opt {
        name: "--damage-at",
        good: &["7.5", "0", "3"],
    },
    Opt {
        name: "--severity",
        good: &["0", "0.1", "0.99"],
    },
    Opt {
        name: "--bridge-damping",
        good: &["0", "0.03", "0.2"],
    },
    Opt {
        name: "--midspan-mass",
        good: &["0", "17.8", "1000"],
    },
    Opt {
        name: "--count",
        good: &["1", "6", "20"],
    },
];

const SIMULATE: &[Opt] = &[
    Opt {
        name: "--bridge",
        good: &["15", "lab"],
    },
    Opt {
        name: "--elements",
        good: &["4", "10"],
    },
    Opt {
        name: "--severity",
        good: &["0", "0.3"],
    },
    Opt {
        name: "--damage-at",
        good: &["5", "7.5"],
    },
    Opt {
        name: "--vehicle",
        good: &["halfcar", "quartercar", "sprung", "force", "lab-v1"],
    },
    Opt {
        name: "--mass",
        good: &["1000", "18000"],
    },
    Opt {
        name: "--stiffness",
        good: &["1e5", "1e7"],
    },
    Opt {
        name: "--suspension-damping",
        good: &["0", "1e4"],
    },
    Opt {
        name: "--axle-distance",
        good: &["2", "4.5"],
    },
    Opt {
        name: "--speed",
        good: &["5", "10", "20"],
    },
    Opt {
        name: "--road",
        good: &["smooth", "A", "C"],
    },
    Opt {
        name: "--seed",
        good: &["0", "7"],
    },
    Opt {
        name: "--approach",
        good: &["0", "5"],
    },
    Opt {
        name: "--dt",
        good: &["0.002", "0.01"],
    },
    Opt {
        name: "--fs",
        good: &["50", "100"],
    },
];

const CWT: &[Opt] = &[
    Opt {
        name: "--scales",
        good: &["2,4,8", "1.5", "16,32"],
    },
    Opt {
        name: "--fs",
        good: &["100", "20"],
    },
    Opt {
        name: "--column",
        good: &["a", "b"],
    },
];

const BENCH: &[Opt] = &[
    Opt {
        name: "--signals",
        good: &["1", "2"],
    },
    Opt {
        name: "--samples",
        good: &["64", "100"],
    },
    Opt {
        name: "--scales",
        good: &["1", "4"],
    },
];

/// Study keys (section, key) and values that keep a `--check` quick.
const KEYS: &[(&str, &str, &[&str])] = &[
    ("base", "bridge", &["\"15\"", "\"25\"", "\"lab\""]),
    ("base", "speed", &["2.0", "10.0", "20"]),
    ("base", "severity", &["0.1", "0.0"]),
    ("base", "damage-at", &["\"L/2\"", "5.0", "\"3L/8\""]),
    ("base", "damping", &["0.03", "0.0"]),
    ("base", "road", &["\"smooth\"", "\"A\""]),
    ("base", "road-seed", &["1", "2"]),
    ("base", "vehicle", &["\"halfcar\"", "\"quartercar\""]),
    ("base", "fs", &["100.0", "200"]),
    ("base", "elements", &["10", "30"]),
    ("transform", "normalize", &["true", "false"]),
    ("transform", "band-hz", &["[1.0, 3.0]", "[0.5, 10.0]"]),
    (
        "transform",
        "frequencies",
        &["{ min = 0.5, max = 10.0, count = 8 }", "[1.0, 2.0]"],
    ),
    (
        "output",
        "channels",
        &["[\"axle1\"]", "[\"midspan\", \"axle2\"]"],
    ),
    ("output", "maps", &["true", "false"]),
    ("montecarlo", "runs", &["2", "4"]),
    ("montecarlo", "snr-db", &["40.0", "20"]),
    ("montecarlo", "false-alarm", &["0.05", "0.2"]),
];

/// TOML values that are wrong for most keys.
const BAD_TOML: &[&str] = &[
    "-1",
    "0",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "\"\"",
    "\"x\"",
    "[]",
    "{}",
    "true",
    "[1, \"a\"]",
    "99999999999999999",
    "\"L/0\"",
    "\"-L\"",
];

/// Runs the binary with a time limit; returns (exit code, stderr).
fn run(args: &[String], cwd: &Path) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_driveby"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        if t0.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("driveby {args:?} ran for more than 60 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Checks one case's outcome; `names` are the options or keys it used.
fn judge(args: &[String], code: i32, err: &str, names: &[&str]) {
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "driveby {args:?} panicked:\n{err}"
    );
    assert!(
        code == 0 || code == 2,
        "driveby {args:?} exited {code}:\n{err}"
    );
    if code == 2 {
        let line = err.lines().find(|l| l.contains("error")).unwrap_or("");
        assert!(
            names.iter().any(|n| line.contains(n)) || line.contains("--"),
            "driveby {args:?}: the error does not name an option or key:\n{err}"
        );
    }
}

/// Files in `dir` (names).
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn options(rng: &mut ChaCha8Rng, table: &[Opt], most: usize) -> (Vec<String>, Vec<&'static str>) {
    let mut args = Vec::new();
    let mut names = Vec::new();
    for _ in 0..rng.random_range(1..=most) {
        let o = &table[rng.random_range(0..table.len())];
        let v = if rng.random_bool(0.6) {
            o.good[rng.random_range(0..o.good.len())]
        } else {
            BAD[rng.random_range(0..BAD.len())]
        };
        // Half as `--name=value`, half as `--name value`: a value that
        // starts with `-` must reach the option's check either way.
        if rng.random_bool(0.5) {
            args.push(format!("{}={v}", o.name));
        } else {
            args.push(o.name.to_string());
            args.push(v.to_string());
        }
        names.push(o.name);
    }
    (args, names)
}

#[test]
fn the_command_line_never_panics_and_names_what_it_refuses() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261216);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("in.csv"),
        "a,b\n".to_string() + &"1,2\n3,5\n-1,0\n".repeat(40),
    )
    .unwrap();
    let t0 = Instant::now();
    let mut counts = [0usize; 2];
    for case in 0..600 {
        let before = listing(dir);
        let (mut args, names, outputs): (Vec<String>, Vec<&str>, bool) = match case % 4 {
            0 => {
                let (a, n) = options(&mut rng, MODES, 3);
                (a, n, false)
            }
            1 => {
                let (a, n) = options(&mut rng, SIMULATE, 4);
                (a, n, true)
            }
            2 => {
                let (a, n) = options(&mut rng, CWT, 3);
                (a, n, true)
            }
            _ => {
                let (a, n) = options(&mut rng, BENCH, 3);
                (a, n, false)
            }
        };
        let cmd: &[&str] = match case % 4 {
            0 => &["modes"],
            1 => &["simulate", "--out", "sim.csv"],
            2 => &["cwt", "--input", "in.csv", "--out", "w.npy"],
            _ => &["bench", "cwt", "--runs", "1"],
        };
        // cwt needs one of --scales/--freqs; give the default when the case has none.
        if case % 4 == 2 && !args.iter().any(|a| a.starts_with("--scales")) {
            args.push("--scales=4".into());
        }
        let mut full: Vec<String> = cmd.iter().map(|s| s.to_string()).collect();
        full.extend(args);
        let (code, err) = run(&full, dir);
        judge(&full, code, &err, &names);
        counts[usize::from(code == 2)] += 1;
        if code == 2 && outputs {
            assert_eq!(
                listing(dir),
                before,
                "driveby {full:?} failed and left files behind"
            );
        }
        for f in ["sim.csv", "w.npy", "w.scales.csv", "w.json"] {
            let _ = std::fs::remove_file(dir.join(f));
        }
    }
    eprintln!(
        "fuzz: 600 command lines, {} accepted, {} refused, in {:.1} s",
        counts[0],
        counts[1],
        t0.elapsed().as_secs_f64()
    );
    assert!(
        counts[0] > 10 && counts[1] > 10,
        "the cases are not mixed: {counts:?}"
    );
}

#[test]
fn study_files_never_panic_and_name_the_key_they_refuse() {
    let mut rng = ChaCha8Rng::seed_from_u64(8608);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let t0 = Instant::now();
    let mut counts = [0usize; 2];
    for case in 0..400 {
        // A base study plus 1–3 keys set at random, good or bad.
        let mut sections: Vec<(&str, Vec<String>)> = vec![
            (
                "base",
                vec!["bridge = \"15\"".into(), "speed = 10.0".into()],
            ),
            (
                "transform",
                vec!["frequencies = { min = 0.5, max = 10.0, count = 8 }".into()],
            ),
            ("output", vec![]),
        ];
        let mut names: Vec<String> = Vec::new();
        for _ in 0..rng.random_range(1..=3) {
            let (sec, key, good) = KEYS[rng.random_range(0..KEYS.len())];
            let v = if rng.random_bool(0.5) {
                good[rng.random_range(0..good.len())]
            } else {
                BAD_TOML[rng.random_range(0..BAD_TOML.len())]
            };
            let line = format!("{key} = {v}");
            match sections.iter_mut().find(|(s, _)| *s == sec) {
                Some((_, lines)) => {
                    lines.retain(|l| !l.starts_with(&format!("{key} =")));
                    lines.push(line);
                }
                None => sections.push((sec, vec![line])),
            }
            names.push(format!("{sec}.{key}"));
            names.push(key.to_string());
        }
        // A Monte-Carlo block needs a rough road and a noise level.
        if let Some((_, lines)) = sections.iter_mut().find(|(s, _)| *s == "montecarlo") {
            for (k, v) in [("runs", "2"), ("seed", "1"), ("snr-db", "40.0")] {
                if !lines.iter().any(|l| l.starts_with(&format!("{k} ="))) {
                    lines.push(format!("{k} = {v}"));
                }
            }
            if let Some((_, base)) = sections.iter_mut().find(|(s, _)| *s == "base") {
                if !base.iter().any(|l| l.starts_with("road =")) {
                    base.push("road = \"A\"".into());
                }
            }
        }
        let text: String = sections
            .iter()
            .map(|(s, lines)| format!("[{s}]\n{}\n", lines.join("\n")))
            .collect();
        let study = dir.join(format!("s{case}.toml"));
        std::fs::write(&study, &text).unwrap();
        let out = dir.join(format!("out{case}"));
        let full: Vec<String> = [
            "run",
            study.to_str().unwrap(),
            "--check",
            "--out",
            out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let (code, err) = run(&full, dir);
        let mut all: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        all.extend([
            "study",
            "base",
            "transform",
            "output",
            "montecarlo",
            "reference",
        ]);
        judge(&full, code, &err, &all);
        assert!(
            !out.exists(),
            "run --check wrote {}:\n{text}",
            out.display()
        );
        counts[usize::from(code == 2)] += 1;
    }
    eprintln!(
        "fuzz: 400 study files, {} valid, {} refused, in {:.1} s",
        counts[0],
        counts[1],
        t0.elapsed().as_secs_f64()
    );
    assert!(
        counts[0] > 10 && counts[1] > 10,
        "the cases are not mixed: {counts:?}"
    );
}

const SLURM: &[Opt] = &[
    Opt {
        name: "--shards",
        good: &["1", "2", "7"],
    },
    Opt {
        name: "--cpus-per-task",
        good: &["1", "8"],
    },
    Opt {
        name: "--throttle",
        good: &["1"],
    },
    Opt {
        name: "--time",
        good: &["30", "2:00:00", "1-00:00:00"],
    },
    Opt {
        name: "--partition",
        good: &["debug", "gpu-a100"],
    },
    Opt {
        name: "--account",
        good: &["proj_1"],
    },
    Opt {
        name: "--runs",
        good: &["2", "4"],
    },
    Opt {
        name: "--out",
        good: &["o", "o$(touch${IFS}PWNED)", "o`touch${IFS}PWNED`"],
    },
    Opt {
        name: "--sbatch-arg",
        good: &["--qos=short", "--mem=2G"],
    },
];

const COMPARE: &[Opt] = &[
    Opt {
        name: "--span",
        good: &["10", "8"],
    },
    Opt {
        name: "--vehicle-length",
        good: &["0", "1"],
    },
    Opt {
        name: "--margin",
        good: &["0", "1"],
    },
    Opt {
        name: "--margin-after",
        good: &["0", "0.5"],
    },
    Opt {
        name: "--rate",
        good: &["50", "100"],
    },
    Opt {
        name: "--spread-floor",
        good: &["1e-3", "0.1"],
    },
    Opt {
        name: "--band-hz",
        good: &["1:3", "0.5:10"],
    },
    Opt {
        name: "--freqs",
        good: &["0.5:10:16", "1:5:4"],
    },
    Opt {
        name: "--channel",
        good: &["a1", "a1:0"],
    },
];

/// `slurm` and `compare` with random option values: exit 0 or 2, never a
/// panic; a refused command leaves nothing; every script `slurm` writes
/// passes `bash -n` and no value runs as a command (no PWNED marker).
#[test]
fn slurm_and_compare_never_panic_and_name_what_they_refuse() {
    let mut rng = ChaCha8Rng::seed_from_u64(27);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("s.toml"),
        "name = \"fz\"\n[base]\nbridge = \"15\"\nroad = \"A\"\n[montecarlo]\nruns = 2\nseed = 1\nsnr-db = 40.0\n\
         [transform]\nfrequencies = { min = 0.5, max = 10.0, count = 8 }\n[output]\nchannels = [\"axle1\"]\n",
    )
    .unwrap();
    let mut rec = String::from("t,x,a1\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        rec += &format!("{t},{},{}\n", -2.0 + 5.0 * t, (7.0 * t).sin());
    }
    std::fs::write(dir.join("c.csv"), rec).unwrap();
    let mut counts = [0usize; 2];
    for case in 0..160 {
        let before = listing(dir);
        let slurm = case % 2 == 0;
        let (args, names) = options(&mut rng, if slurm { SLURM } else { COMPARE }, 3);
        let mut full: Vec<String> = if slurm {
            vec!["slurm".into(), "s.toml".into()]
        } else {
            [
                "compare",
                "--baseline",
                "c.csv",
                "c.csv",
                "--current",
                "c.csv",
                "--out",
                "cmp",
                "--time-column",
                "t",
                "--position-column",
                "x",
                "--backend",
                "cpu",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect()
        };
        // The required options, unless the case sets them.
        for (o, v) in if slurm {
            vec![("--shards", "2")]
        } else {
            vec![("--span", "10"), ("--channel", "a1")]
        } {
            if !args.iter().any(|a| a.starts_with(o)) {
                full.extend([o.to_string(), v.to_string()]);
            }
        }
        full.extend(args);
        let (code, err) = run(&full, dir);
        // A message about a record names its file (e.g. a missing column).
        let mut all = names.clone();
        all.extend(["c.csv", "s.toml"]);
        judge(&full, code, &err, &all);
        counts[usize::from(code == 2)] += 1;
        assert!(!dir.join("PWNED").exists(), "driveby {full:?} ran a value");
        if code == 2 {
            assert_eq!(
                listing(dir),
                before,
                "driveby {full:?} failed and left files behind"
            );
        }
        if code == 0 && slurm {
            let out = full
                .iter()
                .position(|a| a == "--out")
                .map(|i| full[i + 1].clone())
                .or_else(|| {
                    full.iter()
                        .find_map(|a| a.strip_prefix("--out=").map(String::from))
                })
                .unwrap_or_else(|| "out/fz".into());
            for s in ["array.sh", "merge.sh"] {
                let p = dir.join(&out).join("slurm").join(s);
                let o = Command::new("bash").arg("-n").arg(&p).output().unwrap();
                assert!(o.status.success(), "bash -n {}: {full:?}", p.display());
            }
        }
        for d in [
            "o",
            "o$(touch${IFS}PWNED)",
            "o`touch${IFS}PWNED`",
            "out",
            "cmp",
        ] {
            let _ = std::fs::remove_dir_all(dir.join(d));
        }
    }
    eprintln!("fuzz: 160 slurm/compare command lines, {counts:?} (accepted, refused)");
    assert!(
        counts[0] > 5 && counts[1] > 5,
        "the cases are not mixed: {counts:?}"
    );
}

/// Every array inside `v`, by JSON pointer, for the structural edits below.
fn arrays(v: &serde_json::Value, at: String, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Array(a) => {
            if !a.is_empty() {
                out.push(at.clone());
            }
            for (i, x) in a.iter().enumerate() {
                arrays(x, format!("{at}/{i}"), out);
            }
        }
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                arrays(x, format!("{at}/{k}"), out);
            }
        }
        _ => {}
    }
}

/// `merge` of randomly damaged shard records (issue 27): truncations, flipped
/// bytes and edits that keep the old digest are named as damaged; edits
/// resealed with a new digest that change a record's shape (an element
/// dropped from a list, another run range or job range) are caught by the
/// cross-checks behind it. Every case exits 0 or 2 with one line, never
/// panics, and a refused merge leaves the study folder as it was.
#[test]
fn merges_of_randomly_damaged_shards_never_panic_nor_change_the_folder() {
    let mut rng = ChaCha8Rng::seed_from_u64(2727);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("s.toml"),
        "name = \"fm\"\n[base]\nbridge = \"15\"\nroad = \"A\"\nspeed = 20.0\nseverity = 0.3\n[sweep]\ndamage-at = [\"L/2\", \"L/4\", \"3L/4\"]\n\
         [montecarlo]\nruns = 3\nseed = 1\nsnr-db = 40.0\n\
         [transform]\nfrequencies = { min = 0.5, max = 10.0, count = 8 }\n[output]\nchannels = [\"axle1\"]\npictures = false\n",
    )
    .unwrap();
    for k in ["0/2", "1/2"] {
        let args: Vec<String> = ["run", "s.toml", "--shard", k, "--out", "o", "--jobs", "1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let (code, err) = run(&args, dir);
        assert_eq!(code, 0, "{err}");
    }
    let records: Vec<std::path::PathBuf> = [
        "o/shards/0-of-2/shard.json",
        "o/shards/1-of-2/shard.json",
        "o/shards/0-of-2/scenarios/s0000/part.json",
        "o/shards/0-of-2/scenarios/s0001/part.json",
        "o/shards/1-of-2/scenarios/s0001/part.json",
        "o/shards/1-of-2/scenarios/s0002/part.json",
    ]
    .iter()
    .map(|p| dir.join(p))
    .collect();
    let pristine: Vec<String> = records
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let merge: Vec<String> = vec!["merge".into(), "o".into()];
    let (code, err) = run(&merge, dir);
    assert_eq!(code, 0, "{err}");
    let good = std::fs::read(dir.join("o/summary.csv")).unwrap();
    let mut counts = [0usize; 2];
    for case in 0..40 {
        let i = rng.random_range(0..records.len());
        let text = &pristine[i];
        let damaged = match case % 4 {
            0 => text[..rng.random_range(1..text.len())].to_string(),
            1 => {
                let mut b = text.clone().into_bytes();
                let at = rng.random_range(0..b.len());
                b[at] = if b[at] == b'7' { b'3' } else { b'7' };
                String::from_utf8_lossy(&b).into_owned()
            }
            2 => {
                // A digit changed, the old digest kept.
                let digits: Vec<usize> = text
                    .char_indices()
                    .filter(|(_, c)| c.is_ascii_digit())
                    .map(|(k, _)| k)
                    .collect();
                let at = digits[rng.random_range(0..digits.len())];
                let c = if &text[at..at + 1] == "9" { "1" } else { "9" };
                format!("{}{c}{}", &text[..at], &text[at + 1..])
            }
            _ => {
                // A list shortened or a range moved, resealed with a new digest.
                let mut v: serde_json::Value = serde_json::from_str(text).unwrap();
                let c = &mut v["content"];
                if c.get("acc").is_some() && rng.random_bool(0.7) {
                    let mut paths = Vec::new();
                    arrays(&c["acc"], String::new(), &mut paths);
                    paths.retain(|p| !p.starts_with("/band_hz") && !p.starts_with("/vehicle_hz"));
                    let p = &paths[rng.random_range(0..paths.len())];
                    c["acc"]
                        .pointer_mut(p)
                        .unwrap()
                        .as_array_mut()
                        .unwrap()
                        .pop();
                } else if c.get("acc").is_some() {
                    c["acc"]["start_run"] = (c["acc"]["start_run"].as_u64().unwrap() + 1).into();
                } else {
                    c["jobs"][1] = (c["jobs"][1].as_u64().unwrap() + 1).into();
                }
                v["content_sha256"] = driveby::io::sealed::content_sha256(&v["content"]).into();
                serde_json::to_string(&v).unwrap()
            }
        };
        std::fs::write(&records[i], &damaged).unwrap();
        let before = listing(&dir.join("o"));
        let summary = std::fs::read(dir.join("o/summary.csv")).unwrap();
        let (code, err) = run(&merge, dir);
        judge(&merge, code, &err, &["shard", "scenario"]);
        counts[usize::from(code == 2)] += 1;
        if code == 2 {
            assert_eq!(listing(&dir.join("o")), before, "case {case}: {err}");
            assert_eq!(
                std::fs::read(dir.join("o/summary.csv")).unwrap(),
                summary,
                "case {case}: a refused merge changed the results"
            );
        } else {
            // Accepted only where the damage left the content as it was
            // (e.g. a byte flipped in the digest's neighbourhood that the
            // JSON reads the same): the results are the pristine ones.
            assert_eq!(
                std::fs::read(dir.join("o/summary.csv")).unwrap(),
                good,
                "case {case}: damage merged into other results: {}",
                records[i].display()
            );
        }
        std::fs::write(&records[i], text).unwrap();
    }
    eprintln!("fuzz: 40 damaged shard records, {counts:?} (accepted, refused)");
    assert!(counts[1] >= 36, "most damage must be refused: {counts:?}");
}
