"""Sweep points identical to ngspice 39 for .ac and .noise, spans not whole decades or
octaves included: the rules of analog.sweep against closed forms and against ngspice live."""
from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from analog.ac import ac
from analog.noise import noise
from analog.sweep import sweep_frequencies
from circuits import NetlistError, parse_string


def test_ac_dec_is_stretched_to_end_at_fstop():
    """.ac dec 10 1 35: ⌊10·log10 35⌋ = 15 steps of ratio 35^(1/15), the last exactly 35 Hz."""
    f = sweep_frequencies("dec", 10, 1.0, 35.0, "ac")
    assert len(f) == 16 and f[-1] == pytest.approx(35.0, rel=16 * 2.3e-16)  # 15 products
    np.testing.assert_allclose(f[1:] / f[:-1], 35.0 ** (1 / 15), rtol=1e-14)


def test_unstretched_sweeps_include_a_point_within_reltol():
    """oct 4 from 1 Hz: 8 Hz = 2^(12/4) counts while 8 ≤ f2·(1 + 2^(1/4)·reltol)."""
    r = 2 ** 0.25
    just_in = 8 / (1 + r * 1e-3) * (1 + 1e-9)
    just_out = 8 / (1 + r * 1e-3) * (1 - 1e-9)
    assert sweep_frequencies("oct", 4, 1.0, just_in)[-1] == pytest.approx(8.0, rel=1e-14)
    assert len(sweep_frequencies("oct", 4, 1.0, just_in)) == 13
    assert len(sweep_frequencies("oct", 4, 1.0, just_out)) == 12
    assert len(sweep_frequencies("oct", 4, 1.0, 7.9905, "ac", reltol=1e-6)) == 12
    # .noise does not stretch dec
    f = sweep_frequencies("dec", 10, 1.0, 35.0, "noise")
    assert len(f) == 16 and f[-1] == pytest.approx(10 ** 1.5, rel=1e-14)


def test_a_dec_span_shorter_than_one_step_is_refused_where_it_is_written():
    with pytest.raises(NetlistError, match=r"shorter than one step"):
        parse_string("s\nV1 a 0 ac 1\nR1 a 0 1\n.ac dec 2 1 3.16\n.end\n")
    with pytest.raises(ValueError, match="shorter than one step"):
        sweep_frequencies("dec", 2, 1.0, 3.16, "ac")


CASES = [("dec", 10, 1, 35), ("dec", 7, 3, 47), ("dec", 3, 1, 5), ("dec", 20, 0.01, 1000),
         ("dec", 5, 2, 19.99999999999), ("dec", 2, 1, 3.17), ("oct", 4, 1, 10),
         ("oct", 4, 1, 7.9905), ("oct", 4, 1, 7.99), ("oct", 1, 1, 1.9961), ("oct", 1, 1, 1.996),
         ("oct", 10, 1, 3), ("lin", 5, 1, 10), ("lin", 7, 0.5, 2.25)]


def ngspice_frequencies(ngspice, tmp_path, deck: str) -> np.ndarray:
    path = tmp_path / "sweep.cir"
    path.write_text(deck)
    out = subprocess.run([ngspice, "-b", str(path)], capture_output=True, text=True,
                         timeout=60).stdout
    rows = {}
    for block in out.split("Index")[1:]:  # every page of the frequency tables
        lines = block.splitlines()
        if not lines or lines[0].split()[:1] != ["frequency"]:
            continue
        for ln in lines[2:]:
            p = ln.split()
            if len(p) >= 2 and p[0].isdigit():
                rows[int(p[0])] = float(p[1].rstrip(","))
    return np.array([rows[k] for k in sorted(rows)])


@pytest.mark.ngspice
@pytest.mark.parametrize("analysis", ["ac", "noise"])
@pytest.mark.parametrize("case", CASES, ids=[" ".join(map(str, c)) for c in CASES])
def test_points_equal_ngspice(ngspice, tmp_path, analysis, case):
    """Count equal, values to ngspice's 7 printed digits; through ac() and noise() too."""
    kind, n, f1, f2 = case
    sweep = f"{kind} {n} {f1!r} {f2!r}"
    if analysis == "ac":
        deck = f"s\nV1 a 0 dc 0 ac 1\nR1 a 0 1\n.ac {sweep}\n.print ac v(a)\n.end\n"
    else:
        deck = (f"s\nV1 a 0 dc 0 ac 1\nR1 a b 1k\nR2 b 0 1k\n.noise v(b) V1 {sweep}\n"
                ".print noise all\n.end\n")
    want = ngspice_frequencies(ngspice, tmp_path, deck)
    net = parse_string(deck)
    got = ac(net).freqs if analysis == "ac" else noise(net).freqs
    assert len(got) == len(want) and len(got) > 0
    np.testing.assert_allclose(got, want, rtol=5e-7)  # ngspice prints 7 significant digits


@pytest.mark.ngspice
def test_reltol_option_moves_the_end_as_in_ngspice(ngspice, tmp_path):
    deck = ("s\nV1 a 0 dc 0 ac 1\nR1 a 0 1\n.options reltol=1e-6\n.ac oct 4 1 7.9905\n"
            ".print ac v(a)\n.end\n")
    want = ngspice_frequencies(ngspice, tmp_path, deck)
    assert len(want) == 12 and len(ac(parse_string(deck)).freqs) == 12
    assert math.isclose(ac(parse_string(deck.replace("reltol=1e-6", "reltol=1e-3"))).freqs[-1], 8.0)


@pytest.mark.ngspice
def test_frequencies_bit_identical_to_ngspice_rawfile(ngspice):
    """The same recurrence as ngspice's frequency loop (f *= ratio, f += step): every
    frequency of its rawfile to the bit, the accumulated rounding included (ngspice's
    "1 kHz" of dec 10 1 1k is not 1000.0), and `.ac lin 2` one point as in ngspice 39."""
    from analog.mna import assemble
    from analog.ngspice import run
    sweeps = [("ac", "dec 10 1 1k"), ("ac", "dec 100 1 1meg"), ("ac", "dec 13 7.5 3.3meg"),
              ("ac", "oct 10 1 3"), ("ac", "lin 11 1 2"), ("ac", "lin 2 1 10"),
              ("noise", "dec 20 10m 1k"), ("noise", "oct 4 1 10"), ("noise", "lin 10 0.1 1")]
    theirs = []
    for analysis, sweep in sweeps:  # one run each: ngspice runs two .ac cards in reverse
        card = f".ac {sweep}" if analysis == "ac" else f".noise v(b) V1 {sweep}"
        deck = f"s\nV1 a 0 dc 0 ac 1\nR1 a b 1k\nR2 b 0 1k\n{card}\n.end\n"
        plot = run(deck).plots[0]
        system = assemble(parse_string(deck))
        spec = system.netlist.analyses[0]
        got = ac(system, spec).freqs if analysis == "ac" else noise(system, spec).freqs
        want = np.real(np.asarray(plot.vectors["frequency"]))
        assert got.tobytes() == want.tobytes(), sweep
        theirs.append(plot)
    assert 1000.0 < theirs[0].vectors["frequency"][-1].real < 1000.0 * (1 + 1e-14)
    assert len(theirs[5].vectors["frequency"]) == 1
