#!/usr/bin/env python3
"""Markdown tables of a finished detection-variability study (issue 23),
for docs/detection.md: per severity, the AUC [95 %] of one indicator per
variability case x channel x K, and the channel's linear bound at the
largest K.

Usage: python3 scripts/variability-table.py OUT_DIR [INDICATOR]
       (e.g. out/detection-variability band_rms_diff)
"""
import csv
import sys


def main(out, indicator):
    with open(f"{out}/montecarlo.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["indicator"] == indicator]
    cases, channels, ks = [], [], []
    for r in rows:
        for lst, key in ((cases, "case"), (channels, "channel"), (ks, "passes")):
            if r[key] not in lst:
                lst.append(r[key])
    ks.sort(key=int)
    for sev in sorted({r["severity"] for r in rows}, key=float, reverse=True):
        print(f"\n{float(sev) * 100:.0f} % at L/2, `{indicator}`, AUC [95 %] at K = {', '.join(ks)}; "
              f"linear bound at K = {ks[-1]}:\n")
        print("| case | " + " | ".join(channels) + " |")
        print("|---|" + "---|" * len(channels))
        for case in cases:
            cells = []
            for ch in channels:
                sel = {r["passes"]: r for r in rows
                       if r["case"] == case and r["severity"] == sev and r["channel"] == ch}
                auc = " / ".join(
                    f"{float(sel[k]['auc']):.2f} [{float(sel[k]['auc_lo']):.2f}, {float(sel[k]['auc_hi']):.2f}]"
                    for k in ks if k in sel)
                b = sel.get(ks[-1], {}).get("bound_auc", "")
                cells.append(auc + (f"; bound {float(b):.2f}" if b else ""))
            print(f"| {case} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "band_rms_diff")
