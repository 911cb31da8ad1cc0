#!/usr/bin/env python3
"""The mutants of the working tree that earlier mutation runs have not tested yet.

Runs made on other commits are matched mutant by mutant: two mutants are the same when they
change the same text of the same line (file, function, kind, replacement, the mutated text
and its whole source line), so a mutant on a line that changed since counts as new. Each
earlier run is COMMIT:SHARD (the shard as given to scripts/mutants.sh, round-robin, or "all")
and may name a file of the mutants it finished when it was stopped early (COMMIT:SHARD:FILE,
one name per line as cargo-mutants writes them into caught.txt, missed.txt, ...).

    scripts/mutants-left.py MODULE RUN [RUN ...] > left.re
    RE="$(cat left.re)" scripts/mutants.sh MODULE

prints an anchored regex of the names of the mutants left (for scripts/mutants.sh's RE) and,
on stderr, how many there are per file. Needs git and cargo-mutants.
"""
import collections
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def mutants(tree, module, shard):
    """The mutants of MODULE in the checkout TREE with their matching keys."""
    args = ["cargo", "mutants", "--list", "--json", "--package", "poppet"]
    args += ["-f", f"crates/poppet/src/{module}/*.rs"]
    if shard != "all":
        args += ["--shard", shard, "--sharding", "round-robin"]
    listed = subprocess.run(args, cwd=tree, capture_output=True, text=True, check=True)
    lines = {}
    out = []
    for m in json.loads(listed.stdout):
        path = m["file"]
        if path not in lines:
            with open(os.path.join(tree, path)) as f:
                lines[path] = f.read().split("\n")
        src = lines[path]
        s, e = m["span"]["start"], m["span"]["end"]
        if s["line"] == e["line"]:
            text = src[s["line"] - 1][s["column"] - 1 : e["column"] - 1]
        else:
            text = "\n".join(
                [src[s["line"] - 1][s["column"] - 1 :]]
                + src[s["line"] : e["line"] - 1]
                + [src[e["line"] - 1][: e["column"] - 1]]
            )
        function = (m.get("function") or {}).get("function_name", "")
        key = (path, function, m["genre"], m["replacement"], text, src[s["line"] - 1].strip())
        out.append((m["name"], key))
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    module, runs = sys.argv[1], sys.argv[2:]
    tested = collections.Counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i, run in enumerate(runs):
            commit, shard, *finished = run.split(":", 2)
            tree = os.path.join(tmp, str(i))
            subprocess.run(
                ["git", "-C", ROOT, "worktree", "add", "-q", "--detach", tree, commit], check=True
            )
            try:
                listed = mutants(tree, module, shard)
            finally:
                subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", tree], check=True)
            if finished:
                with open(finished[0]) as f:
                    done = set(f.read().split("\n"))
                listed = [(n, k) for n, k in listed if n in done]
            for _, key in listed:
                tested[key] += 1
            print(f"{run}: {len(listed)} mutants", file=sys.stderr)
    seen = collections.Counter()
    left = []
    for name, key in mutants(ROOT, module, "all"):
        seen[key] += 1
        if seen[key] > tested[key]:
            left.append(name)
    per_file = collections.Counter(n.split(":")[0] for n in left)
    for path, n in sorted(per_file.items()):
        print(f"{path}: {n}", file=sys.stderr)
    print(f"left: {len(left)}", file=sys.stderr)
    print("^(" + "|".join(re.escape(n) for n in left) + ")$")


if __name__ == "__main__":
    main()
