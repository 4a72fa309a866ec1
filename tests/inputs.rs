//! Issue 27 item 5: inputs are read only from regular files, with the size
//! limit checked before reading. A FIFO (which would block forever), a
//! device such as /dev/zero (which never ends) and a folder are refused in
//! one line, exit 2, at once — as a study file, a road file, an EJ table, a
//! compare record and a `cwt --input` signal.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs the CLI in `cwd`, killing it after 30 s (a hang fails the test).
fn driveby(args: &[&str], cwd: &Path) -> (i32, String) {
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
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            return (status.code().unwrap_or(-1), err);
        }
        if t0.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("{args:?} still running after 30 s (a blocking read?)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn fifos_devices_and_folders_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    std::fs::create_dir(d.join("folder")).unwrap();
    let study = |road: &str| {
        format!(
            "name = \"s\"\n[base]\nbridge = \"15\"\nroad-file = \"{road}\"\nseverity = 0.1\n[output]\nchannels = [\"axle1\"]\n"
        )
    };
    for (i, bad) in ["/dev/zero", "pipe", "folder"].iter().enumerate() {
        std::fs::write(d.join(format!("road{i}.toml")), study(bad)).unwrap();
    }
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["run".into(), "/dev/zero".into(), "--check".into()],
            "study file",
        ),
        (
            vec!["run".into(), "pipe".into(), "--check".into()],
            "study file",
        ),
        (
            vec!["run".into(), "folder".into(), "--check".into()],
            "study file",
        ),
        (
            vec!["run".into(), "road0.toml".into(), "--check".into()],
            "road file",
        ),
        (
            vec!["run".into(), "road1.toml".into(), "--check".into()],
            "road file",
        ),
        (
            vec!["run".into(), "road2.toml".into(), "--check".into()],
            "road file",
        ),
        (
            vec!["modes".into(), "--damage".into(), "ej:/dev/zero".into()],
            "EJ table",
        ),
        (
            vec!["modes".into(), "--damage".into(), "ej:pipe".into()],
            "EJ table",
        ),
        (
            [
                "cwt",
                "--input",
                "/dev/zero",
                "--column",
                "a",
                "--scales",
                "4,8",
                "--out",
                "w.npy",
            ]
            .map(String::from)
            .to_vec(),
            "--input",
        ),
        (
            [
                "cwt", "--input", "pipe", "--column", "a", "--scales", "4,8", "--out", "w.npy",
            ]
            .map(String::from)
            .to_vec(),
            "--input",
        ),
        (
            [
                "compare",
                "--baseline",
                "/dev/zero",
                "/dev/zero",
                "--current",
                "pipe",
                "--out",
                "out",
                "--time-column",
                "t",
                "--channel",
                "a1",
                "--span",
                "10",
            ]
            .map(String::from)
            .to_vec(),
            "record",
        ),
    ];
    for (args, what) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, err) = driveby(&a, d);
        assert!(!err.contains("panicked"), "{a:?}: {err}");
        assert_eq!(code, 2, "{a:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{a:?}: one line: {err}");
        assert!(
            err.contains(what) && (err.contains("regular file") || err.contains("folder")),
            "{a:?}: {err}"
        );
    }
}

/// The limit is checked before reading: a sparse file past a road file's
/// limit (400 MB, 10⁷ rows of ~40 bytes) is refused without being read.
#[test]
fn sizes_are_checked_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let f = std::fs::File::create(d.join("big.csv")).unwrap();
    f.set_len(401_000_000).unwrap();
    std::fs::write(
        d.join("s.toml"),
        "name = \"s\"\n[base]\nbridge = \"15\"\nroad-file = \"big.csv\"\nseverity = 0.1\n[output]\nchannels = [\"axle1\"]\n",
    )
    .unwrap();
    let t0 = Instant::now();
    let (code, err) = driveby(&["run", "s.toml", "--check"], d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("road file") && err.contains("401000000 bytes"),
        "{err}"
    );
    assert!(t0.elapsed() < Duration::from_secs(10));
}
