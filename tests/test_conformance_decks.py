"""Decks written for the conformance matrix (docs/ngspice-conformance.md), against ngspice 39.

Each deck packs the constructs of several rows of the matrix that no other test runs live:
the general syntax of a deck (comments, continuation, case, suffixes and units, ``gnd``,
parameters and their three spellings, ``.include``, ``.title``, cards after ``.end``, options
that do not change a linear answer), the ``.print ac`` output forms against the table
ngspice itself prints, and initial conditions with ``uic``, ``tstart`` and ``tmax``.  One
ngspice run per deck checks every vector it writes.
"""
from __future__ import annotations

import csv
import subprocess

import numpy as np
import pytest

from analog.cli import main as analog_main
from analog.ngspice import run
from analog.rawfile import read_raw

SYNTAX = """General syntax: comments, continuation, suffixes, parameters, include, options
* a full-line comment
.title conformance: general syntax
.param rbase=1k gain={2*1.5} half='rbase/2'
.param pick={gain > 2 ? 1 : 0}
.include sub.inc
VIN In 0 DC 1.5 AC 1 30 ; an inline comment
R1 in mid 2.2kOhm $ another inline comment
C1 mid gnd c=10nF
rload mid 0
+ {rbase}
E1 e 0 mid 0 gain
RE e 0 {half*(1+pick)}
IB 0 mid dc 1u ac 0.5m
X1 e out stage rs=2k
R2 out x r=3k
L2 x 0 l=1m
.options abstol=1e-12 vntol=1e-6 gmin=1e-12 itl1=100 itl2=50 itl4=10 method=gear noacct
+ chgtol=1e-14 trtol=7 pivtol=1e-13 pivrel=1e-3 maxord=2 xmu=0.5
* options ngspice does not know, one with a list value (Xyce's), are ignored by it
.options timeint breakpoints=1m,2m
.op
.ac dec 5 10 1meg
.noise v(out) VIN dec 5 10 1meg 1
.save all
.plot ac vdb(out)
.print ac vm(out) vp(out) vr(out) vi(out) vdb(out) v(e,out) i(VIN)
.print noise onoise inoise
.end
* ngspice 39 reads on past .end: this load is part of the circuit
RX out 0 47k
.end
"""

INCLUDE = """* an included file with a subcircuit and its default parameter
.subckt stage a b params: rs=1k
Rs a b {rs}
Cs b 0 1n
.ends stage
"""

TRAN_IC = """initial conditions on C and L, uic, tstart and tmax
V1 in 0 0
R1 in a 1k
C1 a 0 1u ic=1
R2 in b 10
L1 b 0 10m ic=2m
.options reltol=1e-7 abstol=1e-15 vntol=1e-12
.tran 10u 5m 1m 2u uic
.end
"""


def _ours(path, tmp_path, fmt: str):
    out = tmp_path / f"ours-{fmt}"
    assert analog_main([str(path), "--format", fmt, "-o", str(out), "--force"]) == 0
    return out


def _rel(got: np.ndarray, want: np.ndarray) -> float:
    scale = max(float(np.abs(want).max()), float(np.ptp(want.real)))
    return float(np.abs(got - want).max()) / scale if scale else float(np.abs(got).max())


@pytest.fixture(scope="module")
def syntax(ngspice, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("syntax")
    (tmp / "sub.inc").write_text(INCLUDE)
    deck = tmp / "syntax.cir"
    deck.write_text(SYNTAX)
    ref = run(deck, executable=ngspice)
    ours = read_raw(_ours(deck, tmp, "raw") / "syntax.raw")
    printed = subprocess.run([ngspice, "-b", str(deck)], cwd=tmp, capture_output=True,
                             text=True, timeout=60).stdout
    return deck, tmp, ref, ours, printed


@pytest.mark.ngspice
def test_general_syntax_agrees_with_ngspice(syntax):
    """Every vector of the op, AC and noise plots ngspice writes: op and AC are one linear
    solve at the same points (1e-9 of a vector's scale covers ngspice's LU); noise differs by
    ngspice's Boltzmann constant, √(1 + 3.5e-7)."""
    _, _, ref, ours, _ = syntax
    by_kind = {p.kind: p for p in ours}
    assert ref.op["v(out)"][0] != 0 and "v(x1.b)" not in ref.op  # the port maps onto 'out'
    for kind in ("op", "ac"):
        mine, theirs = by_kind[kind], ref.plot(kind)
        common = [n for n in theirs.vectors if n in mine.vectors and n != "frequency"]
        assert len(common) >= 6, (kind, list(theirs.vectors))
        for name in common:
            assert _rel(mine[name], theirs[name]) <= 1e-9, (kind, name)
    for name in ("onoise_spectrum", "inoise_spectrum"):
        np.testing.assert_allclose(by_kind["noise"][name], ref.noise[name], rtol=1e-6)


def _printed_columns(text: str) -> dict[str, np.ndarray]:
    """The columns of ngspice's printed tables (``Index frequency col…`` pages)."""
    cols: dict[str, dict[int, float]] = {}
    names: list[str] = []
    for line in text.splitlines():
        parts = line.split()
        if parts[:1] == ["Index"]:
            names = parts
        elif names and parts and parts[0].isdigit() and len(parts) == len(names):
            for n, v in zip(names[1:], parts[1:]):
                cols.setdefault(n.lower(), {})[int(parts[0])] = float(v)
    return {n: np.array([d[k] for k in sorted(d)]) for n, d in cols.items()}


@pytest.mark.ngspice
def test_print_ac_output_forms_agree_with_the_table_ngspice_prints(syntax):
    """``.print ac vm vp vr vi vdb v(a,b) i(V)``: our CSV columns against ngspice's printed
    table, which carries 7 significant digits (half a unit of the last: 5e-7 relative) for a
    positive value and 6 for a negative one (5e-6)."""
    deck, tmp, _, _, printed = syntax
    table = _printed_columns(printed)
    with open(_ours(deck, tmp, "csv") / "syntax.ac.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    # a column per output of each card (.plot's vdb(out) too); the first of a name is kept
    ours = {}
    for k, name in enumerate(rows[0]):
        ours.setdefault(name, np.array([float(r[k]) for r in rows[1:]]))
    np.testing.assert_allclose(ours["freq"], table["frequency"], rtol=5e-7, atol=0)
    for name in ("vm(out)", "vp(out)", "vr(out)", "vi(out)", "vdb(out)"):
        want = table[name]
        # ngspice prints a negative value with one decimal less (-1.24246e+00)
        rtol = np.where(want < 0, 5e-6, 5e-7)
        assert np.all(np.abs(ours[f"{name}.re"] - want) <= rtol * np.abs(want)), name


@pytest.mark.ngspice
def test_initial_conditions_uic_tstart_and_tmax_agree_with_ngspice(ngspice, tmp_path):
    """C ``ic=``, L ``ic=`` with ``uic``; output from ``tstart`` with ngspice's step at most
    ``tmax`` = 2 us.  Both modes have τ = 1 ms, so linear interpolation of ngspice's points
    costs at most h²/(8τ²) = 5e-7 of the largest value, and ngspice at reltol = 1e-7 adds
    about 10·reltol."""
    from analog.transient import tran
    from circuits import parse_string

    ref = run(TRAN_IC, executable=ngspice).tran
    res = tran(parse_string(TRAN_IC), probes=["v(a)", "i(L1)", "v(b)"])
    assert res.time[0] == pytest.approx(1e-3) and ref["time"][0] >= 1e-3
    assert np.diff(ref["time"]).max() <= 2e-6 * (1 + 1e-9)
    inside = res.time >= ref["time"][0]
    for ours, theirs in (("v(a)", "v(a)"), ("i(L1)", "i(l1)"), ("v(b)", "v(b)")):
        want = np.interp(res.time[inside], ref["time"], ref[theirs])
        assert _rel(res[ours][inside], want) <= 5e-7 + 1e-6, ours


@pytest.mark.ngspice
def test_interp_prints_the_grid_we_write(ngspice, tmp_path):
    """``.options interp``: ngspice interpolates its steps (≤ tmax = 2 us) linearly onto the
    ``tstep`` grid, the grid our transient writes anyway.  Read from the table ngspice prints
    (its 39 rawfile under interp repeats the variable list after ``Binary:``, which no reader
    takes): 7 digits (5e-7, 5e-6 for a negative value) plus the interpolation bound above
    and ngspice's reltol-level error."""
    from analog.transient import tran
    from circuits import parse_string

    deck = TRAN_IC.replace("vntol=1e-12", "vntol=1e-12 interp").replace(
        ".end", ".print tran v(a) v(b)\n.end")
    path = tmp_path / "interp.cir"
    path.write_text(deck)
    printed = subprocess.run([ngspice, "-b", str(path)], cwd=tmp_path, capture_output=True,
                             text=True, timeout=60).stdout
    table = _printed_columns(printed)
    res = tran(parse_string(deck), probes=["v(a)", "v(b)"])
    # ngspice 39 under interp starts at tstart + tstep: tstart itself is not printed
    np.testing.assert_allclose(table["time"], res.time[1:], rtol=5e-7, atol=0)
    for name in ("v(a)", "v(b)"):
        want = table[name]
        tol = np.where(want < 0, 5e-6, 5e-7) * np.abs(want) + (5e-7 + 1e-6) * np.abs(want).max()
        assert np.all(np.abs(res[name][1:] - want) <= tol), name
