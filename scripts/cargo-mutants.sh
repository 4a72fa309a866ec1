#!/usr/bin/env bash
# Issue 29: cargo-mutants (crates.io) over the statistics, the indicators,
# the study spec and compare's maps, narrowed with --file to that code and
# with the test binaries that exercise it (edges, inputs and fuzz hold the
# study files' bad-input tests; a whole-crate run takes days on
# 2 cores). Runs in place in a scratch git worktree (its own target, a hard
# link copy of this checkout's warm one), so this checkout is never mutated.
#
#     bash scripts/cargo-mutants.sh [FILE ...]     # default: the issue's four
#     MUTANTS_ARGS=--iterate bash scripts/cargo-mutants.sh FILE   # go on
#
# Output: $MUTANTS_OUT (default /tmp/driveby-cargo-mutants)/mutants.out/
# (caught.txt, missed.txt, timeout.txt, unviable.txt, outcomes.json).
# Survivors are triaged in docs/testing.md.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=${MUTANTS_OUT:-/tmp/driveby-cargo-mutants}
files=("$@")
[ ${#files[@]} -gt 0 ] || files=(src/study/stats.rs src/study/indicators.rs 'src/study/spec/*.rs' src/compare/maps.rs)
command -v cargo-mutants >/dev/null || cargo install --locked cargo-mutants
wt="$out/tree"
if [ ! -d "$wt" ]; then
    git worktree add --detach "$wt" HEAD
    if [ -d target ]; then
        cp -al target "$wt/target"
        # Cargo rewrites driveby's own build-script output, fingerprints and
        # artifacts in place: hard-linked, a mutant's build would overwrite
        # this checkout's (seen: a stale source digest in target/debug).
        # Only the dependencies, which never change, stay shared.
        for p in build/driveby-* .fingerprint/driveby-* deps/*driveby* incremental/driveby-* driveby libdriveby.*; do
            rm -rf "$wt"/target/*/$p
        done
        # Cargo's cached rustc probe too: shared, it once cached a failed
        # probe (rustc given a test's shell stub as its input) and made
        # every later mutant of that run, and this checkout's builds,
        # fail with "failed to run rustc to learn about target-specific
        # information" (reported as unviable).
        rm -f "$wt"/target/.rustc_info.json
    fi
fi
args=()
for f in "${files[@]}"; do args+=(--file "$f"); done
cd "$wt"
# MUTANTS_ARGS: more cargo-mutants options, e.g. --iterate (skip what an
# earlier run in $out caught) or --re PATTERN.
# MUTANTS_TESTS: the test binaries, as cargo test arguments, and after a
# `--` the test binaries' own (the default is every binary that reaches the
# four files). The runs in docs/testing.md narrow it per file, e.g. for
# src/study/spec/ no compare (9 s, a third of a mutant's test time) and
# --skip of fuzz's slurm and merge tests.
tests=${MUTANTS_TESTS:---lib --test stats_oracles --test study_keys --test studies --test paired \
--test compare --test bound --test pod --test edges --test inputs --test fuzz --test study_bounds \
--test study_sweep --test study_defaults --test variability --test wander --test traffic_pass --test output_sets}
# The targets go to every cargo invocation (--cargo-arg): cargo-mutants'
# build phase is a `cargo test --no-run` that would otherwise build and link
# every one of the crate's ~45 test binaries for each mutant, the narrowed
# ones or not; what follows a `--` in MUTANTS_TESTS goes to the test binaries.
targets=()
rest=()
read -ra words <<<"$tests"
for ((i = 0; i < ${#words[@]}; i++)); do
    case ${words[i]} in
        --) rest=("${words[@]:i}"); break ;;
        --test) i=$((i + 1)); targets+=("--cargo-arg=--test=${words[i]}") ;;
        *) targets+=("--cargo-arg=${words[i]}") ;;
    esac
done
[ ${#rest[@]} -eq 0 ] || rest=(-- "${rest[@]}")
# shellcheck disable=SC2086
cargo mutants --in-place --no-shuffle "${args[@]}" "${targets[@]}" ${MUTANTS_ARGS:-} \
    --output "$out" "${rest[@]}"
echo "cargo-mutants: report in $out/mutants.out (worktree $wt: remove with git worktree remove --force $wt)"
