"""Whole-process time of the paper's transient, as a user runs it, against ngspice 39.

Deck: the quarter car + ISD seat + five-DOF human (netlists/vehicle_seat_isd.net) driven by a
TRNOISE road velocity, ``.tran 1m 100`` (100 001 points), two printed outputs.  Timed, each a
fresh process, medians of ``REPEAT`` runs in the same session:

* ``ngspice -b deck`` (table to stdout, discarded) and ``ngspice -b -r deck.raw deck``;
* ``python -m analog deck --out DIR`` (CSV of the printed outputs) and ``--format raw``
  (every node voltage and branch current in ngspice's binary rawfile);
* the import floor: ``python -c "import numpy, scipy.linalg, scipy.sparse, networkx"``.

Prints each median and the ratio ours / ngspice (target ≤ 0.2).  Run:
``python bench/bench_process.py``
"""
from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import NETLISTS, environment

from analog.ngspice import find_ngspice

REPEAT = 5


def deck() -> str:
    text = (NETLISTS / "vehicle_seat_isd.net").read_text()
    text = text.replace(".include lib/", f".include {NETLISTS}/lib/")
    text = text.replace("Vroad road 0 dc 0 ac 1", "Vroad road 0 dc 0 trnoise(0.1 1m 0 0)")
    text = re.sub(r"^\.ac .*$", ".tran 1m 100", text, flags=re.M)
    return re.sub(r"^\.print ac .*$", ".print tran v(seat) v(xh.head)", text, flags=re.M)


def wall(cmd: list[str], cwd: str) -> float:
    """Median wall time [s] of ``cmd`` as a fresh process (one warm-up run first)."""
    def once() -> float:
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        return time.perf_counter() - t0
    once()
    return statistics.median(once() for _ in range(REPEAT))


def main() -> int:
    ng = find_ngspice()
    if ng is None:
        print("ngspice not found: install Debian's ngspice to run the comparison", file=sys.stderr)
        return 1
    print(environment())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "road.cir"
        path.write_text(deck())
        py = sys.executable
        runs = {
            "ngspice -b": [ng, "-b", str(path)],
            "ngspice -b -r raw": [ng, "-b", "-r", str(Path(tmp) / "ng.raw"), str(path)],
            # --force: every repeat writes over the previous one's outputs
            "analog --out (csv)": [py, "-m", "analog", str(path), "--out", str(Path(tmp) / "csv"),
                                   "--force"],
            "analog --format raw": [py, "-m", "analog", str(path), "--out", str(Path(tmp) / "raw"),
                                    "--format", "raw", "--force"],
            "import floor": [py, "-c", "import numpy, scipy.linalg, scipy.sparse, networkx"],
        }
        times = {name: wall(cmd, tmp) for name, cmd in runs.items()}
    base = times["ngspice -b"]
    print("paper transient, 100 s at 1 ms, TRNOISE road (whole process, medians of "
          f"{REPEAT}):")
    for name, t in times.items():
        print(f"  {name:<22s} {t:7.3f} s   ours/ngspice {t / base:5.2f}")
    print(f"  target: analog <= 0.2 x ngspice -b ({0.2 * base:.3f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
