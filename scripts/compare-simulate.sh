#!/usr/bin/env bash
# The whole `poppet simulate` (every event to CSV, no trajectory, no figures, maxima located)
# against its own engine (`poppet bench --repeat 1`, one run in a process of its own), the two
# alternating round by round so that both see the same state of the machine. Cases (a) and (b);
# prints the best and the median of ROUNDS runs of each and their ratios.
# Usage: scripts/compare-simulate.sh [ROUNDS]   (default 15)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds="${1:-15}"
cargo build --release -q -p poppet-cli
bin=./target/release/poppet
# The wall time in a command's JSON output, parsed after the command has ended (a python3 in a
# pipe beside it would take the second core from `simulate`'s writer thread).
wall() { python3 -c 'import json,sys; print(json.load(sys.stdin)["wall_s"])' <<<"$1"; }
for case in a b; do
  if [ "$case" = a ]; then q=2 delta=10; else q=0.1 delta=20; fi
  sims=() engines=()
  for _ in $(seq "$rounds"); do
    dir=$(mktemp -d)
    sims+=("$(wall "$("$bin" simulate --q "$q" --delta "$delta" --t-end 2000 --rtol 1e-10 --atol 1e-10 \
      --no-trajectory --no-figures --out "$dir" --json)")")
    rm -rf "$dir"
    engines+=("$(wall "$("$bin" bench --json --repeat 1 --case "$case")")")
  done
  python3 - "$case" "${sims[*]}" "${engines[*]}" <<'PY'
import statistics, sys
case, sims, engines = sys.argv[1], list(map(float, sys.argv[2].split())), list(map(float, sys.argv[3].split()))
bs, be = min(sims), min(engines)
ms, me = statistics.median(sims), statistics.median(engines)
print(f"({case}) simulate best {bs * 1e3:.2f} ms, median {ms * 1e3:.2f} ms; engine best {be * 1e3:.2f} ms, "
      f"median {me * 1e3:.2f} ms; ratio of bests {bs / be:.2f}x, of medians {ms / me:.2f}x")
PY
done
