#!/usr/bin/env bash
# Side-by-side speed of `poppet bench` and the numba peer (../shared/peers/prv_numba.py) on the
# reference cases, in one run on this machine (w2 with the peer on as many threads as poppet
# has cores), and the whole `poppet simulate` (files written) against its own engine. Each
# side: best of REPEAT runs.
# Usage: scripts/compare-peers.sh [REPEAT]   (sets up a Python venv in /tmp/peers if needed)
set -euo pipefail
cd "$(dirname "$0")/.."
repeat="${1:-5}"
peers="$(cd .. && pwd)/shared/peers"
py=/tmp/peers/bin/python
if ! "$py" -c "import numba, scipy" 2>/dev/null; then
  python3 -m venv /tmp/peers && /tmp/peers/bin/pip install -q numpy scipy numba
fi
cargo build --release -q -p poppet-cli
# The wall time in a command's JSON output. The command's output is read whole first: a
# python3 started in a pipe beside it takes the second core while `simulate`'s writer thread
# and the threaded peer need it (simulate case b, 20 runs each, alternated: best 7.5 ms with
# the pipe, 6.3 ms without; medians 9.6 and 9.2 ms).
wall_of() {
  python3 -c 'import json,sys; print(json.load(sys.stdin)["wall_s"])' <<<"$1"
}
best_peer() { # q delta
  local best=1e9
  for _ in $(seq "$repeat"); do
    local w
    w=$(wall_of "$("$py" "$peers/prv_numba.py" w1 --q "$1" --delta "$2" --tend 2000 --rtol 1e-10 --atol 1e-10)")
    best=$(python3 -c "print(min($best, $w))")
  done
  echo "$best"
}
ours=$(./target/release/poppet bench --json --repeat "$repeat")
# Case (b) again with every chatter sequence summed afresh (no reuse of recurring ones).
fresh=$(./target/release/poppet bench --json --repeat "$repeat" --case b --no-chatter-reuse |
  sed 's/"case":"b"/"case":"b-fresh"/')
pa=$(best_peer 2 10)
pb=$(best_peer 0.1 20)
threads=$(nproc)
pd=1e9
for _ in $(seq "$repeat"); do
  w=$(wall_of "$("$py" "$peers/prv_numba.py" w2 --nq 200 --delta 10 --tend 500 --ttrans 300 --rtol 1e-8 --atol 1e-8 --threads "$threads")")
  pd=$(python3 -c "print(min($pd, $w))")
done
# The whole `poppet simulate` of cases (a) and (b), files written (no trajectory, no figures),
# with the maxima located (the default) and without (--no-maxima: the engine's work). Each run
# writes into a fresh folder, as a first run does: rerunning into the same folder also times
# the kernel writing back the previous run's files.
best_simulate() { # q delta [flags]
  local best=1e9 dir q=$1 delta=$2
  shift 2
  for _ in $(seq "$repeat"); do
    local w
    dir=$(mktemp -d)
    w=$(wall_of "$(./target/release/poppet simulate --q "$q" --delta "$delta" --t-end 2000 --rtol 1e-10 --atol 1e-10 \
      --no-trajectory --no-figures --out "$dir" --json "$@")")
    rm -rf "$dir"
    best=$(python3 -c "print(min($best, $w))")
  done
  echo "$best"
}
# The engine in a process of its own, run once (as `simulate` runs it): best of REPEAT processes.
best_single() { # case
  local best=1e9
  for _ in $(seq "$repeat"); do
    local w
    w=$(wall_of "$(./target/release/poppet bench --json --repeat 1 --case "$1")")
    best=$(python3 -c "print(min($best, $w))")
  done
  echo "$best"
}
sa=$(best_simulate 2 10)
sb=$(best_simulate 0.1 20)
na=$(best_simulate 2 10 --no-maxima)
nb=$(best_simulate 0.1 20 --no-maxima)
ea=$(best_single a)
eb=$(best_single b)
echo "$(date -u +%Y-%m-%d), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
python3 - "$pa" "$pb" "$pd" "$sa" "$sb" "$na" "$nb" "$ea" "$eb" <<PY
import json, sys
peer = {"a": float(sys.argv[1]), "b": float(sys.argv[2]), "b-fresh": float(sys.argv[2]), "d": float(sys.argv[3])}
print(f"{'case':<8}{'poppet wall_s':>15}{'peer wall_s':>14}{'speed-up':>10}{'impacts':>10}{'summed':>9}{'sticks':>8}")
for line in """$ours
$fresh""".splitlines():
    c = json.loads(line)
    n = c["case"]
    if n not in peer:
        continue
    print(f"{n:<8}{c['wall_s']:>15.4f}{peer[n] / 1:>14.4f}{peer[n] / c['wall_s']:>9.2f}x{c.get('impacts', c.get('window_impacts', 0)):>10}{c.get('impacts_summed', ''):>9}{c.get('sticks', ''):>8}")
    engine = {"a": c["wall_s"]} if n == "a" else ({"b": c["wall_s"]} if n == "b" else {})
    if engine:
        globals().setdefault("engines", {}).update(engine)
sim = {"a": float(sys.argv[4]), "b": float(sys.argv[5])}
nomax = {"a": float(sys.argv[6]), "b": float(sys.argv[7])}
single = {"a": float(sys.argv[8]), "b": float(sys.argv[9])}
print()
print("simulate: files written, maxima located (default) and not (--no-maxima); the engine")
print("best of REPEAT runs in one process, and run once in a process of its own")
print(f"{'case':<6}{'simulate':>10}{'no-maxima':>11}{'engine':>9}{'engine once':>13}{'ratio':>8}{'no-max ratio':>14}{'vs once':>9}")
for n in ["a", "b"]:
    e = engines[n]
    print(f"{n:<6}{sim[n]:>10.4f}{nomax[n]:>11.4f}{e:>9.4f}{single[n]:>13.4f}{sim[n] / e:>7.2f}x{nomax[n] / e:>13.2f}x{nomax[n] / single[n]:>8.2f}x")
PY
