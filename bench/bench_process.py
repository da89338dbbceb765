"""Whole-process time of the paper's transient, as a user runs it, against ngspice 39.

Deck: the quarter car + ISD seat + five-DOF human (netlists/vehicle_seat_isd.net) driven by a
TRNOISE road velocity, ``.tran 1m 100`` (100 001 points), two printed outputs.  Timed, each a
fresh process, medians of ``REPEAT`` runs in the same session:

* ``ngspice -b deck`` (table to stdout, discarded) and ``ngspice -b -r deck.raw deck``;
* ``python -m analog deck --out DIR`` (CSV of the printed outputs) and ``--format raw``
  (every node voltage and branch current in ngspice's binary rawfile);
* the import floor: ``python -c "import numpy, scipy.linalg, scipy.sparse"``;
* a small deck, ``netlists/rc_lowpass.net`` (.ac and .tran), ``python -m analog`` against
  ``ngspice -b`` (target: ≤ 0.5 s whole process).

Prints each median and the ratio ours / ngspice: the CSV run against ``ngspice -b``, the
rawfile run against ``ngspice -b -r`` (target ≤ 0.2).  Run:
``python bench/bench_process.py``
"""
from __future__ import annotations

import re
import statistics
import sys
import tempfile
from pathlib import Path

from _common import NETLISTS, environment, ngspice_or_say, timed

REPEAT = 5


def deck() -> str:
    text = (NETLISTS / "vehicle_seat_isd.net").read_text()
    text = text.replace(".include lib/", f".include {NETLISTS}/lib/")
    text = text.replace("Vroad road 0 dc 0 ac 1", "Vroad road 0 dc 0 trnoise(0.1 1m 0 0)")
    text = re.sub(r"^\.ac .*$", ".tran 1m 100", text, flags=re.M)
    return re.sub(r"^\.print ac .*$", ".print tran v(seat) v(xh.head)", text, flags=re.M)


def wall(cmd: list[str], cwd: str) -> tuple[float, float]:
    """Median wall and CPU times [s] of ``cmd`` as a fresh process (one warm-up run first)."""
    timed(cmd, cwd)
    runs = [timed(cmd, cwd) for _ in range(REPEAT)]
    return statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)


def main() -> int:
    ng = ngspice_or_say()
    if ng is None:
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
            "import floor": [py, "-c", "import numpy, scipy.linalg, scipy.sparse"],
            "rc_lowpass ngspice -b": [ng, "-b", str(NETLISTS / "rc_lowpass.net")],
            "rc_lowpass analog": [py, "-m", "analog", str(NETLISTS / "rc_lowpass.net"), "--out",
                                  str(Path(tmp) / "rc"), "--force"],
        }
        measured = {name: wall(cmd, tmp) for name, cmd in runs.items()}
    times = {name: w for name, (w, _) in measured.items()}
    cpu = {name: c for name, (_, c) in measured.items()}
    against = {"analog --out (csv)": "ngspice -b", "analog --format raw": "ngspice -b -r raw",
               "rc_lowpass analog": "rc_lowpass ngspice -b"}
    print("paper transient, 100 s at 1 ms, TRNOISE road, and rc_lowpass (whole process, "
          f"medians of {REPEAT}):")
    for name, t in times.items():
        ratio = (f"ours/{against[name]} {t / times[against[name]]:5.2f} (cpu "
                 f"{cpu[name] / cpu[against[name]]:.2f})") if name in against else ""
        print(f"  {name:<22s} {t:7.3f} s  cpu {cpu[name]:7.3f} s   {ratio}")
    raw = times["analog --format raw"] / times["ngspice -b -r raw"]
    print(f"  target: analog --format raw <= 0.2 x ngspice -b -r: {raw:.2f} "
          f"({raw / 0.2:.2f} x target)")
    print(f"  target: rc_lowpass <= 0.5 s: {times['rc_lowpass analog']:.3f} s "
          f"({times['rc_lowpass analog'] / 0.5:.2f} x target)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
