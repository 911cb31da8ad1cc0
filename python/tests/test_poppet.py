"""The Python package against the command line (the same library, reached another way):
event counts, end states, Hopf points, orbits and branches for the same inputs; numpy shapes
and dtypes; exceptions for bad input; Ctrl-C and the released GIL."""

import json
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import poppet

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """The `poppet` binary: $POPPET_CLI, or the workspace's release build (built if missing)."""
    path = Path(os.environ.get("POPPET_CLI", ROOT / "target" / "release" / "poppet"))
    if not path.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", "poppet-cli"], cwd=ROOT, check=True
        )
    return str(path)


def run_json(cli, *args):
    out = subprocess.run([cli, *args], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# A grid of 48 cases over q in [0.05, 12] and δ in [2, 40]: both sides of the Hopf point at
# every δ, impacts, chatter and sticking (small q), smooth cycles and the stable equilibrium.
CASES = [
    (q, delta)
    for q in [0.05, 0.1, 0.5, 1.0, 2.0, 4.0, 6.0, 7.5, 8.0, 9.0, 10.0, 12.0]
    for delta in [2.0, 10.0, 25.0, 40.0]
]


@pytest.mark.parametrize("q,delta", CASES)
def test_simulate_matches_the_command_line(cli, tmp_path, q, delta):
    s = run_json(
        cli, "simulate", "--q", str(q), "--delta", str(delta), "--t-end", "150",
        "--no-trajectory", "--no-figures", "--json", "--out", str(tmp_path),
    )
    r = poppet.simulate(q=q, delta=delta, t_end=150.0)
    assert r.completed and s["completed"]
    for k in ["impacts", "sticks", "nfev", "steps", "chatters", "grazes", "releases"]:
        assert r.summary[k] == s[k], k
    assert (r.impacts, r.sticks, r.nfev) == (s["impacts"], s["sticks"], s["nfev"])
    # The same computation: the same end state, bit for bit.
    assert r.y_end.tolist() == s["y_end"]
    # The events and maxima files of the command line, row for row.
    ev = r.events
    for name, keep in [("events.csv", ev["kind"] != "maximum"), ("maxima.csv", ev["kind"] == "maximum")]:
        rows = (tmp_path / name).read_text().strip().splitlines()[1:]
        assert len(rows) == int(keep.sum()), name
        for row, kind, t, y1, y3 in zip(rows, ev["kind"][keep], ev["t"][keep], ev["y1"][keep], ev["y3"][keep]):
            f = row.split(",")
            assert f[0] == kind
            assert (float(f[1]), float(f[2]), float(f[4])) == (t, y1, y3)


def test_simulation_arrays_have_their_shapes_and_dtypes():
    r = poppet.simulate(q=0.1, delta=20.0, t_end=50.0, dt=0.5)
    assert r.t.dtype == np.float64 and r.y.dtype == np.float64
    assert r.y.shape == (len(r.t), 3)
    assert r.y_end.shape == (3,)
    # Uniform samples from 0 to t_end, the last at t_end itself.
    assert r.t[0] == 0.0 and r.t[-1] == 50.0
    assert np.allclose(np.diff(r.t), 0.5)
    ev = r.events
    assert set(ev) == {"kind", "t", "y1", "y2", "y3"}
    assert all(ev[k].shape == ev["kind"].shape for k in ev)
    assert ev["kind"].dtype.kind == "U"
    assert r.sticks > 0 and "stick" in set(ev["kind"])
    # Impacts are on the seat.
    assert np.all(ev["y1"][ev["kind"] == "impact"] == 0.0)
    none = poppet.simulate(q=2.0, delta=10.0, t_end=20.0, samples=False)
    assert none.t.shape == (0,) and none.y.shape == (0, 3)


def test_hopf_and_the_orbit_match_the_command_line(cli):
    for delta in [3.0, 10.0, 25.0, 40.0]:
        s = run_json(cli, "hopf", "--delta", str(delta), "--json")
        p = poppet.hopf(delta=delta)
        assert len(p) == len(s["points"])
        for a, b in zip(p, s["points"]):
            assert (a.q, a.omega, a.l1, a.kind) == (b["q"], b["omega"], b["l1"], b["kind"])
    for q, delta in [(5.0, 10.0), (2.0, 10.0), (4.0, 10.0), (3.0, 20.0)]:
        s = run_json(cli, "orbit", "--q", str(q), "--delta", str(delta), "--json")
        o = poppet.orbit(q=q, delta=delta)
        assert o.period == s["period"]
        assert o.impacts_per_period == s["impacts_per_period"]
        assert o.stable == s["stable"]
        assert o.multipliers.dtype == np.complex128
        assert o.multipliers.tolist() == [complex(a, b) for a, b in s["multipliers"]]
    # Where the command line finds no periodic orbit (irregular motion at q = 7, δ = 10),
    # Python raises NoSolution with the same message.
    out = subprocess.run([cli, "orbit", "--q", "7", "--delta", "10"], capture_output=True, text=True)
    assert out.returncode != 0
    with pytest.raises(poppet.NoSolution) as e:
        poppet.orbit(q=7.0, delta=10.0)
    assert str(e.value) in out.stderr


def test_the_hopf_cycle_branch_matches_the_command_line(cli, tmp_path):
    s = run_json(
        cli, "continue", "--from", "hopf", "--delta", "10", "--no-figures", "--json",
        "--out", str(tmp_path),
    )
    b = poppet.continue_orbit(start="hopf", delta=10.0)
    kinds = [p["kind"] for p in b.special]
    assert "hopf" in kinds and "grazing" in kinds
    g = next(p for p in b.special if p["kind"] == "grazing")
    # The paper's grazing point at δ = 10: q ≈ 7.5572.
    assert g["q"] == pytest.approx(7.5572, abs=1e-4)
    # The same special points as the command line's, to the bit.
    mine = [(p["kind"], p["q"], p["delta"], p["period"]) for p in b.special]
    theirs = [(p["kind"], p["q"], p["delta"], p["period"]) for p in s["special"]]
    assert mine == theirs
    assert len(b.param) == s["points"]
    assert b.state.shape == (len(b.param), 3)
    assert b.stable.dtype == np.bool_


def test_bad_input_is_a_value_error_and_a_failed_computation_no_solution():
    bad = [
        lambda: poppet.simulate(q=-1.0),
        lambda: poppet.simulate(t_end=0.0),
        lambda: poppet.simulate(y0=(0.1, 0.0)),
        lambda: poppet.simulate(rtol=0.0),
        lambda: poppet.simulate(q=float("nan")),
        lambda: poppet.hopf(q_min=5.0, q_max=1.0),
        lambda: poppet.orbit(window=-1.0),
        lambda: poppet.continue_orbit(start="nowhere"),
        lambda: poppet.continue_orbit(start="orbit", q=5.0, delta=10.0),  # no `to`
        lambda: poppet.continue_orbit(stop_at=["folds"]),
        lambda: poppet.sweep(param="x"),
        lambda: poppet.sweep(n=0),
        lambda: poppet.sweep(direction="sideways"),
        lambda: poppet.map(nq=100_000, ndelta=100_000),
        lambda: poppet.preimages(k=0),
        lambda: poppet.preimages(section="diagonal"),
        lambda: poppet.units(None),
        lambda: poppet.units("/nonexistent/valve.toml"),
        lambda: poppet.units({"poppet": {"mass": "1 parsec"}}),
    ]
    for i, f in enumerate(bad):
        with pytest.raises(ValueError):
            f()
    with pytest.raises(poppet.NoSolution):
        poppet.orbit(q=50.0, delta=10.0)  # the stable equilibrium: no periodic orbit
    assert issubclass(poppet.NoSolution, Exception)


def test_a_physical_valve_from_a_file_or_a_dict(cli):
    path = ROOT / "examples" / "oil-valve.toml"
    u = poppet.units(str(path))
    out = subprocess.run([cli, "units", str(path)], capture_output=True, text=True, check=True)
    s = json.loads(out.stdout)
    for k in ["kappa", "delta", "beta", "q", "r"]:
        assert u["dimensionless"][k] == s["dimensionless"][k]
    # The same valve as a dict (TOML read by Python) gives the same parameters.
    import tomllib

    with open(path, "rb") as f:
        d = tomllib.load(f)
    assert poppet.units(d)["dimensionless"] == u["dimensionless"]
    r = poppet.simulate(valve=str(path), t_end=20.0)
    assert r.summary["parameters"]["delta"] == u["dimensionless"]["delta"]


def test_sweep_map_chart_and_preimages_have_their_shapes():
    pts = poppet.sweep(start=1.0, end=9.5, n=6, delta=10.0)
    assert len(pts) == 12 and {p["direction"] for p in pts} == {"up", "down"}
    # Above the Hopf point (q ≈ 8.49) the equilibrium is stable from either side.
    top = [p for p in pts if p["value"] == 9.5]
    assert all(p["class"] == "equilibrium" for p in top)
    m = poppet.map(nq=5, ndelta=3)
    assert m["q"].shape == m["class"].shape == m["coexistence"].shape == (15,)
    pre = poppet.preimages(q=0.1, delta=10.0, k=2, samples=20)
    assert pre["y"].shape == (len(pre["k"]), 3)
    assert set(pre["k"]) == {1, 2}
    assert np.all(pre["y"][:, 0] == 0.0) and np.all(pre["y"][:, 1] < 0.0)


def test_a_long_call_releases_the_gil_and_stops_on_ctrl_c():
    # While a long run computes, another Python thread keeps running (the GIL is released);
    # SIGINT after 0.3 s ends the run with KeyboardInterrupt within a second. Python's own
    # handler is installed first: a process started in the background by a shell without job
    # control inherits SIGINT ignored, and Python then keeps it ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.01)

    threading.Thread(target=tick, daemon=True).start()
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        poppet.simulate(q=2.0, delta=10.0, t_end=1e7, samples=False)
    elapsed = time.monotonic() - t0
    stop.set()
    assert 0.25 < elapsed < 1.5, elapsed
    assert sum(1 for t in ticks if t0 < t < t0 + 0.3) >= 10
    # A map stops the same way, between grid points.
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        poppet.map(nq=200, ndelta=200)
    assert time.monotonic() - t0 < 3.0


def test_to_pandas_gives_the_samples_and_the_events():
    pd = pytest.importorskip("pandas")
    r = poppet.simulate(q=2.0, delta=10.0, t_end=30.0)
    samples, events = r.to_pandas()
    assert isinstance(samples, pd.DataFrame) and list(samples.columns) == ["t", "y1", "y2", "y3"]
    assert len(samples) == len(r.t) and np.array_equal(samples["y3"].to_numpy(), r.y[:, 2])
    assert list(events.columns) == ["kind", "t", "y1", "y2", "y3"]
    assert (events["kind"] == "impact").sum() == r.impacts


def test_check_is_the_clis_check(cli, tmp_path):
    """poppet.check and `poppet check --json` give the same verdicts, ranges and margins."""
    valve = str(ROOT / "examples" / "oil-valve-lift.toml")
    mine = poppet.check(valve, points=10)
    cli = run_json(cli, "check", valve, "--points", "10", "--json", "--out", str(tmp_path))
    for key in ["set_pressure_bar", "rated_flow_lpm", "ranges", "hopf",
                "overpressure_mean_percent", "overpressure_peak_percent", "blowdown_percent",
                "verdicts", "overall", "definitions", "pinned_from"]:
        assert mine[key] == cli[key], key
    assert any(v["name"] == "stable-at-rated-flow" and v["pass"] for v in mine["verdicts"])


def test_check_refuses_bad_requests():
    valve = str(ROOT / "examples" / "oil-valve.toml")
    for kwargs in [dict(points=1), dict(lift_limit=2.0), dict(flow_lpm=-1.0),
                   dict(flow_range_lpm=(5.0, 1.0)), dict(lift_max=-1.0)]:
        with pytest.raises(ValueError):
            poppet.check(valve, **kwargs)
    with pytest.raises(ValueError):
        poppet.check(None)


def test_every_keyword_default_is_the_library_s():
    # One home for defaults: each function's keyword defaults equal the library's constants
    # (the same ones the command line's flags take their defaults from).
    import inspect

    table = json.loads(poppet._poppet.defaults())
    assert len(table) >= 10
    for name, want in table.items():
        params = inspect.signature(getattr(poppet, name)).parameters
        for key, value in want.items():
            got = params[key].default
            if isinstance(value, list):
                assert tuple(got) == tuple(value), (name, key, got, value)
            else:
                assert got == value, (name, key, got, value)


def test_the_chart_is_the_command_line_s_chart(cli, tmp_path):
    # The same chart through Python and `poppet chart`: every cell's class and coexistence
    # mark, and the curves point by point.
    c = poppet.chart(q=(0.05, 14.0), delta=(1.0, 20.0), n=6)
    assert c["classes"].shape == c["coexistence"].shape == (6, 6)
    assert c["q"].shape == c["delta"].shape == (6,)
    s = run_json(
        cli, "chart", "--n", "6", "--q-range", "0.05:14", "--delta-range", "1:20",
        "--quiet", "--json", "--allow-missing", "--out", str(tmp_path),
    )
    rows = (tmp_path / "map" / "map.csv").read_text().strip().splitlines()
    head = rows[0].split(",")
    cells = [r.split(",") for r in rows[1:]]
    assert len(cells) == 36
    for i, row in enumerate(cells):
        assert row[head.index("class")] == c["classes"][i // 6, i % 6]
        assert (row[head.index("coexistence")] == "true") == c["coexistence"][i // 6, i % 6]
    mine = c["curves"]["curves"]
    assert len(mine) == len(s["curves"])
    for a, b in zip(mine, s["curves"]):
        assert a["kind"] == b["part"]
        assert [tuple(p) for p in a["points"]] == [(p["q"], p["delta"]) for p in b["points"]]


def test_a_valve_file_that_never_ends_is_refused():
    # /dev/zero would be read until memory runs out: the file is refused past the limit.
    if not os.path.exists("/dev/zero"):
        pytest.skip("no /dev/zero")
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="larger than"):
        poppet.simulate(valve="/dev/zero")
    assert time.monotonic() - t0 < 5.0
