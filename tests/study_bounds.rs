//! Every bounded key of a study file at its bounds (issue 29, from
//! cargo-mutants over `src/study/spec/`): `[montecarlo]`,
//! `[montecarlo.variability]` and the rules between its keys, `[output]`,
//! `[transform]`, the study name and the `[base]` keys `Params::resolve`
//! bounds. Each end of an allowed range is accepted (landing in the plan)
//! and the value one step outside is refused with an error that names the
//! key, so a bound that moves, or a check that is dropped, fails here. The
//! ranges are the ones docs/studies.md gives.

use driveby::cwt::{log_frequencies, Precision};
use driveby::physics::beam::MAX_ELEMENTS;
use driveby::physics::limits::SPEED_RANGE;
use driveby::physics::road::MAX_TRACK;
use driveby::study::spec::plan::MAX_NAME_LEN;
use driveby::study::spec::variability::{VariabilityPlan, MAX_TRAFFIC_GAP, MAX_WANDER};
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
        "{BASE}road = \"A\"\n[montecarlo]\n{}\n\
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
    refusal(study(lines), &format!("{lines:?}"), key);
}

/// The error text of `r`, which must be a refusal naming `key`; `what`
/// is the input, for the panic messages.
fn refusal<T>(r: Result<T, String>, what: &str, key: &str) -> String {
    match r {
        Ok(_) => panic!("{what}: accepted"),
        Err(e) => {
            assert!(e.contains(key), "{what}: `{e}` does not name {key}");
            e
        }
    }
}

/// `[base]`'s first lines in every study here: the paper's 15 m bridge at 2 m/s.
const BASE: &str = "[base]\nbridge = \"15\"\nspeed = 2.0\n";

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
        refusal(
            out(&["channels = [\"profile1\"]", bad]),
            bad,
            "output.profile-highpass",
        );
    }
    assert!(out(&["x-axis = \"position\""]).is_ok());
    assert!(out(&["x-axis = \"time\""]).is_ok());
    refusal(out(&["x-axis = \"distance\""]), "distance", "output.x-axis");
    refusal(out(&["channels = []"]), "no channel", "output.channels");
}

/// The scenario's validated `[montecarlo.variability]` for a table of
/// `lines` (cargo-mutants' spec/variability.rs), or the error's text.
fn variability(lines: &[&str]) -> Result<VariabilityPlan, String> {
    let text = format!(
        "{BASE}road = \"A\"\n[montecarlo]\nruns = 2\nseed = 1\n\
         snr-db = 40.0\n[montecarlo.variability]\n{}\n",
        lines.join("\n")
    );
    Study::parse(&text, "bounds")
        .map(|s| s.scenarios[0].variability.clone())
        .map_err(|e| e.to_string())
}

/// `lines` are refused with an error naming `montecarlo.variability.KEY`.
fn refused_variability(lines: &[&str], key: &str) {
    let key = format!("montecarlo.variability.{key}");
    refusal(variability(lines), &format!("{lines:?}"), &key);
}

/// Every spread key of `[montecarlo.variability]` at 0 and at its
/// largest value (docs/studies.md) lands in its own field of the plan,
/// and one step outside either end, NaN or infinity, is refused with the
/// key named. `temperature-ref = 50` keeps a 30 °C range above freezing.
#[test]
fn variability_spreads() {
    type Field = fn(&VariabilityPlan) -> f64;
    let rows: [(&str, f64, Field); 12] = [
        ("speed-jitter", 5.0, |p| p.speed_jitter),
        ("speed-campaign", 5.0, |p| p.speed_campaign),
        ("speed-change", 0.1, |p| p.speed_change.pass),
        ("speed-change-campaign", 0.1, |p| p.speed_change.campaign),
        ("mass", 0.2, |p| p.mass.pass),
        ("mass-campaign", 0.2, |p| p.mass.campaign),
        ("inertia", 0.2, |p| p.inertia.pass),
        ("inertia-campaign", 0.2, |p| p.inertia.campaign),
        ("wander", MAX_WANDER, |p| p.wander.pass),
        ("wander-campaign", MAX_WANDER, |p| p.wander.campaign),
        ("temperature", 30.0, |p| p.temperature.pass),
        ("temperature-campaign", 30.0, |p| p.temperature.campaign),
    ];
    let none = variability(&[]).unwrap();
    assert!(!none.any(), "no source: {none:?}");
    for (key, max, field) in rows {
        let t0 = "temperature-ref = 50.0";
        for x in [0.0, max / 3.0, max] {
            let line = format!("{key} = {x:?}");
            let p = variability(&[&line, t0]).unwrap_or_else(|e| panic!("{line}: {e}"));
            assert_eq!(field(&p), x, "{line}");
            assert_eq!(p.any(), x > 0.0, "{line}: any()");
            // No other field moved.
            for (other, _, f) in rows {
                if other != key {
                    assert_eq!(f(&p), 0.0, "{line}: {other}");
                }
            }
        }
        for bad in [-max / 100.0, max * 1.01, f64::NAN, f64::INFINITY] {
            let line = format!("{key} = {}", toml_float(bad));
            refused_variability(&[&line, t0], key);
        }
    }
}

/// A float as TOML writes it (nan, inf).
fn toml_float(x: f64) -> String {
    match x {
        x if x.is_nan() => "nan".into(),
        x if x.is_infinite() => if x > 0.0 { "inf" } else { "-inf" }.into(),
        x => format!("{x:?}"),
    }
}

/// The rules between `[montecarlo.variability]` keys, each at its edge:
/// 3σ of the wheel-path wander within the road's track, the temperature
/// range above freezing, κ in [−0.02, 0.02] /°C without taking EJ below
/// half, T₀ in [0, 50] °C, and EJ(T) = EJ₀·(1 + κ(T − T₀)).
#[test]
fn variability_rules() {
    // 3 (wander + wander-campaign) = MAX_TRACK exactly is allowed.
    let c = MAX_TRACK / 3.0 - MAX_WANDER;
    assert_eq!(3.0 * (MAX_WANDER + c), MAX_TRACK);
    let w = format!("wander = {MAX_WANDER:?}");
    variability(&[&w, &format!("wander-campaign = {c:?}")]).unwrap();
    let over = format!("wander-campaign = {:?}", c + 0.01);
    refused_variability(&[&w, &over], "wander");

    // Default T0 = 10 °C: the range may reach down to just above 0 °C.
    let p = variability(&["temperature = 6.0", "temperature-campaign = 3.99"]).unwrap();
    assert_eq!(p.temperature_ref, 10.0);
    refused_variability(
        &["temperature = 6.0", "temperature-campaign = 4.0"],
        "temperature",
    );
    refused_variability(&["temperature = 10.0"], "temperature");
    // T0 bounds; with no temperature range any T0 in [0, 50].
    for t0 in [0.0, 50.0] {
        let p = variability(&[&format!("temperature-ref = {t0:?}")]).unwrap();
        assert_eq!(p.temperature_ref, t0);
    }
    for t0 in ["-0.5", "50.5", "nan"] {
        refused_variability(&[&format!("temperature-ref = {t0}")], "temperature-ref");
    }
    // κ bounds, default −0.004 /°C, and EJ above half: |κ| span = 0.5 allowed.
    assert_eq!(variability(&[]).unwrap().kappa, -0.004);
    for k in [-0.02, 0.02] {
        let p = variability(&[&format!("temperature-coefficient = {k:?}")]).unwrap();
        assert_eq!(p.kappa, k);
    }
    for k in ["-0.0201", "0.0201", "inf"] {
        refused_variability(
            &[&format!("temperature-coefficient = {k}")],
            "temperature-coefficient",
        );
    }
    let hot = ["temperature-ref = 50.0", "temperature-coefficient = 0.02"];
    variability(&[
        hot[0],
        hot[1],
        "temperature = 20.0",
        "temperature-campaign = 5.0",
    ])
    .unwrap();
    refused_variability(
        &[
            hot[0],
            hot[1],
            "temperature = 20.0",
            "temperature-campaign = 5.5",
        ],
        "temperature-coefficient",
    );
    let p = variability(&["temperature-ref = 12.0", "temperature-coefficient = -0.005"]).unwrap();
    assert_eq!(p.ej_factor(12.0), 1.0);
    assert_eq!(p.ej_factor(22.0), 1.0 - 0.005 * 10.0);
    assert_eq!(p.ej_factor(2.0), 1.0 + 0.005 * 10.0);
}

/// Other traffic: a probability in (0, 1] with a gap `[min, max]` within
/// ±MAX_TRAFFIC_GAP m, min ≤ max; its keys refused without it; its speed in
/// the crossing's range; the paper's truck by default.
#[test]
fn variability_traffic() {
    let gap = "traffic-gap = [-5.0, 10.0]";
    for p in [1e-9, 0.5, 1.0] {
        let plan = variability(&[&format!("traffic = {p:?}"), gap]).unwrap();
        let t = plan.traffic.as_ref().expect("traffic");
        assert_eq!((t.probability, t.gap, t.speed), (p, (-5.0, 10.0), None));
        assert_eq!(t.vehicle.name(), "halfcar");
        assert!(plan.any());
    }
    refused_variability(&["traffic = 1.01", gap], "traffic");
    refused_variability(&["traffic = -0.1", gap], "traffic");
    assert!(variability(&["traffic = 0.0"]).unwrap().traffic.is_none());
    for k in [gap, "traffic-vehicle = \"halfcar\"", "traffic-speed = 2.0"] {
        let name = k.split(' ').next().unwrap();
        refused_variability(&["traffic = 0.0", k], name);
        refused_variability(&[k], name);
    }
    refused_variability(&["traffic = 0.5"], "traffic-gap");
    let m = MAX_TRAFFIC_GAP;
    // The far end behind (how far ahead is bounded by the approach too:
    // spec::plan's rule).
    let far = format!("traffic-gap = [{:?}, {:?}]", -m, 1.0 - m);
    let plan = variability(&["traffic = 0.5", &far]).unwrap();
    assert_eq!(plan.traffic.unwrap().gap, (-m, 1.0 - m));
    let plan = variability(&["traffic = 0.5", "traffic-gap = [3.0, 3.0]"]).unwrap();
    assert_eq!(plan.traffic.unwrap().gap, (3.0, 3.0));
    for g in [
        "[3.0, 2.0]".to_string(),
        format!("[{:?}, 0.0]", -m - 0.5),
        format!("[0.0, {:?}]", m + 0.5),
        "[1.0]".into(),
        "[1.0, 2.0, 3.0]".into(),
        "[0.0, nan]".into(),
        "[-inf, 0.0]".into(),
    ] {
        let line = format!("traffic-gap = {g}");
        let r = variability(&["traffic = 0.5", &line]);
        let e = refusal(r, &line, "montecarlo.variability.traffic-gap");
        assert!(e.contains(&format!("±{m} m")), "{g}: {e}");
    }
    let (lo, hi) = SPEED_RANGE;
    // Behind the instrumented vehicle: at a crawl the other one covers
    // almost nothing in the approach.
    let behind = "traffic-gap = [-5.0, 0.0]";
    for c in [lo, hi] {
        let plan =
            variability(&["traffic = 0.5", behind, &format!("traffic-speed = {c:?}")]).unwrap();
        assert_eq!(plan.traffic.unwrap().speed, Some(c));
    }
    for c in [lo / 2.0, hi * 1.01] {
        refused_variability(
            &["traffic = 0.5", gap, &format!("traffic-speed = {c:?}")],
            "traffic-speed",
        );
    }
    let plan = variability(&["traffic = 0.5", gap, "traffic-vehicle = \"quarter-car\""]);
    match plan {
        Ok(p) => assert_eq!(p.traffic.unwrap().vehicle.name(), "quarter-car"),
        Err(e) => panic!("{e}"),
    }
    refused_variability(
        &["traffic = 0.5", gap, "traffic-vehicle = \"tank\""],
        "traffic-vehicle",
    );
}

/// A sensor model comes from a preset or from any one of its figures
/// alone (spec::variability's `explicit`): each `sensor-*` key without a
/// preset gives a sensor with that figure and the others at the bare
/// model's (no noise, no ADC, ±16 g, gravity sensed), a preset alone its
/// own figures, and no sensor key no sensor; a sensor counts in `any()`.
#[test]
fn sensor_keys_alone_make_a_sensor() {
    use driveby::study::sensor::{SensorModel, SensorPreset};
    let bare = SensorModel {
        density_ug: 0.0,
        corner_hz: 0.0,
        bits: 0,
        range_g: 16.0,
        gravity: true,
    };
    for (line, want) in [
        (
            "sensor-density = 30.0",
            SensorModel {
                density_ug: 30.0,
                ..bare
            },
        ),
        (
            "sensor-corner = 2.0",
            SensorModel {
                corner_hz: 2.0,
                ..bare
            },
        ),
        ("sensor-bits = 16", SensorModel { bits: 16, ..bare }),
        (
            "sensor-range = 4.0",
            SensorModel {
                range_g: 4.0,
                ..bare
            },
        ),
        (
            "sensor-gravity = false",
            SensorModel {
                gravity: false,
                ..bare
            },
        ),
        ("sensor = \"mems\"", SensorPreset::Mems.model()),
    ] {
        let v = variability(&[line]).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert_eq!(v.sensor, Some(want), "{line}");
        assert!(v.any(), "{line}");
    }
    let v = variability(&[]).unwrap();
    assert_eq!(v.sensor, None);
    assert!(!v.any());
}

/// A `[[case]]`'s `variability` table replaces the study's keys it sets
/// and keeps the others; its `speed-jitter` replaces `montecarlo.speed-jitter`.
#[test]
fn case_variability_overlays_the_study_table() {
    let text = format!(
        "{BASE}road = \"A\"\n[montecarlo]\nruns = 2\nseed = 1\n\
         snr-db = 40.0\nspeed-jitter = 0.25\n[montecarlo.variability]\nmass = 0.05\nwander = 0.1\n\
         [[case]]\nlabel = \"plain\"\n[[case]]\nlabel = \"heavy\"\n\
         variability = {{ mass = 0.15, speed-jitter = 1.0 }}\n"
    );
    let s = Study::parse(&text, "bounds").unwrap();
    let (a, b) = (&s.scenarios[0].variability, &s.scenarios[1].variability);
    assert_eq!(
        (a.mass.pass, a.wander.pass, a.speed_jitter),
        (0.05, 0.1, 0.25)
    );
    assert_eq!(
        (b.mass.pass, b.wander.pass, b.speed_jitter),
        (0.15, 0.1, 1.0)
    );
    let bad = text.replace("mass = 0.15", "mass = 0.5");
    let r = Study::parse(&bad, "bounds").map_err(|e| e.to_string());
    refusal(r, "a case's mass = 0.5", "montecarlo.variability.mass");
}

/// The study `name` (the default output folder): 1 to MAX_NAME_LEN ASCII
/// letters, digits, `-`, `_` or `.`, not `.` or `..`, at both ends.
#[test]
fn study_names() {
    let named = |name: &str| {
        let text = format!("name = \"{name}\"\n{BASE}");
        Study::parse(&text, "unnamed")
            .map(|s| s.name)
            .map_err(|e| e.to_string())
    };
    let longest = "n".repeat(MAX_NAME_LEN);
    for ok in ["a", "x.y-z_09", "..a", longest.as_str()] {
        assert_eq!(named(ok).as_deref(), Ok(ok));
    }
    let too_long = "n".repeat(MAX_NAME_LEN + 1);
    for bad in [
        "",
        ".",
        "..",
        "a/b",
        "a b",
        "é",
        "tab\\t",
        too_long.as_str(),
    ] {
        refusal(named(bad), &format!("{bad:?}"), "invalid name");
    }
    // Without a name, the default (the file's stem) is checked the same way.
    let e = Study::parse("[base]\nspeed = 2.0\n", "bad name").unwrap_err();
    assert!(e.to_string().contains("name"), "{e}");
}

/// Wheel-path wander needs a synthetic road class under the tested and the
/// reference crossing alike: either one smooth is refused.
#[test]
fn wander_needs_a_road_class_on_both_crossings() {
    let text = |base_road: &str, reference: &str| {
        format!(
            "{BASE}road = \"{base_road}\"\n{reference}\
             [montecarlo]\nruns = 2\nseed = 1\nsnr-db = 40.0\n[montecarlo.variability]\nwander = 0.1\n"
        )
    };
    let ok = Study::parse(&text("A", ""), "w").unwrap();
    assert_eq!(ok.scenarios[0].variability.wander.pass, 0.1);
    for (base_road, reference) in [
        ("A", "[reference]\nseverity = 0.0\nroad = \"smooth\"\n"),
        ("smooth", "[reference]\nseverity = 0.0\nroad = \"A\"\n"),
        ("smooth", ""),
    ] {
        let r = Study::parse(&text(base_road, reference), "w").map_err(|e| e.to_string());
        let what = format!("{base_road} / {reference}");
        let e = refusal(r, &what, "montecarlo.variability.wander");
        assert!(e.contains("road class"), "{what}: {e}");
    }
}

/// `[transform]` at its bounds: a real wavelet, its precision, frequencies
/// by list or log range (count 1 … 4096, 0 < min ≤ max) or scales
/// (≥ 1/16 sample), not both, and the band 0 < low ≤ high; the default
/// grid is 64 log-spaced frequencies over 0.5–10 Hz.
#[test]
fn transform_keys() {
    let parse = |lines: &str| {
        let text = format!("{BASE}[transform]\n{lines}\n");
        Study::parse(&text, "t").map_err(|e| e.to_string())
    };
    let refused = |lines: &str, key: &str| {
        refusal(parse(lines), lines, key);
    };
    let s = parse("").unwrap();
    assert_eq!(s.frequencies, log_frequencies(0.5, 10.0, 64).unwrap());
    assert_eq!(
        (s.kernel.precision.get(), s.explicit_scales.is_none()),
        (12, true)
    );
    for (n, lo, hi) in [(1, 2.0, 2.0), (4096, 0.5, 10.0), (3, 1e-3, 1e3)] {
        let s = parse(&format!(
            "frequencies = {{ min = {lo:?}, max = {hi:?}, count = {n} }}"
        ))
        .unwrap();
        assert_eq!(s.frequencies, log_frequencies(lo, hi, n).unwrap());
    }
    for n in [0, 4097, -1] {
        refused(
            &format!("frequencies = {{ min = 0.5, max = 10.0, count = {n} }}"),
            "transform.frequencies.count",
        );
    }
    for (lo, hi) in [
        ("0.0", "1.0"),
        ("-1.0", "1.0"),
        ("2.0", "1.0"),
        ("1.0", "inf"),
        ("nan", "1.0"),
    ] {
        refused(
            &format!("frequencies = {{ min = {lo}, max = {hi}, count = 4 }}"),
            "transform.frequencies",
        );
    }
    assert_eq!(
        parse("frequencies = [3.0, 1.0]").unwrap().frequencies,
        [3.0, 1.0]
    );
    refused("frequencies = []", "transform.frequencies");
    refused("frequencies = [1.0, 0.0]", "transform.frequencies[1]");
    refused("frequencies = [1.0, nan]", "transform.frequencies[1]");
    let s = parse("scales = [0.0625, 40.0]").unwrap();
    assert_eq!(
        (s.explicit_scales, s.frequencies.len()),
        (Some(vec![0.0625, 40.0]), 0)
    );
    refused("scales = [1.0, 0.06]", "transform.scales[1]");
    refused("scales = [inf]", "transform.scales[0]");
    refused("scales = []", "transform.scales");
    refused("scales = [2.0]\nfrequencies = [1.0]", "transform.scales");
    for (lo, hi) in [(1e-9, 1e-9), (0.5, 20.0)] {
        let s = parse(&format!("band-hz = [{lo:?}, {hi:?}]")).unwrap();
        assert_eq!(s.band_hz, Some([lo, hi]));
    }
    for b in [
        "[0.0, 1.0]",
        "[2.0, 1.0]",
        "[nan, 1.0]",
        "[1.0, inf]",
        "[-1.0, 1.0]",
    ] {
        refused(&format!("band-hz = {b}"), "transform.band-hz");
    }
    for (w, ok) in [
        ("morl", true),
        ("mexh", true),
        ("gaus8", true),
        ("cmor1.5-1.0", false),
        ("shan", false),
        ("db4", false),
    ] {
        match parse(&format!("wavelet = \"{w}\"")) {
            Ok(s) => assert!(ok, "{w} accepted as {:?}", s.kernel.wavelet),
            Err(e) => assert!(!ok && e.contains("transform.wavelet"), "{w}: {e}"),
        }
    }
    let (lo, hi) = (Precision::MIN, Precision::MAX);
    for p in [lo, hi] {
        assert_eq!(
            parse(&format!("precision = {p}"))
                .unwrap()
                .kernel
                .precision
                .get(),
            p
        );
    }
    for p in [lo as i64 - 1, hi as i64 + 1] {
        refused(&format!("precision = {p}"), "transform.precision");
    }
}

/// The `[base]` keys that `Params::resolve` bounds itself, at their edges:
/// each in-range value lands in the physics spec, each one outside is
/// refused with `base.KEY` named.
#[test]
fn base_keys_at_their_bounds() {
    let setup = |lines: &str| {
        let text = format!("{BASE}{lines}\n");
        Study::parse(&text, "b")
            .map(|s| s.scenarios[0].test.clone())
            .map_err(|e| e.to_string())
    };
    let refused = |lines: &str, key: &str| {
        refusal(setup(lines), lines, key);
    };
    // elements in [2, MAX_ELEMENTS].
    for n in [2, MAX_ELEMENTS] {
        assert_eq!(setup(&format!("elements = {n}")).unwrap().beam.elements, n);
    }
    for n in [1, MAX_ELEMENTS + 1] {
        refused(&format!("elements = {n}"), "base.elements");
    }
    // severity in [0, 1): none at 0; the damage at damage-at (default L/2).
    assert!(setup("severity = 0.0").unwrap().beam.damage.is_none());
    let d = setup("severity = 0.999").unwrap().beam.damage.unwrap();
    assert_eq!((d.position, d.severity), (7.5, 0.999));
    for s in ["1.0", "-0.01", "nan"] {
        refused(&format!("severity = {s}"), "base.severity");
    }
    for (at, x) in [
        ("0.0", 0.0),
        ("15.0", 15.0),
        ("\"L/4\"", 3.75),
        ("\"3L/5\"", 9.0),
    ] {
        let d = setup(&format!("severity = 0.2\ndamage-at = {at}")).unwrap();
        assert_eq!(d.beam.damage.unwrap().position, x, "damage-at = {at}");
    }
    for at in ["15.01", "-0.01", "\"2L\""] {
        refused(
            &format!("severity = 0.2\ndamage-at = {at}"),
            "base.damage-at",
        );
        // Checked with no damage too (the bridge model, which checks it
        // again, has none to check then): a mistake whatever the severity.
        refused(&format!("damage-at = {at}"), "base.damage-at");
    }
    // point-mass >= 0 kg, at point-mass-at on the span (default L/2),
    // the position checked even without a mass.
    assert!(setup("point-mass = 0.0")
        .unwrap()
        .beam
        .point_masses
        .is_empty());
    assert!(setup("point-mass = 0.0\npoint-mass-at = 3.0")
        .unwrap()
        .beam
        .point_masses
        .is_empty());
    assert_eq!(
        setup("point-mass = 100.0").unwrap().beam.point_masses,
        [(7.5, 100.0)]
    );
    for (at, x) in [("0.0", 0.0), ("15.0", 15.0), ("\"L/3\"", 5.0)] {
        let b = setup(&format!("point-mass = 50.0\npoint-mass-at = {at}")).unwrap();
        assert_eq!(b.beam.point_masses, [(x, 50.0)], "point-mass-at = {at}");
    }
    for pm in ["-1.0", "nan", "inf"] {
        refused(&format!("point-mass = {pm}"), "base.point-mass");
    }
    // Too heavy (over 1000 × the beam's mass): named before the position,
    // the supports and the damage list are looked at (the bridge model
    // checks the mass again, after them).
    for other in ["point-mass-at = 15.5", "supports = \"0:rigid; 20:rigid\""] {
        refused(
            &format!("point-mass = 1e12\n{other}"),
            "invalid base.point-mass =",
        );
    }
    for at in ["15.5", "-0.5"] {
        refused(
            &format!("point-mass = 50.0\npoint-mass-at = {at}"),
            "base.point-mass-at",
        );
        refused(&format!("point-mass-at = {at}"), "base.point-mass-at");
    }
    // road-seed >= 0; the class and seed reach the road spec.
    let r = setup("road = \"C\"\nroad-seed = 0").unwrap().crossing.road;
    assert_eq!(
        (r.class.map(|c| format!("{c:?}")), r.seed),
        (Some("C".into()), 0)
    );
    assert_eq!(
        setup("road = \"A\"\nroad-seed = 7")
            .unwrap()
            .crossing
            .road
            .seed,
        7
    );
    assert!(setup("road = \"smooth\"")
        .unwrap()
        .crossing
        .road
        .class
        .is_none());
    refused("road = \"A\"\nroad-seed = -1", "base.road-seed");
    // The physics' own errors renamed to the study key, which is all the
    // name (the damage list's "damage position", "damage end" and "damage
    // support" are `base.damage`).
    refused("supports = \"0:rigid; 20:rigid\"", "base.supports = ");
    refused("damage = \"element:20:0.3\"", "base.damage = 20");
    refused("damage = \"interval:5:3:0.2\"", "base.damage = 3");
    refused("damage = \"support:20:rigid\"", "base.damage = 20");
}

/// Other traffic must fit every pass (spec::plan's `check_traffic`): no
/// speed change, and the other vehicle at or before the entry when the
/// record starts, i.e. its gap ahead at most its speed × the approach time
/// of the fastest pass (3σ of the speed draws), for the tested and the
/// reference crossing alike.
#[test]
fn other_traffic_fits_the_approach() {
    // `speed` m/s over a class A road; `more` after [base]; `jitter` is
    // montecarlo.speed-jitter; `var` the variability lines beside traffic.
    let study = |speed: f64, more: &str, jitter: f64, var: &str| {
        let text = format!(
            "[base]\nbridge = \"15\"\nspeed = {speed:?}\nroad = \"A\"\n{more}\
             [montecarlo]\nruns = 2\nseed = 1\nsnr-db = 40.0\nspeed-jitter = {jitter:?}\n\
             [montecarlo.variability]\ntraffic = 0.5\n{var}\n"
        );
        Study::parse(&text, "t").map_err(|e| e.to_string())
    };
    let gap_refused = |r: Result<Study, String>, lead: &str| {
        let e = refusal(r, "the gap", "montecarlo.variability.traffic-gap");
        assert!(e.contains(&format!("<= {lead} m")), "{e}");
    };
    // 2 m/s: a 12 m approach (6 s), so an equally fast other vehicle may
    // start up to 12 m ahead; one at 1 m/s, 6 m.
    study(2.0, "", 0.0, "traffic-gap = [-3.0, 12.0]").unwrap();
    gap_refused(study(2.0, "", 0.0, "traffic-gap = [-3.0, 12.01]"), "12.000");
    let slow = "traffic-speed = 1.0\n";
    study(2.0, "", 0.0, &format!("{slow}traffic-gap = [0.0, 6.0]")).unwrap();
    gap_refused(
        study(2.0, "", 0.0, &format!("{slow}traffic-gap = [0.0, 6.01]")),
        "6.000",
    );
    // At 1 m/s the approach is its 10 m minimum: 10 m ahead allowed. With a
    // speed jitter of 0.25 m/s the fastest pass (1.75 m/s) has a 10.5 m
    // approach of 6 s, in which the other vehicle at 1 m/s covers 6 m.
    study(1.0, "", 0.0, "traffic-gap = [0.0, 10.0]").unwrap();
    study(1.0, "", 0.25, "traffic-gap = [0.0, 6.0]").unwrap();
    gap_refused(study(1.0, "", 0.25, "traffic-gap = [0.0, 6.01]"), "6.000");
    // The campaign offset counts as the jitter does.
    let campaign = "speed-campaign = 0.25\n";
    study(1.0, "", 0.0, &format!("{campaign}traffic-gap = [0.0, 6.0]")).unwrap();
    gap_refused(
        study(
            1.0,
            "",
            0.0,
            &format!("{campaign}traffic-gap = [0.0, 6.01]"),
        ),
        "6.000",
    );
    let both = "speed-campaign = 0.125\n";
    gap_refused(
        study(1.0, "", 0.125, &format!("{both}traffic-gap = [0.0, 6.01]")),
        "6.000",
    );
    // The reference crossing at 1 m/s (10 m approach, other vehicle at 1 m/s).
    let reference = "[reference]\nseverity = 0.0\nspeed = 1.0\n";
    study(2.0, reference, 0.0, "traffic-gap = [0.0, 10.0]").unwrap();
    gap_refused(
        study(2.0, reference, 0.0, "traffic-gap = [0.0, 10.5]"),
        "10.000",
    );
    // A longer approach lets it start further ahead; behind is always fine.
    study(2.0, "approach = 20.0\n", 0.0, "traffic-gap = [0.0, 20.0]").unwrap();
    study(2.0, "", 0.0, "traffic-gap = [-900.0, -800.0]").unwrap();
    // No speed change with traffic.
    let with_change = "traffic-gap = [0.0, 1.0]\nspeed-change = 0.01";
    let e = refusal(
        study(2.0, "", 0.0, with_change),
        with_change,
        "montecarlo.variability.traffic",
    );
    assert!(e.contains("speed-change"), "{e}");
}
