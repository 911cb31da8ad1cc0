#!/usr/bin/env bash
# Side-by-side speed of `poppet bench` and the numba peer (../shared/peers/prv_numba.py) on the
# reference cases, in one run on this machine (w2 with the peer on as many threads as poppet
# has cores), and the whole `poppet simulate` (files written) against its own engine.
# The two sides alternate round by round (one poppet process, then one peer process, for each
# case), so that both see the same state of the machine; each side: best of REPEAT rounds
# (poppet's engine best of 3 runs within its process, as the peer times itself after its JIT).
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
bin=./target/release/poppet
threads=$(nproc)
# Every command's JSON line is kept whole and parsed after the command has ended: a python3
# started in a pipe beside it takes the second core while `simulate`'s writer thread and the
# threaded peer need it (simulate case b, 20 runs each, alternated: best 7.5 ms with the pipe,
# 6.3 ms without; medians 9.6 and 9.2 ms).
log=$(mktemp)
trap 'rm -f "$log"' EXIT
record() { # label command...
  local label=$1 out
  shift
  out=$("$@")
  printf '%s\t%s\n' "$label" "$out" >>"$log"
}
# The whole `poppet simulate` of cases (a) and (b), files written (no trajectory, no figures),
# with the maxima located (the default) and without (--no-maxima: the engine's work). Each run
# writes into a fresh folder, as a first run does: rerunning into the same folder also times
# the kernel writing back the previous run's files.
simulate() { # label q delta [flags]
  local label=$1 q=$2 delta=$3 dir
  shift 3
  dir=$(mktemp -d)
  record "$label" "$bin" simulate --q "$q" --delta "$delta" --t-end 2000 --rtol 1e-10 --atol 1e-10 \
    --no-trajectory --no-figures --out "$dir" --json "$@"
  rm -rf "$dir"
}
w1() { # label q delta
  record "$1" "$py" "$peers/prv_numba.py" w1 --q "$2" --delta "$3" --tend 2000 --rtol 1e-10 --atol 1e-10
}
for _ in $(seq "$repeat"); do
  record a "$bin" bench --json --repeat 3 --case a
  w1 peer-a 2 10
  record b "$bin" bench --json --repeat 3 --case b
  w1 peer-b 0.1 20
  record b-fresh "$bin" bench --json --repeat 3 --case b --no-chatter-reuse
  w1 peer-b-fresh 0.1 20
  record d "$bin" bench --json --repeat 1 --case d
  record peer-d "$py" "$peers/prv_numba.py" w2 --nq 200 --delta 10 --tend 500 --ttrans 300 \
    --rtol 1e-8 --atol 1e-8 --threads "$threads"
  simulate sim-a 2 10
  simulate nomax-a 2 10 --no-maxima
  # The engine in a process of its own, run once (as `simulate` runs it).
  record once-a "$bin" bench --json --repeat 1 --case a
  simulate sim-b 0.1 20
  simulate nomax-b 0.1 20 --no-maxima
  record once-b "$bin" bench --json --repeat 1 --case b
done
echo "$(date -u '+%Y-%m-%d %H:%M UTC'), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), best of $repeat alternated rounds"
python3 - "$log" <<'PY'
import json, sys
runs = {}
for line in open(sys.argv[1]):
    label, text = line.rstrip("\n").split("\t", 1)
    runs.setdefault(label, []).append(json.loads(text))
def best(label):
    return min(r["wall_s"] for r in runs[label])
def last(label):
    return runs[label][-1]
print(f"{'case':<8}{'poppet wall_s':>15}{'peer wall_s':>14}{'speed-up':>10}{'impacts':>10}{'summed':>9}{'sticks':>8}")
for n in ["a", "b", "b-fresh", "d"]:
    ours, peer, c = best(n), best("peer-" + n), last(n)
    impacts = c.get("impacts", c.get("window_impacts", 0))
    print(f"{n:<8}{ours:>15.4f}{peer:>14.4f}{peer / ours:>9.2f}x{impacts:>10}{c.get('impacts_summed', ''):>9}{c.get('sticks', ''):>8}")
print()
print("simulate: files written, maxima located (default) and not (--no-maxima); the engine")
print("best of 3 runs in one process (the rows above), and run once in a process of its own")
print(f"{'case':<6}{'simulate':>10}{'no-maxima':>11}{'engine':>9}{'engine once':>13}{'ratio':>8}{'no-max ratio':>14}{'vs once':>9}")
for n in ["a", "b"]:
    s, m, e, o = best("sim-" + n), best("nomax-" + n), best(n), best("once-" + n)
    print(f"{n:<6}{s:>10.4f}{m:>11.4f}{e:>9.4f}{o:>13.4f}{s / e:>7.2f}x{m / e:>13.2f}x{m / o:>8.2f}x")
PY
