"""The study meets its stops: the seats in transient runs with end-stops and friction.

The linear study rates each seat by exact stationary values and constrains its
working space (SWS), because in a real seat the travel ends at buffers.  Here the
passive, the paper's and the optimized seat run with those buffers and with the
linkage's dry friction, on ISO 8608 class C and D roads at 72 and 108 km/h
(:data:`SCENARIOS`), and the linear conclusions are compared with what the runs give.

The netlist is the model: each run's deck is the study's seat netlist (its ``to_net``
text, parameters included) standing on the bundled quarter car (one-way, as in the
study: ``Ebase`` makes the seat base follow the body's velocity without loading it),
plus an ``endstop`` and a ``coulomb`` instance of ``netlists/lib/nonlinear.lib``
between seat and base.  The road is a seeded realisation
(:meth:`isd.ride.road.Road.velocity_realisation`) written into the deck as the
``PWL(...)`` points of ``Vroad`` — inline, because ngspice 39 has no ``PWL file=``
(it aborts on it, checked live) and the deck runs in ``ngspice -b`` as it is.  Two
ammeters give the numbers: ``i(Vam)``, the current of a 1 F capacitor whose voltage is
``v(seat)``, is the seat's acceleration [m/s²]; ``i(Vstop)`` is the end-stop's force [N].

Every output time is a PWL point, so both simulators land on the same times and the
metrics are computed on that grid alike (:func:`metrics`).
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from circuits import Netlist, parse_string
from circuits.writer import to_net
from isd.ride.comfort import batch_mean_squares, rms_with_error, vdv, vdv_gaussian, weighted
from isd.ride.road import Road

#: The scenarios: key → (ISO 8608 class, speed [km/h]).
SCENARIOS = {"C_72": ("C", 72.0), "C_108": ("C", 108.0), "D_72": ("D", 72.0),
             "D_108": ("D", 108.0)}
#: The seats compared (keys of the study's metrics).
DESIGNS = ("passive", "paper_isd", "optimized")
#: Seconds run before the metrics' window: the deck starts at rest (its operating point)
#: while the road is stationary from t = 0; the slowest modes (body bounce ~1 Hz, Wk's
#: 0.4 Hz high-pass) decay by e⁻⁵ and more in 5 s.
SETTLE = 5.0
#: Batches of the batch-means standard errors.
BATCHES = 20
#: The decks' ``.options reltol`` (ngspice's default is 1e-3).  The step control holds each
#: step's truncation error to about trtol·reltol of the charges; at 1e-3 the two
#: simulators' runs of a 100 s class D deck at 108 km/h (16 impacts) differ by 6e-4 in seat
#: RMS and 3.6e-3 in VDV, each integrator's own error at the impacts' peaks; at 1e-4 by
#: 2e-6 and 6e-6 (impacts alike) for 1.36 times the steps.  Written into the deck, so that
#: ``ngspice -b`` runs it at the same tolerances.
RELTOL = 1e-4
#: The decks' ``.options abstol`` [A], the floor of every branch current's tolerance: here
#: a force [N] or, in the ammeter of the 1 F capacitor, an acceleration [m/s²].  ngspice's
#: default 1e-12 (1 pN) is an electrical scale; at reltol 1e-4 it leaves the relative
#: tolerance alone near a force's zero, and the optimized seat's fast electrical mode
#: (L/R ≈ 0.7 µs with c33 at its bound) then drives the step below delmin at t ≈ 50 µs,
#: in ngspice 39 as here ("timestep too small").  1 µN is far below every force that
#: matters in a seat (tens to thousands of newtons).
ABSTOL = 1e-6
#: Where the values of :class:`Stops` come from (written into the report and summary).
SOURCES = {
    "gap": "±50 mm free travel: the issue's typical commercial-vehicle seat (a 100 mm "
           "stroke); an assumption, not a measurement of the study's seat (the paper gives "
           "no travel)",
    "k": "200 kN/m, the default of netlists/lib/nonlinear.lib's endstop (a rubber buffer "
         "about 13 × the seat spring k1)",
    "c": "1 kN·s/m while in contact, the default of netlists/lib/nonlinear.lib's endstop",
    "f0": "50 N, an assumed linkage friction (no value is published for this seat)",
    "v0": "10 mm/s stick band: small against the seat's relative velocities (~0.1 m/s RMS) "
          "and wide enough that a reversal is not a near-discontinuity for the time step",
}


@dataclass(frozen=True)
class Stops:
    """End-stops and friction between seat and base.

    gap : free travel to each stop [m]; k : stop stiffness [N/m]; c : stop damping in
    contact [N·s/m]; f0 : Coulomb friction [N] (0: none); v0 : its stick band [m/s].
    """

    gap: float = 0.05
    k: float = 2e5
    c: float = 1e3
    f0: float = 50.0
    v0: float = 0.01

    @classmethod
    def of(cls, config) -> "Stops":
        """The stops of a :class:`isd.study.config.StudyConfig`."""
        return cls(config.endstop_gap, config.endstop_k, config.endstop_c,
                   config.friction_f0, config.friction_v0)


@dataclass(frozen=True)
class Run:
    """One run on its output grid: time [s], seat acceleration [m/s²], seat-to-base
    travel ``x(seat) − x(base)`` [m], end-stop force on the base [N]."""

    time: np.ndarray
    acc: np.ndarray
    travel: np.ndarray
    stop_force: np.ndarray
    steps: int = 0
    seconds: float = 0.0


def _cards(text: str) -> list[str]:
    """The cards of a netlist text, ``+`` continuations kept with their card."""
    cards: list[list[str]] = []
    for line in text.splitlines():
        if line.startswith("+") and cards:
            cards[-1].append(line)
        else:
            cards.append([line])
    return ["\n".join(c) for c in cards]


def _parts(net: Netlist) -> tuple[list[str], list[str], list[str], list[str]]:
    """``to_net(net)`` split into annotations, ``.param`` cards, subcircuit definitions
    and top-level element cards (the title, analyses, ``.print`` and ``.end`` dropped)."""
    notes, params, subckts, elements = [], [], [], []
    inside = False
    for card in _cards(to_net(net))[1:]:
        low = card.lower()
        if inside or low.startswith(".subckt"):
            subckts.append(card)
            inside = not low.startswith(".ends")
        elif low.startswith("*@"):
            notes.append(card)
        elif low.startswith(".param"):
            params.append(card)
        elif not low.startswith((".", "*")) and card.strip():
            elements.append(card)
    return notes, params, subckts, elements


def library_subckts(lib_text: str, names=("endstop", "coulomb")) -> str:
    """The definitions ``names`` of a library's text, each with the comment block above it."""
    lines = lib_text.splitlines()
    out: list[str] = []
    for name in names:
        start = next((i for i, ln in enumerate(lines)
                      if ln.lower().split()[:2] == [".subckt", name]), None)
        if start is None:
            raise ValueError(f"the library defines no subcircuit '{name}'")
        first = start
        while first > 0 and lines[first - 1].startswith("*"):
            first -= 1
        end = next(i for i in range(start, len(lines)) if lines[i].lower().startswith(".ends"))
        out += lines[first:end + 1] + [""]
    return "\n".join(out)


def _pwl(name: str, t: np.ndarray, v: np.ndarray) -> str:
    """``name road 0 PWL(t v ...)`` on lines of about 100 characters (9 digits: the deck's
    numbers are the road, for both simulators)."""
    pairs = [f"{a:.9g} {b:.9g}" for a, b in zip(t, v)]
    lines, cur = [], f"{name} road 0 PWL("
    for p in pairs:
        if len(cur) + len(p) > 100:
            lines.append(cur)
            cur = "+"
        cur += ("" if cur.endswith("(") else " ") + p
    return "\n".join(lines + [cur + ")"])


def deck(seat: Netlist, vehicle: Netlist, lib_text: str, t: np.ndarray, v: np.ndarray,
         stops: Stops, title: str) -> str:
    """The deck of one run: ``seat`` on ``vehicle``, driven by the road velocity ``v`` [m/s]
    at times ``t`` [s] (the output step and stop time are those of ``t``)."""
    notes, params, subckts, elements = _parts(seat)
    _, _, _, car = _parts(vehicle)
    source = next(c.split()[0] for c in elements if c.lower().startswith("v"))
    road = next(c.split()[0] for c in car if c.lower().startswith("v"))
    dt = float(t[1] - t[0])
    body = [("Ebase base 0 body 0 1" if c.split()[0] == source else c) for c in elements]
    lines = [title,
             "* The study's seat netlist standing on the bundled quarter car (one-way: Ebase",
             "* sets v(base) = v(body) without loading the body), with end-stops and linkage",
             "* friction between seat and base (netlists/lib/nonlinear.lib).  The road is the",
             "* seeded ISO 8608 road velocity [m/s] as PWL points.  i(Vam) = seat acceleration",
             "* [m/s^2] (a 1 F capacitor at v(seat)); i(Vstop) = end-stop force [N];",
             "* v(xstop.x) = seat-to-base travel [m].",
             f"*@ input {road}",
             *[n for n in notes if not n.lower().startswith("*@ input")],
             *params, *subckts, library_subckts(lib_text).rstrip(),
             _pwl(road, t, v),
             *[c for c in car if c.split()[0] != road],
             *body,
             f"Xstop seat sa endstop gap={stops.gap!r} k={stops.k!r} c={stops.c!r}",
             "Vstop sa base 0"]
    if stops.f0 > 0:
        lines.append(f"Xfric seat base coulomb f0={stops.f0!r} v0={stops.v0!r}")
    lines += ["Eacc acc 0 seat 0 1", "Vam acc am 0", "Cacc am 0 1",
              "* tolerances of the mechanics (isd.study.nonlinear.RELTOL, ABSTOL): the",
              "* truncation error ten times below ngspice's default, currents (forces [N])",
              "* resolved to 1 uN",
              f".options reltol={RELTOL:g} abstol={ABSTOL:g}",
              f".tran {dt!r} {float(t[-1])!r}", ".print tran i(vam) v(xstop.x) i(vstop)",
              ".end"]
    return "\n".join(lines) + "\n"


def simulate(text: str, path: str = "<deck>") -> Run:
    """Run a deck of :func:`deck` with :func:`analog.nonlinear.tran.tran`."""
    from analog.nonlinear.tran import tran

    t0 = _time.perf_counter()
    r = tran(parse_string(text, path))
    return Run(r.time, r["i(vam)"], r["v(xstop.x)"], r["i(vstop)"], int(r.stats["steps"]),
               _time.perf_counter() - t0)


def simulate_all(decks: dict[str, str], workers: int = 0):
    """Run every deck (name → text) with :func:`simulate`, yielding ``(name, Run)`` as each
    ends: in this process when ``workers`` is 0, else as tasks of a local Dask cluster of
    ``workers`` processes (:func:`isd.cluster.local_client`; the runs are independent, and
    the same deck gives the same run in any process)."""
    if workers <= 0:
        for name, text in decks.items():
            yield name, simulate(text, name)
        return
    from isd.cluster import local_client

    with local_client(min(workers, len(decks)), "the study's runs with end-stops on "
                      "several processes (--workers)") as client:
        from distributed import as_completed

        futures = {client.submit(simulate, text, name, key=f"isd-study-{name}", pure=False):
                   name for name, text in decks.items()}
        for future in as_completed(futures):
            yield futures[future], future.result()


def impacts(travel: np.ndarray, gap: float) -> np.ndarray:
    """Indices where the travel enters a stop: ``|x| > gap`` after ``|x| ≤ gap``."""
    out = np.abs(np.asarray(travel)) > gap
    return np.flatnonzero(out[1:] & ~out[:-1]) + 1


def metrics(run: Run, gap: float, settle: float = SETTLE) -> dict[str, float]:
    """The run's metrics over ``[settle, end]``: seat RMS [m/s²] with its batch-means
    standard error, Wk RMS, VDV of the Wk-weighted seat acceleration (ISO 2631-1 §6.3,
    over the window) [m/s^1.75], peak |a| [m/s²], impacts and impacts per minute, peak
    |travel| [m] and stop force [N]."""
    dt = float(run.time[1] - run.time[0])
    k0 = int(round(settle / dt))
    a = np.asarray(run.acc)[k0:]
    aw = weighted(run.acc, dt)[k0:]  # the filter runs from t = 0 and settles with the seat
    rms, se = rms_with_error(a, BATCHES)
    hits = impacts(run.travel, gap)
    n = int(np.sum(hits >= k0))
    window = dt * (len(a) - 1)
    return {"seat_rms": rms, "seat_rms_se": se, "seat_wk_rms": float(np.sqrt(np.mean(aw ** 2))),
            "seat_vdv": float(vdv(aw, dt)), "peak_seat": float(np.max(np.abs(a))),
            "impacts": n, "impacts_per_min": 60.0 * n / window,
            "max_travel": float(np.max(np.abs(run.travel[k0:]))),
            "peak_stop_force": float(np.max(np.abs(run.stop_force[k0:]))),
            "window_s": window}


def _reduction(ref: Run, other: Run, settle: float) -> tuple[float, float]:
    """Seat RMS reduction of ``other`` against ``ref`` on the same road, and its standard
    error from the paired batches (the same road makes the two batches' errors move together)."""
    dt = float(ref.time[1] - ref.time[0])
    k0 = int(round(settle / dt))
    m_ref, m_oth = (batch_mean_squares(r.acc[k0:], BATCHES) for r in (ref, other))
    value = 1 - np.sqrt(m_oth.mean() / m_ref.mean())
    per = 1 - np.sqrt(m_oth / m_ref)
    return float(value), float(per.std(ddof=1) / np.sqrt(len(per)))


def section(config, seats: dict[str, Netlist], vehicle: Netlist, lib_text: str,
            linear: dict[str, dict[str, dict]], progress=None, workers: int = 0) -> dict:
    """All runs of the section.

    Parameters
    ----------
    config : StudyConfig
        ``nonlinear_duration`` (the metrics' window; the runs are :data:`SETTLE` longer),
        ``nonlinear_dt``, the stops, ``seed``, ``road_form``, ``white_noise``.
    seats : dict
        :data:`DESIGNS` → seat netlist (parameters as the study rated them).
    vehicle : Netlist
        The quarter car.
    lib_text : str
        ``netlists/lib/nonlinear.lib``.
    linear : dict
        Scenario → design → the linear study's metrics (``seat_response(...).to_dict()``).
    progress : callable, optional
        Called with a line of text as each run ends.
    workers : int
        Run the decks on a local Dask cluster of this many processes
        (:func:`simulate_all`); 0: one after another in this process.

    Returns
    -------
    dict
        ``summary`` (for ``summary.json["nonlinear"]``), ``decks`` (file name → text) and
        ``window`` (time, acceleration and stop force around the first impact of the run
        with most impacts, for the figure).
    """
    stops = Stops.of(config)
    dt, duration = config.nonlinear_dt, config.nonlinear_duration
    out: dict = {d: {} for d in DESIGNS}
    decks: dict[str, str] = {}
    runs: dict[tuple[str, str], Run] = {}
    of_name: dict[str, tuple[str, str]] = {}  # deck name -> (scenario, design)
    for i, (key, (cls, speed)) in enumerate(SCENARIOS.items()):
        road = Road.iso(cls, speed, form=config.road_form, white_noise=config.white_noise)
        t, v = road.velocity_realisation(duration + SETTLE, dt,
                                         np.random.default_rng((config.seed, 19, i)))
        for design in DESIGNS:
            name = f"nonlinear/{design}_{key}.net"
            title = (f"{design} seat with end-stops (gap {stops.gap:g} m) and friction "
                     f"(f0 {stops.f0:g} N), ISO 8608 class {cls} road at {speed:g} km/h, "
                     f"seed {config.seed}")
            decks[name] = deck(seats[design], vehicle, lib_text, t, v, stops, title)
            of_name[name] = key, design
    for name, run in simulate_all(decks, workers):
        key, design = of_name[name]
        runs[key, design] = run
        m = metrics(run, stops.gap)
        lin = linear[key][design]
        m["linear"] = {"seat_rms": lin["rms"]["seat"], "seat_wk_rms": lin["wk_rms"]["seat"],
                       "seat_vdv_expected": float(vdv_gaussian(lin["wk_rms"]["seat"],
                                                               m["window_s"])),
                       "sws": lin["sws"]}
        m.update(netlist=name, steps=run.steps, runtime_s=run.seconds)
        out[design][key] = m
        if progress:
            progress(f"{name}: {run.seconds:.1f} s, {m['impacts']} impacts")
    out = {d: {k: out[d][k] for k in SCENARIOS} for d in DESIGNS}  # in scenario order
    moves = {}
    for key in SCENARIOS:
        row = {}
        for design in ("paper_isd", "optimized"):
            lin = linear[key]
            row[f"{design}_linear"] = 1 - lin[design]["rms"]["seat"] / lin["passive"]["rms"]["seat"]
            row[f"{design}_nonlinear"], row[f"{design}_nonlinear_se"] = _reduction(
                runs[key, "passive"], runs[key, design], SETTLE)
        moves[key] = row
    out["reductions"] = moves
    out["settings"] = {"duration_s": duration, "settle_s": SETTLE, "dt_s": dt,
                       "reltol": RELTOL, "abstol": ABSTOL,
                       "seed": config.seed, "batches": BATCHES,
                       "scenarios": {k: {"road_class": c, "speed_kmh": s}
                                     for k, (c, s) in SCENARIOS.items()},
                       "stops": {"gap_m": stops.gap, "k_n_per_m": stops.k,
                                 "c_ns_per_m": stops.c, "f0_n": stops.f0, "v0_m_per_s": stops.v0},
                       "sources": SOURCES,
                       "road": "the same seeded realisation for the three seats of a scenario "
                               "(numpy Generator seeded (seed, 19, scenario index))"}
    busiest = max(runs, key=lambda kd: (out[kd[1]][kd[0]]["impacts"], kd[0] == "D_108"))
    return {"summary": out, "decks": decks, "window": _window(runs[busiest], stops.gap, busiest)}


def _window(run: Run, gap: float, which: tuple[str, str], half: float = 0.75) -> dict:
    """Time, seat acceleration and stop force over ±``half`` s about the run's first impact
    after settling (about the peak acceleration when it has none)."""
    dt = float(run.time[1] - run.time[0])
    k0 = int(round(SETTLE / dt))
    hits = impacts(run.travel, gap)
    hits = hits[hits >= k0]
    k = int(hits[0]) if len(hits) else k0 + int(np.argmax(np.abs(run.acc[k0:])))
    w = slice(max(0, k - int(half / dt)), k + int(half / dt) + 1)
    return {"scenario": which[0], "design": which[1], "time": run.time[w], "acc": run.acc[w],
            "stop_force": run.stop_force[w], "impact": bool(len(hits))}
