#!/usr/bin/env bash
# Mutation testing of the core modules with cargo-mutants (installed from crates.io when
# missing). Too long for CI: every mutant is a rebuild of the library (about 5 s with the
# incremental `mutants` profile of Cargo.toml) and a 20 to 25 s run of the suites, and sim and
# flow alone have 2 143 mutants (about 4 a minute on 2 cores with JOBS=2: some 9 hours).
#
#   scripts/mutants.sh [MODULES] [SHARD]
#
# MODULES: space-separated library modules or files (default "sim flow"; "flow/taylor" is
# one file of a module); SHARD: k/n to run every n-th
# mutant only (round-robin, so a shard samples every file; default: all). The tests run are
# the suites that exercise the modules, and the library's unit tests when a module other than
# sim and flow is mutated (override with TESTS, e.g. TESTS="--test equilibria"); JOBS builds
# in parallel (default 1). Results go to OUT/mutants.out/ (OUT default .) and a per-module
# summary is printed. ITERATE=1 skips the mutants caught in the previous run in OUT; RE
# keeps only the mutants whose names (as `cargo mutants --list` shows them) match a regex,
# e.g. RE='stepper.rs:(1[6-9]|2)' for the stepper from line 160 on. scripts/mutants-left.py
# gives the RE of the mutants that runs on earlier commits have not tested yet.
set -euo pipefail
cd "$(dirname "$0")/.."
MODULES=${1:-"sim flow"}
SHARD=${2:-}
OUT=${OUT:-.}
CORE="--test contact --test simulator --test chatter --test forced --test flow --test taylor --test geometry --test ball --test sweep --test orbits --test stops --test reversal"
case " $MODULES " in
*" orbits "* | *" cont "* | *" equilibria "*)
    CORE="--lib $CORE --test equilibria --test curves"
    ;;
esac
TESTS=${TESTS:-$CORE}
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked
ARGS=()
for m in $MODULES; do
    case $m in
    */*) ARGS+=(-f "crates/poppet/src/$m.rs") ;;
    *) ARGS+=(-f "crates/poppet/src/$m/*.rs") ;;
    esac
done
[ -n "$SHARD" ] && ARGS+=(--shard "$SHARD" --sharding round-robin)
[ -n "${ITERATE:-}" ] && ARGS+=(--iterate)
[ -n "${RE:-}" ] && ARGS+=(--re "$RE")
# The test targets go to every cargo call (the build too, which otherwise builds them all).
for t in $TESTS; do ARGS+=(--cargo-arg="$t"); done
cargo mutants "${ARGS[@]}" --package poppet --profile mutants -j "${JOBS:-1}" --no-shuffle \
    --minimum-test-timeout ${TIMEOUT:-20} --timeout ${TIMEOUT:-20} --output "$OUT" || true
echo "== per module: caught / missed / timeout / unviable"
for m in $MODULES; do
    case $m in */*) m=$m.rs ;; *) m=$m/ ;; esac
    c=$(grep -c "src/$m" "$OUT/mutants.out/caught.txt" 2>/dev/null || true)
    x=$(grep -c "src/$m" "$OUT/mutants.out/missed.txt" 2>/dev/null || true)
    t=$(grep -c "src/$m" "$OUT/mutants.out/timeout.txt" 2>/dev/null || true)
    u=$(grep -c "src/$m" "$OUT/mutants.out/unviable.txt" 2>/dev/null || true)
    echo "$m: caught ${c:-0}, missed ${x:-0}, timeout ${t:-0}, unviable ${u:-0}"
done
