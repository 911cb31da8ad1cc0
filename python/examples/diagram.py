"""The one-parameter bifurcation diagram of the relief valve at δ = 10 (Hős & Champneys,
Fig. 5 style): impact velocities of the attractors found by sweeping q up and down, with the
cycle born at the Hopf point continued to its grazing.

    python python/examples/diagram.py            # writes diagram.png beside the script
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import poppet  # noqa: E402

DELTA = 10.0

# Brute force: up and down sweeps side by side (two threads), impact speeds at every impact.
points = poppet.sweep(param="q", start=0.2, end=10.0, n=120, direction="both", delta=DELTA)

# The Hopf point and the smooth cycle born there, continued to grazing.
[hopf] = poppet.hopf(delta=DELTA)
cycle = poppet.continue_orbit(start="hopf", delta=DELTA)
grazing = next(p for p in cycle.special if p["kind"] == "grazing")

fig, ax = plt.subplots(figsize=(9, 4.5), dpi=150)
for direction, colour, marker in [("up", "tab:blue", "."), ("down", "tab:orange", "x")]:
    qs, vs = [], []
    for p in points:
        if p["direction"] != direction:
            continue
        speeds = [abs(s["value"]) for s in p["attractor"]["samples"] if s["kind"] == "impact"]
        for v in speeds[-40:] or [0.0]:
            qs.append(p["value"])
            vs.append(v)
    ax.scatter(qs, vs, s=4, c=colour, marker=marker, label=f"sweep {direction}")
ax.plot(cycle.param, [0.0] * len(cycle.param), "k-", lw=2, label="Hopf cycle (no impact)")
ax.axvline(hopf.q, color="tab:red", ls="--", lw=1, label=f"Hopf, q = {hopf.q:.4f} ({hopf.kind})")
ax.axvline(grazing["q"], color="tab:green", ls=":", lw=1, label=f"grazing, q = {grazing['q']:.4f}")
ax.set_xlabel("flow rate q")
ax.set_ylabel("impact velocity |y2|")
ax.set_title(f"relief valve, δ = {DELTA}: attractors against q")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
fig.tight_layout()
out = Path(__file__).with_name("diagram.png")
fig.savefig(out)
print(f"written {out}")
