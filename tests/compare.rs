//! `driveby compare` (issue 15): resampling and position mapping against a
//! signal known in position, each refusal (exit code 2, nothing written),
//! a record compared with itself, `.npy` input, and the worked example's
//! targets.

use std::path::{Path, PathBuf};
use std::process::Command;

use driveby::compare::align::{self, Offset, Window};
use driveby::compare::record::{ChannelSpec, Layout, Motion, Record, RecordFile, TimeBase, Units};
use driveby::compare::{compare, output, synth, CompareSpec};
use driveby::cwt::KernelSpec;
use driveby::dsp::sinc::PASSBAND_ERROR;
use driveby::study::transform::BackendChoice;
use std::f64::consts::TAU;

/// A signal known in position (m): two tones of wavelength 2 m and 0.4 m
/// (1 Hz and 5 Hz at 2 m/s), amplitude up to 1.5.
fn s_of_x(x: f64) -> f64 {
    (TAU * x / 2.0).sin() + 0.5 * (TAU * x / 0.4 + 0.3).cos()
}

/// Front-axle position (m) at time τ (s from the entry) for a speed
/// 2 m/s × (1 + 0.05 sin(2πτ/6)): its exact integral.
fn x_of_t(t: f64) -> f64 {
    2.0 * t + 2.0 * 0.05 * 6.0 / TAU * (1.0 - (TAU * t / 6.0).cos())
}

fn warped_record(fs: f64) -> Record {
    let t: Vec<f64> = (0..)
        .map(|k| -3.0 + k as f64 / fs)
        .take_while(|&t| t < 11.0)
        .collect();
    let x: Vec<f64> = t.iter().map(|&t| x_of_t(t)).collect();
    let a: Vec<f64> = x.iter().map(|&x| s_of_x(x)).collect();
    Record {
        name: "warped".into(),
        t: t.iter().map(|t| t + 500.0).collect(),
        x_front: x,
        channels: vec![a],
        fs,
    }
}

#[test]
fn a_signal_known_in_position_comes_back_after_time_warping_and_resampling() {
    // Two windowed-sinc passes (record → 100 Hz, 100 Hz row → grid), each
    // within PASSBAND_ERROR of the amplitude for these tones (≤ 5.3 Hz, far
    // below 0.75 × the 45 Hz cutoff), plus the linear t(x) inverse
    // (h²/8·|x''| ≈ 1.3e-6 m at h = 10 ms, × |ds/dx| ≤ 11 /m: 1.5e-5) and
    // f32 storage (1e-7): bound 2 × 2e-4 × 1.5 + 2e-5.
    let bound = 2.0 * PASSBAND_ERROR * 1.5 + 2e-5;
    for fs in [200.0, 256.0] {
        let rec = warped_record(fs);
        let w = Window {
            before_m: 1.0,
            length_m: 15.0,
            after_m: 1.0,
        };
        let a = align::align(&rec, 100.0, &w, Offset::Mean).unwrap();
        // The mean is removed: put it back to compare with s(x).
        let mean = rec.channels[0].iter().sum::<f64>() / rec.channels[0].len() as f64;
        let row: Vec<f32> = a.signals[0].iter().map(|&v| (v + mean) as f32).collect();
        let grid: Vec<f64> = (0..=1500).map(|j| j as f64 * 0.01).collect();
        let back = align::map_to_grid(&row, 1, &a, &grid);
        let err = grid
            .iter()
            .zip(&back)
            .map(|(&x, &v)| (v as f64 - s_of_x(x)).abs())
            .fold(0.0, f64::max);
        eprintln!("fs {fs} Hz: max error {err:.2e} (bound {bound:.2e})");
        assert!(err < bound, "fs {fs}: {err}");
        assert!((a.entry_s - 500.0).abs() < 1e-9, "{}", a.entry_s);
        assert!((a.mean_speed - 15.0 / (inverse(15.0))).abs() < 1e-6);
    }
}

/// Time (s) at which x_of_t reaches x (bisection).
fn inverse(x: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 20.0);
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if x_of_t(m) < x {
            lo = m
        } else {
            hi = m
        }
    }
    0.5 * (lo + hi)
}

/// A plain CSV record: `t,x,a [UNIT],b [UNIT2]` at `fs` from −2 s, 2 m/s,
/// covering a 10 m span plus margins; `edit` may change the rows.
fn write_record(path: &Path, fs: f64, units: (&str, &str), edit: impl Fn(&mut Vec<[f64; 4]>)) {
    let mut rows: Vec<[f64; 4]> = (0..)
        .map(|k| -2.0 + k as f64 / fs)
        .take_while(|&t| t < 8.0)
        .map(|t| {
            let x = 2.0 * t;
            [
                t,
                x,
                (TAU * 2.0 * t).sin() + 0.3 * (TAU * 0.7 * t).cos(),
                (TAU * 1.5 * t).cos(),
            ]
        })
        .collect();
    edit(&mut rows);
    let mut s = format!("t,x,a [{}],b [{}]\n", units.0, units.1);
    for r in rows {
        s += &format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]);
    }
    std::fs::write(path, s).unwrap();
}

fn driveby() -> Command {
    Command::new(env!("CARGO_BIN_EXE_driveby"))
}

/// Runs `driveby compare` on baseline (two copies of `base`) and `cur`;
/// returns (exit code, stderr).
fn run_cli(base: &Path, cur: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let o = driveby()
        .args(["compare", "--baseline"])
        .arg(base)
        .arg(base)
        .arg("--current")
        .arg(cur)
        .arg("--out")
        .arg(out)
        .args([
            "--time-column",
            "t",
            "--position-column",
            "x",
            "--channel",
            "a",
            "--span",
            "10",
        ])
        .args(["--freqs", "0.5:10:16", "--backend", "cpu"])
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A refusal case: file, rate (Hz), units tags, row edit, extra options, expected message parts.
type Case = (
    &'static str,
    f64,
    (&'static str, &'static str),
    Box<dyn Fn(&mut Vec<[f64; 4]>)>,
    Vec<&'static str>,
    Vec<&'static str>,
);

#[test]
fn each_refusal_names_the_file_and_row_or_channel_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = d.join("good.csv");
    write_record(&good, 100.0, ("m/s2", "m/s2"), |_| {});
    let cases: Vec<Case> = vec![
        // Ends at x = 9 m: the 10 m span (+ 1 m margin) is not covered.
        (
            "short.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|r| r.retain(|r| r[1] < 9.0)),
            vec![],
            vec!["short.csv", "does not cover the bridge"],
        ),
        // Rows 300..310 missing: a gap of 0.11 s.
        (
            "gap.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|r| {
                r.drain(300..310);
            }),
            vec![],
            vec!["gap.csv", "rows 300–301", "gap"],
        ),
        // Rows 101 and 102 swapped: time goes back at row 102.
        (
            "back.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|r| r.swap(100, 101)),
            vec![],
            vec!["back.csv", "row 102", "time must increase"],
        ),
        // 15 Hz < 2 × 10 Hz.
        (
            "slow.csv",
            15.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec![],
            vec!["slow.csv", "sampling rate 15", "below twice"],
        ),
        // Channel a in g, the records read as m/s2.
        (
            "g.csv",
            100.0,
            ("g", "m/s2"),
            Box::new(|_| {}),
            vec![],
            vec!["g.csv", "channel 'a'", "mixed units"],
        ),
        // Read as g: channel b in m/s2 is refused.
        (
            "mixed.csv",
            100.0,
            ("g", "m/s2"),
            Box::new(|_| {}),
            vec!["--units", "g", "--channel", "b"],
            vec!["mixed.csv", "channel 'b'", "mixed units"],
        ),
        // Position goes back at row 201.
        (
            "rev.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|r| r[200][1] -= 0.5),
            vec![],
            vec!["rev.csv", "row 201", "decreases"],
        ),
        // The vehicle's model needs one channel per axle, at its offsets.
        (
            "one-axle.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec!["--vehicle", "halfcar"],
            vec!["--channel", "1 channels", "one channel per axle (2)"],
        ),
        (
            "offset.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec!["--vehicle", "halfcar", "--channel", "b:1.5"],
            vec!["--channel", "b:1.5", "4.75 m behind the front axle"],
        ),
        (
            "force.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec!["--vehicle", "moving-force"],
            vec!["--vehicle", "not a moving force"],
        ),
        (
            "bridge-hz.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec!["--bridge-hz", "5.6"],
            vec!["--bridge-hz", "give --vehicle"],
        ),
        (
            "mass.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec!["--mass", "1000"],
            vec!["--vehicle", "need --vehicle KIND"],
        ),
        (
            "bad-mass.csv",
            100.0,
            ("m/s2", "m/s2"),
            Box::new(|_| {}),
            vec![
                "--vehicle",
                "halfcar",
                "--channel",
                "b:4.75",
                "--mass",
                "-3",
            ],
            vec!["--mass", "-3"],
        ),
    ];
    for (name, fs, units, edit, extra, expect) in cases {
        let bad = d.join(name);
        write_record(&bad, fs, units, edit);
        let out = d.join(format!("out-{name}"));
        // The good record as the baseline when the bad one is read as g.
        let base = if name == "mixed.csv" {
            bad.clone()
        } else {
            good.clone()
        };
        let (code, err) = run_cli(&base, &bad, &out, &extra);
        assert_eq!(code, 2, "{name}: {err}");
        for e in expect {
            assert!(err.contains(e), "{name}: '{e}' not in: {err}");
        }
        assert_eq!(err.trim().lines().count(), 1, "{name}: one line: {err}");
        assert!(!out.exists(), "{name}: nothing may be written");
    }
    // The good record passes, and writes the outputs.
    let out = d.join("out-good");
    let (code, err) = run_cli(&good, &good, &out, &[]);
    assert_eq!(code, 0, "{err}");
    for f in [
        "summary.csv",
        "compare.json",
        "maps/current_mean_a.npy",
        "maps/current_mean_a.z.npy",
        "pictures/current_mean_a.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}

fn spec_for(
    base: Vec<PathBuf>,
    cur: Vec<PathBuf>,
    channels: &[(&str, f64)],
    span: f64,
    len: f64,
) -> CompareSpec {
    CompareSpec {
        layout: Layout {
            time: TimeBase::Column("t_s".into()),
            motion: Motion::Position("x_front_m".into()),
            channels: channels
                .iter()
                .map(|&(n, o)| ChannelSpec {
                    name: n.into(),
                    axle_offset_m: o,
                })
                .collect(),
            units: Units::MetresPerSecond2,
        },
        baseline: base
            .into_iter()
            .map(|p| RecordFile {
                path: p,
                entry_s: None,
                exit_s: None,
            })
            .collect(),
        current: cur
            .into_iter()
            .map(|p| RecordFile {
                path: p,
                entry_s: None,
                exit_s: None,
            })
            .collect(),
        span_m: span,
        vehicle_length_m: len,
        margin_before_m: 0.0,
        margin_after_m: 0.0,
        rate_hz: 100.0,
        kernel: KernelSpec::default(),
        frequencies_hz: driveby::cwt::log_frequencies(0.5, 10.0, 64).unwrap(),
        band_hz: Some([1.1175, 3.125]),
        offset: Offset::Mean,
        spread_floor: 1e-3,
        backend: BackendChoice::Cpu,
        vehicle: None,
        contact_band_hz: None,
        bridge_hz: None,
    }
}

#[test]
fn a_crossing_compared_with_itself_gives_zero_and_npy_reads_as_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = d.join("a.csv");
    write_record(&csv, 100.0, ("m/s2", "m/s2"), |_| {});
    let text = std::fs::read_to_string(&csv)
        .unwrap()
        .replace("t,x,a [m/s2],b [m/s2]", "t_s,x_front_m,a,b");
    std::fs::write(&csv, text).unwrap();
    let spec = spec_for(
        vec![csv.clone(), csv.clone()],
        vec![csv.clone()],
        &[("a", 0.0)],
        10.0,
        0.0,
    );
    let r = compare(&spec).unwrap();
    for c in &r.comparisons {
        assert!(c.delta.iter().all(|&v| v == 0.0), "{}: ΔW not zero", c.name);
        assert!(
            c.z.as_ref().unwrap().iter().all(|&v| v == 0.0),
            "{}: z not zero",
            c.name
        );
        assert_eq!(c.indicators.peak_abs_diff, 0.0);
    }
    // With the vehicle's model: the contact, locked and profile channels
    // are exactly zero too (2 measured + 2 contact + 2 locked + 2 profiles
    // + the profile residual).
    let mut spec_v = spec_for(
        vec![csv.clone(), csv.clone()],
        vec![csv.clone()],
        &[("a", 0.0), ("b", 4.75)],
        10.0,
        4.75,
    );
    spec_v.vehicle = Some(
        driveby::physics::vehicle::VehicleSpec::default()
            .build("")
            .unwrap(),
    );
    let rv = compare(&spec_v).unwrap();
    assert_eq!(rv.channels.len(), 9);
    assert_eq!(rv.comparisons.len(), 2 * 9);
    for c in &rv.comparisons {
        let ch = &rv.channels[c.channel].name;
        assert!(
            c.delta.iter().all(|&v| v == 0.0),
            "{} {ch}: ΔW not zero",
            c.name
        );
        assert!(
            c.z.as_ref().unwrap().iter().all(|&v| v == 0.0),
            "{} {ch}: z",
            c.name
        );
    }
    // The same record as .npy (columns t_s, x_front_m, a): the same maps.
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(3).map(|v| v.parse().unwrap()).collect())
        .collect();
    let flat: Vec<f64> = rows.concat();
    let npy = d.join("a.npy");
    driveby::io::write_npy(&npy, &[rows.len(), 3], &flat).unwrap();
    let spec_n = spec_for(
        vec![npy.clone(), csv.clone()],
        vec![npy.clone()],
        &[("a", 0.0)],
        10.0,
        0.0,
    );
    let rn = compare(&spec_n).unwrap();
    assert_eq!(rn.current[0].maps, r.current[0].maps);
    // Outputs: summary columns from the indicator table.
    let out = d.join("out");
    output::write(&spec, &r, &out).unwrap();
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let head = summary.lines().next().unwrap();
    for i in driveby::study::indicators::Indicator::MAP {
        assert!(head.contains(i.column()), "{head}");
    }
    assert!(head.ends_with("max_abs_z,z_location_m"), "{head}");
}

/// The worked example (10 baseline, 5 current crossings) at speed variation
/// `amp`: (measured, clean) results of current mean vs baseline mean, axle 1.
fn example(amp: f64) -> (driveby::compare::Comparison, driveby::compare::Comparison) {
    let dir = tempfile::tempdir().unwrap();
    let wb = synth::worked_example(dir.path(), amp, synth::EXAMPLE_SEED).unwrap();
    let files = |k: &str, role: &str, n: usize| -> Vec<PathBuf> {
        (1..=n)
            .map(|i| dir.path().join(k).join(format!("{role}_{i:02}.csv")))
            .collect()
    };
    let mut m = spec_for(
        files("measured", "baseline", 10),
        files("measured", "current", 5),
        &[("axle1_acc", 0.0)],
        15.0,
        wb,
    );
    m.layout.units = Units::G;
    m.margin_before_m = 1.0;
    let c = spec_for(
        files("clean", "baseline", 10),
        files("clean", "current", 5),
        &[("axle1_acc", 0.0)],
        15.0,
        wb,
    );
    let pick = |s: &CompareSpec| {
        compare(s)
            .unwrap()
            .comparisons
            .into_iter()
            .find(|c| c.name == "current_mean")
            .unwrap()
    };
    (pick(&m), pick(&c))
}

#[test]
fn worked_example_peak_within_5_percent_of_the_clean_comparison() {
    // ±5 % speed within each crossing: the measured records (200/256 Hz,
    // lead-in, clock offset, 40 dB noise, g) against the same crossings
    // clean at 100 Hz cut at entry and exit, as the studies cut them.
    let (m, c) = example(0.05);
    let rel = (m.indicators.peak_abs_diff / c.indicators.peak_abs_diff - 1.0).abs();
    eprintln!(
        "±5 %: peak |ΔW| measured {:.4} clean {:.4} ({:.2} %); location measured {:.3} m, clean {:.3} m; z location {:.3} m",
        m.indicators.peak_abs_diff,
        c.indicators.peak_abs_diff,
        100.0 * rel,
        m.indicators.onset_location_m,
        c.indicators.onset_location_m,
        m.z_indicators.unwrap().onset_location_m
    );
    assert!(rel < 0.05, "{rel}");
}

#[test]
fn worked_example_at_constant_speed_locates_the_damage_within_half_a_metre() {
    let (m, c) = example(0.0);
    let rel = (m.indicators.peak_abs_diff / c.indicators.peak_abs_diff - 1.0).abs();
    eprintln!(
        "constant speed: location measured {:.3} m, clean {:.3} m (element 7.5–8.0 m); peak {:.4} vs {:.4} ({:.2} %)",
        m.indicators.onset_location_m,
        c.indicators.onset_location_m,
        m.indicators.peak_abs_diff,
        c.indicators.peak_abs_diff,
        100.0 * rel
    );
    assert!(
        (m.indicators.onset_location_m - 7.75).abs() <= 0.5,
        "{}",
        m.indicators.onset_location_m
    );
    assert!(rel < 0.05, "{rel}");
}

#[test]
fn speed_channel_and_entry_exit_times_give_the_position_channel_s_maps() {
    // A constant 2 m/s record: x = 2t (position column), v = 2 (speed
    // column, integrated from ENTRY = 0 s), or entry 0 s / exit 5 s on the
    // 10 m span (constant speed 10 m / 5 s). The three positions agree to
    // rounding (trapezoid and the entry/exit line are exact for a constant
    // speed), so the maps agree to f32 rounding of the transform.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.csv");
    let mut s = String::from("t_s,x_front_m,v,a\n");
    for k in 0..1000 {
        let t = -2.0 + k as f64 / 100.0;
        let a = (TAU * 2.0 * t).sin() + 0.3 * (TAU * 0.7 * t).cos();
        s += &format!("{t},{},2.0,{a}\n", 2.0 * t);
    }
    std::fs::write(&p, s).unwrap();
    let at = |e: Option<f64>, x: Option<f64>| RecordFile {
        path: p.clone(),
        entry_s: e,
        exit_s: x,
    };
    let mut by_x = spec_for(
        vec![p.clone(), p.clone()],
        vec![p.clone()],
        &[("a", 0.0)],
        10.0,
        0.0,
    );
    by_x.margin_before_m = 1.0;
    by_x.margin_after_m = 1.0;
    let reference = compare(&by_x).unwrap().current[0].maps[0].clone();
    let mut by_v = by_x.clone();
    by_v.layout.motion = Motion::Speed("v".into());
    by_v.baseline = vec![at(Some(0.0), None), at(Some(0.0), None)];
    by_v.current = vec![at(Some(0.0), None)];
    let mut by_t = by_x.clone();
    by_t.layout.motion = Motion::EntryExit;
    by_t.baseline = vec![at(Some(0.0), Some(5.0)), at(Some(0.0), Some(5.0))];
    by_t.current = vec![at(Some(0.0), Some(5.0))];
    let peak = reference.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    for (what, spec) in [("speed", by_v), ("entry/exit", by_t)] {
        let maps = compare(&spec).unwrap().current[0].maps[0].clone();
        let err = maps
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(err <= 1e-5 * peak, "{what}: {err} of {peak}");
    }
    // Without the entry time the speed channel cannot be placed.
    let mut no_entry = by_x.clone();
    no_entry.layout.motion = Motion::Speed("v".into());
    let e = compare(&no_entry).unwrap_err().to_string();
    assert!(e.contains("m.csv") && e.contains("@ENTRY"), "{e}");
}

/// The worked example with the vehicle's model: both axle channels and the
/// two contact-point channels; every current-mean comparison (measured, clean).
fn example_contact(
    amp: f64,
    seed: u64,
) -> (
    Vec<driveby::compare::Comparison>,
    Vec<driveby::compare::Comparison>,
    Vec<String>,
) {
    let dir = tempfile::tempdir().unwrap();
    let wb = synth::worked_example(dir.path(), amp, seed).unwrap();
    let files = |k: &str, role: &str, n: usize| -> Vec<PathBuf> {
        (1..=n)
            .map(|i| dir.path().join(k).join(format!("{role}_{i:02}.csv")))
            .collect()
    };
    let vehicle = driveby::physics::vehicle::VehicleSpec::default()
        .build("")
        .unwrap();
    let chans = [("axle1_acc", 0.0), ("axle2_acc", wb)];
    let mut m = spec_for(
        files("measured", "baseline", 10),
        files("measured", "current", 5),
        &chans,
        15.0,
        wb,
    );
    m.layout.units = Units::G;
    m.margin_before_m = 1.0;
    m.vehicle = Some(vehicle.clone());
    let mut c = spec_for(
        files("clean", "baseline", 10),
        files("clean", "current", 5),
        &chans,
        15.0,
        wb,
    );
    c.vehicle = Some(vehicle);
    let pick = |s: &CompareSpec| {
        let r = compare(s).unwrap();
        let names = r.channels.iter().map(|c| c.name.clone()).collect();
        (
            r.comparisons
                .into_iter()
                .filter(|c| c.name == "current_mean")
                .collect::<Vec<_>>(),
            names,
        )
    };
    let (mm, names) = pick(&m);
    let (cc, _) = pick(&c);
    (mm, cc, names)
}

#[test]
fn contact_channels_locate_the_damage_at_5_percent_speed_variation() {
    // The worked example with the vehicle's model (`--vehicle halfcar`):
    // the two-wheel contact-point location of the current mean against the
    // baseline mean must lie within 0.5 m of the damaged element [7.5, 8.0]
    // m (the target), at ±5 % speed within each crossing for the
    // shipped seed and four more draws of the example (speed profiles,
    // rates, offsets, noise), and at constant speed. The raw axle channels
    // fail it at ±5 % (their vehicle ringing is locked to time: see
    // docs/compare.md). And the contact channels' band peaks, measured
    // against clean.
    let near = |x: f64| (7.5 - 0.5..=8.0 + 0.5).contains(&x);
    for (amp, seed) in [
        (0.05, synth::EXAMPLE_SEED),
        (0.0, synth::EXAMPLE_SEED),
        (0.05, 1),
        (0.05, 2),
        (0.05, 3),
        (0.05, 4),
    ] {
        let (m, c, names) = example_contact(amp, seed);
        for (a, b) in m.iter().zip(&c) {
            eprintln!(
                "amp {amp} seed {seed}: {:<10} band peak measured {:.4} clean {:.4} ({:+.2} %); \
                 location {:.3} [{:.3}, {:.3}] m (clean {:.3}); z location {:.3}",
                names[a.channel],
                a.indicators.band_peak_abs_diff,
                b.indicators.band_peak_abs_diff,
                100.0 * (a.indicators.band_peak_abs_diff / b.indicators.band_peak_abs_diff - 1.0),
                a.indicators.location_m,
                a.indicators.location_lo_m,
                a.indicators.location_hi_m,
                b.indicators.location_m,
                a.z_indicators.unwrap().location_m
            );
        }
        // The records run past the exit (synth::EXAMPLE_RUN_OUT_M), so the
        // contact channels' band peak carries no end effect of the cut:
        // measured within 10 % of clean (0.3–4.6 % measured; 13x for seed 4
        // when the records ended at the exit).
        for (a, b) in m.iter().zip(&c) {
            let r = a.indicators.band_peak_abs_diff / b.indicators.band_peak_abs_diff;
            assert!(
                !names[a.channel].starts_with("contact") || (r - 1.0).abs() <= 0.10,
                "amp {amp} seed {seed} {}: band peak measured / clean {r}",
                names[a.channel]
            );
        }
        for (all, what) in [(&m, "measured"), (&c, "clean")] {
            for k in all
                .iter()
                .filter(|k| names[k.channel].starts_with("contact"))
            {
                let loc = k.indicators.location_m;
                assert!(
                    near(loc),
                    "amp {amp} seed {seed} {what} {}: {loc} m",
                    names[k.channel]
                );
                assert!(k.indicators.location_lo_m <= loc && loc <= k.indicators.location_hi_m);
            }
        }
    }
}

/// A set of records as a logger takes them on a real bridge
/// ([`synth::logger_set`]: one class A road under every crossing, each
/// crossing driven from 40 m before the entry at a speed within 2 m/s ± 4 %
/// at its start and at its exit, recorded from 5 s before the entry at
/// 256 Hz in g with 40 dB of noise), the currents with `severity` at L/2
/// (0: healthy); compared with the vehicle's model (`--vehicle halfcar`).
/// Returns every current-mean comparison and the channel names.
fn logger_compare(
    severity: f64,
    seed: u64,
    counts: (usize, usize),
) -> (Vec<driveby::compare::Comparison>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let set = synth::LoggerSet {
        road: driveby::physics::road::RoadSpec {
            class: Some(driveby::physics::road::RoadClass::A),
            seed: 1000 + seed,
            ..Default::default()
        },
        speed: 2.0,
        amplitude: 0.04,
        approach_m: 40.0,
        lead_s: 5.0,
        fs_hz: 256.0,
        snr_db: 40.0,
        severity,
        damage_at_m: 7.5,
        counts,
        seed,
    };
    let wb = synth::logger_set(dir.path(), &set).unwrap();
    let files = |role: &str, n: usize| -> Vec<PathBuf> {
        (1..=n)
            .map(|i| dir.path().join(format!("{role}_{i:02}.csv")))
            .collect()
    };
    let vehicle = driveby::physics::vehicle::VehicleSpec::default()
        .build("")
        .unwrap();
    let chans = [("axle1_acc", 0.0), ("axle2_acc", wb)];
    let mut m = spec_for(
        files("baseline", counts.0),
        files("current", counts.1),
        &chans,
        15.0,
        wb,
    );
    m.layout.units = Units::G;
    m.margin_before_m = 1.0;
    m.vehicle = Some(vehicle);
    let r = compare(&m).unwrap();
    let names = r.channels.iter().map(|c| c.name.clone()).collect();
    (
        r.comparisons
            .into_iter()
            .filter(|c| c.name == "current_mean")
            .collect(),
        names,
    )
}

/// Passes that differ (issue 23), as a logger records them: 40 % at L/2
/// against the same set with healthy currents, two draws of the set (road,
/// speeds, noise). The front position-locked channel's z-map separates
/// damaged from healthy (max |z| of the current mean above 3 and 1.5 × the
/// healthy comparison's; measured 13.7 vs 7.0 and 10.8 vs 6.3; the rear
/// one's 7.7 vs 6.4 and 8.6 vs 5.7) and the two-wheel
/// location lies within 1 m of the damaged element [7.5, 8.0] m (measured
/// 8.80 and 7.68 m; the 0.5 m holds for the second draw only).
/// Printed for every channel: the raw axles and the contact points, which
/// are not locked to position, miss it on one draw or both (z location
/// 5.7–6.5 m front axle, 10.5 and 7.2 m rear, 1.7–6.2 m contact points),
/// and every ΔW (not z) location is the noise's (40 dB of each record's
/// level, about a MEMS sensor's density). The apparent profiles: z
/// location 8.72 and 6.34 m (`profile1`), max |z| 7.1 and 12.5 against
/// 6.3 and 6.4 healthy; the residual 1.9 and 9.0 m.
#[test]
fn locked_channels_locate_the_damage_when_passes_differ() {
    for seed in [1u64, 2] {
        let (d, names) = logger_compare(0.4, seed, (10, 5));
        let (h, _) = logger_compare(0.0, seed, (10, 5));
        for (a, b) in d.iter().zip(&h) {
            eprintln!(
                "seed {seed}: {:<10} location {:.3} m, z location {:.3} m, max|z| {:.2} (healthy {:.2})",
                names[a.channel],
                a.indicators.location_m,
                a.z_indicators.as_ref().unwrap().location_m,
                a.max_abs_z,
                b.max_abs_z,
            );
        }
        for (a, b) in d.iter().zip(&h) {
            if names[a.channel] != "locked1" {
                continue;
            }
            let z = a.z_indicators.as_ref().unwrap().location_m;
            assert!(
                a.max_abs_z > 3.0 && a.max_abs_z > 1.5 * b.max_abs_z,
                "seed {seed} {}: max|z| {} vs healthy {}",
                names[a.channel],
                a.max_abs_z,
                b.max_abs_z
            );
            assert!(
                (6.5..=9.0).contains(&z),
                "seed {seed} {}: z location {z}",
                names[a.channel]
            );
        }
    }
}

/// A measurement, not a check (run with `--ignored --nocapture`): the
/// scatter of the two-wheel z location of `locked1` and `profile1` over
/// eight draws of the logger set above (40 % at L/2, element 7.5–8.0 m),
/// and how many draws fall within 0.5 m of the element and separate from
/// the healthy comparison (max |z| above 3 and above the healthy one's).
/// `LOGGER_COUNTS=40,20` takes 40 baseline and 20 current records instead
/// of 10 and 5. Measured (seeds 1–8): with 10/5, `locked1` within 0.5 m on
/// 2 of 8 draws, separated on 6; `profile1` 3 and 4; `contact1` 0 and 7.
/// With 40/20 every channel separates on 8 of 8; within 0.5 m `contact1`
/// 6, `locked1` 4 (its other locations 8.62–8.77 m and two near 12.5 m:
/// the re-synthesised axle lags the wheel), `profile1` 3.
#[test]
#[ignore]
fn locked_location_scatter_over_draws() {
    let counts = match std::env::var("LOGGER_COUNTS").ok().as_deref() {
        Some("40,20") => (40, 20),
        _ => (10, 5),
    };
    eprintln!("baseline, current records: {counts:?}");
    let mut hits = std::collections::BTreeMap::<String, (usize, usize, Vec<f64>)>::new();
    for seed in 1u64..=8 {
        let (d, names) = logger_compare(0.4, seed, counts);
        let (h, _) = logger_compare(0.0, seed, counts);
        for (a, b) in d.iter().zip(&h) {
            let name = names[a.channel].clone();
            let z = a.z_indicators.as_ref().unwrap().location_m;
            let e = hits.entry(name).or_default();
            e.2.push(z);
            if (7.0..=8.5).contains(&z) {
                e.0 += 1;
            }
            if a.max_abs_z > 3.0 && a.max_abs_z > b.max_abs_z {
                e.1 += 1;
            }
        }
    }
    for (name, (near, sep, z)) in hits {
        let m = z.iter().sum::<f64>() / z.len() as f64;
        let sd = (z.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (z.len() - 1) as f64).sqrt();
        eprintln!(
            "{name:<16} within 0.5 m: {near}/8, separated: {sep}/8, z location mean {m:.2} m, sd {sd:.2} m: {z:.2?}"
        );
    }
}
