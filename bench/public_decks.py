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
share of decks that agree by default or that way.  Prints one row per deck — deck, ngspice ran?, ours ran?, agree?,
reason — and the percentage "agree / ngspice ran"; ``--markdown FILE`` also writes the
table.  Run: ``python bench/public_decks.py [-k SUBSTRING] [--markdown docs/…]``.
"""
from __future__ import annotations

import argparse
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


def _tran_error(ng, us, name: str) -> tuple[float, float]:
    """Largest difference of a transient vector relative to ngspice's range, and how much
    of it sampling alone can explain.

    The two runs sample the waveform at different times (ngspice at its own steps, which
    need not include a source's corners; ours at the output grid), so each trace is
    interpolated onto the other's times by a monotone cubic (PCHIP: third order where the
    waveform is smooth, no overshoot at a corner) and the smaller of the two differences
    is taken: agreement in either direction means both sample one waveform.  The second
    number is, for a direction, how far that trace's linear and cubic readings are apart at
    the other's times: a difference below it says nothing either way (the smallest over the
    directions whose difference it covers, else over both)."""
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
        err = float(np.max(np.abs(cubic - yb[inside]))) / scale
        amb = float(np.max(np.abs(cubic - np.interp(tb[inside], ta, ya)))) / scale
        found.append((err, amb))
    if not found:
        return np.inf, 0.0
    err = min(e for e, _ in found)
    covered = [a for e, a in found if e <= a]
    return err, (min(covered) if covered else min(a for _, a in found))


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


def compare(ng_plots, our_plots, at_times=None, g_scale: float = 0.0
            ) -> tuple[bool, str, float | None]:
    """Compare every common vector of the plots both runs made, kind by kind in order.

    A transient is compared at ngspice's own time points, where ``at_times(k, times)``
    (:func:`exact_tran`) computes ours exactly; without it, by interpolation
    (:func:`_tran_error`).  ``g_scale`` [S] (:func:`conductance_scale`) sets the rounding
    allowance of the currents: 64·eps of the largest current or of ``g_scale`` times the
    largest voltage, whichever is larger."""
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
        tol = TOL.get(ng.kind, TOL_DEFAULT)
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
                rel, amb = _tran_error(ng, us, name)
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


def run_deck(deck: Deck) -> Outcome:
    """Run one deck with both programs and compare."""
    with tempfile.TemporaryDirectory(prefix="public-deck-") as tmp:
        src = Path(tmp, Path(deck.path).name)
        src.write_bytes(deck.text())
        ng_raw = Path(tmp, "ngspice.raw")
        try:
            proc = subprocess.run([find_ngspice() or "ngspice", "-b", "-r", str(ng_raw),
                                   str(src)], cwd=tmp, capture_output=True, text=True,
                                  errors="replace", timeout=TIMEOUT, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            return Outcome(deck, False, False, False, f"ngspice: no result within {TIMEOUT:g} s")
        bad = NG_FAILURE.search(proc.stdout + "\n" + proc.stderr)
        if proc.returncode != 0 or bad:
            why = bad.group(0).strip() if bad else f"exit status {proc.returncode}"
            return Outcome(deck, False, False, False, f"ngspice: {why[:80]}")
        try:
            ng_plots = read_raw(ng_raw.read_bytes()) if ng_raw.exists() else []
        except RawfileError as exc:
            return Outcome(deck, False, False, False, f"ngspice's rawfile: {exc}")
        if not ng_plots:
            return Outcome(deck, False, False, False, "ngspice wrote no plot")
        plots, failure = _ours(src, Path(tmp, "ours"))
        if failure:
            return Outcome(deck, True, False, False, failure)
        agree, why, worst = compare(ng_plots, plots, exact_tran(src), conductance_scale(src))
        if not any(p.kind == "tran" for p in ng_plots):
            return Outcome(deck, True, True, agree, why, worst)
        # the second column: ngspice's own variable step, compared at its accepted points
        plots, failure = _ours(src, Path(tmp, "ours-ngspice"), "--method", "ngspice")
        ng_agree, ng_why = (False, failure) if failure else \
            compare(ng_plots, plots, None, conductance_scale(src))[:2]
        tight, tight_why = (None, "")
        if not agree:  # is ours the exact answer that ngspice's default only approximates?
            tight, tight_why = _tight(src, ng_plots, exact_tran(src), conductance_scale(src))
        return Outcome(deck, True, True, agree, why, worst, ng_agree, ng_why, tight, tight_why)


#: ngspice's tolerances for the tight reference run, and its largest step as a fraction of
#: the transient's span: each far below the defaults (reltol 1e-3, abstol 1e-12, vntol 1e-6,
#: chgtol 1e-14, tmax = span/50), so the run's truncation error is below the comparison's 1e-3.
TIGHT_OPTIONS = ".options reltol=1e-7 abstol=1e-15 vntol=1e-12 chgtol=1e-20"
TIGHT_STEPS = 20000


def tight_deck(text: str) -> str | None:
    """The deck with :data:`TIGHT_OPTIONS` and ``tmax`` = span / :data:`TIGHT_STEPS` on its
    ``.tran`` cards; None when it has no ``.tran`` card outside a ``.control`` block."""
    out, changed, placed, control = [], False, False, False
    for line in text.splitlines():
        low = line.strip().lower()
        if low.startswith(".control"):
            control = True
        elif low.startswith(".endc"):
            control = False
        elif not control and low.startswith(".tran"):
            line = _tight_tran(line)
            if line is None:
                return None
            changed = True
        if changed and not placed and low.split()[:1] == [".end"]:
            out.append(TIGHT_OPTIONS)
            placed = True
        out.append(line)
    if not changed:
        return None
    if not placed:
        out.append(TIGHT_OPTIONS)
    return "\n".join(out) + "\n"


def _tight_tran(line: str) -> str | None:
    """``.tran tstep tstop [tstart [tmax]] [uic]`` with tmax at most span / TIGHT_STEPS."""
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
    tmax = (vals[1] - start) / TIGHT_STEPS
    if len(vals) > 3 and vals[3] > 0:
        tmax = min(tmax, vals[3])
    return " ".join([tok[0], nums[0], nums[1], repr(start), repr(tmax), *uic])


def _tight(src: Path, ng_plots, at_times, g_scale: float) -> tuple[bool | None, str]:
    """(ours agrees with ngspice's tight run?, why; and ngspice's default against it)."""
    text = tight_deck(src.read_text(errors="replace"))
    if text is None:
        return None, ""
    tight_src = src.with_name(src.stem + "-tight" + src.suffix)
    tight_src.write_text(text)
    raw = src.with_name("ngspice-tight.raw")
    try:
        proc = subprocess.run([find_ngspice() or "ngspice", "-b", "-r", str(raw), str(tight_src)],
                              cwd=src.parent, capture_output=True, text=True, errors="replace",
                              timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return None, f"tight ngspice: no result within {TIMEOUT:g} s"
    if proc.returncode != 0 or not raw.exists():
        return None, f"tight ngspice: exit status {proc.returncode}"
    tight = read_raw(raw.read_bytes())
    plots, failure = _ours(src, src.parent / "ours-again")
    if failure:
        return None, failure
    agree, why, _ = compare(tight, plots, at_times, g_scale)
    _, _, ng_worst = compare(tight, ng_plots, None, g_scale)
    default = "?" if ng_worst is None else f"{ng_worst:.2g}"
    return agree, f"{why}; ngspice's default vs its tight run: {default}"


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
            "agree with tight ngspice |", "|---|---|---|---|---|---|---|"]
    for o in outcomes:
        ng = yes[o.agree_ngspice] + (f" ({o.reason_ngspice.replace('|', '/')})"
                                     if o.agree_ngspice is False else "")
        tight = yes[o.agree_tight] + (f" ({o.reason_tight.replace('|', '/')})"
                                      if o.reason_tight else "")
        rows.append(f"| `{o.deck.name}` | {yes[o.ngspice_ran]} | {yes[o.ours_ran]} | "
                    f"{yes[o.agree]} | {o.reason.replace('|', '/')} | {ng} | {tight} |")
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
    return "\n".join(rows)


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
        if line.startswith(("agree / ngspice ran", "agree by default", "agree with ngspice")):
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
    out[last + 1:last + 1] = [
        "", f"agree / ngspice ran: {agree}/{ran} = {100 * agree / max(ran, 1):.1f} % ({len(rows)} decks)",
        f"agree by default or with --method ngspice: {either}/{ran} = {100 * either / max(ran, 1):.1f} %",
        f"agree with ngspice's default or, where they differ, with ngspice at tight tolerances: "
        f"{exact}/{ran} = {100 * exact / max(ran, 1):.1f} %"]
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
