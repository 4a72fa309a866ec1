#!/usr/bin/env python3
"""Whether two study output folders hold the same results.

"Byte-identical" in this project means (issue 26, item 0): `summary.csv`,
`montecarlo.csv`/`.json`, every `runs.csv`, every `result.json` and every
`.npy` map equal byte for byte, and `manifest.json` equal once its timing,
program and host fields are left out. Two fields carry the program's source
digest by design and are left out too: each `result.json`'s scenario
`hash` and the manifest's scenario hashes and statuses (the hashes include
`driveby::SOURCE_DIGEST`, so a rebuilt binary recomputes rather than
resumes; everything they hash besides the digest is compared through the
results themselves). PNG pictures are not compared.

    python3 scripts/same-outputs.py [--added PREFIX] BEFORE_DIR AFTER_DIR [BEFORE_DIR AFTER_DIR ...]

`--added bound` compares `montecarlo.csv` and `.json` as they were before a
change that added columns and keys: the AFTER side's `montecarlo.csv`
columns starting with `bound_` and its `montecarlo.json` keys named `bound`
are dropped first, and everything else must still match byte for byte (the
CSV) or value for value (the JSON). Issue 24's closing check.

Exits 1 and names every difference; 0 when every pair matches.
"""

import json
import csv
import os
import sys

# Manifest fields that describe the run, not its results: the program (with
# its source digest), the threads, the clocks and rates, the device's byte
# counters, and how many scenarios and crossings this invocation computed or
# reused (a resumed run simulates fewer crossings into the same results).
RUN_FIELDS = {"program", "threads", "crossings", "crossings_per_s", "computed", "reused", "device", "timings_s"}
# Per-scenario manifest fields of the same kind: the hash (source digest) and
# whether this invocation computed or reused it.
SCENARIO_RUN_FIELDS = {"hash", "status"}


def compared_files(root):
    out = []
    for dirpath, _, names in os.walk(root):
        for n in names:
            if n in ("summary.csv", "montecarlo.csv", "montecarlo.json", "runs.csv",
                     "result.json", "manifest.json") or n.endswith(".npy"):
                out.append(os.path.relpath(os.path.join(dirpath, n), root))
    return sorted(out)


def strip_manifest(v, path=()):
    if isinstance(v, dict):
        return {k: strip_manifest(x, path + (k,)) for k, x in v.items()
                if k not in RUN_FIELDS and not (k in SCENARIO_RUN_FIELDS and "scenarios" in path)}
    if isinstance(v, list):
        return [strip_manifest(x, path) for x in v]
    return v


ADDED = None


def drop_key(v, key):
    if isinstance(v, dict):
        return {k: drop_key(x, key) for k, x in v.items() if k != key}
    if isinstance(v, list):
        return [drop_key(x, key) for x in v]
    return v


def csv_without(path, prefix):
    """The CSV's text with the columns whose names start with `prefix` removed."""
    lines = open(path, newline="").read().split("\n")
    rows = list(csv.reader(lines[:-1] if lines and lines[-1] == "" else lines))
    keep = [i for i, h in enumerate(rows[0]) if not h.startswith(prefix)]
    return [[r[i] for i in keep] for r in rows]


def same(a, b, rel):
    pa, pb = os.path.join(a, rel), os.path.join(b, rel)
    name = os.path.basename(rel)
    if ADDED and name == "montecarlo.csv":
        return [r for r in csv.reader(open(pa, newline=""))] == csv_without(pb, ADDED + "_")
    if ADDED and name == "montecarlo.json":
        return json.load(open(pa)) == drop_key(json.load(open(pb)), ADDED)
    if name == "manifest.json":
        ja, jb = (strip_manifest(json.load(open(p))) for p in (pa, pb))
        return ja == jb
    if name == "result.json":
        return _raw_without_hash(pa) == _raw_without_hash(pb)
    return open(pa, "rb").read() == open(pb, "rb").read()


def _raw_without_hash(p):
    """The file's bytes with its hash value blanked (the rest compared as written)."""
    text = open(p, "rb").read().decode()
    h = json.loads(text).get("hash")
    return text.replace(h, "") if h else text


def main(argv):
    global ADDED
    if argv[:1] == ["--added"] and len(argv) > 1:
        ADDED, argv = argv[1], argv[2:]
    if len(argv) < 2 or len(argv) % 2:
        print(__doc__)
        return 2
    bad = 0
    for a, b in zip(argv[::2], argv[1::2]):
        fa, fb = compared_files(a), compared_files(b)
        if fa != fb:
            print(f"{a} vs {b}: different file sets: only before {sorted(set(fa) - set(fb))}, only after {sorted(set(fb) - set(fa))}")
            bad += 1
            continue
        diffs = [f for f in fa if not same(a, b, f)]
        for f in diffs:
            print(f"{a} vs {b}: {f} differs")
        bad += len(diffs)
        if not diffs:
            print(f"{a} vs {b}: {len(fa)} files identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
