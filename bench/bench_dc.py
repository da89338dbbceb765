"""``.dc`` sweeps on 4 001 unknowns, whole process as a user runs it, against ngspice 39.

Deck: a resistive ladder of 4 000 nodes (``R<k>`` 1 kΩ in series, ``RG<k>`` 10 kΩ to
ground) driven by ``V1`` (4 000 node voltages + one branch current), 101 points swept:

* ``.dc R5 100 10100 100`` (a resistor: one factorisation, a rank-one update per point);
* ``.dc V1 0 1 0.01`` (a source: two solves and a superposition);
* ``.dc TEMP 0 100 1`` (``RG1`` has ``tc1``);
* ``.dc rr 100 10100 100`` on ``R5 {rr}`` (a ``.param``; ngspice 39 refuses it: ours only).

Timed, each a fresh process, medians of ``REPEAT``: ``ngspice -b deck`` and ``python -m
analog deck`` (its summary); and, in this process, the sweep alone (:func:`analog.dc.dc`
on the parsed netlist) and the parse.  Prints the ratios ours / ngspice (target ≤ 1 for the
resistor and the source sweep, whole process).  Run: ``python bench/bench_dc.py``
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import environment, median_time, ngspice_or_say

REPEAT = 5
NODES = 4000
CARDS = {"resistor": ".dc R5 100 10100 100", "source": ".dc V1 0 1 0.01",
         "TEMP": ".dc TEMP 0 100 1", "param": ".dc rr 100 10100 100"}


def deck(card: str) -> str:
    lines = ["resistive ladder", "V1 n0 0 1", ".param rr=1k"]
    for k in range(1, NODES):
        value = "{rr}" if k == 5 and card.startswith(".dc rr") else "1k"
        tc = " tc1=0.01" if k == 1 else ""
        lines += [f"R{k} n{k - 1} n{k} {value}", f"RG{k} n{k} 0 10k{tc}"]
    return "\n".join(lines + [card, ".print dc v(n10) v(n100)", ".end", ""])


def wall(cmd: list[str]) -> float:
    """Median wall time [s] of ``cmd`` as a fresh process (one warm-up run first)."""
    def once() -> float:
        t0 = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        return time.perf_counter() - t0
    once()
    return statistics.median(once() for _ in range(REPEAT))


def main() -> int:
    ng = ngspice_or_say()
    if ng is None:
        return 1
    from analog.dc import dc
    from analog.mna import assemble
    from circuits import parse_file

    print(environment())
    print(f".dc on {NODES + 1} unknowns, 101 points (whole process, medians of {REPEAT}):")
    with tempfile.TemporaryDirectory() as tmp:
        for kind, card in CARDS.items():
            path = Path(tmp) / f"{kind}.cir"
            path.write_text(deck(card))
            ours = wall([sys.executable, "-m", "analog", str(path)])
            netlist = parse_file(path)
            parse = median_time(lambda: parse_file(path), repeat=REPEAT)
            system = assemble(netlist)
            sweep = median_time(lambda: dc(system), repeat=REPEAT)
            if kind == "param":  # ngspice 39: "not in the circuit"
                print(f"  {kind:<9s} ours {ours:6.3f} s  (parse {parse:.3f} s, sweep "
                      f"{sweep:.3f} s; ngspice 39 refuses a .param sweep)")
                continue
            theirs = wall([ng, "-b", str(path)])
            print(f"  {kind:<9s} ours {ours:6.3f} s  ngspice {theirs:6.3f} s  ours/ngspice "
                  f"{ours / theirs:5.2f}   (parse {parse:.3f} s, sweep {sweep:.3f} s = "
                  f"{sweep / theirs:.2f} x ngspice's whole run)")
    print("  target: ours/ngspice <= 1 for the resistor and the source sweep")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
