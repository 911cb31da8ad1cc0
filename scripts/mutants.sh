#!/usr/bin/env bash
# Mutation testing of the core modules with cargo-mutants (installed from crates.io when
# missing). Too long for CI: every mutant is a rebuild of the library and a test run (33 s
# each here), and sim and flow alone have 1743 mutants.
#
#   scripts/mutants.sh [MODULES] [SHARD]
#
# MODULES: space-separated library modules (default "sim flow"); SHARD: k/n to run every n-th
# mutant only (round-robin, so a shard samples every file; default: all). The tests run are
# the library's unit tests and the suites that exercise the modules (override with TESTS, e.g.
# TESTS="--test equilibria"); results go to OUT/mutants.out/ (OUT default .) and a per-module
# summary is printed.
set -euo pipefail
cd "$(dirname "$0")/.."
MODULES=${1:-"sim flow"}
SHARD=${2:-}
OUT=${OUT:-.}
TESTS=${TESTS:-"--test simulator --test flow --test ball --test sweep --test orbits"}
command -v cargo-mutants >/dev/null || cargo install cargo-mutants --locked
ARGS=()
for m in $MODULES; do ARGS+=(-f "crates/poppet/src/$m/*.rs"); done
[ -n "$SHARD" ] && ARGS+=(--shard "$SHARD" --sharding round-robin)
# shellcheck disable=SC2086
cargo mutants "${ARGS[@]}" --package poppet --profile release -j 1 --no-shuffle \
    --minimum-test-timeout 60 --output "$OUT" \
    -- --lib $TESTS || true
echo "== per module: caught / missed / timeout / unviable"
for m in $MODULES; do
    c=$(grep -c "src/$m/" "$OUT/mutants.out/caught.txt" 2>/dev/null || true)
    x=$(grep -c "src/$m/" "$OUT/mutants.out/missed.txt" 2>/dev/null || true)
    t=$(grep -c "src/$m/" "$OUT/mutants.out/timeout.txt" 2>/dev/null || true)
    u=$(grep -c "src/$m/" "$OUT/mutants.out/unviable.txt" 2>/dev/null || true)
    echo "$m: caught ${c:-0}, missed ${x:-0}, timeout ${t:-0}, unviable ${u:-0}"
done
