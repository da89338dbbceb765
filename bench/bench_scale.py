"""Circuit size against ngspice 39: RC ladders of 1 000, 10 000 and 100 000 elements.

Each deck is an RC ladder (``R = 10 Ω``, ``C = 1 nF`` per section) driven at one end by a
source with ``ac 1`` and a PULSE, run as a user runs it, each a fresh process:

* AC: ``.ac dec 100 1k 1meg`` (301 points), two printed outputs;
* transient: ``.tran 1u 1m`` (1 001 points), two printed outputs.

For ``ngspice -b deck`` and ``python -m analog deck --out DIR``, run alternately ``REPEAT``
times (3 at most from 100 000 elements; ours once at 1 000 000), it prints the median wall
times, the median of the per-pair ratios ours / ngspice (wall and CPU) and the peak
resident memory of our process.  ``python -m analog`` chooses its paths itself: for these AC
sweeps a tridiagonal LU per frequency after reverse Cuthill–McKee (``analog.banded``,
keeping only the printed outputs), adaptive sparse TR-BDF2 for transients beyond 400
unknowns per independent block.  Then a 20×20 RLC power grid with decaps (``tests/grids.py``, ≈ 2 300 unknowns, the
adaptive transient's case) against ngspice at its defaults and at the tight tolerances the
tests hold it to (``reltol=1e-6``, ``tmax`` 0.5 ps).
Then the targets of issue 18 item 5, each as a ratio: the parser's time per card at 10 000
and 100 000 cards (in process, ≤ 10 µs), and, at 10 000 elements, the computation after
parsing (check, assembly, AC, CSV; in process) against ngspice's whole run (≤ 1).
``--max 1000000`` adds the million-element AC and transient (peak RSS < 8 GB).
Run:  ``python bench/bench_scale.py [--max 100000] [--repeat 5]``
"""
from __future__ import annotations

import argparse
import resource
import statistics
import sys
import tempfile
from pathlib import Path

from _common import environment, median_time, ngspice_or_say, timed

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from grids import rlc_grid  # noqa: E402

REPEAT = 5
#: targets of issue 18 item 5: ours/ngspice of the whole process, by (elements, analysis)
TARGETS = {(10_000, "ac"): 3.0, (10_000, "tran"): 0.5, (100_000, "ac"): 1.5,
           (100_000, "tran"): 0.5}


def ladder(sections: int, cards: list[str]) -> str:
    lines = [f"RC ladder of {sections} sections ({2 * sections} R and C elements)",
             "V1 n0 0 dc 0 ac 1 pulse(0 1 0 1u 1u 1m 2m)"]
    for i in range(sections):
        lines += [f"R{i + 1} n{i} n{i + 1} 10", f"C{i + 1} n{i + 1} 0 1n"]
    return "\n".join(lines + cards + [".end"]) + "\n"


def run(cmd: list[str], cwd: str, repeat: int) -> tuple[float, float, float]:
    """Median wall and CPU times [s] and the peak RSS [MB] of the largest child so far."""
    runs = [timed(cmd, cwd) for _ in range(repeat)]
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return (statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs), rss)


def paired(ng: list[str], ours: list[str], cwd: str, repeat: int):
    """ngspice and ours run alternately ``repeat`` times, so that both meet the same load
    of a shared machine: their median walls and CPUs [s], the medians of the per-pair
    wall and CPU ratios ours / ngspice, and the peak RSS [MB] so far."""
    pairs = [(timed(ng, cwd), timed(ours, cwd)) for _ in range(repeat)]
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    med = statistics.median
    return (med(a[0] for a, _ in pairs), med(b[0] for _, b in pairs),
            med(b[0] / a[0] for a, b in pairs), med(b[1] / a[1] for a, b in pairs), rss)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max", type=int, default=100_000, help="largest element count")
    ap.add_argument("--repeat", type=int, default=REPEAT, help="runs per median (up to 10 000 "
                    "elements; 1 beyond)")
    args = ap.parse_args()
    ng = ngspice_or_say()
    if ng is None:
        return 1
    print(environment())
    print(f"{'elements':>9s} {'analysis':>8s} {'ngspice [s]':>12s} {'ours [s]':>9s} {'ours/ng':>8s} "
          f"{'target':>7s} {'cpu ours/ng':>11s} {'peak RSS so far [MB]':>21s}")
    ng_ac10k = None
    with tempfile.TemporaryDirectory() as tmp:
        for elements in (1_000, 10_000, 100_000, 1_000_000):
            if elements > args.max:
                break
            n = elements // 2
            # the 100 000-element runs take seconds each: 3 pairs at most (ngspice's
            # transient there is 12-16 s)
            repeat = min(args.repeat, 3) if elements >= 100_000 else args.repeat
            for kind, cards in (("ac", [".ac dec 100 1k 1meg", f".print ac v(n{n}) v(n{n // 2})"]),
                                ("tran", [".tran 1u 1m", f".print tran v(n{n}) v(n{n // 2})"])):
                path = Path(tmp) / f"{kind}{elements}.cir"
                path.write_text(ladder(n, cards))
                ours = [sys.executable, "-m", "analog", str(path), "--out",
                        str(Path(tmp) / "out"), "--force"]
                if elements < 1_000_000:
                    t_ng, t_us, ratio, cpu_ratio, rss = paired([ng, "-b", str(path)], ours, tmp,
                                                               repeat)
                else:  # ours alone: the memory bound
                    t_us, _, rss = run(ours, tmp, 1)
                    t_ng = ratio = cpu_ratio = float("nan")
                if (elements, kind) == (10_000, "ac"):
                    ng_ac10k = t_ng
                target = TARGETS.get((elements, kind))
                shown = f"{target:7.2f}" if target else f"{'':7s}"
                print(f"{elements:9d} {kind:>8s} {t_ng:12.3f} {t_us:9.3f} {ratio:8.2f} "
                      f"{shown} {cpu_ratio:11.2f} {rss:21.0f}")
        deck, _ = rlc_grid(20)
        tight, _ = rlc_grid(20, ".options reltol=1e-6 abstol=1e-12 vntol=1e-9", tmax="0.5p")
        paths = {}
        for name, text in (("grid", deck), ("grid_tight", tight)):
            paths[name] = Path(tmp) / f"{name}.cir"
            paths[name].write_text(text)
        t_ng, _, _ = run([ng, "-b", str(paths["grid"])], tmp, args.repeat)
        t_tight, _, _ = run([ng, "-b", str(paths["grid_tight"])], tmp, args.repeat)
        t_us, _, rss = run([sys.executable, "-m", "analog", str(paths["grid"]), "--out",
                         str(Path(tmp) / "grid_out"), "--force"], tmp, args.repeat)
        print(f"20x20 RLC grid, .tran 10p 4n: ngspice {t_ng:.3f} s, ngspice tight {t_tight:.3f} s, "
              f"ours {t_us:.3f} s ({t_us / t_ng:.2f} x ngspice, {t_us / t_tight:.2f} x tight), "
              f"peak RSS so far {rss:.0f} MB")
        in_process(tmp, args, ng_ac10k)
    return 0


def in_process(tmp: str, args, ng_ac10k: float | None) -> None:
    """The parser per card, and the 10 000-element AC after parsing against ngspice."""
    import gc

    from analog.ac import ac
    from analog.mna import assemble
    from analog.transient import default_probes
    from circuits import parse_file
    from circuits.graph import check

    print("in process (medians):")
    for elements in (10_000, 100_000):
        if elements > args.max:
            break
        path = Path(tmp) / f"ac{elements}.cir"
        repeat = args.repeat if elements <= 10_000 else min(args.repeat, 3)
        t = median_time(lambda: parse_file(path), repeat)
        print(f"  parser, {elements} cards: {t / elements * 1e6:6.1f} us/card "
              f"({t:.3f} s; target <= 10 us/card: {t / elements / 10e-6:.2f} x target)")
    if ng_ac10k and args.max >= 10_000:
        net = parse_file(Path(tmp) / "ac10000.cir")
        gc.freeze()  # as the command: the parsed netlist is not walked by later collections

        def after_parse() -> None:
            check(net)
            system = assemble(net)
            res = ac(system, net.analyses[0])
            res.to_csv(Path(tmp) / "after.csv", default_probes(system, "ac"))
        t = median_time(after_parse, args.repeat)
        print(f"  10 000-element AC after parsing: {t:.3f} s = {t / ng_ac10k:.2f} x ngspice's "
              f"whole run (target <= 1)")


if __name__ == "__main__":
    raise SystemExit(main())
