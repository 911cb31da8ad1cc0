#!/usr/bin/env python3
"""Every flag of every command, one at a time, set to each of a set of edge values (NaN,
infinities, zero, negative, huge, tiny, malformed), on top of a quick base request.

A run must end within LIMIT seconds with exit code 0 or 2, without a panic, and an error must
be one line. Prints each run that does not, then a count. Too long for CI (about 2000 runs,
20 to 30 minutes on 2 cores); `tests/random_args.rs` draws random combinations in CI.

Usage: scripts/flag-sweep.py [COMMAND ...]   (default: every command below)
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "poppet")
EXAMPLE = os.path.join(ROOT, "examples", "water-valve.toml")
LIMIT = 20.0

# A quick base request per command (the flags under test are added to it).
BASE = {
    "simulate": ["--t-end", "50", "--no-figures"],
    "equilibrium": [],
    "hopf": [],
    "hopf-curve": [],
    "orbit": [],
    "continue": ["--from", "orbit", "--to", "3"],
    "curve": ["grazing"],
    "sweep": ["--from", "1", "--to", "3", "--n", "4"],
    "diagram": [],
    "map": ["--q", "1:3:3", "--delta", "5:10:3"],
    "preimages": [],
    "basins": [],
    "chart": ["--n", "12"],
    "check": [EXAMPLE],
    "units": [EXAMPLE],
}
# Commands that write no output folder.
NO_OUT = {"hopf", "orbit", "units"}
VALUES = ["nan", "inf", "-inf", "-1", "0", "-0", "1e300", "1e-300", "1e-9", "abc"]


def flags(command):
    """The flags of `command` that take a value, from its help."""
    text = subprocess.run([BIN, command, "--help"], capture_output=True, text=True).stdout
    found = re.findall(r"^\s+(?:-\w, )?(--[a-z0-9-]+) <", text, re.M)
    return [f for f in found if f not in ("--out", "--valve")]


def main():
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "poppet-cli"], cwd=ROOT, check=True)
    commands = sys.argv[1:] or list(BASE)
    bad = runs = 0
    for command in commands:
        for flag in flags(command):
            for value in VALUES:
                out = tempfile.mkdtemp()
                args = [BIN, command, *BASE[command], flag, value]
                if command not in NO_OUT:
                    args += ["--out", out]
                start = time.time()
                try:
                    p = subprocess.run(args, capture_output=True, text=True, timeout=LIMIT)
                    code, err = p.returncode, p.stderr.strip().splitlines()
                except subprocess.TimeoutExpired:
                    code, err = "killed", []
                took = time.time() - start
                shutil.rmtree(out, ignore_errors=True)
                runs += 1
                last = err[-1][:160] if err else ""
                panicked = any("panicked" in line for line in err)
                if code not in (0, 2) or panicked:
                    print(f"{command} {flag} {value}: exit {code} after {took:.1f} s {last}")
                    bad += 1
                elif code == 2 and len(err) != 1:
                    print(f"{command} {flag} {value}: an error of {len(err)} lines: {last}")
                    bad += 1
    print(f"{runs} runs, {bad} not ending cleanly within {LIMIT:.0f} s")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
