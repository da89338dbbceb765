"""Public linear decks nobody here wrote, run by ngspice 39 and by ``python -m analog``.

The decks are not in this repository: ``bench/public_decks.toml`` names each one by
repository, commit and path, and this script reads it from the local mirror that the
``fetch`` tool made (``/work/.mirror/<owner>+<name>/repo``, or ``$MIRRORS``) with
``git --git-dir … show COMMIT:PATH``.  Each deck is written to a temporary directory and run
as it is, in two fresh processes:

* ``ngspice -b -r deck.raw deck`` (through :func:`analog.ngspice.run`); it *ran* when it
  exited cleanly and wrote at least one plot;
* ``python -m analog deck --format raw -o DIR`` (every node voltage and branch current).

Every vector both rawfiles hold (same plot kind, in order) is compared relative to the
ngspice vector's range (its peak-to-peak, or its largest magnitude when that is larger, so
a constant is compared relative to itself), beyond a rounding allowance of 64·eps of the
largest vector of its kind: at most 1e-3 for a transient, 1e-6 for every other analysis.
A transient is compared at ngspice's own time points, where ours is solved exactly
(:func:`exact_tran`); beyond the exact path's size, the two sample sets are interpolated
onto each other.  A deck with a transient is run a second time with ``--method ngspice``
(ngspice's own variable step, compared at its accepted points): a second column, and the
share of decks that agree by default or that way.  A deck whose default differs is run by
ngspice once more (does ngspice repeat its own answer? a TRNOISE deck does not: its
Gaussian pool is seeded from the process id) and, unless it is random, against ngspice's
converged answer (:func:`settled_reference`: tight tolerances, ``tmax`` quartered until
the Richardson estimate of the finest run's error is a tenth of the tolerance): is ours
the exact answer that ngspice's default approximates?  Prints one row per deck — deck,
ngspice ran?, ours ran?, agree?, reason, and those three columns — and the percentages;
``--markdown FILE`` also writes the table, ``--update`` replaces the decks' rows of a
record.  Run: ``python bench/public_decks.py [-k SUBSTRING] [--update docs/…]``.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from _common import ROOT

from analog.ngspice import find_ngspice
from analog.rawfile import RawfileError, read_raw

MANIFEST = Path(__file__).with_name("public_decks.toml")
MIRRORS = Path(os.environ.get("MIRRORS", "/work/.mirror"))
#: Tolerance relative to a vector's range: a transient's ngspice points are its own
#: adaptive steps (interpolated here), every other analysis is solved at the same points.
TOL = {"tran": 1e-3}
TOL_DEFAULT = 1e-6
TIMEOUT = 120.0  # [s] per deck and program
#: Plots whose vectors are not node voltages or branch currents of one analysis point set
#: (ngspice's integrated noise, its pole/zero and sensitivity listings) are not compared.
SKIP_KINDS = {"noise_total", "sens"}
#: ngspice lines that mean its run failed; a deck's ``.control`` plot command that cannot
#: open a window in batch mode ("display type PrinterOnly") does not count: the analyses ran.
NG_FAILURE = re.compile(r"^\s*error\b(?!.*(PrinterOnly|viewport))|singular matrix|circuit not "
                        r"parsed|simulation\(s\) aborted|timestep too small",
                        re.IGNORECASE | re.MULTILINE)

#: The first error line of ours → its cause (a card, form or element), in this order.
CAUSES = (
    (r"'\.dc'|\.dc\b", ".dc (planned: dc)"),
    (r"'\.tf'", ".tf (planned: dc)"),
    (r"'\.temp'|option temp|tnom", ".temp / temp options (planned: dc)"),
    (r"\.meas", ".meas (planned: meas)"),
    (r"'\.four'", ".four (planned: meas)"),
    (r"'\.ic'", ".ic (planned: cards)"),
    (r"'\.nodeset'", ".nodeset (planned: cards)"),
    (r"'\.func'", ".func (planned: cards)"),
    (r"'\.lib'|\.endl", ".lib sections (planned: cards)"),
    (r"'\.csparam'", ".csparam (planned: cards)"),
    (r"ground cannot be a port|'gnd'", "GND as a port (planned: cards)"),
    (r"parameter 'm'|m=", "M= multiplier (planned: cards)"),
    (r"only the linear form", "E/G VALUE/POLY, F/H POLY (planned: elem)"),
    (r"'t\w*' \(transmission line\)", "T line (planned: elem)"),
    (r"SFFM|\bAM\b", "SFFM/AM source"),
    (r"TRNOISE", "TRNOISE value refused"),
    (r"expected an output like", ".print expression output (planned: meas)"),
    (r"unsupported element", "nonlinear element"),
    (r"\.model", ".model"),
    (r"unsupported card", "unsupported card"),
    (r"singular", "singular circuit"),
)


@dataclass(frozen=True)
class Deck:
    """One manifest entry: where the deck lives, and why it was chosen."""

    repo: str
    commit: str
    path: str
    note: str = ""

    @property
    def name(self) -> str:
        return f"{self.repo.split('/')[-1]}:{self.path}"

    def text(self) -> bytes:
        """The deck's bytes at its commit, from the local mirror."""
        git_dir = MIRRORS / self.repo.replace("/", "+") / "repo"
        return subprocess.run(["git", "--git-dir", str(git_dir), "show",
                               f"{self.commit}:{self.path}"], check=True,
                              capture_output=True).stdout


@dataclass(frozen=True)
class Outcome:
    """One deck's row of the table."""

    deck: Deck
    ngspice_ran: bool
    ours_ran: bool
    agree: bool
    reason: str
    worst: float | None = None  # largest relative difference over the common vectors
    #: with ``--method ngspice`` (ngspice's own steps), for a deck with a transient:
    #: whether it agrees, and why (None: no transient, or the default run failed)
    agree_ngspice: bool | None = None
    reason_ngspice: str = ""
    #: for a transient deck whose default differs: whether ours agrees with ngspice run at
    #: tight tolerances (:func:`tight_deck`), and how far ngspice's default is from that run
    agree_tight: bool | None = None
    reason_tight: str = ""
    #: for a deck whose default differs: whether a second ngspice run gives ngspice's
    #: answer again (False: the deck is random, no run can agree sample by sample)
    ngspice_repeats: bool | None = None


def load_manifest(path: Path = MANIFEST) -> list[Deck]:
    """Every ``[[deck]]`` of the manifest, in order."""
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    return [Deck(d["repo"], d["commit"], d["path"], d.get("note", "")) for d in data["deck"]]


def cause_of(message: str) -> str:
    """The cause a refusal message names (see :data:`CAUSES`), else the message itself."""
    # the lists a message ends with ("(supported: …", "(expected DC, AC, …") name other
    # constructs: only the part before them says what was refused
    head = re.split(r" \((?:supported|expected|known)\b", message)[0]
    for pattern, cause in CAUSES:
        if re.search(pattern, head, re.IGNORECASE):
            return cause
    return message.strip()[:90]


#: Rounding allowance of a solve, relative to the largest vector of the same kind (every
#: voltage, every current) in the plot: an exactly zero branch current (a VCVS into a
#: capacitor at DC, sand23.cir's i(e.x1.ea); an inductor in a cut set, bug971.cir) is
#: rounding noise in both runs (1.4e-25 A ngspice, -3.4e-30 A ours, against 3 mA).
ROUNDING = 64 * np.finfo(float).eps


def _scale_range(ref: np.ndarray) -> float:
    mag = float(np.max(np.abs(ref))) if ref.size else 0.0
    spread = float(np.ptp(ref.real) + (np.ptp(ref.imag) if np.iscomplexobj(ref) else 0.0))
    return max(mag, spread)


def _relative(got: np.ndarray, ref: np.ndarray, noise: float) -> float:
    """Largest difference beyond the rounding ``noise``, relative to ngspice's range."""
    scale = _scale_range(ref)
    err = max(float(np.max(np.abs(got - ref))) - noise, 0.0) if got.size else 0.0
    return err / scale if scale > 0 else (0.0 if err == 0 else np.inf)


def _tran_error(ng, us, name: str) -> tuple[float, float, float]:
    """Largest difference of a transient vector relative to ngspice's range, how much of
    it sampling alone can explain, and the largest difference beyond that, point by point.

    The two runs sample the waveform at different times (ngspice at its own steps, which
    need not include a source's corners; ours at the output grid), so each trace is
    interpolated onto the other's times by a monotone cubic (PCHIP: third order where the
    waveform is smooth, no overshoot at a corner) and the smaller of the two differences
    is taken: agreement in either direction means both sample one waveform.  The second
    number is, for a direction, how far that trace's linear and cubic readings are apart at
    the other's times: a difference below it says nothing either way (the smallest over the
    directions whose difference it covers, else over both).  The third is the difference at
    each time less that time's own linear–cubic gap (where a fast edge falls between two
    samples, the reading there is open by that much), its largest, the smaller of the two
    directions."""
    from scipy.interpolate import PchipInterpolator
    t_ng, y_ng = _distinct(ng["time"].real, ng[name].real)
    t_us, y_us = _distinct(us["time"].real, us[name].real)
    scale = _scale_range(y_ng) or 1.0
    found = []
    for (ta, ya), (tb, yb) in (((t_ng, y_ng), (t_us, y_us)), ((t_us, y_us), (t_ng, y_ng))):
        inside = (tb >= ta[0]) & (tb <= ta[-1])
        if len(ta) < 2 or not inside.any():
            continue
        cubic = PchipInterpolator(ta, ya)(tb[inside])
        diff = np.abs(cubic - yb[inside])
        gap = np.abs(cubic - np.interp(tb[inside], ta, ya))
        found.append((float(diff.max()) / scale, float(gap.max()) / scale,
                      float(np.maximum(diff - gap, 0.0).max()) / scale))
    if not found:
        return np.inf, 0.0, np.inf
    err = min(e for e, _, _ in found)
    covered = [a for e, a, _ in found if e <= a]
    return err, (min(covered) if covered else min(a for _, a, _ in found)), \
        min(b for _, _, b in found)


def _distinct(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop repeated times (a breakpoint written twice), keeping the later value."""
    keep = np.append(np.diff(t) > 0, True)
    return t[keep], y[keep]


def _roots_error(ref: np.ndarray, got: np.ndarray) -> float:
    """Poles or zeros as multisets: the largest distance after sorting, relative to the
    largest magnitude (ngspice lists them in its own order)."""
    if ref.shape != got.shape:
        return np.inf
    key = lambda z: (round(z.real, 6), abs(z.imag), z.imag)  # noqa: E731
    a = np.array(sorted(ref, key=key))
    b = np.array(sorted(got, key=key))
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    err = float(np.max(np.abs(a - b))) if a.size else 0.0
    return err / scale if scale > 0 else (0.0 if err == 0 else np.inf)


def exact_tran(src: Path):
    """``at(k, times)``: the deck's k-th ``.tran`` solved exactly at ``times`` [s] (each a
    point of the exact path's grid, :func:`analog.transient.tran` ``times=``), as
    ``{vector name: values}`` with our rawfile's names; ``None`` where it cannot be, or
    where a block has more than ``TRAN_EXACT_LIMIT`` unknowns (the default path is then
    TR-BDF2, and the comparison falls back to interpolating the two sample sets)."""
    from analog import rawfile
    from analog.mna import assemble
    from analog.transient import tran
    from circuits import Probe, TranSpec, parse_file

    def at(k: int, times: np.ndarray) -> dict | None:
        try:
            net = parse_file(str(src))
            spec = [a for a in net.analyses if isinstance(a, TranSpec)][k]
            system = assemble(net)
            from analog.blocks import split
            from analog.defaults import TRAN_EXACT_LIMIT
            if max((len(b.rows) for b in split(system)), default=0) > TRAN_EXACT_LIMIT:
                return None  # beyond the exact path's size (its default is TR-BDF2 there)
            unknowns = ([Probe("v", (n,)) for n in system.nodes]
                        + [Probe("i", (b,)) for b in system.branches])
            # T lines: the delay-exact method of characteristics ('auto' chooses it; the
            # matrix exponential cannot hold a delay), solved at the same times
            from analog.tline import has_lines
            method = "auto" if has_lines(net) else "exact"
            res = tran(system, spec, probes=unknowns, method=method, times=times)
        except Exception:  # noqa: BLE001 - any failure: compare the sample sets instead
            return None
        x = np.column_stack([res[p] for p in unknowns])
        return {k: v.real for k, v in rawfile.tran_plot(system, res.time, x).vectors.items()}
    return at


def conductance_scale(src: Path) -> float:
    """The largest conductance of the deck's circuit [S] (its MNA matrix's largest entry
    among the node rows), 0 where it cannot be assembled.

    A current that is exactly zero is computed from node voltages as a sum of
    conductance·voltage terms, so its rounding noise is of order eps·G·V, not eps times
    the largest current (which may be that zero itself: BUG_359_SON's i(vin) through a
    capacitor at DC is 4.3e-19 A in ngspice's run, exactly 0 in ours)."""
    try:
        from analog.mna import assemble
        from circuits import parse_file
        system = assemble(parse_file(str(src)), sparse=False)
    except Exception:  # noqa: BLE001 - a circuit the linear assembly does not take
        return 0.0
    n = len(system.nodes)
    return float(np.max(np.abs(system.G[:n, :n]))) if n else 0.0


def compare(ng_plots, our_plots, at_times=None, g_scale: float = 0.0, tol_scale: float = 1.0,
            sampling: bool = False) -> tuple[bool, str, float | None]:
    """Compare every common vector of the plots both runs made, kind by kind in order.

    A transient is compared at ngspice's own time points, where ``at_times(k, times)``
    (:func:`exact_tran`) computes ours exactly; without it, by interpolation
    (:func:`_tran_error`).  ``g_scale`` [S] (:func:`conductance_scale`) sets the rounding
    allowance of the currents: 64·eps of the largest current or of ``g_scale`` times the
    largest voltage, whichever is larger.  ``tol_scale`` scales every tolerance (two
    reference runs of ngspice held to a fraction of it, :func:`settled_reference`);
    ``sampling`` discounts from an interpolated transient's difference, time by time, what
    the two sample sets leave open there (:func:`_tran_error`'s third number: two runs
    that resolve a fast edge at different points read each other there to no better)."""
    worst, where, compared = 0.0, "", 0
    by_kind: dict[str, list] = {}
    for p in our_plots:
        by_kind.setdefault(p.kind, []).append(p)
    seen: dict[str, int] = {}
    for ng in ng_plots:
        if ng.kind in SKIP_KINDS:
            continue
        k = seen.get(ng.kind, 0)
        seen[ng.kind] = k + 1
        ours = by_kind.get(ng.kind, [])
        if k >= len(ours):
            return False, f"no {ng.kind} plot of ours (ngspice's {ng.name})", None
        us = ours[k]
        tol = TOL.get(ng.kind, TOL_DEFAULT) * tol_scale
        if ng.kind == "pz":
            groups = [(g, [n for n in ng.vectors if g in n]) for g in ("pole", "zero")]
            for g, names in groups:
                ref = np.array([ng.vectors[n][0] for n in names])
                got = np.array([us.vectors[n][0] for n in us.vectors if g in n])
                rel = _roots_error(ref, got)
                compared += 1
                if rel > tol:
                    return False, f"pz {g}s: {rel:.2g} of the largest ({len(ref)} ngspice, " \
                        f"{len(got)} ours)", rel
                worst, where = max((worst, where), (rel, f"pz {g}s"))
            continue
        scale_name = "time" if ng.kind == "tran" else next(iter(ng.vectors))
        exact = (at_times(k, ng.vectors["time"].real)
                 if ng.kind == "tran" and at_times is not None else None)
        peak = {q: max((float(np.max(np.abs(v))) for n, v in ng.vectors.items()
                        if n.startswith(q + "(") and v.size), default=0.0) for q in "vi"}
        peak["i"] = max(peak["i"], g_scale * peak["v"])
        for name, ref in ng.vectors.items():
            noise = ROUNDING * peak.get(name[0], 0.0)
            if name == scale_name or name not in us.vectors:
                continue
            got = us.vectors[name]
            amb = 0.0
            if exact is not None and name in exact:
                rel = _relative(exact[name], ref.real, noise)
            elif ng.kind == "tran":
                rel, amb, beyond = _tran_error(ng, us, name)
                if sampling:
                    rel = beyond
                scale = _scale_range(ref.real)  # the same rounding allowance as above
                rel = max(rel - noise / scale, 0.0) if scale > 0 else rel
            else:
                if got.shape != ref.shape:
                    return False, f"{ng.kind}: {len(got)} points, ngspice {len(ref)}", None
                rel = _relative(got, ref, noise)
            compared += 1
            if rel > worst:
                worst, where = rel, f"{ng.kind} {name}"
            if rel > tol:
                if ng.kind == "tran" and rel <= amb:
                    return False, (f"tran sampling: {name} {rel:.2g} of its range, within what "
                                   f"the two sample sets leave open ({amb:.2g})"), rel
                return False, f"{ng.kind} {name}: {rel:.2g} of its range (tolerance {tol:g})", rel
    if not compared:
        return False, "no common vector", None
    return True, f"{compared} vectors, worst {worst:.1g} ({where})", worst


def _ngspice(src: Path, raw: Path, timeout: float = TIMEOUT,
             max_bytes: float | None = None) -> tuple[list, str]:
    """``ngspice -b -r raw src`` as a fresh process: (its plots, "") or ([], why not); a
    rawfile beyond ``max_bytes`` is not read."""
    try:
        proc = subprocess.run([find_ngspice() or "ngspice", "-b", "-r", str(raw), str(src)],
                              cwd=src.parent, capture_output=True, text=True,
                              errors="replace", timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return [], f"ngspice: no result within {timeout:g} s"
    bad = NG_FAILURE.search(proc.stdout + "\n" + proc.stderr)
    if proc.returncode != 0 or bad:
        why = bad.group(0).strip() if bad else f"exit status {proc.returncode}"
        return [], f"ngspice: {why[:80]}"
    size = raw.stat().st_size if raw.exists() else 0
    if max_bytes is not None and size > max_bytes:
        return [], f"its rawfile is {size / 1e9:.1f} GB, beyond the bench's {max_bytes / 1e9:g} GB"
    try:
        plots = read_raw(raw.read_bytes()) if raw.exists() else []
    except RawfileError as exc:
        return [], f"ngspice's rawfile: {exc}"
    return (plots, "") if plots else ([], "ngspice wrote no plot")


def run_deck(deck: Deck) -> Outcome:
    """Run one deck with both programs and compare."""
    with tempfile.TemporaryDirectory(prefix="public-deck-") as tmp:
        src = Path(tmp, Path(deck.path).name)
        src.write_bytes(deck.text())
        ng_plots, ng_failure = _ngspice(src, Path(tmp, "ngspice.raw"))
        if ng_failure:
            return Outcome(deck, False, False, False, ng_failure)
        plots, failure = _ours(src, Path(tmp, "ours"))
        if failure:
            return Outcome(deck, True, False, False, failure)
        g_scale = conductance_scale(src)
        agree, why, worst = compare(ng_plots, plots, exact_tran(src), g_scale)
        repeats = None
        if not agree:
            # does ngspice itself give this answer twice?  A random source (TRNOISE's
            # Gaussian pool is seeded from the process id) makes each run a new sample
            again, again_failure = _ngspice(src, Path(tmp, "ngspice-again.raw"))
            repeats, again_why, _ = (None, again_failure, None) if again_failure else \
                compare(ng_plots, again, None, g_scale)
            if repeats is False:
                why = f"{why}; ngspice's own second run differs ({again_why})"
        tran = any(p.kind == "tran" for p in ng_plots)
        ng_agree, ng_why = None, ""
        if tran:  # the second column: ngspice's own variable step, at its accepted points
            plots, failure = _ours(src, Path(tmp, "ours-ngspice"), "--method", "ngspice")
            ng_agree, ng_why = (False, failure) if failure else \
                compare(ng_plots, plots, None, g_scale)[:2]
        tight, tight_why = (None, "")
        if not agree and repeats is not False:
            # is ours the exact answer that ngspice's default only approximates (its
            # truncation error in a transient, its Newton error in .op or .dc)?
            tight, tight_why = _tight(src, ng_plots, exact_tran(src) if tran else None,
                                      g_scale)
        return Outcome(deck, True, True, agree, why, worst, ng_agree, ng_why, tight, tight_why,
                       repeats)


#: ngspice's tolerances for the tight reference runs, each far below the defaults (reltol
#: 1e-3, abstol 1e-12, vntol 1e-6, chgtol 1e-14); a deck without a transient (its Newton
#: error alone: ``.op``, ``.dc``) is run at these and then at a reltol 100 times smaller.
TIGHT_OPTIONS = ".options reltol=1e-7 abstol=1e-15 vntol=1e-12 chgtol=1e-20"
TIGHTER_OPTIONS = ".options reltol=1e-9 abstol=1e-15 vntol=1e-12 chgtol=1e-20"
#: a transient's tight runs, coarsest first: its largest step ``tmax`` = span / steps
#: (ngspice's default is span / 50), each a quarter of the one before
TIGHT_STEPS = (20_000, 80_000, 320_000, 1_280_000)
#: two successive tight runs within this fraction of the comparison's tolerance (every
#: vector) are settled: the finer one is ngspice's own converged answer, and only a
#: settled reference counts as agreeing
SETTLED = 0.1
TIGHT_TIMEOUT = 600.0  # [s] for all of one deck's tight runs
#: [bytes] the largest tight rawfile read: a 2 915-unknown deck at reltol 1e-7 wrote 13 GB,
#: whose reading exhausted a 24 GB machine; 6 004 vectors at span/80 000 are 4.5 GB
TIGHT_RAW_LIMIT = 6e9


def tight_deck(text: str, steps: int = TIGHT_STEPS[0],
               options: str = TIGHT_OPTIONS) -> str | None:
    """The deck with ``options`` and ``tmax`` = span / ``steps`` on its ``.tran`` cards
    (outside a ``.control`` block); None when a ``.tran`` card cannot be read."""
    out, placed, control = [], False, False
    for line in text.splitlines():
        low = line.strip().lower()
        if low.startswith(".control"):
            control = True
        elif low.startswith(".endc"):
            control = False
        elif not control and low.startswith(".tran"):
            line = _tight_tran(line, steps)
            if line is None:
                return None
        if not placed and not control and low.split()[:1] == [".end"]:
            out.append(options)
            placed = True
        out.append(line)
    if not placed:
        out.append(options)
    return "\n".join(out) + "\n"


def _has_tran(text: str) -> bool:
    control = False
    for line in text.splitlines():
        low = line.strip().lower()
        control = (control or low.startswith(".control")) and not low.startswith(".endc")
        if not control and low.startswith(".tran"):
            return True
    return False


def tight_levels(text: str) -> list[tuple[str, str]]:
    """The tight reference decks, coarsest first, each with its label: a transient deck at
    :data:`TIGHT_OPTIONS` and each of :data:`TIGHT_STEPS`, any other deck at
    :data:`TIGHT_OPTIONS` and :data:`TIGHTER_OPTIONS` ([] when a ``.tran`` card cannot be
    read)."""
    if _has_tran(text):
        decks = [(f"tmax = span/{n}", tight_deck(text, n)) for n in TIGHT_STEPS]
    else:
        decks = [("reltol 1e-7", tight_deck(text)),
                 ("reltol 1e-9", tight_deck(text, options=TIGHTER_OPTIONS))]
    return [(label, d) for label, d in decks if d is not None] if all(
        d is not None for _, d in decks) else []


def _tight_tran(line: str, steps: int) -> str | None:
    """``.tran tstep tstop [tstart [tmax]] [uic]`` with tmax at most span / ``steps``."""
    from circuits.units import parse_value

    tok = line.split(";")[0].split()
    uic = [t for t in tok[1:] if t.lower() == "uic"]
    nums = [t for t in tok[1:] if t.lower() != "uic"]
    try:
        vals = [parse_value(t)[0] for t in nums[:4]]
    except ValueError:
        return None
    if len(vals) < 2:
        return None
    start = vals[2] if len(vals) > 2 else 0.0
    tmax = (vals[1] - start) / steps
    if len(vals) > 3 and vals[3] > 0:
        tmax = min(tmax, vals[3])
    return " ".join([tok[0], nums[0], nums[1], repr(start), repr(tmax), *uic])


def _moved(a_plots, b_plots, g_scale: float) -> float:
    """The largest difference between two runs' vectors, kind by kind, as a fraction of
    that kind's tolerance (inf when a vector is missing), beyond what their sample sets
    leave open (``compare(sampling=True)``)."""
    out = 0.0
    for kind in {p.kind for p in a_plots} - SKIP_KINDS:
        _, _, worst = compare([p for p in a_plots if p.kind == kind],
                              [p for p in b_plots if p.kind == kind], None, g_scale, math.inf,
                              sampling=True)
        out = max(out, math.inf if worst is None else worst / TOL.get(kind, TOL_DEFAULT))
    return out


def settled_reference(src: Path, g_scale: float, timeout: float = TIGHT_TIMEOUT
                      ) -> tuple[list | None, str]:
    """ngspice's converged answer to the deck ``src``: its tight runs
    (:func:`tight_levels`), refined until the finest one's own error is below
    :data:`SETTLED` of the comparison's tolerance.

    That error is estimated from the differences of successive runs (:func:`_moved`:
    point by point, beyond what their two sample sets leave open), as in Richardson
    extrapolation: when the last difference is ``d`` and the one before it ``r·d`` with
    ``r ≥ 2`` (the runs converge, each level ``r`` times closer), the finest run is within
    ``d/(r − 1)`` of the limit; a first difference alone bounds it by ``d``.  Returns (the
    finest run's plots, how it settled), or (None, why not: a run failed, the time ran out,
    or the runs still move)."""
    levels = tight_levels(src.read_text(errors="replace"))
    if not levels:
        return None, ""
    deadline = time.monotonic() + timeout
    prev, moves = None, []
    for k, (label, text) in enumerate(levels):
        path = src.with_name(f"{src.stem}-tight{k}{src.suffix}")
        path.write_text(text)
        raw = src.with_name(f"ngspice-tight{k}.raw")
        left = deadline - time.monotonic()
        plots, why = _ngspice(path, raw, left, TIGHT_RAW_LIMIT) if left > 0 else \
            ([], "ngspice: no result within 0 s")
        raw.unlink(missing_ok=True)  # the finest runs' rawfiles are hundreds of MB
        if why.startswith("ngspice: no result within"):
            return None, (f"tight ngspice: no result within {timeout:g} s" if prev is None
                          else f"tight ngspice not settled within {timeout:g} s (at "
                               f"{prev[0]}; {_diffs(moves)})")
        if why:
            return None, f"tight ngspice ({label}): {why.removeprefix('ngspice: ')}"
        if prev is not None:
            moves.append(_moved(plots, prev[1], g_scale))
            d = moves[-1]
            r = moves[-2] / d if len(moves) > 1 and d > 0 else math.inf
            error = d if len(moves) == 1 else (d / (r - 1) if r >= 2 else math.inf)
            if error <= SETTLED:
                return plots, (f"settled at {label}, error ≤ {error:.2g} of the tolerance "
                               f"({_diffs(moves)})")
        prev = (label, plots)
    return None, f"tight ngspice not settled (at {prev[0]}; {_diffs(moves)})"


def _diffs(moves: list[float]) -> str:
    return "successive runs apart by " + ", ".join(f"{m:.2g}" for m in moves) + \
        " of the tolerance"


def _tight(src: Path, ng_plots, at_times, g_scale: float) -> tuple[bool | None, str]:
    """(ours agrees with ngspice's settled tight run?, why; and ngspice's default against
    it)."""
    tight, how = settled_reference(src, g_scale)
    if tight is None:  # no reference to agree with or not: unknown, and why
        return None, how
    plots, failure = _ours(src, src.parent / "ours-again")
    if failure:
        return None, failure
    agree, why, _ = compare(tight, plots, at_times, g_scale)
    _, _, ng_worst = compare(tight, ng_plots, None, g_scale)
    default = "?" if ng_worst is None else f"{ng_worst:.2g}"
    return agree, f"{why}; {how}; ngspice's default vs its tight run: {default}"


def _ours(src: Path, out: Path, *args: str) -> tuple[list, str]:
    """``python -m analog src --format raw -o out [args]``: (its plots, "") or ([], why)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    try:
        proc = subprocess.run([sys.executable, "-m", "analog", str(src), "--format", "raw",
                               "-o", str(out), *args], cwd=src.parent, env=env,
                              capture_output=True, text=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return [], f"ours: no result within {TIMEOUT:g} s"
    raw = out / (src.stem + ".raw")
    if proc.returncode != 0 or not raw.exists():
        lines = [ln for ln in proc.stderr.splitlines() if "error" in ln]
        first = (lines[0] if lines else proc.stderr.strip().splitlines()[-1:] or ["?"])
        first = first if isinstance(first, str) else first[0]
        msg = first.split("error:", 1)[-1]
        return [], f"{cause_of(msg)}: {msg.strip()[:100]}"
    return read_raw(raw.read_bytes()), ""


def table(outcomes: list[Outcome]) -> str:
    """The markdown table of the outcomes and the percentage line."""
    yes = {True: "yes", False: "no", None: "–"}
    rows = ["| deck | ngspice ran | ours ran | agree | reason | agree, --method ngspice | "
            "agree with tight ngspice | ngspice repeats itself |",
            "|---|---|---|---|---|---|---|---|"]
    for o in outcomes:
        ng = yes[o.agree_ngspice] + (f" ({o.reason_ngspice.replace('|', '/')})"
                                     if o.agree_ngspice is False else "")
        tight = yes[o.agree_tight] + (f" ({o.reason_tight.replace('|', '/')})"
                                      if o.reason_tight else "")
        rows.append(f"| `{o.deck.name}` | {yes[o.ngspice_ran]} | {yes[o.ours_ran]} | "
                    f"{yes[o.agree]} | {o.reason.replace('|', '/')} | {ng} | {tight} | "
                    f"{yes[o.ngspice_repeats]} |")
    ran = sum(o.ngspice_ran for o in outcomes)
    agree = sum(o.agree for o in outcomes)
    # the decks whose ngspice answer a user can have: by default, or with --method ngspice
    either = sum(o.agree or bool(o.agree_ngspice) for o in outcomes)
    rows.append("")
    rows.append(f"agree / ngspice ran: {agree}/{ran} = {100 * agree / max(ran, 1):.1f} % "
                f"({len(outcomes)} decks)")
    rows.append(f"agree by default or with --method ngspice: {either}/{ran} = "
                f"{100 * either / max(ran, 1):.1f} %")
    # the exact answer: ours agrees with ngspice itself once ngspice's truncation is removed
    exact = sum(o.agree or bool(o.agree_tight) for o in outcomes)
    rows.append(f"agree with ngspice's default or, where they differ, with ngspice at tight "
                f"tolerances: {exact}/{ran} = {100 * exact / max(ran, 1):.1f} %")
    rows.append(_repeatable(exact, ran - sum(o.ngspice_repeats is False for o in outcomes)))
    return "\n".join(rows)


def _repeatable(exact: int, det: int) -> str:
    return (f"the same, of the decks whose answer ngspice repeats (a second ngspice run "
            f"agrees with its first): {exact}/{det} = {100 * exact / max(det, 1):.1f} %")


def _cells(row: str) -> list[str]:
    return [c.strip() for c in row.strip().strip("|").split(" | ")]


def update_record(path: Path, outcomes: list[Outcome]) -> str:
    """The markdown record ``path`` (a table as :func:`table` writes, under any text) with the
    rows of ``outcomes``' decks replaced, rows of an older, narrower table widened with "–",
    and the percentage lines counted again over every row."""
    fresh = {_cells(r)[0]: r for r in table(outcomes).splitlines() if r.startswith("| `")}
    head = table([]).splitlines()[:2]
    lines, out, rows, inside = path.read_text().splitlines(), [], [], False
    for line in lines:
        if line.startswith("| deck |") or (line.startswith("|---") and out and
                                            out[-1].startswith("| deck |")):
            out.append(head[0] if line.startswith("| deck") else head[1])
            inside = True
            continue
        inside = inside and line.startswith("|")
        if inside and line.startswith("| `"):
            cells = _cells(line)
            row = fresh.pop(cells[0], None) or \
                "| " + " | ".join(cells + ["–"] * (len(_cells(head[0])) - len(cells))) + " |"
            rows.append(row)
            out.append(row)
            continue
        if line.startswith(("agree / ngspice ran", "agree by default", "agree with ngspice",
                            "the same, of the decks")):
            continue
        out.append(line)
    if fresh:  # decks new to the record: after its last row
        last = max(i for i, ln in enumerate(out) if ln in rows)
        out[last + 1:last + 1] = list(fresh.values())
        rows += list(fresh.values())
    last = max(i for i, ln in enumerate(out) if ln in rows)
    ran = sum(_cells(r)[1] == "yes" for r in rows)
    agree = sum(_cells(r)[3] == "yes" for r in rows)
    either = sum(_cells(r)[3] == "yes" or _cells(r)[5].startswith("yes") for r in rows)
    exact = sum(_cells(r)[3] == "yes" or _cells(r)[6].startswith("yes") for r in rows)
    det = ran - sum(_cells(r)[7] == "no" for r in rows)
    out[last + 1:last + 1] = [
        "", f"agree / ngspice ran: {agree}/{ran} = {100 * agree / max(ran, 1):.1f} % ({len(rows)} decks)",
        f"agree by default or with --method ngspice: {either}/{ran} = {100 * either / max(ran, 1):.1f} %",
        f"agree with ngspice's default or, where they differ, with ngspice at tight tolerances: "
        f"{exact}/{ran} = {100 * exact / max(ran, 1):.1f} %", _repeatable(exact, det)]
    text = "\n".join(out) + "\n"
    return re.sub(r"\n{3,}", "\n\n", text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-k", action="append", default=[],
                    help="only decks whose name contains this (repeat: any of them)")
    ap.add_argument("--markdown", type=Path, help="also write the table to this file")
    ap.add_argument("--update", type=Path,
                    help="replace these decks' rows in this record (e.g. docs/public-decks.md) "
                         "and count its percentages again")
    args = ap.parse_args(argv)
    if args.update and not args.update.is_file():  # checked before the decks run, not after
        ap.error(f"--update {args.update}: no such record (it replaces rows of an existing "
                 "file, e.g. docs/public-decks.md)")
    decks = [d for d in load_manifest() if not args.k or any(k in d.name for k in args.k)]
    outcomes = []
    t0 = time.perf_counter()
    for d in decks:
        o = run_deck(d)
        outcomes.append(o)
        extra = "" if o.agree_ngspice is None else \
            f" | --method ngspice: agree={o.agree_ngspice:d} {o.reason_ngspice}"
        if o.agree_tight is not None or o.reason_tight:
            extra += f" | tight ngspice: agree={bool(o.agree_tight):d} {o.reason_tight}"
        print(f"{d.name:<78s} ng={o.ngspice_ran:d} ours={o.ours_ran:d} agree={o.agree:d} "
              f"{o.reason}{extra}", flush=True)
    text = table(outcomes)
    print()
    print(text)
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.markdown:
        args.markdown.write_text(text + "\n")
    if args.update:
        args.update.write_text(update_record(args.update, outcomes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
