#!/usr/bin/env bash
# Taylor flights against DOP853 on the valve's impacting orbit (case a: q = 2, δ = 10,
# t ∈ [0, 2000]) at rtol = atol = 1e-8, 1e-10, 1e-12: best wall time of REPEAT runs of
# `poppet simulate` (events written, no trajectory, no figures), steps, impacts, and the
# distance of the end state from a DOP853 run at 1e-14 (max over components, relative).
# Usage: scripts/compare-flights.sh [REPEAT]
set -euo pipefail
cd "$(dirname "$0")/.."
repeat="${1:-9}"
cargo build --release -q -p poppet-cli
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
run() { # tol flights
  ./target/release/poppet simulate --q 2 --delta 10 --t-end 2000 --rtol "$1" --atol "$1" \
    --flights "$2" --no-trajectory --no-figures --out "$dir/o" --json
}
run 1e-14 dop853 >"$dir/ref.json"
echo "$(date -u +%Y-%m-%d), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
printf '%-7s %-7s %10s %8s %8s %10s\n' tol flights wall_s steps impacts distance
for tol in 1e-8 1e-10 1e-12; do
  for m in dop853 taylor; do
    for _ in $(seq "$repeat"); do run "$tol" "$m"; done >"$dir/runs.json"
    python3 - "$dir/ref.json" "$dir/runs.json" "$tol" "$m" <<'PY'
import json, sys
ref = json.load(open(sys.argv[1]))
runs = [json.loads(l) for l in open(sys.argv[2]) if l.strip()]
best = min(r["wall_s"] for r in runs)
r = runs[0]
d = max(abs(a - b) / (1 + abs(b)) for a, b in zip(r["y_end"], ref["y_end"]))
print(f"{sys.argv[3]:<7} {sys.argv[4]:<7} {best:>10.5f} {r['steps']:>8} {r['impacts']:>8} {d:>10.1e}")
PY
  done
done
