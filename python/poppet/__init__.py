"""poppet from Python: the pressure relief valve of Hős & Champneys (Physica D, 2012).

Every function takes the valve as keywords: ``q``, ``delta``, ``kappa``, ``beta``, ``r``
(dimensionless; unset ones keep the paper's defaults κ = 1.25, β = 20, r = 0.8), and
optionally ``valve=``, a physical valve (the path of a TOML file as in the repository's
``examples/``, or a dict of the same shape with unit strings such as ``"2.5 bar"``), whose
dimensionless parameters the keywords then override.

Results are plain objects with numpy arrays. Errors are Python exceptions: ``ValueError`` for
bad input, :class:`NoSolution` for a valid computation that found no answer; long calls
release the GIL and stop on Ctrl-C (``KeyboardInterrupt``).

User-defined models stay in Rust for now (see the library guide, chapter 2).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _poppet
from ._poppet import NoSolution

__version__ = _poppet.__version__

__all__ = [
    "NoSolution",
    "simulate",
    "Simulation",
    "hopf",
    "hopf_curve",
    "HopfPoint",
    "HopfCurve",
    "orbit",
    "Orbit",
    "continue_orbit",
    "Branch",
    "sweep",
    "map",
    "chart",
    "preimages",
    "units",
    "check",
]

ValveLike = Union[None, str, "os.PathLike[str]", Dict[str, Any]]


def _spec(valve: ValveLike, **params: Optional[float]) -> str:
    """The valve of a call as the JSON text the compiled core reads."""
    spec: Dict[str, Any] = {
        "params": {k: float(v) for k, v in params.items() if v is not None}
    }
    if valve is None:
        pass
    elif isinstance(valve, dict):
        spec["physical"] = valve
    elif isinstance(valve, (str, os.PathLike)):
        limit = _poppet.MAX_FILE_BYTES
        try:
            with open(valve, encoding="utf-8") as f:
                text = f.read(limit + 1)
        except (OSError, UnicodeDecodeError) as e:
            raise ValueError(f"cannot read valve file {valve}: {e}") from None
        if len(text) > limit:
            raise ValueError(
                f"valve file {valve} is larger than {limit // 1024} KiB: not a valve file"
            )
        spec["physical_toml"] = text
    else:
        raise ValueError("valve must be a TOML file path or a dict")
    return json.dumps(spec, allow_nan=True)


def _state(y0: Optional[Sequence[float]]) -> Optional[Tuple[float, float, float]]:
    if y0 is None:
        return None
    y = tuple(float(v) for v in y0)
    if len(y) != 3:
        raise ValueError(f"y0 needs three values (y1, y2, y3), got {len(y)}")
    return y  # type: ignore[return-value]


def _floats(rows: List[Any]) -> np.ndarray:
    """A float array from JSON numbers, with NaN where JSON had null."""
    return np.array([np.nan if v is None else v for v in rows], dtype=float)


def _complex(pairs: List[List[float]]) -> np.ndarray:
    return np.array([complex(re, im) for re, im in pairs], dtype=complex)


@dataclass
class Simulation:
    """A simulated run.

    ``t`` and ``y`` are the samples (``y`` of shape (n, 3): lift y1, velocity y2, pressure
    y3); ``events`` holds numpy arrays ``kind``, ``t``, ``y1``, ``y2``, ``y3`` (for an impact
    the state just before it; for summed chatter its end). ``summary`` has every counter of
    the run (``steps``, ``grazes``, ``chatters``, ``max_chatter_error``, ...).
    """

    impacts: int
    sticks: int
    nfev: int
    y_end: np.ndarray
    t: np.ndarray
    y: np.ndarray
    events: Dict[str, np.ndarray]
    completed: bool
    error: Optional[str]
    summary: Dict[str, Any] = field(repr=False)

    def to_pandas(self):
        """The samples and the events as two pandas DataFrames (needs pandas)."""
        import pandas as pd

        samples = pd.DataFrame(
            {"t": self.t, "y1": self.y[:, 0], "y2": self.y[:, 1], "y3": self.y[:, 2]}
        )
        return samples, pd.DataFrame(self.events)


def simulate(
    q: Optional[float] = None,
    delta: Optional[float] = None,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    y0: Optional[Sequence[float]] = None,
    t_end: float = 100.0,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    dt: Optional[float] = None,
    max_steps: int = 10_000_000,
    resolve_chatter: bool = False,
    samples: bool = True,
    points_per_step: int = 4,
    valve: ValveLike = None,
) -> Simulation:
    """Simulates the valve from ``y0`` (default ``(0.1, 0, δ)``) to ``t_end``.

    Impacts are located to near machine precision, chatter is summed to its accumulation point
    (``resolve_chatter=True`` resolves every impact instead), sticking and release are exact.
    ``dt`` gives uniform samples (default: every step, with ``points_per_step - 1`` points
    inside it, and both sides of every event; inside summed chatter the bounces themselves);
    ``samples=False`` keeps only the events. A run that fails part-way (a budget) returns what
    it computed with ``completed`` false and the reason in ``error``.
    """
    d = _poppet.simulate(
        _spec(valve, q=q, delta=delta, kappa=kappa, beta=beta, r=r),
        _state(y0),
        float(t_end),
        float(rtol),
        float(atol),
        None if dt is None else float(dt),
        int(max_steps),
        bool(resolve_chatter),
        bool(samples),
        int(points_per_step),
    )
    s = json.loads(d["summary"])
    ey = d["event_y"]
    events = {
        "kind": np.array(d["event_kind"], dtype=str),
        "t": d["event_t"],
        "y1": ey[:, 0].copy(),
        "y2": ey[:, 1].copy(),
        "y3": ey[:, 2].copy(),
    }
    return Simulation(
        impacts=s["impacts"],
        sticks=s["sticks"],
        nfev=s["nfev"],
        y_end=d["y_end"],
        t=d["t"],
        y=d["y"],
        events=events,
        completed=s["completed"],
        error=s["error"],
        summary=s,
    )


@dataclass
class HopfPoint:
    """A Hopf point of the equilibrium: where, its frequency ``omega``, its first Lyapunov
    coefficient ``l1`` and ``kind`` (``supercritical``, ``subcritical`` or ``degenerate``)."""

    q: float
    delta: float
    omega: float
    l1: float
    kind: str


def _hopf_point(p: Dict[str, Any]) -> HopfPoint:
    return HopfPoint(
        q=p["q"],
        delta=p["delta"],
        omega=p["omega"],
        l1=np.nan if p["l1"] is None else p["l1"],
        kind=p["kind"],
    )


def hopf(
    delta: Optional[float] = None,
    q_min: float = 1e-3,
    q_max: float = 1e3,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    valve: ValveLike = None,
) -> List[HopfPoint]:
    """The Hopf points of the equilibrium branch for q in ``[q_min, q_max]`` at fixed δ."""
    pts = json.loads(
        _poppet.hopf(
            _spec(valve, delta=delta, kappa=kappa, beta=beta, r=r),
            float(q_min),
            float(q_max),
        )
    )
    return [_hopf_point(p) for p in pts]


@dataclass
class HopfCurve:
    """The Hopf curve in (q, δ): arrays ``q``, ``delta``, ``omega``, ``l1``, ``kind`` along
    it, and its Bautin points (l1 = 0)."""

    q: np.ndarray
    delta: np.ndarray
    omega: np.ndarray
    l1: np.ndarray
    kind: np.ndarray
    bautin: List[HopfPoint]


def hopf_curve(
    delta_min: float = 0.001,
    delta_max: float = 50.0,
    q_max: float = 1e4,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    valve: ValveLike = None,
) -> HopfCurve:
    """The Hopf curve for δ in ``[delta_min, delta_max]``, with its Bautin points."""
    c = json.loads(
        _poppet.hopf_curve(
            _spec(valve, kappa=kappa, beta=beta, r=r),
            float(delta_min),
            float(delta_max),
            float(q_max),
        )
    )
    pts = c["points"]
    return HopfCurve(
        q=_floats([p["q"] for p in pts]),
        delta=_floats([p["delta"] for p in pts]),
        omega=_floats([p["omega"] for p in pts]),
        l1=_floats([p["l1"] for p in pts]),
        kind=np.array([p["kind"] for p in pts], dtype=str),
        bautin=[_hopf_point(p) for p in c["bautin"]],
    )


@dataclass
class Orbit:
    """An attracting periodic orbit: its ``period``, impacts per period, whether it
    ``sticks``, its Floquet ``multipliers`` (complex, the trivial multiplier 1 first), ``stable``,
    and ``point``, its state on the section."""

    period: float
    impacts_per_period: int
    sticks: bool
    multipliers: np.ndarray
    stable: bool
    point: np.ndarray


def orbit(
    q: Optional[float] = None,
    delta: Optional[float] = None,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    y0: Optional[Sequence[float]] = None,
    transient: float = 300.0,
    window: float = 200.0,
    valve: ValveLike = None,
) -> Orbit:
    """The periodic orbit the motion from ``y0`` settles on, refined by Newton's method on
    its impact (or section) map. Raises :class:`NoSolution` where the motion settles on no
    periodic orbit (an equilibrium, chaos)."""
    o = json.loads(
        _poppet.orbit(
            _spec(valve, q=q, delta=delta, kappa=kappa, beta=beta, r=r),
            _state(y0),
            float(transient),
            float(window),
        )
    )
    return Orbit(
        period=o["period"],
        impacts_per_period=o["impacts_per_period"],
        sticks=o["sticks"],
        multipliers=_complex(o["multipliers"]),
        stable=o["stable"],
        point=np.array(o["point"], dtype=float),
    )


@dataclass
class Branch:
    """A branch of periodic orbits: arrays along it (``param``, ``period``, ``amplitude``,
    ``min_position``, ``stable``, ``label``), the state on the section (``state``, shape
    (n, 3)), the multipliers of each point, the special points found (``special``: a list of
    dicts with ``kind``, ``param``, ``q``, ``delta``, ``period``), why it ended (``stop``) and
    the full result (``raw``: the doubled branch, the impacting branch through grazing, the
    Hopf point)."""

    param: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    min_position: np.ndarray
    stable: np.ndarray
    label: List[Optional[str]]
    state: np.ndarray
    multipliers: List[np.ndarray]
    special: List[Dict[str, Any]]
    stop: Any
    raw: Dict[str, Any] = field(repr=False)


def _branch(points: List[Dict[str, Any]], raw: Dict[str, Any], special, stop) -> Branch:
    return Branch(
        param=_floats([p["param"] for p in points]),
        period=_floats([p["period"] for p in points]),
        amplitude=_floats([p["amplitude"] for p in points]),
        min_position=_floats([p["min_position"] for p in points]),
        stable=np.array([p["stable"] for p in points], dtype=bool),
        label=[p["label"] for p in points],
        state=np.array([p["state"] for p in points], dtype=float).reshape(-1, 3),
        multipliers=[_complex(p["multipliers"]) for p in points],
        special=special,
        stop=stop,
        raw=raw,
    )


def continue_orbit(
    start: str = "hopf",
    param: str = "q",
    to: Optional[float] = None,
    q: Optional[float] = None,
    delta: Optional[float] = None,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    tol: float = 1e-10,
    stop_at: Sequence[str] = (),
    switch: bool = False,
    through_grazing: bool = False,
    valve: ValveLike = None,
) -> Branch:
    """Continues a branch of periodic orbits in ``param``.

    ``start="hopf"`` follows the cycle born at the Hopf point to its grazing (``to`` only
    bounds it); ``start="orbit"`` starts from the attracting orbit at the given parameters
    and runs to ``to`` (required), through folds, period doublings and grazing, whose
    points are located and labelled. ``switch`` also follows the doubled branch from the
    first period doubling; ``through_grazing`` the impacting branch born at grazing.
    """
    r_ = json.loads(
        _poppet.continue_orbit(
            _spec(valve, q=q, delta=delta, kappa=kappa, beta=beta, r=r),
            start,
            param,
            None if to is None else float(to),
            float(tol),
            list(stop_at),
            bool(switch),
            bool(through_grazing),
        )
    )
    res = r_["result"]
    return _branch(res["points"], res, r_["special"], res.get("stop"))


def sweep(
    param: str = "q",
    start: float = 0.1,
    end: float = 10.0,
    n: int = 100,
    direction: str = "both",
    q: Optional[float] = None,
    delta: Optional[float] = None,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    y0: Optional[Sequence[float]] = None,
    transient: float = 300.0,
    window: float = 200.0,
    tol: float = 1e-8,
    valve: ValveLike = None,
) -> List[Dict[str, Any]]:
    """A brute-force sweep of ``n`` values of ``param`` from ``start`` to ``end``.

    ``direction``: ``"up"``, ``"down"`` (each value starts from the previous one's end, so
    hysteresis shows), ``"both"`` (the two side by side on two threads) or ``"fresh"`` (every
    value from ``y0``, in parallel). Each point is a dict with ``value``, ``direction``,
    ``class`` and ``attractor`` (impact speeds, pressure maxima, period estimate).
    """
    dirs = ["up", "down"] if direction == "both" else [direction]
    return json.loads(
        _poppet.sweep(
            _spec(valve, q=q, delta=delta, kappa=kappa, beta=beta, r=r),
            param,
            float(start),
            float(end),
            int(n),
            dirs,
            _state(y0),
            float(transient),
            float(window),
            float(tol),
        )
    )


def map(  # noqa: A001 - the name the CLI uses
    q: Tuple[float, float] = (0.05, 12.0),
    delta: Tuple[float, float] = (1.0, 20.0),
    nq: int = 40,
    ndelta: int = 30,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    tol: float = 1e-8,
    probe: bool = True,
    transient: float = 100.0,
    window: float = 50.0,
    valve: ValveLike = None,
) -> Dict[str, np.ndarray]:
    """The brute-force (q, δ) map on an ``nq`` × ``ndelta`` grid, computed on all cores.

    Returns arrays ``q``, ``delta``, ``class`` (the library's class names: ``equilibrium``,
    ``periodic``, ``impacting-periodic-k``, ``chatter-sticking``, ``pinned``,
    ``impacting-stop-k``, ``irregular``, or ``failed``) and ``coexistence`` (a stable
    equilibrium beside an oscillation, seen with ``probe``), one entry per grid point, q the
    slow index. The defaults (window, tolerance) are the library's map defaults, as for
    ``poppet map``.
    """
    cells = json.loads(
        _poppet.map(
            _spec(valve, kappa=kappa, beta=beta, r=r),
            (float(q[0]), float(q[1])),
            (float(delta[0]), float(delta[1])),
            int(nq),
            int(ndelta),
            float(tol),
            bool(probe),
            float(transient),
            float(window),
        )
    )
    return {
        "q": _floats([c["q"] for c in cells]),
        "delta": _floats([c["delta"] for c in cells]),
        "class": np.array([c["class"] for c in cells], dtype=str),
        "coexistence": np.array([c["coexistence"] for c in cells], dtype=bool),
    }


def chart(
    q: Tuple[float, float] = (0.05, 12.0),
    delta: Tuple[float, float] = (1.0, 20.0),
    n: int = 100,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    tol: float = 1e-10,
    curves: bool = True,
    valve: ValveLike = None,
) -> Dict[str, Any]:
    """The stability chart in (q, δ), the same library study as ``poppet chart`` and the
    explorer's chart: the brute-force map on an ``n`` × ``n`` grid (``q`` and ``delta`` the
    axis values, ``classes`` and ``coexistence`` an ``(n, n)`` array each, rows δ, columns
    q) and, with ``curves``, the Hopf, grazing, period-doubling, fold and end-of-sticking
    curves (``curves``: the library's result, each curve with its ``kind`` and points, and
    its ``failures``: never dropped silently). ``missing`` lists what could not be
    computed; ``tol`` is the curves' tolerance."""
    res = json.loads(
        _poppet.chart(
            _spec(valve, kappa=kappa, beta=beta, r=r),
            (float(q[0]), float(q[1])),
            (float(delta[0]), float(delta[1])),
            int(n),
            bool(curves),
            float(tol),
        )
    )
    nn = int(n)
    res["q"] = _floats(res["q"])
    res["delta"] = _floats(res["delta"])
    res["classes"] = np.array(res["classes"], dtype=str).reshape(nn, nn)
    res["coexistence"] = np.array(res["coexistence"], dtype=bool).reshape(nn, nn)
    return res


def preimages(
    q: Optional[float] = None,
    delta: Optional[float] = None,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
    k: int = 5,
    y3_max: Optional[float] = None,
    samples: int = 200,
    section: str = "impact",
    valve: ValveLike = None,
) -> Dict[str, np.ndarray]:
    """The pre-images of orders 1 to ``k`` of the grazing set ``{y1 = 0, y2 = 0, y3 > δ}``
    on the impact section (``section="velocity-zero"``: on y2 = 0). Returns arrays ``k``,
    ``branch``, ``g`` (the pressure of the grazing point reached) and ``y`` (shape (n, 3))."""
    pts = json.loads(
        _poppet.preimages(
            _spec(valve, q=q, delta=delta, kappa=kappa, beta=beta, r=r),
            int(k),
            None if y3_max is None else float(y3_max),
            int(samples),
            section,
        )
    )
    return {
        "k": np.array([p["k"] for p in pts], dtype=int),
        "branch": np.array([p["branch"] for p in pts], dtype=int),
        "g": _floats([p["g"] for p in pts]),
        "y": np.array([p["y"] for p in pts], dtype=float).reshape(-1, 3),
    }


def units(valve: ValveLike) -> Dict[str, Any]:
    """A physical valve's dimensionless parameters (``kappa``, ``delta``, ``beta``, ``q``,
    ``r``) and its reference scales in SI units (lift, pressure, time, velocity, flow,
    frequency), with its set pressure."""
    if valve is None:
        raise ValueError("units needs a physical valve (a TOML file path or a dict)")
    return json.loads(_poppet.units(_spec(valve)))


def check(
    valve: ValveLike,
    *,
    flow_lpm: Optional[float] = None,
    flow_range_lpm: Optional[Tuple[float, float]] = None,
    points: int = 40,
    lift_limit: Optional[float] = None,
    max_overpressure: float = 10.0,
    blowdown_band: Tuple[float, float] = (2.0, 20.0),
    lift_max: Optional[float] = None,
    q: Optional[float] = None,
    delta: Optional[float] = None,
    kappa: Optional[float] = None,
    beta: Optional[float] = None,
    r: Optional[float] = None,
) -> Dict[str, Any]:
    """The designer's verdict on a physical valve, as ``poppet check`` gives it: the regimes
    over a flow range swept up and down (``ranges``), the Hopf point (``hopf``) and grazing,
    ``overpressure_mean_percent``, ``overpressure_peak_percent`` and
    ``overpressure_transient_percent`` at the rated flow, ``blowdown_percent`` (None for a
    constant area), the highest pressure and impact velocity, ``verdicts`` (each ``name``,
    ``threshold``, ``value``, ``pass``, ``applies``, ``first_failure_lpm``) and ``overall``;
    the terms under ``definitions``; every flow under ``points``. Flows are in l/min, pressures
    in bar.

    ``flow_lpm`` is the rated flow (default: the valve file's pump flow), ``flow_range_lpm``
    the range checked (default 0 to 1.2 x rated), ``lift_limit`` a fraction of the full lift
    for a side-by-side check with the lift stopped there (``what_if``). The dimensionless
    keywords (``lift_max`` the upper stop) override the file's values.
    """
    if valve is None:
        raise ValueError("check needs a physical valve (a TOML file path or a dict)")
    return json.loads(
        _poppet.check(
            _spec(valve, q=q, delta=delta, kappa=kappa, beta=beta, r=r, lift_max=lift_max),
            None if flow_lpm is None else float(flow_lpm),
            None if flow_range_lpm is None else (float(flow_range_lpm[0]), float(flow_range_lpm[1])),
            int(points),
            None if lift_limit is None else float(lift_limit),
            float(max_overpressure),
            (float(blowdown_band[0]), float(blowdown_band[1])),
        )
    )
