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
    assert!(head
        .starts_with("t,x_front,mid_disp,mid_acc,axle1_acc,axle1_force,road1_m,road1_rate_m_s\n"));
}

/// Reads a simulate CSV: header and rows.
fn read_csv(p: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i]).collect()
}

fn simulate_to(p: &std::path::Path, args: &[&str]) -> std::process::Output {
    let out = driveby()
        .arg("simulate")
        .args(args)
        .arg("--out")
        .arg(p)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `simulate --road A --seed 7` at 2 and 5 m/s: the road columns give the
/// same r(x) on the bridge. With fs = 50·c the samples fall on the same
/// positions (0.02 m apart); they agree to the rounding of x = c·t (1e-15 m
/// of position, far below 1e-12 m of elevation).
#[test]
fn same_seed_same_road_at_two_speeds() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    simulate_to(
        &a,
        &["--road", "A", "--seed", "7", "--speed", "2", "--fs", "100"],
    );
    simulate_to(
        &b,
        &["--road", "A", "--seed", "7", "--speed", "5", "--fs", "250"],
    );
    let (ha, ra) = read_csv(&a);
    let (hb, rb) = read_csv(&b);
    for name in ["road1_m", "road2_m"] {
        let (xa, xb) = (column(&ha, &ra, "x_front"), column(&hb, &rb, "x_front"));
        let (pa, pb) = (column(&ha, &ra, name), column(&hb, &rb, name));
        assert_eq!(xa.len(), xb.len());
        let mut on_bridge = 0;
        for k in 0..xa.len() {
            assert!((xa[k] - xb[k]).abs() < 1e-12, "positions differ at {k}");
            assert!(
                (pa[k] - pb[k]).abs() < 1e-12,
                "{name} at x = {}: {} vs {}",
                xa[k],
                pa[k],
                pb[k]
            );
            on_bridge += usize::from(xa[k] <= 15.0);
        }
        assert!(on_bridge > 700);
        let rms = (pa.iter().map(|v| v * v).sum::<f64>() / pa.len() as f64).sqrt();
        assert!(rms > 1e-4, "{name} looks smooth: rms {rms}");
    }
    // The rates differ by the speed ratio: ṙ = c·r'(x).
    let (qa, qb) = (
        column(&ha, &ra, "road1_rate_m_s"),
        column(&hb, &rb, "road1_rate_m_s"),
    );
    for k in 0..qa.len() {
        assert!((qa[k] * 2.5 - qb[k]).abs() < 1e-9 * (1.0 + qb[k].abs()));
    }
}

/// `--road-file`: a profile written from the class-A road's own columns is
/// driven over again; a file that does not cover the travel is refused with
/// the file and the missing range named, and no output is written.
#[test]
fn road_file_drives_the_same_road() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.csv");
    simulate_to(
        &a,
        &[
            "--road",
            "A",
            "--seed",
            "3",
            "--speed",
            "2",
            "--fs",
            "1000",
            "--approach",
            "0",
        ],
    );
    let (h, rows) = read_csv(&a);
    let (x, r) = (column(&h, &rows, "x_front"), column(&h, &rows, "road1_m"));
    // The rear axle 4.75 m behind saw x − 4.75: together they cover [-4.75, 19.75].
    let (xr, rr) = (column(&h, &rows, "x_front"), column(&h, &rows, "road2_m"));
    let mut prof = String::from("x_m,r_m\n");
    let mut pts: Vec<(f64, f64)> = xr
        .iter()
        .zip(&rr)
        .map(|(x, r)| (x - 4.75, *r))
        .filter(|(x, _)| *x < 0.0)
        .collect();
    pts.extend(x.iter().copied().zip(r.iter().copied()));
    for (x, r) in &pts {
        prof += &format!("{x},{r:e}\n");
    }
    let file = dir.path().join("profile.csv");
    std::fs::write(&file, prof).unwrap();
    let b = dir.path().join("b.csv");
    simulate_to(
        &b,
        &[
            "--road-file",
            file.to_str().unwrap(),
            "--speed",
            "2",
            "--fs",
            "1000",
            "--approach",
            "0",
        ],
    );
    let (hb, rb) = read_csv(&b);
    let rf = column(&hb, &rb, "road1_m");
    assert_eq!(rf.len(), r.len());
    for k in 0..r.len() {
        // The file's nodes are the samples: equal to the printed digits.
        assert!((rf[k] - r[k]).abs() < 1e-15, "road at {}", x[k]);
    }
    // The responses agree closely: only the interpolant between 2 mm nodes
    // differs (measured 7.5e-5; the bound leaves 13x).
    let (aa, ab) = (
        column(&h, &rows, "axle1_acc"),
        column(&hb, &rb, "axle1_acc"),
    );
    let num: f64 = aa.iter().zip(&ab).map(|(p, q)| (p - q).powi(2)).sum();
    let den: f64 = aa.iter().map(|p| p * p).sum();
    eprintln!(
        "road file vs class A: axle 1 acceleration relative L2 {:.2e}",
        (num / den).sqrt()
    );
    assert!(
        (num / den).sqrt() < 1e-3,
        "axle 1 acceleration differs by {}",
        (num / den).sqrt()
    );

    // The default approach on a rough road (max(10 m, 6 s × 2 m/s) = 12 m) is not covered.
    let c = dir.path().join("c.csv");
    let out = driveby()
        .args(["simulate", "--road-file", file.to_str().unwrap(), "--out"])
        .arg(&c)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("profile.csv") && err.contains("missing [-16.750, -4.750)"),
        "{err}"
    );
    assert!(!c.exists());
    // A class and a file at once is refused.
    let out = driveby()
        .args([
            "simulate",
            "--road",
            "B",
            "--road-file",
            file.to_str().unwrap(),
            "--out",
        ])
        .arg(&c)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("road-file"));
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
        // Issue 13's examples: physical and resource bounds at the edge.
        (&["--suspension-damping", "1e300"], "--suspension-damping"),
        (&["--speed", "1e300"], "--speed"),
        (&["--speed", "1e-6"], "--speed"),
        (&["--fs", "0.1"], "--fs"),
        (&["--fs", "1e9"], "--fs"),
        (&["--fs", "1", "--speed", "50"], "--fs"),
        (
            &["--speed", "0.02", "--dt", "1e-6", "--fs", "1000"],
            "--speed",
        ),
        // Work bound (steps × modes, crossing::MAX_MODE_STEPS): 4.5e6 steps
        // are fine on 30 elements (2.7e8) but not on 500 (4.5e9).
        (
            &["--elements", "500", "--dt", "2e-6", "--fs", "1000"],
            "--dt",
        ),
        (
            &[
                "--bridge", "custom", "--span", "1e6", "--ej", "1e9", "--mu", "100",
            ],
            "--span",
        ),
        (&["--vehicle", "sprung-mass", "--mass", "1e300"], "--mass"),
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
    // Used to panic in the Cholesky factorisation, or to print 0 Hz.
    for (args, field) in [
        (
            &[
                "--bridge", "custom", "--span", "1e300", "--ej", "1e9", "--mu", "100",
            ][..],
            "--span",
        ),
        (
            &[
                "--bridge", "custom", "--span", "10", "--ej", "1e9", "--mu", "1e300",
            ][..],
            "--mu",
        ),
        (&["--elements", "2000"][..], "--elements"),
    ] {
        let out = driveby().arg("modes").args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(field) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}
