"""Benchmarks of the analog solver against ngspice 39, measured in the same run.

Model: quarter car + ISD seat + five-DOF human (netlists/vehicle_seat_isd.net).
Prints medians and ratios (ngspice time / our time).  Run:  python bench/bench_analog.py
"""
from __future__ import annotations

import re
import time

import numpy as np
from _common import NETLISTS, environment, median_time, ngspice_or_say, seat_chain

from analog.ac import ac
from analog.mna import assemble
from analog.ngspice import run
from analog.statespace import state_space
from analog.transient import _direct, recurrence, tran
from circuits import Probe, TranSpec, parse_string

BASE = (NETLISTS / "vehicle_seat_isd.net").read_text()


def _variant(cards: str) -> str:
    """The vehicle netlist with other analysis cards (includes made absolute)."""
    text = re.sub(r"^\.ac .*$|^\.print .*$", "", BASE, flags=re.M)
    text = text.replace(".include lib/", f".include {NETLISTS}/lib/")
    return text.replace("\n.end", f"\n{cards}\n.end")


def bench_ac() -> None:
    text = _variant(".ac lin 3001 0.1 100")
    ng = [run(text).analysis_time for _ in range(5)]
    ng_t = float(np.median(ng))
    net = parse_string(text)
    system = assemble(net)
    probes = ["v(body)", "v(seat)", "v(xh.head)"]
    freqs = np.linspace(0.1, 100, 3001)
    whole = median_time(lambda: ac(assemble(net), freqs, probes=probes))
    ss = state_space(system)
    L = system.output_matrix([Probe.from_text(p) for p in probes])
    sweep = median_time(lambda: ss.transfer(freqs, L))
    reduce = median_time(lambda: state_space(system))
    print(f"AC 3001 points, 3 outputs: ngspice analysis {ng_t * 1e3:7.2f} ms | ours: sweep of the "
          f"reduced model {sweep * 1e3:6.3f} ms (ratio {ng_t / sweep:6.1f}x, target >= 10x); "
          f"reduction {reduce * 1e3:.3f} ms; assembly+reduction+sweep {whole * 1e3:.3f} ms "
          f"(ratio {ng_t / whole:.1f}x)")


def bench_tran() -> None:
    cards = ".tran 1m 100"
    text = _variant(cards).replace("Vroad road 0 dc 0 ac 1", "Vroad road 0 dc 0 trnoise(0.1 1m 0 0)")
    t0 = time.perf_counter()
    ng = run(text, timeout=600)
    ng_wall = time.perf_counter() - t0
    ng_t = ng.analysis_time or ng_wall
    net = parse_string(text)
    system = assemble(net)
    ours = median_time(lambda: tran(system, probes=["v(xh.head)", "v(seat)"]), repeat=5)
    # accuracy of the modal recurrence against the direct exact discretisation
    spec = net.analyses[0]
    ss = state_space(system)
    t = 1e-3 * np.arange(100001)
    rng = np.random.default_rng(1)
    u = np.interp(t, t, 0.1 * rng.standard_normal(len(t)))[:, None]
    w_modal = recurrence(ss, np.zeros(ss.order), u, t)
    rate = np.diff(u, axis=0) / 1e-3
    w_direct = _direct(ss, np.zeros(ss.order), u, np.diff(t), rate)
    L = system.output_matrix([Probe("v", ("xh.head",))])
    C, _ = ss.output(L)
    y1, y2 = w_modal @ C.T, w_direct @ C.T
    err = np.max(np.abs(y1 - y2)) / np.ptp(y2)
    print(f"tran 100 s @ 1 ms   ngspice {ng_t:8.3f} s    ours {ours * 1e3:8.2f} ms   ratio "
          f"{ng_t / ours:7.1f}x  (target >= 50x); modal vs direct exact: {err:.2e} of range "
          f"(target <= 1e-9); spec {spec.tstep:g} s / {spec.tstop:g} s")


def bench_many_seats() -> None:
    net = parse_string(seat_chain(1000, ".ac dec 100 0.1 100"))
    system = assemble(net)
    t_ac = median_time(lambda: ac(system), repeat=3)
    print(f"1000 seats AC       {len(net.elements)} elements, {system.size} unknowns, "
          f"301 points: {t_ac:.3f} s (target <= 0.5 s)")
    spec = TranSpec(1e-3, 10.0)
    per_seat = []
    for n in (100, 200, 400, 800):
        s = assemble(parse_string(seat_chain(n, ".tran 1m 10")))
        probes = [f"v(xh{i}.head)" for i in range(n)]
        tt = median_time(lambda: tran(s, spec, probes=probes), repeat=3)
        per_seat.append(tt / n)
        print(f"  tran 10 s @ 1 ms, {n:4d} seats: {tt:7.3f} s  = {tt / n * 1e3:6.3f} ms/seat")
    print(f"  cost per seat varies by a factor {max(per_seat) / min(per_seat):.2f} over 8x seats "
          "(linear in N when ~1)")


def main() -> int:
    if ngspice_or_say() is None:
        return 1
    print(environment())
    bench_ac()
    bench_tran()
    bench_many_seats()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
