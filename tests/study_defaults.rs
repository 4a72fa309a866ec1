//! What a study file leaves out (issue 29, from cargo-mutants over
//! `src/study/spec/schema.rs`): every default that docs/studies.md's
//! `[montecarlo]`, `[transform]` and `[output]` tables state, read from
//! those tables, against the plan of a study that omits the key. Serde
//! fills a missing table (the type's `Default`) and a missing key of a
//! given table (the field's `default = …` function) by different code, so
//! each table is taken both ways where the file may leave it out.

use driveby::cwt::{log_frequencies, Precision};
use driveby::study::indicators::Indicator;
use driveby::study::spec::{Pairing, Study};

/// docs/studies.md.
const DOCS: &str = include_str!("../docs/studies.md");

/// The default cell of `key`'s row in docs/studies.md's `` ### `[table]` ``
/// section, without its backticks (and a string's quotes).
fn documented(table: &str, key: &str) -> String {
    let head = format!("### `[{table}]`");
    let section = DOCS
        .split_once(&head)
        .unwrap_or_else(|| panic!("docs/studies.md has no {head}"))
        .1;
    let section = section.split("\n#").next().unwrap();
    let row = format!("| `{key}` |");
    let line = section
        .lines()
        .find(|l| l.starts_with(&row))
        .unwrap_or_else(|| panic!("docs/studies.md's [{table}] has no row {key}"));
    let cell = line.split('|').nth(2).unwrap().trim();
    cell.trim_matches('`').trim_matches('"').to_string()
}

/// A TOML value written as `text` (a default cell such as `["axle1"]`).
fn value(text: &str) -> toml::Value {
    format!("v = {text}")
        .parse::<toml::Table>()
        .map(|t| t["v"].clone())
        .unwrap_or_else(|e| panic!("`{text}` is not a TOML value: {e}"))
}

fn parse(text: &str) -> Study {
    Study::parse(text, "defaults").unwrap_or_else(|e| panic!("{text}\n: {e}"))
}

/// The 15 m bridge at 2 m/s on a class A road.
const BASE: &str = "[base]\nbridge = \"15\"\nspeed = 2.0\nroad = \"A\"\n";

/// `[montecarlo]` with only what it needs (runs, seed, and noise, which a
/// paired study requires): every other key at its documented default.
#[test]
fn montecarlo_defaults_are_the_documented_ones() {
    let s = parse(&format!(
        "{BASE}[montecarlo]\nruns = 2\nseed = 1\nsnr-db = 40.0\n"
    ));
    let mc = s.montecarlo.expect("a Monte-Carlo study");
    assert_eq!(documented("montecarlo", "pairing"), "paired");
    assert_eq!(mc.pairing, Pairing::Paired);
    let pfa: f64 = documented("montecarlo", "false-alarm").parse().unwrap();
    assert_eq!((pfa, mc.false_alarm), (0.05, 0.05));
    let ind = Indicator::parse(&documented("montecarlo", "indicator"), "docs").unwrap();
    assert_eq!(mc.indicators, [ind]);
    assert_eq!(ind, Indicator::BandPeakAbsDiff);
    let k: usize = documented("montecarlo", "passes").parse().unwrap();
    assert_eq!(mc.passes, [k]);
    let jitter: f64 = documented("montecarlo", "speed-jitter").parse().unwrap();
    assert_eq!(mc.speed_jitter, jitter);
    let b: usize = documented("montecarlo", "bootstrap").parse().unwrap();
    assert_eq!(mc.bootstrap, b);
    let bound: bool = documented("montecarlo", "bound").parse().unwrap();
    assert_eq!(mc.bound, bound);
    assert_eq!(
        documented("montecarlo", "[montecarlo.variability]"),
        "all off"
    );
    assert!(!mc.variability.any());
    assert_eq!(mc.noise_rms, None);
}

/// Studies of `[base]` alone and of `[base]` with `table` (a table given
/// with one key), each with its text for the messages: the table absent
/// and the table given without the keys under test.
fn absent_and_given(table: &str) -> [(String, Study); 2] {
    [BASE.to_string(), format!("{BASE}{table}")].map(|text| {
        let s = parse(&text);
        (text, s)
    })
}

/// `[transform]` absent, and given with only `band-hz`.
#[test]
fn transform_defaults_are_the_documented_ones() {
    let p: u32 = documented("transform", "precision").parse().unwrap();
    let f = value(&documented("transform", "frequencies"));
    let (lo, hi, n) = (
        f["min"].as_float().unwrap(),
        f["max"].as_float().unwrap(),
        f["count"].as_integer().unwrap() as usize,
    );
    assert_eq!(documented("transform", "scales"), "—");
    let normalize: bool = documented("transform", "normalize").parse().unwrap();
    assert!(normalize);
    // The band comes from the vehicle when not given.
    assert_eq!(documented("transform", "band-hz"), "vehicle");
    for (text, s) in absent_and_given("[transform]\nband-hz = [1.0, 3.0]\n") {
        assert_eq!(
            s.kernel.wavelet.name(),
            documented("transform", "wavelet"),
            "{text}"
        );
        assert_eq!(s.kernel.precision.get(), p);
        assert_eq!(s.kernel.precision, Precision::DEFAULT);
        assert_eq!(s.frequencies, log_frequencies(lo, hi, n).unwrap(), "{text}");
        assert_eq!(s.explicit_scales, None);
        assert_eq!(s.normalize, normalize, "{text}");
    }
    assert_eq!(parse(BASE).band_hz, None);
}

/// `[output]` absent, and given with only `profile-highpass`.
#[test]
fn output_defaults_are_the_documented_ones() {
    let channels: Vec<String> = value(&documented("output", "channels"))
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(channels, ["axle1"]);
    let flag = |key: &str| -> bool { documented("output", key).parse().unwrap() };
    assert_eq!((flag("maps"), flag("pictures")), (true, true));
    assert_eq!(documented("output", "[[output.heatmap]]"), "none");
    for (text, s) in absent_and_given("[output]\nprofile-highpass = 0.05\n") {
        let names: Vec<&str> = s.channels.iter().map(|c| c.name()).collect();
        assert_eq!(names, channels, "{text}");
        assert_eq!(s.output.channels, channels, "{text}");
        assert_eq!(
            (s.output.maps, s.output.coefficient_maps, s.output.pictures),
            (flag("maps"), flag("coefficient-maps"), flag("pictures")),
            "{text}"
        );
        assert_eq!(s.output.x_axis, documented("output", "x-axis"), "{text}");
        assert!(s.output.heatmap.is_empty());
    }
    assert_eq!(parse(BASE).output.profile_highpass, None);
}

/// A heatmap's indicator: `peak_abs_diff` unless named (docs/studies.md's
/// `[[output.heatmap]]` row), and the one named when it is.
#[test]
fn heatmap_indicator_default_and_named() {
    let heat = |extra: &str| {
        parse(&format!(
            "{BASE}[sweep]\nspeed = [1.0, 2.0]\nseverity = [0.1, 0.2]\n\
             [[output.heatmap]]\nx = \"speed\"\ny = \"severity\"\n{extra}"
        ))
        .output
        .heatmap[0]
            .indicator
    };
    assert!(DOCS.contains("`indicator` (default `peak_abs_diff`)"));
    assert_eq!(heat(""), Indicator::PeakAbsDiff);
    assert_eq!(heat("indicator = \"onset_time_s\"\n"), Indicator::OnsetTime);
}
