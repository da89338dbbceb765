""".dc, .tf and the circuit temperature (.temp, .options temp/tnom, tc1/tc2 on R, L, C)
against ngspice 39 live, one run per deck; the forms ngspice refuses against exact
closed forms; refusals with their located messages."""
from __future__ import annotations

import numpy as np
import pytest

from analog import ngspice as ng
from analog.dc import dc, dc_plot, sweep_values
from analog.noise import noise
from analog.rawfile import read_raw, to_raw
from analog.tf import tf, tf_plot
from circuits import NetlistError, parse_string

# the linear solve is exact: rounding only (the circuits' condition numbers are < 1e3)
RTOL = 1e-12

NESTED = """nested source sweep
V1 a 0 1
R1 a b 1k tc1=0.01 dtemp=10
R2 b 0 2k
R3 b c 4k m=2
Vs c 0 0.5
I1 0 b 1m
.dc V1 -1 1 0.25 I1 2m 0 -0.5m
.print dc v(b) i(vs) i(v1)
.end
"""


def _compare(deck: str, ngspice_plot, ours, names=("v(a)", "v(b)")):
    for name in names:
        np.testing.assert_allclose(ours[name], ngspice_plot[name], rtol=RTOL, atol=1e-15)


@pytest.mark.ngspice
def test_nested_source_sweep_matches_ngspice(ngspice):
    ref = ng.run(NESTED).plot("dc")
    res = dc(parse_string(NESTED))
    assert res.scale == "v-sweep" and len(res.sweep) == 9 * 5 == len(ref["v(v-sweep)"])
    np.testing.assert_array_equal(res.sweep, ref["v(v-sweep)"])
    np.testing.assert_allclose(res.outer, np.repeat([2e-3, 1.5e-3, 1e-3, 0.5e-3, 0.0], 9),
                               atol=1e-18)
    for p in ("v(a)", "v(b)", "v(c)", "i(v1)", "i(vs)"):
        np.testing.assert_allclose(res[p], ref[p], rtol=RTOL, atol=1e-18)
    # our rawfile plot reads back with ngspice's names and types
    plot = read_raw(to_raw("t", [dc_plot(res)]))[0]
    # in ngspice's order too (its V sources' branches in reverse: analog.raw_order)
    assert plot.name == "DC transfer characteristic" and list(plot.vectors) == list(ref.vectors)
    assert plot.types["v(v-sweep)"] == "voltage"


SWEEPS = """resistor temp and current sweeps
I1 0 a 1m
R1 a b 1k tc1=0.01 tc2=1e-4
R2 b 0 2k tc1=-2e-3
R3 b 0 4k m=2
C1 b 0 1u
L1 b 0 1 tc1=0.1
R4 b 0 1k
.options tnom=20
.temp 45
"""


@pytest.mark.ngspice
@pytest.mark.parametrize("card,scale,points", [
    (".dc R2 1k 3k 250", "res-sweep", 9), (".dc TEMP -40 125 15", "temp-sweep", 12),
    (".dc I1 0 1p 0.1p", "i-sweep", 13),  # the absolute end rule: 1.1 pA and 1.2 pA count
    (".dc R3 4k 1k -1k TEMP 0 50 25", "res-sweep", 12), (".dc I1 0 0.3 0.1", "i-sweep", 4)])
def test_resistor_temp_and_current_sweeps_match_ngspice(ngspice, card, scale, points):
    deck = SWEEPS.replace("L1 b 0 1 tc1=0.1\n", "") + card + "\n.end\n"
    ref = ng.run(deck).plot("dc")
    res = dc(parse_string(deck))
    assert res.scale == scale and len(res.sweep) == points
    scale_name = {"i-sweep": "i(i-sweep)"}.get(scale, scale)
    np.testing.assert_array_equal(res.sweep, ref[scale_name])
    _compare(deck, ref, res)
    assert dc_plot(res).types.get(scale_name) == ("current" if scale == "i-sweep" else scale)


@pytest.mark.ngspice
def test_temperature_cards_and_tc_on_r_l_c_match_ngspice_ac_and_op(ngspice):
    """.temp 45 beside .options temp=30 (.temp wins), tnom=20; tc1/tc2/dtemp on R, L, C."""
    deck = ("temperature\nV1 a 0 dc 1 ac 1\nR1 a b 1k tc1=0.01 tc2=1e-4\n"
            "C1 b 0 1u tc1=0.02 tc2=1e-3 dtemp=5\nL1 b c 1m tc1=0.03 dtemp=-4\nR2 c 0 10 dtemp=3 tc1=5e-3\n"
            ".temp 45\n.options temp=30 tnom=20\n.ac lin 5 100 1k\n.op\n.end\n")
    run = ng.run(deck)
    from analog.ac import ac
    from analog.op import op
    n = parse_string(deck)
    res = ac(n)
    for p in ("v(b)", "v(c)", "i(l1)"):
        np.testing.assert_allclose(res[p], run.ac[p], rtol=1e-10)
    np.testing.assert_allclose(op(n)["v(b)"], run.op["v(b)"][0], rtol=RTOL)


@pytest.mark.ngspice
def test_noise_at_another_temperature_matches_ngspice(ngspice):
    """Thermal noise 4k(T + dtemp)/R at .temp 85 with tc1 (R at 85 °C)."""
    deck = ("noise\nV1 a 0 dc 0 ac 1\nR1 a b 1k tc1=3e-3\nR2 b 0 3k dtemp=20\nC1 b 0 10n\n"
            ".temp 85\n.noise v(b) V1 dec 5 10 100k\n.end\n")
    ref = ng.run(deck).noise
    res = noise(parse_string(deck))
    # ngspice's Boltzmann constant is 1.38064852e-23 (CODATA 2014), ours the exact SI
    # 1.380649e-23: the densities differ by the square root of their ratio, 1.7e-7
    k_ratio = np.sqrt(1.380649e-23 / 1.38064852e-23)
    np.testing.assert_allclose(res.onoise, ref["onoise_spectrum"] * k_ratio, rtol=1e-9)
    cold = noise(parse_string(deck.replace(".temp 85", ".temp 27")))
    assert not np.allclose(cold.onoise, res.onoise, rtol=1e-3, atol=0)


TF_DECKS = [
    ("tf v\nV1 a 0 dc 1\nR1 a b 1k\nR2 b 0 2k\nE1 c 0 b 0 3\nR3 c d 100\nR4 d 0 50\n"
     ".tf v(d) V1\n.end\n"),
    ("tf i\nI1 0 a dc 1m\nR1 a b 1k\nR2 b 0 2k\nVs b c 0\nR3 c 0 500\nH1 d 0 Vs 10\nR4 d 0 50\n"
     ".tf i(Vs) I1\n.end\n"),
    ("tf v2\nI1 0 a dc 1m\nR1 a b 1k\nR2 b 0 2k\nVs b c 0\nR3 c 0 500\nH1 d 0 Vs 10\nR4 d 0 50\n"
     "L1 d e 1m\nR5 e 0 7\n.tf v(d,b) I1\n.end\n"),
    ("tf same\nV1 a 0 2\nR1 a b 1k\nR2 b 0 3k\nG1 b 0 a 0 1m\n.tf i(V1) V1\n.end\n"),
]


@pytest.mark.ngspice
@pytest.mark.parametrize("deck", TF_DECKS)
def test_tf_matches_ngspice_names_and_values(ngspice, deck):
    ref = ng.run(deck).plot("tf")
    res = tf(parse_string(deck))
    ours = read_raw(to_raw("t", [tf_plot(res)]))[0]
    assert ours.name == "Transfer Function" and list(ours.vectors) == list(ref.vectors)
    for name in ref.vectors:
        np.testing.assert_allclose(ours[name], ref[name], rtol=RTOL)
    assert res.lines()[0] == "Transfer function information:"


PARAM = """param sweep
.param rv=1k vin=1
V1 a 0 {vin}
R1 a b {rv}
R2 b 0 {2*rv}
R3 b 0 1k
"""


def test_param_sweep_and_the_forms_ngspice_refuses_are_exact(tmp_path):
    """.param (ngspice 39: 'not in the circuit'): v(b) = vin·(2rv‖1k)/(rv + 2rv‖1k)."""
    path = tmp_path / "p.cir"
    path.write_text(PARAM + ".dc vin list 1 2 5 rv 1k 3k 1k\n.end\n")
    from circuits import parse_file
    n = parse_file(path)
    assert sum("ngspice 39 refuses" in w.message for w in n.warnings) == 3  # list, 2 params
    res = dc(n)
    assert res.scale == "param-sweep"
    vin, rv = res.sweep, res.outer
    par = 2 * rv * 1e3 / (2 * rv + 1e3)
    np.testing.assert_allclose(res["v(b)"], vin * par / (rv + par), rtol=RTOL)
    text = PARAM + ".dc rv dec 2 1k 100k\n.end\n"
    res = dc(parse_string(text), text=text)
    np.testing.assert_allclose(res.sweep, 1e3 * 10 ** (np.arange(5) / 2), rtol=1e-14)
    with pytest.raises(Exception, match="pass its text"):
        dc(parse_string(text))


@pytest.mark.parametrize("card,expected", [
    (".dc V1 oct 2 1 4", [1, 2 ** 0.5, 2, 2 ** 1.5, 4]),
    (".dc V1 lin 5 -1 1", [-1, -0.5, 0, 0.5, 1]),
    (".dc V1 1 1 -0.5", [1.0]),  # start = stop: one point whatever the sign (ngspice)
    (".dc V1 0 1 2", [0.0]),
])
def test_sweep_points(card, expected):
    spec = parse_string(f"s\nV1 a 0 1\nR1 a 0 1\n{card}\n.end\n").analyses[0]
    np.testing.assert_allclose(sweep_values(spec.sweeps[0]), expected, rtol=1e-15)


@pytest.mark.parametrize("card,col,message", [
    (".dc V1 0 1 0", 12, r"a zero increment never reaches stop \(ngspice 39 loops for ever\)"),
    (".dc V1 0 1 -0.25", 12, r"the increment leads away from stop, ngspice 39 computes no "
                             r"point \(write incr 0.25, or swap start and stop\)"),
    (".dc C1 0 1 0.1", 5, r"'c1' is a Capacitor; sweep an independent V or I source, a "
                          r"resistor, TEMP or a global .param"),
    (".dc nope 0 1 0.1", 5, r"no source, resistor or .param 'nope' in the netlist"),
    (".dc R1 -1 1 0.5", 5, r"the swept resistance reaches 0 Ω"),
    (".dc V1 0 1 0.5 V1 0 1 1", 16, r"sweeps 'v1' twice"),
    (".dc V1 0 1 0.5 R1 1 2 1 TEMP 0 1 1", 25, r"at most two sweeps"),
    (".dc V1 dec 10 0 1", 15, r"needs 0 < start <= stop"),
    (".tf v(zz) V1", 1, r".tf v\(zz\): no node 'zz'"),
    (".tf v(a) R1", 10, r"the .tf input must be an independent V or I source, got 'R1'"),
    (".tf i(R1) V1", 1, r"'r1' is not a voltage source"),
    (".temp 30 40", 10, r".temp takes one temperature .* write .dc TEMP start stop incr"),
])
def test_refusals_are_located(card, col, message):
    with pytest.raises(NetlistError) as exc:
        parse_string(f"s\nV1 a 0 1\nR1 a 0 1\nC1 a 0 1\n{card}\n.end\n")
    d = exc.value.diagnostics[0]
    assert (d.loc.line, d.loc.col) == (5, col), d.format()
    assert __import__("re").search(message, d.message), d.message


def test_cli_writes_dc_and_tf_csv(tmp_path, capsys):
    from analog.cli import main
    path = tmp_path / "d.cir"
    path.write_text(NESTED.replace(".end", ".tf v(b) I1\n.end"))
    assert main([str(path), "--out", str(tmp_path / "o")]) == 0
    head = (tmp_path / "o" / "d.dc.csv").read_text().splitlines()
    assert head[0] == "v-sweep,v(b),i(vs),i(v1)" and len(head) == 46
    rows = (tmp_path / "o" / "d.tf.csv").read_text().splitlines()
    assert rows[1].startswith("transfer_function,") and rows[3].startswith("output_impedance_at_v(b),")
    assert main([str(path), "--out", str(tmp_path / "r"), "--format", "raw"]) == 0
    plots = read_raw(tmp_path / "r" / "d.raw")
    assert [p.kind for p in plots] == ["dc", "tf"] and plots[1].name == "Transfer Function"
    assert main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "(45 points, v-sweep)" in out and "i1#input_impedance = " in out


OPEN_VCVS = """a VCVS whose only load is a resistor into a capacitor (sand23.cir's EA)
VCC 2 0 15
R1 2 1 10k
R2 1 0 5k
E1 11 0 1 0 3
R3 11 12 5k
C1 12 0 1p
G1 0 14 0 12 1m
R4 14 0 75
.dc VCC 10 15 5
.end
"""


@pytest.mark.ngspice
def test_vcvs_branch_current_into_an_open_path_is_zero(ngspice):
    """At DC no current flows into C1, so i(e1) = 0 exactly: ngspice's and ours are
    rounding noise (Xyce's BUG_1011/sand23.cir: 1.4e-25 A against -3.4e-30 A, which the
    public-deck bench read as "1 of the range" until it floored ranges at ngspice's
    ABSTOL), far below the eps-level of the other currents."""
    ref = ng.run(OPEN_VCVS).plot("dc")
    res = dc(parse_string(OPEN_VCVS))
    scale = np.abs(ref["i(vcc)"]).max()
    for p in ("v(1)", "v(11)", "v(12)", "v(14)", "i(vcc)"):
        np.testing.assert_allclose(res[p], ref[p], rtol=RTOL, atol=1e-18)
    np.testing.assert_allclose(res["v(12)"], 3 * res["v(1)"], rtol=RTOL)
    assert np.all(np.abs(res["i(e1)"]) <= 8 * np.finfo(float).eps * scale)
    assert np.all(np.abs(ref["i(e1)"]) <= 8 * np.finfo(float).eps * scale)
