"""Currents of elements without a branch of their own (R, C, a subcircuit's R), read as
ngspice 39 reads them, each form against ngspice live.

On an element card ngspice 39 reads ``i(R1)`` through a 0 V source ``v_r1`` it puts in
series with R1's first node (``inp_meas_current``, inpcom.c; circuits.meas_current): the
deck gains the node ``<n1>_vmeas_K`` and the branch ``i(v_r1)``, and the reading card sees
the current into R1's first node.  On ``.meas``/``.four``/``.print`` there is no such vector:
ngspice fails that measurement or ignores that card and runs on (a warning here), except in
braces or ``par('…')`` of ``.meas``, where it stops (a located error here).  ``P()``/``W()``
are no vectors of ngspice 39 at all.
"""
from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

from analog.ac import ac
from analog.dc import dc
from analog.ngspice import run
from analog.op import op
from analog.transient import tran
from circuits import parse_string
from circuits.errors import NetlistError

RELTOL = 1e-6
OPTIONS = f".options reltol={RELTOL:g} abstol=1e-12 vntol=1e-9\n"
#: B, E VALUE and a subcircuit's B reading an R, C and L current; every source is linear
DECK = """element currents read on element cards
""" + OPTIONS + """V1 1 0 DC 2 SIN(0 1 1k) AC 1
R1 1 2 1k
L1 2 3 10m
C1 3 0 1u
R2 3 0 500
B1 4 0 V=i(L1)*1k+i(R1)*100
R4 4 0 1
B2 5 0 V={i(C1)*1k}
R5 5 0 1
E1 6 0 value={2*i(R2)}
R6 6 0 1
X1 1 0 sub
.subckt sub a b
Ra a m 2k
Rb m b 2k
Bs n b I=i(Ra)*2
Rs n b 1k
.ends
{analysis}
.end
"""
#: what ngspice 39 adds to the deck (checked in test_inserted_sources_are_ngspices)
ADDED = {"v(2_vmeas_0)", "v(1_vmeas_1)", "v(3_vmeas_2)", "v(3_vmeas_3)", "v(x1.a_vmeas_4)",
         "i(v_l1)", "i(v_r1)", "i(v_c1)", "i(v_r2)", "i(v.x1.v_ra)"}
#: the outputs that read the currents
READERS = ("v(4)", "v(5)", "v(6)", "v(x1.n)", "i(v_r1)", "i(v_c1)", "i(v.x1.v_ra)")


def _deck(analysis: str) -> str:
    return DECK.replace("{analysis}", analysis)


@pytest.mark.ngspice
def test_inserted_sources_are_ngspices(ngspice):
    text = _deck(".op")
    ng = run(text, executable=ngspice).op
    assert ADDED <= set(ng.vectors)
    got = op(parse_string(text))
    for name, ref in ng.vectors.items():
        if name in ("v(e1_int1)", "i(be1)"):  # ngspice's own form of E VALUE, not ours
            continue
        assert got[name] == pytest.approx(ref[0], rel=2 * RELTOL, abs=1e-12), name
    # the current into R1's first node: (v(1) - v(2))/R1, and v(4) reads it
    i_r1 = (got["v(1)"] - got["v(2)"]) / 1e3
    assert got["i(v_r1)"] == pytest.approx(i_r1, rel=1e-12)
    assert got["v(4)"] == pytest.approx(1e3 * got["i(l1)"] + 100 * i_r1, rel=1e-12)
    assert got["v(x1.n)"] == pytest.approx(-2e3 * got["v(1)"] / 4e3, rel=1e-12)


@pytest.mark.ngspice
def test_dc_and_ac_against_ngspice(ngspice):
    text = _deck(".dc V1 -1 2 0.5\n.ac dec 5 10 100k")
    ng = run(text, executable=ngspice)
    net = parse_string(text)
    ours_dc, ours_ac = dc(net), ac(net)
    for p in READERS:
        np.testing.assert_allclose(ours_dc[p], np.real(ng.plot("dc")[p]), rtol=2 * RELTOL,
                                   atol=1e-12, err_msg=p)
        ref = ng.ac[p]
        np.testing.assert_allclose(ours_ac[p], ref, rtol=1e-9,
                                   atol=1e-12 * np.max(np.abs(ref)), err_msg=p)


@pytest.mark.ngspice
def test_tran_against_ngspice(ngspice):
    text = _deck(".tran 10u 3m")
    ng = run(text, executable=ngspice).tran
    t = np.real(ng["time"])
    probes = list(READERS)
    ours = tran(parse_string(text), probes=probes, times=t)
    for p in probes:  # at ngspice's time points
        ref = np.real(ng[p])
        diff = np.max(np.abs(ours[p] - ref))
        assert diff <= RELTOL * np.max(np.abs(ref)) + 1e-12, (p, diff)


@pytest.mark.ngspice
def test_resistor_temp_reading_a_resistor_current(ngspice):
    # Xyce's BUG_1203_SON form: R2 is ngspice's B source i = v(2)/(i(v_r1))
    text = ("temp= reads a resistor's current\nV1 1 0 1\nR1 1 0 1 TC=0.1 temp={V(2)}\n"
            "V2 2 0 1\nR2 2 0 1 TC=0.1 temp={I(R1)}\n.dc V2 1 5 1\n.end\n")
    ng = run(text, executable=ngspice).plot("dc")
    ours = dc(parse_string(text))
    for p in ("i(v1)", "i(v2)", "i(v_r1)", "v(1_vmeas_0)"):
        np.testing.assert_allclose(ours[p], np.real(ng[p]), rtol=1e-9, atol=1e-15, err_msg=p)
    v2 = np.arange(1.0, 6.0)
    np.testing.assert_allclose(ours["i(v2)"], -v2 / (1 / v2), rtol=1e-12)  # closed form


def _ngspice_says(ngspice, tmp_path, text: str) -> tuple[int, str]:
    deck = tmp_path / "d.cir"
    deck.write_text(text)
    out = subprocess.run([ngspice, "-b", str(deck)], capture_output=True, text=True,
                         cwd=tmp_path, timeout=60)
    return out.returncode, out.stdout + out.stderr


BASE = "refused\nV1 1 0 SIN(0 2 1k)\nR1 1 2 1k\nR2 2 0 3k\n.tran 10u 2m\n.print tran v(2)\n"


@pytest.mark.ngspice
@pytest.mark.parametrize("card, ngspice_says, ours", [
    # from the top, ngspice looks for x1.r1 at the top level only
    ("B9 9 0 V=i(x1.ra)\nR9 9 0 1\nX1 1 0 s\n.subckt s a b\nRa a b 1\n.ends",
     "unknown controlling source v_x1.ra", r"7:10: .*i\(x1\.ra\).*'x1\.ra' does not exist"),
    # after a comma inp_meas_current leaves i(R1) as it is
    ("B9 9 0 V=max(0,i(R1))\nR9 9 0 1", "unknown controlling source r1",
     r"7:16: .*i\(r1\).*'r1' is a Resistor"),
    (".meas tran m find {i(R1)*2} at=0.3m", "Undefined parameter [i]",
     r"7:20: .*i\(r1\): R1 has no branch current.*inside braces"),
    (".meas tran m find {P(R1)-P(R2)} at=0.3m", "Undefined parameter [p]",
     r"7:22: .*P\(R1\)-P\(R2\)"),
    (".meas tran m find par('i(R1)*2') at=0.3m", "bpa_00: unknown controlling source r1",
     r"7:24: .*i\(r1\).*par\('…'\)"),
])
def test_forms_ngspice_stops_on_are_refused(ngspice, tmp_path, card, ngspice_says, ours):
    text = BASE + card + "\n.end\n"
    rc, said = _ngspice_says(ngspice, tmp_path, text)
    assert ngspice_says in said and ("fatal" in said.lower() or rc != 0)
    with pytest.raises(NetlistError, match=ours):
        parse_string(text)


@pytest.mark.ngspice
@pytest.mark.parametrize("card, ngspice_says, ours", [
    (".meas tran m find i(R1) at=0.3m", "no such vector as i(r1)",
     r"i\(r1\): R1 has no branch current.*card is ignored"),
    (".meas tran m find P(R1) at=0.3m", "no such vector as p(r1)", r"card is ignored"),
    (".meas tran m find W(R1) at=0.3m", "no such vector as w(r1)", r"card is ignored"),
    (".four 1k v(2) i(R1)", "no such function as i,\n    or i(r1) is not available",
     r"whole card is ignored"),
    (".four 1k v(2) P(R1)", "no such function as p,\n    or p(r1) is not available",
     r"whole card is ignored"),
    (".four 1k {P(R1) - P(R2)}", "no such function as {p,\n    or {p(r1) is not available",
     r"braced output .*\{p, or \{p\(r1\) is not available.*whole card is ignored"),
    (".four 1k {W(R1)-W(R2)}", "no such function as {w,\n    or {w(r1) is not available",
     r"whole card is ignored"),
    (".four 1k {v(2)*2}", "no such function as {v,\n    or {v(2) is not available",
     r"whole card is ignored"),
])
def test_forms_ngspice_ignores_are_warned_and_ignored(ngspice, tmp_path, card, ngspice_says,
                                                       ours):
    text = BASE + card + "\n.meas tran ok find v(2) at=0.3m\n.end\n"
    rc, said = _ngspice_says(ngspice, tmp_path, text)
    assert rc == 0 and ngspice_says in said and "\nok " in said
    assert "Fourier analysis for" not in said
    net = parse_string(text)
    warned = [w for w in net.warnings if w.loc.line == 7]
    assert len(warned) == 1 and re.search(ours, warned[0].message), warned
    assert [m.name for m in net.measures] == ["ok"] and not net.fours


AT_DECK = """device parameters
V1 1 0 DC 2 SIN(0 2 1k)
R1 1 2 1k m=2
R2 2 0 3k
.tran 10u 2m
{cards}
.end
"""


@pytest.mark.ngspice
def test_device_parameters_ngspice_reads_are_warned_and_ignored(ngspice, tmp_path):
    # .print: ngspice prints the current into R1's first node (m= included) and its power
    text = AT_DECK.format(cards=".op\n.print op @r1[i] @r1[p]").replace(".tran 10u 2m\n", "")
    rc, said = _ngspice_says(ngspice, tmp_path, text)
    row = re.search(r"^0\s+(\S+)\s+(\S+)\s*$", said.split("@r1[p]", 1)[1], re.MULTILINE)
    got = op(parse_string(text))
    v12 = got["v(1)"] - got["v(2)"]
    assert float(row[1]) == pytest.approx(2 * v12 / 1e3, rel=1e-6)
    assert float(row[2]) == pytest.approx(2 * v12 ** 2 / 1e3, rel=1e-6)
    net = parse_string(text)
    assert not net.prints
    assert [w.message for w in net.warnings if w.loc.line == 6] == [
        ".print: '@r1[i]' is a device parameter, not an output of this simulator (read a "
        "current through a 0 V source, i(Vx)); ngspice 39 prints it; the card is ignored"]
    # .four transforms it; .meas reads it when saved (here by .four), else fails
    text = AT_DECK.format(cards=".four 1k @r1[i]\n.meas tran saved find @r1[i] at=0.3m\n"
                          ".meas tran unsaved find @r2[i] at=0.3m")
    rc, said = _ngspice_says(ngspice, tmp_path, text)
    assert rc == 0 and "Fourier analysis for @r1[i]" in said
    assert "unsaved  find(AT) : out of interval" in said and re.search(r"\nsaved\s+=", said)
    net = parse_string(text)
    warned = {w.loc.line: w.message for w in net.warnings}
    assert "ngspice 39 transforms it; the card is ignored" in warned[6]
    assert "'@r1[i]' is a device parameter" in warned[7] and "out of interval" in warned[7]
    assert "'@r2[i]' is a device parameter" in warned[8]
    assert not net.fours and not net.measures
    # savecurrents: ngspice's rawfile holds each device's current, ours warns
    text = AT_DECK.format(cards=".op\n.options savecurrents")
    assert {"i(@r1[i])", "i(@r2[i])"} <= set(run(text, executable=ngspice).op.vectors)
    warned = [w.message for w in parse_string(text).warnings if w.loc.line == 7]
    assert len(warned) == 1 and "option savecurrents" in warned[0]


@pytest.mark.ngspice
def test_continuation_lines_and_repeated_references(ngspice):
    # the reference on a continuation line, twice on one card and once more on another:
    # one 0 V source, the counter K of ngspice's node names advanced by each reference
    text = ("continued\nV1 1 0 2\nR1 1 2 1k\nR2 2 0 1k\nB1 4 0\n+ V=i(R1)*1k+i(R1)*1k\n"
            "R4 4 0 1\nB2 5 0 I={i(R2)*2}\nR5 5 0 1\n.op\n.end\n")
    ng = run(text, executable=ngspice).op
    assert {"v(1_vmeas_0)", "v(2_vmeas_2)", "i(v_r1)", "i(v_r2)"} <= set(ng.vectors)
    got = op(parse_string(text))
    for name, ref in ng.vectors.items():
        assert got[name] == pytest.approx(ref[0], rel=1e-9, abs=1e-15), name
    assert got["v(4)"] == pytest.approx(2e3 * got["i(v_r1)"], rel=1e-12)


@pytest.mark.ngspice
def test_meas_reading_a_param_is_kept(ngspice, tmp_path, capsys):
    # the check of .meas vectors reads the .param names as names, not as vectors
    from analog.cli import main
    text = ("params\n.param k=2\nV1 1 0 2\nR1 1 0 1k\n.tran 10u 1m\n"
            ".meas tran m find par('v(1)*k') at=0.3m\n.end\n")
    rc, said = _ngspice_says(ngspice, tmp_path, text)
    assert rc == 0 and re.search(r"^m\s+=\s+4\.000000e\+00", said, re.MULTILINE)
    deck = tmp_path / "p.cir"
    deck.write_text(text)
    assert main([str(deck)]) == 0
    assert re.search(r"^m\s+=\s+4\.000000e\+00", capsys.readouterr().out, re.MULTILINE)
