//! Issue 27 items 1 and 2: no output replaces an input (by name, inode or
//! canonical path), nothing resolves outside the output folder, and the
//! output sets of `run` and `compare` are committed whole: a refused or
//! failed command leaves the visible folder as it was, a rerun resumes
//! from the staged work, and stale files of the earlier set are removed
//! only where its record lists them.

#[path = "common/cli.rs"]
mod cli;
use cli::{driveby, tree};

use std::path::Path;

const STUDY: &str = "name = \"sets\"\n[base]\nbridge = \"15\"\nspeed = 10.0\nseverity = 0.2\n[sweep]\ndamage-at = [\"L/2\", \"L/4\"]\n[transform]\nfrequencies = { min = 0.5, max = 10.0, count = 8 }\n[output]\nchannels = [\"axle1\"]\npictures = true\n";

/// A record at 100 Hz over 10 s: time, front-axle position (2 m/s from −2 m), one channel.
fn write_record(path: &Path, phase: f64) {
    let mut s = String::from("t,x,a\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        s += &format!(
            "{t},{},{}\n",
            -2.0 + 2.0 * t,
            (std::f64::consts::TAU * 2.0 * t + phase).sin()
        );
    }
    std::fs::write(path, s).unwrap();
}

/// `cli::compare` at the 8 frequencies these tests use.
fn compare(d: &Path, out: &str, current: &[&str]) -> (i32, String) {
    cli::compare(d, out, current, "0.5:10:8")
}

#[test]
fn no_output_replaces_an_input() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir_all(d.join("out")).unwrap();
    // A study file inside the output folder at a name driveby writes.
    for name in ["summary.csv", "manifest.json"] {
        std::fs::write(d.join("out").join(name), STUDY).unwrap();
        let before = tree(&d.join("out"));
        let (code, err) = driveby(&["run", &format!("out/{name}"), "--out", "out"], d);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("the study file is inside the output folder") && err.contains(name),
            "{err}"
        );
        assert_eq!(tree(&d.join("out")), before, "nothing changed");
        std::fs::remove_file(d.join("out").join(name)).unwrap();
    }
    // A road file there too (the study itself outside).
    std::fs::write(d.join("out/summary.csv"), "x_m,r_m\n-200,0\n200,0\n").unwrap();
    std::fs::write(
        d.join("r.toml"),
        STUDY.replace(
            "severity = 0.2",
            "severity = 0.2\nroad-file = \"out/summary.csv\"",
        ),
    )
    .unwrap();
    let (code, err) = driveby(&["run", "r.toml", "--out", "out"], d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("road file or EJ table"), "{err}");
    std::fs::remove_file(d.join("out/summary.csv")).unwrap();
    // A study file kept in the folder under its own name is fine, and stays.
    std::fs::write(d.join("out/study.toml"), STUDY).unwrap();
    let (code, err) = driveby(&["run", "out/study.toml", "--out", "out"], d);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("out/study.toml")).unwrap(),
        STUDY
    );
    // A hard link to the study file where an output goes: caught at the
    // commit by its inode, and the input survives.
    std::fs::write(d.join("s.toml"), STUDY.replace("0.2", "0.3")).unwrap();
    std::fs::remove_file(d.join("out/summary.csv")).unwrap();
    std::fs::hard_link(d.join("s.toml"), d.join("out/summary.csv")).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "out", "--force"], d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("the study file is there") && err.contains("never overwrites an input"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("s.toml")).unwrap(),
        STUDY.replace("0.2", "0.3")
    );
    // simulate: an EJ table named as the output.
    std::fs::write(d.join("tab.csv"), "x_m,ej_nm2\n0,1e9\n15,1e9\n").unwrap();
    let (code, err) = driveby(
        &[
            "simulate",
            "--damage",
            "ej:tab.csv",
            "--speed",
            "10",
            "--out",
            "tab.csv",
        ],
        d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--damage"), "{err}");
    assert!(std::fs::read_to_string(d.join("tab.csv"))
        .unwrap()
        .starts_with("x_m,ej_nm2"));
    // compare: records inside maps/ or pictures/, or named summary.csv.
    write_record(&d.join("b1.csv"), 0.0);
    write_record(&d.join("b2.csv"), 0.1);
    std::fs::create_dir_all(d.join("c/maps")).unwrap();
    std::fs::create_dir_all(d.join("c/pictures")).unwrap();
    for at in [
        "c/maps/current_1_a.z.npy",
        "c/maps/baseline_mean_a.npy",
        "c/pictures/current_mean_a.png",
        "c/summary.csv",
    ] {
        write_record(&d.join(at), 0.3);
        let (code, err) = compare(d, "c", &[at]);
        assert_eq!(code, 2, "{at}: {err}");
        assert!(
            err.contains("--current record is inside the output folder"),
            "{err}"
        );
        assert!(std::fs::read_to_string(d.join(at))
            .unwrap()
            .starts_with("t,x,a"));
        std::fs::remove_file(d.join(at)).unwrap();
    }
}

#[test]
fn a_failed_commit_keeps_the_earlier_set_and_the_rerun_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("s.toml"), STUDY).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o"], d);
    assert_eq!(code, 0, "{err}");
    let first = tree(&d.join("o"));
    let listed: serde_json::Value =
        serde_json::from_slice(&first[Path::new("manifest.json")]).unwrap();
    let files: Vec<&str> = listed["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert!(files.contains(&"scenarios/s0000/dw-axle1.png"), "{files:?}");
    let on_disk: Vec<String> = first
        .keys()
        .filter(|k| !k.to_string_lossy().ends_with('/'))
        .map(|k| k.to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, on_disk, "the manifest lists exactly the set");
    // Another study (one more damage site) into the same folder, forced,
    // whose commit fails: a folder sits where a map of the new scenario goes.
    std::fs::write(
        d.join("s.toml"),
        STUDY.replace("\"L/4\"]", "\"L/4\", \"3L/4\"]"),
    )
    .unwrap();
    std::fs::create_dir_all(d.join("o/scenarios/s0002/dw-axle1.npy")).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o", "--force"], d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("is a folder where driveby writes a file"),
        "{err}"
    );
    assert!(
        err.contains("kept in"),
        "the staged work is announced: {err}"
    );
    let mut now = tree(&d.join("o"));
    now.retain(|k, _| !k.starts_with(".driveby-partial") && !k.starts_with("scenarios/s0002"));
    let mut was = first.clone();
    was.retain(|k, _| !k.starts_with("scenarios/s0002"));
    assert_eq!(now, was, "the earlier complete set is intact");
    // Mended, the rerun computes nothing: the staged scenario is reused.
    std::fs::remove_dir(d.join("o/scenarios/s0002/dw-axle1.npy")).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o", "--force"], d);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("0 crossings") || err.contains("3 reused"),
        "{err}"
    );
    assert!(!d.join("o/.driveby-partial").exists());
    // Back to two scenarios, pictures off: the third scenario's files and
    // every picture go (the earlier manifest lists them); a file of the
    // user's in the folder stays.
    std::fs::write(d.join("o/notes.txt"), "mine").unwrap();
    std::fs::write(
        d.join("s.toml"),
        STUDY.replace("pictures = true", "pictures = false"),
    )
    .unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o", "--force"], d);
    assert_eq!(code, 0, "{err}");
    let last = tree(&d.join("o"));
    assert!(
        !last.keys().any(|k| k.to_string_lossy().ends_with(".png")),
        "{last:?}"
    );
    assert!(!d.join("o/scenarios/s0002").exists());
    assert_eq!(
        std::fs::read_to_string(d.join("o/notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn an_interrupted_run_commits_nothing_and_temporaries_are_swept() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("s.toml"), STUDY).unwrap();
    // A killed writer's leftovers: a temporary file and a picture temporary.
    std::fs::create_dir_all(d.join("o/scenarios/s0000")).unwrap();
    std::fs::write(d.join("o/.driveby-x.tmp"), "half").unwrap();
    std::fs::write(d.join("o/scenarios/s0000/.driveby-y.png"), "half").unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o"], d);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("removed 2 temporary file(s)"), "{err}");
    let left: Vec<String> = tree(&d.join("o"))
        .keys()
        .map(|k| k.to_string_lossy().into_owned())
        .filter(|k| k.contains(".driveby-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn symlinked_folders_leading_outside_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("s.toml"), STUDY).unwrap();
    std::fs::create_dir_all(d.join("o")).unwrap();
    std::fs::create_dir_all(d.join("elsewhere")).unwrap();
    std::os::unix::fs::symlink(d.join("elsewhere"), d.join("o/scenarios")).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "o"], d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("outside the output folder"), "{err}");
    assert_eq!(std::fs::read_dir(d.join("elsewhere")).unwrap().count(), 0);
    // A symlinked output folder itself is legitimate.
    std::fs::create_dir_all(d.join("real")).unwrap();
    std::os::unix::fs::symlink(d.join("real"), d.join("link")).unwrap();
    let (code, err) = driveby(&["run", "s.toml", "--out", "link"], d);
    assert_eq!(code, 0, "{err}");
    assert!(d.join("real/summary.csv").exists());
}

#[test]
fn compare_sets_replace_the_earlier_one_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write_record(&d.join("b1.csv"), 0.0);
    write_record(&d.join("b2.csv"), 0.1);
    write_record(&d.join("c1.csv"), 0.3);
    write_record(&d.join("c2.csv"), 0.4);
    let (code, err) = compare(d, "c", &["c1.csv", "c2.csv"]);
    assert_eq!(code, 0, "{err}");
    let first = tree(&d.join("c"));
    assert!(first.contains_key(Path::new("maps/current_2_a.npy")));
    // A failing rerun (compare.json made a folder): everything else intact.
    std::fs::remove_file(d.join("c/compare.json")).unwrap();
    std::fs::create_dir(d.join("c/compare.json")).unwrap();
    let (code, err) = compare(d, "c", &["c1.csv"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is a folder"), "{err}");
    let mut now = tree(&d.join("c"));
    now.retain(|k, _| !k.starts_with("compare.json"));
    let mut was = first.clone();
    was.remove(Path::new("compare.json"));
    assert_eq!(now, was);
    std::fs::remove_dir(d.join("c/compare.json")).unwrap();
    std::fs::write(d.join("c/compare.json"), &first[Path::new("compare.json")]).unwrap();
    // A rerun with fewer current records: the second record's maps go; the
    // temporaries a killed compare left (its PNG writer's too) are swept.
    std::fs::write(d.join("c/.driveby-k.tmp"), "half").unwrap();
    std::fs::write(d.join("c/pictures/.driveby-k.png"), "half").unwrap();
    let (code, err) = compare(d, "c", &["c1.csv"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("removed 2 temporary file(s)"), "{err}");
    assert!(!tree(&d.join("c"))
        .keys()
        .any(|k| k.to_string_lossy().contains(".driveby-")));
    assert!(!d.join("c/maps/current_2_a.npy").exists());
    assert!(d.join("c/maps/current_1_a.npy").exists());
    // A failed compare into a new folder leaves no folder behind.
    let (code, _) = compare(d, "new", &["missing.csv"]);
    assert_ne!(code, 0);
    assert!(!d.join("new").exists());
    // Two channels that would write the same files.
    let mut s = String::from("t,x,a.b,a_b\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        s += &format!("{t},{},{},{}\n", -2.0 + 2.0 * t, t.sin(), t.cos());
    }
    for f in ["b1.csv", "b2.csv", "c1.csv"] {
        std::fs::write(d.join(f), &s).unwrap();
    }
    let args = [
        "compare",
        "--baseline",
        "b1.csv",
        "b2.csv",
        "--current",
        "c1.csv",
        "--out",
        "dup",
        "--time-column",
        "t",
        "--position-column",
        "x",
        "--channel",
        "a.b",
        "--channel",
        "a_b",
        "--span",
        "10",
        "--freqs",
        "0.5:10:8",
        "--backend",
        "cpu",
    ];
    let (code, err) = driveby(&args, d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("writes the same map files"), "{err}");
    assert!(!d.join("dup").exists());
}
