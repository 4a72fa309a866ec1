"""POD fits (issue 24) against statsmodels on the data the study exported.

The study below is run by the CLI; the test rebuilds every group's points
from the scenarios' runs.csv (a = severity, ahat = the h1 column, hit =
ahat > the group's threshold in pod.json) and refits them with statsmodels:
GLM Binomial (logit, probit; IRLS, covariance from the expected
information), OLS of ln ahat on ln a for the uncensored groups (statsmodels'
covariance uses RSS/(n - 2); driveby's tau is the MLE's, RSS/n, so the test
rescales by (n - 2)/n and supplies var(tau) = tau^2/(2n)). Coefficients and
covariances agree to 1e-6 relative; a90 and a90/95 computed here (delta
method for ahat vs a, the profile likelihood-ratio bound for hit/miss, by
statsmodels fits with an offset) agree to 1e-4.
"""
import csv
import json
import math
import subprocess

import numpy as np
import pytest
import statsmodels.api as sm  # 0.15.0, installed by scripts/python-check.sh
from scipy import optimize, stats  # a dependency of statsmodels

STUDY = """
name = "py-pod"
[base]
bridge = "15"
speed = 10.0
road = "smooth"
damage-at = "L/2"
[sweep]
severity = [0.16, 0.2, 0.24, 0.3, 0.38]
[reference]
severity = 0.0
[montecarlo]
runs = 40
seed = 3
snr-db = 20.0
passes = [1, 6]
indicator = ["band_peak_abs_diff", "peak_abs_diff"]
bootstrap = 200
[transform]
frequencies = { min = 0.5, max = 10.0, count = 16 }
[output]
channels = ["axle1"]
pictures = false
"""

P, CONF = 0.9, 0.95


def rel(got, want):
    got, want = np.asarray(got, float), np.asarray(want, float)
    return float(np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-300)))


@pytest.fixture(scope="module")
def study(driveby_bin, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pod")
    path = tmp / "s.toml"
    path.write_text(STUDY)
    out = tmp / "out"
    subprocess.run([driveby_bin, "run", str(path), "--out", str(out), "--backend", "cpu"],
                   check=True, capture_output=True)
    return out, json.loads((out / "pod.json").read_text())


def points(out, g):
    col = f"{g['channel']}_{g['indicator']}_k{g['passes']}_h1"
    ln_a, ahat = [], []
    for e in g["empirical"]:
        with open(out / "scenarios" / e["id"] / "runs.csv") as f:
            for row in csv.DictReader(f):
                ln_a.append(math.log(e["severity"]))
                ahat.append(float(row[col]))
    ln_a, ahat = np.array(ln_a), np.array(ahat)
    return ln_a, ahat, (ahat > g["threshold"]).astype(float)


def model(g, method):
    return next(m for m in g["models"] if m["method"] == method)


def test_hit_miss_glms_agree_with_statsmodels(study):
    out, pod = study
    checked = 0
    for g in pod["groups"]:
        ln_a, _, hit = points(out, g)
        X = sm.add_constant(ln_a)
        for method, link, F in [("hitmiss-logit", sm.families.links.Logit(), stats.logistic),
                                ("hitmiss-probit", sm.families.links.Probit(), stats.norm)]:
            m = model(g, method)
            if m["fit"] is None:
                assert "separated" in m["status"], m["status"]
                continue
            fam = sm.families.Binomial(link=link)
            res = sm.GLM(hit, X, family=fam).fit(tol=1e-14, maxiter=500)
            f = m["fit"]
            assert rel([f["b0"], f["b1"]], res.params) < 1e-6, (method, f, res.params)
            assert rel(f["cov"], res.cov_params()) < 1e-6, (method, f["cov"], res.cov_params())
            b0, b1 = res.params
            ln_a90 = (F.ppf(P) - b0) / b1
            assert rel(m["a90"], math.exp(ln_a90)) < 1e-4
            # The LR bound: the largest ln a90 whose profile deviance is the
            # chi-square(1) quantile at 2*conf - 1; for a fixed x the model is
            # hit ~ F(F^-1(p) + b1 (ln a - x)): a GLM with an offset.
            cut = stats.chi2.ppf(2 * CONF - 1, 1)

            def excess(x):
                r = sm.GLM(hit, (ln_a - x)[:, None], family=fam,
                           offset=np.full_like(ln_a, F.ppf(P))).fit(tol=1e-14, maxiter=500)
                return 2 * (res.llf - r.llf) - cut

            x90_95 = optimize.brentq(excess, ln_a90, ln_a90 + 5.0, xtol=1e-12)
            assert rel(m["a90_95"], math.exp(x90_95)) < 1e-4, (method, m["a90_95"], math.exp(x90_95))
            checked += 1
    assert checked >= 4, "at least two groups with both links fitted"


def test_uncensored_ahat_vs_a_agrees_with_ols(study):
    out, pod = study
    checked = 0
    for g in pod["groups"]:
        if g["censored"]:
            continue
        ln_a, ahat, _ = points(out, g)
        n = len(ln_a)
        res = sm.OLS(np.log(ahat), sm.add_constant(ln_a)).fit()
        m = model(g, "ahat")
        f = m["fit"]
        tau = math.sqrt(res.ssr / n)  # the MLE's tau, not OLS's RSS/(n - 2)
        assert rel([f["beta0"], f["beta1"], f["tau"]], [*res.params, tau]) < 1e-6
        cov = np.zeros((3, 3))
        cov[:2, :2] = res.cov_params() * (n - 2) / n
        cov[2, 2] = tau ** 2 / (2 * n)
        got = np.array(f["cov"])
        assert rel(got[:2, :2], cov[:2, :2]) < 1e-6 and rel(got[2, 2], cov[2, 2]) < 1e-6
        assert np.max(np.abs(got[:2, 2])) < 1e-12 * np.max(np.abs(got))
        b0, b1 = res.params
        mu = (math.log(g["threshold"]) - b0) / b1
        sigma = tau / b1
        J = np.array([[-1 / b1, -mu / b1, 0.0], [0.0, -sigma / b1, 1 / b1]])
        cms = J @ cov @ J.T
        z90, z95 = stats.norm.ppf(P), stats.norm.ppf(CONF)
        ln_a90 = mu + z90 * sigma
        se = math.sqrt(cms[0, 0] + z90 ** 2 * cms[1, 1] + 2 * z90 * cms[0, 1])
        assert rel(m["a90"], math.exp(ln_a90)) < 1e-4
        assert rel(m["a90_95"], math.exp(ln_a90 + z95 * se)) < 1e-4
        assert rel(m["a50"], math.exp(mu)) < 1e-4
        checked += 1
    assert checked >= 1, "an uncensored group"


def test_pod_csv_matches_pod_json(study):
    out, pod = study
    with open(out / "pod.csv") as f:
        rows = list(csv.DictReader(f))
    models = [(g, m) for g in pod["groups"] for m in g["models"]]
    assert len(rows) == len(models)
    for r, (g, m) in zip(rows, models):
        assert (r["channel"], r["indicator"], int(r["passes"]), r["method"]) == \
            (g["channel"], g["indicator"], g["passes"], m["method"])
        if m["a90_95"] is not None:
            assert float(r["a90_95"]) == m["a90_95"]
