//! Oracles for the POD and bound of issue 24 through the public API (so
//! `scripts/mutations.py` can break them): the delta method against finite
//! differences written here, the logit and probit links against the
//! saturated two-dose closed form, the POD threshold against the quantile of
//! the even runs' h0 computed here from runs.csv, and the bound's
//! train/test split against a null signature. The full statsmodels
//! comparison is python/tests/test_pod.py.

use driveby::study::bound::{bound, Features};
use driveby::study::pod::fit::{ahat_pod, glm_hitmiss, AhatFit, Link};
use driveby::study::runner::{run, RunOptions};
use driveby::study::spec::Study;
use driveby::study::transform::BackendChoice;

/// A fit with correlated (β₀, β₁, τ) so that every Jacobian entry matters.
fn fit() -> AhatFit {
    AhatFit {
        beta0: 1.3,
        beta1: 0.8,
        tau: 0.45,
        cov: [
            [0.040, -0.012, 0.004],
            [-0.012, 0.020, -0.003],
            [0.004, -0.003, 0.010],
        ],
        n: 100,
        censored: 0,
        loglik: 0.0,
        iterations: 0,
    }
}

/// cov(μ, σ) = ∇Σ∇ᵀ with ∇ by central differences of μ = (ln â_dec − β₀)/β₁
/// and σ = τ/β₁ (written here), to 1e-8.
#[test]
fn delta_method_matches_finite_differences() {
    let f = fit();
    let dec = 0.2f64.ln();
    let point = |p: [f64; 3]| [(dec - p[0]) / p[1], p[2] / p[1]];
    let base = [f.beta0, f.beta1, f.tau];
    let h = 1e-6;
    let mut grad = [[0.0; 3]; 2];
    for j in 0..3 {
        let (mut up, mut dn) = (base, base);
        up[j] += h;
        dn[j] -= h;
        let (a, b) = (point(up), point(dn));
        for i in 0..2 {
            grad[i][j] = (a[i] - b[i]) / (2.0 * h);
        }
    }
    let c = ahat_pod(&f, dec);
    for i in 0..2 {
        for k in 0..2 {
            let mut want = 0.0;
            for j in 0..3 {
                for l in 0..3 {
                    want += grad[i][j] * f.cov[j][l] * grad[k][l];
                }
            }
            assert!(
                (c.cov[i][k] - want).abs() < 1e-8,
                "cov[{i}][{k}] {} vs {want}",
                c.cov[i][k]
            );
        }
    }
    let [mu, sigma] = point(base);
    assert!((c.mu - mu).abs() < 1e-15 && (c.sigma - sigma).abs() < 1e-15);
}

/// Two dose groups: the saturated fit passes through both observed rates,
/// so b₁ = (F⁻¹(p₂) − F⁻¹(p₁))/(x₂ − x₁) for F the link (logit: ln p/(1−p);
/// probit: Φ⁻¹), which differ.
#[test]
fn links_reach_the_two_dose_closed_form() {
    let (x1, x2) = (0.1f64.ln(), 0.3f64.ln());
    let mut ln_a = Vec::new();
    let mut hit = Vec::new();
    for (x, hits, n) in [(x1, 6, 20), (x2, 15, 20)] {
        for i in 0..n {
            ln_a.push(x);
            hit.push(i < hits);
        }
    }
    let (p1, p2) = (0.3f64, 0.75f64);
    let logit = |p: f64| (p / (1.0 - p)).ln();
    let probit = driveby::study::dist::quantile;
    for (link, inv) in [
        (Link::Logit, &logit as &dyn Fn(f64) -> f64),
        (Link::Probit, &probit),
    ] {
        let f = glm_hitmiss(&ln_a, &hit, link).unwrap();
        let b1 = (inv(p2) - inv(p1)) / (x2 - x1);
        let b0 = inv(p1) - b1 * x1;
        assert!(
            (f.b1 - b1).abs() < 1e-9 && (f.b0 - b0).abs() < 1e-9,
            "{link:?}: {f:?} vs {b0}, {b1}"
        );
    }
}

/// Pure noise features (no signature), 48 of them, 50 training runs: held
/// out, the bound's AUC stays at chance; trained on the runs it is measured
/// on, it would over-fit far above 0.5.
#[test]
fn the_bound_trains_on_the_even_runs_and_tests_on_the_odd() {
    let p = 48;
    let draw = |k: u64| -> Vec<f32> {
        (0..100 * p as u64)
            .map(|i| driveby::study::jobs::normal(k * 10_000_019 + i) as f32)
            .collect()
    };
    let f = Features {
        p,
        h0: draw(1),
        h1: draw(2),
    };
    let b = bound("axle1", 1, &f, 1000, 3).unwrap();
    assert_eq!((b.train_runs, b.test_runs), (50, 50));
    assert!(
        b.auc_lo < 0.5 && 0.5 < b.auc_hi && (b.auc - 0.5).abs() < 0.15,
        "{b:?}"
    );
}

/// The POD threshold of a group is the (1 − PFA) quantile of the even
/// runs' h0 pooled over its scenarios: the order statistic ⌈(1 − PFA)·n⌉
/// computed here from the runs.csv the study wrote.
#[test]
fn pod_threshold_is_the_even_runs_quantile() {
    let text = r#"
name = "pod-threshold"
[base]
bridge = "15"
speed = 10.0
road = "smooth"
damage-at = "L/2"
[sweep]
severity = [0.1, 0.2, 0.3, 0.4]
[reference]
severity = 0.0
[montecarlo]
runs = 20
seed = 4
snr-db = 20.0
false-alarm = 0.1
indicator = "band_peak_abs_diff"
bootstrap = 100
[transform]
frequencies = { min = 0.5, max = 10.0, count = 16 }
[output]
channels = ["axle1"]
pictures = false
"#;
    let dir = tempfile::tempdir().unwrap();
    let s = Study::parse(text, "pod-threshold").unwrap();
    run(&s, &RunOptions::new(dir.path(), BackendChoice::Cpu)).unwrap();
    let pod: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("pod.json")).unwrap())
            .unwrap();
    let g = &pod["groups"][0];
    let mut even = Vec::new();
    for id in ["s0000", "s0001", "s0002", "s0003"] {
        let t = std::fs::read_to_string(dir.path().join("scenarios").join(id).join("runs.csv"))
            .unwrap();
        let mut lines = t.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let c = head
            .iter()
            .position(|h| *h == "axle1_band_peak_abs_diff_k1_h0")
            .unwrap();
        for (r, l) in lines.enumerate() {
            if r % 2 == 0 {
                even.push(l.split(',').nth(c).unwrap().parse::<f64>().unwrap());
            }
        }
    }
    even.sort_by(f64::total_cmp);
    let k = (0.9 * even.len() as f64).ceil() as usize - 1;
    assert_eq!(g["threshold"].as_f64().unwrap(), even[k], "{g}");
    assert_eq!(g["severities"].as_array().unwrap().len(), 4);
}
