//! `driveby modes` and `driveby simulate` through the binary: public option
//! names, output formats, and bad input (one-line error, exit code 2, no file).

use std::process::Command;

fn driveby() -> Command {
    Command::new(env!("CARGO_BIN_EXE_driveby"))
}

#[test]
fn modes_json_gives_ascending_frequencies() {
    let out = driveby()
        .args(["modes", "--bridge", "25", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f: Vec<f64> = v["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(f.windows(2).all(|w| w[0] < w[1]));
    // Analytic f1 of the 25 m beam (Table 1): (π/2L²)√(EJ/µ).
    let fa = std::f64::consts::PI / (2.0 * 625.0) * (4.865e10f64 / 18_358.0).sqrt();
    assert!((f[0] - fa).abs() / fa < 2e-3);
    let out = driveby()
        .args([
            "modes",
            "--bridge",
            "custom",
            "--span",
            "10",
            "--ej",
            "1e9",
            "--mu",
            "1000",
            "--elements",
            "20",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let damaged = driveby()
        .args(["modes", "--damage-at", "7.5", "--severity", "0.4", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&damaged.stdout).unwrap();
    assert!(v["frequencies_hz"][0].as_f64().unwrap() < 5.6559);
    assert_eq!(v["damage"]["element"], 15);
}

#[test]
fn simulate_writes_the_documented_csv() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.csv");
    let out = driveby()
        .args([
            "simulate",
            "--vehicle",
            "halfcar",
            "--speed",
            "10",
            "--road",
            "A",
            "--seed",
            "4",
            "--out",
        ])
        .arg(&p)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t",
        "x_front",
        "mid_disp",
        "mid_acc",
        "axle1_acc",
        "axle2_acc",
    ] {
        assert!(header.contains(&col), "missing {col} in {header:?}");
    }
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    // 15 m + 4.75 m wheelbase at 10 m/s, sampled at 100 Hz from t = 0.
    assert_eq!(rows.len(), 198);
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[100][1] - 10.0).abs() < 1e-9);

    let sm = dir.path().join("sm.csv");
    let out = driveby()
        .args([
            "simulate",
            "--vehicle",
            "sprung-mass",
            "--bridge",
            "25",
            "--speed",
            "25",
            "--out",
        ])
        .arg(&sm)
        .output()
        .unwrap();
    assert!(out.status.success());
    let head = std::fs::read_to_string(&sm).unwrap();
    assert!(head.starts_with("t,x_front,mid_disp,mid_acc,axle1_acc,axle1_force\n"));
}

#[test]
fn lift_off_is_reported() {
    let out = driveby()
        .args([
            "simulate",
            "--stiffness",
            "1.42e8",
            "--road",
            "A",
            "--dt",
            "2.5e-4",
            "--out",
            "/dev/null",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("lift-off"), "{err}");
}

#[test]
fn bad_input_is_a_one_line_error_with_exit_code_2_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "--span", "-3", "--bridge", "custom", "--ej", "1e9", "--mu", "100",
            ],
            "--span",
        ),
        (&["--speed", "0"], "--speed"),
        (&["--speed", "-2"], "--speed"),
        (&["--vehicle", "sprung-mass", "--mass", "-1"], "--mass"),
        (
            &[
                "--bridge", "custom", "--span", "10", "--ej", "0", "--mu", "100",
            ],
            "--ej",
        ),
        (
            &[
                "--bridge", "custom", "--span", "10", "--ej", "1e9", "--mu", "nan",
            ],
            "--mu",
        ),
        (&["--fs", "0"], "--fs"),
        (&["--damage-at", "15.5", "--severity", "0.1"], "--damage-at"),
        (&["--damage-at", "7.5", "--severity", "1"], "--severity"),
        (&["--damage-at", "7.5", "--severity", "-0.1"], "--severity"),
        (&["--dt", "0.05"], "--dt"),
        (&["--speed", "inf"], "--speed"),
        (&["--bridge", "16"], "--bridge"),
        (&["--vehicle", "truck"], "--vehicle"),
        (&["--road", "Z"], "--road"),
        (&["--stiffness", "NaN"], "--stiffness"),
    ];
    for (args, field) in cases {
        let p = dir.path().join("out.csv");
        let out = driveby()
            .arg("simulate")
            .args(*args)
            .arg("--out")
            .arg(&p)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(field), "{args:?}: {err}");
        assert!(!p.exists(), "{args:?} left a file");
    }
    let out = driveby()
        .args(["modes", "--bridge", "custom", "--span", "10"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
