#!/usr/bin/env python3
"""Markdown tables of a finished POD study (issue 24), for docs/detection.md:
a90/95 per (channel, indicator, K) by each model, and per (channel, K) the
indicators' AUC beside the linear and quadratic bounds at each severity.

Usage: python3 scripts/pod-table.py OUT_DIR   (e.g. out/pod-roughness)
"""
import csv
import sys


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def cell(v, digits=3):
    return "—" if v in ("", None) else f"{float(v):.{digits}f}"


def main(out):
    pod = rows(f"{out}/pod.csv")
    print("| channel | indicator | K | a90/95 â vs a | a90/95 hit/miss logit | a90/95 hit/miss probit |")
    print("|---|---|---|---|---|---|")
    keys = []
    for r in pod:
        k = (r["channel"], r["indicator"], r["passes"])
        if k not in keys:
            keys.append(k)
    for k in keys:
        ms = {r["method"]: r for r in pod if (r["channel"], r["indicator"], r["passes"]) == k}

        def a(m):
            r = ms.get(m)
            if r is None:
                return "—"
            st = r["status"]
            if r["a90_95"] == "":
                if "separated" in st:
                    return "none: hits and misses separated"
                if "does not grow" in st:
                    return "none: no size effect (slope z < 1.645)"
                if "too few" in st:
                    return "none: too few severities"
                return "none: " + st
            if r["in_range"] != "true":
                return "past the sweep"
            return f"{100 * float(r['a90_95']):.1f} %"
        print(f"| {k[0]} | {k[1]} | {k[2]} | {a('ahat')} | {a('hitmiss-logit')} | {a('hitmiss-probit')} |")
    print()
    mc = rows(f"{out}/montecarlo.csv")
    print("| severity | channel | K | best indicator AUC [95 %] | linear bound [95 %] | quadratic bound [95 %] |")
    print("|---|---|---|---|---|---|")
    seen = []
    for r in mc:
        k = (r["severity"], r["channel"], r["passes"])
        if k in seen:
            continue
        seen.append(k)
        same = [x for x in mc if (x["severity"], x["channel"], x["passes"]) == k]
        best = max(same, key=lambda x: float(x["auc"]))
        print(f"| {float(k[0]) * 100:.0f} % | {k[1]} | {k[2]} | {best['indicator']} {cell(best['auc'])} "
              f"[{cell(best['auc_lo'])}, {cell(best['auc_hi'])}] | {cell(r['bound_auc'])} "
              f"[{cell(r['bound_auc_lo'])}, {cell(r['bound_auc_hi'])}] | {cell(r['bound_quadratic_auc'])} "
              f"[{cell(r['bound_quadratic_auc_lo'])}, {cell(r['bound_quadratic_auc_hi'])}] |")


if __name__ == "__main__":
    main(sys.argv[1])
