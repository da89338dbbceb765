"""The lossless transmission line ``T``: exact in AC and at DC, delay-exact in transient,
against ngspice 39 live and the lattice (bounce) diagram; and what it refuses."""
import dataclasses

import numpy as np
import pytest

from analog.ac import ac
from analog.errors import AnalysisError
from analog.ngspice import run
from analog.noise import noise
from analog.op import op
from analog.pz import pz
from analog.sens import sens
from analog.transient import tran
from circuits import parse_string
from circuits.errors import NetlistError
from circuits.writer import to_net, to_ngspice

# T1 matched (50 into 50 Ω), T2 mismatched at both ends (25 Ω source, 200 Ω load); PULSE
# corners on multiples of tstep and of both delays, so the waves are piecewise linear
# with corners on the output grid
PULSE = """T lines driven by a pulse
V1 in 0 DC 0 PULSE(0 1 1n 0.5n 0.5n 3n 40n)
Rs in a 50
T1 a 0 b 0 Z0=50 TD=2n
RL b 0 50
Rs2 in c 25
T2 c 0 d 0 Z0=50 TD=1.5n
RL2 d 0 200
.tran 0.05n 20n
.save all
.end
"""


def _lattice(t, vin, rs, z0, rl, td, passes=40):
    """Port voltages of a line between a source resistance and a load: the bounce sum."""
    gs, gl = (rs - z0) / (rs + z0), (rl - z0) / (rl + z0)
    a = lambda s: vin(s) * z0 / (rs + z0)  # noqa: E731 - the incident wave
    near = a(t) + (1 + gs) * sum(gl ** k * gs ** (k - 1) * a(t - 2 * k * td)
                                 for k in range(1, passes))
    far = (1 + gl) * sum((gl * gs) ** k * a(t - (2 * k + 1) * td) for k in range(passes))
    return near, far


def _vin(t):
    return np.interp(t, [0, 1e-9, 1.5e-9, 4.5e-9, 5e-9, 1.0], [0, 0, 1, 1, 0, 0])


@pytest.mark.ngspice
def test_pulse_on_matched_and_mismatched_lines(ngspice):
    net = parse_string(PULSE)
    r = tran(net)
    assert r.method == "adaptive"
    # against the bounce diagram: every corner is a time point, so exact to rounding
    for names, rs, rl, td in ((("v(a)", "v(b)"), 50, 50, 2e-9), (("v(c)", "v(d)"), 25, 200,
                                                                   1.5e-9)):
        for name, exact in zip(names, _lattice(r.time, _vin, rs, 50, rl, td)):
            assert np.max(np.abs(r[name] - exact)) < 1e-12, name
    ref = run(PULSE, executable=ngspice).plot("tran")
    tt = ref.vectors["time"].real
    for name in ("v(a)", "v(b)"):  # matched: nothing reflects, ngspice is exact too
        assert np.max(np.abs(np.interp(tt, r.time, r[name]) - ref.vectors[name].real)) < 1e-12
    # mismatched: ngspice reads the delayed wave by a quadratic through three of its time
    # points (traload.c), which across a corner of slope change Δs errs by up to
    # 0.1925·Δs·h (the largest error of that interpolant of a kink); reflections add
    # the error up by at most 1/(1 − |Γs·ΓL|)
    h = np.max(np.diff(tt))
    for name in ("v(c)", "v(d)"):
        ds = np.max(np.abs(np.diff(np.diff(r[name]) / np.diff(r.time))))
        tol = 0.1925 * ds * h / (1 - abs(-1 / 3 * 0.6))
        err = np.max(np.abs(np.interp(tt, r.time, r[name]) - ref.vectors[name].real))
        assert err < tol, (name, err, tol)


SINE = """a mismatched line driven by a sine
V1 in 0 DC 0 SIN(0 1 100meg)
Rs2 in c 25
T2 c 0 d 0 Z0=50 TD=1.5n
RL2 d 0 200
.tran 0.01n 8n
.save all
.end
"""


@pytest.mark.ngspice
def test_sine_on_a_mismatched_line_within_its_interpolation_error(ngspice):
    net = parse_string(SINE)
    r = tran(net)
    # the reference: ngspice with its step held to 5 ps and reltol 1e-7
    deck = SINE.replace(".tran 0.01n 8n", ".tran 0.01n 8n 0 5p\n.options reltol=1e-7")
    ref = run(deck, executable=ngspice).plot("tran")
    tt = ref.vectors["time"].real
    w, h_out = 2 * np.pi * 100e6, 0.01e-9
    for name in ("v(c)", "v(d)"):
        ours = np.interp(tt, r.time, r[name])
        peak = np.max(np.abs(r[name]))
        # reading our output linearly between its samples: (hω)²/8 of the peak; the
        # history's own (quadratic) read is held within 0.03·reltol of the waves'
        # range per read (analog.tline.step_lines), summed over the reflections
        tol = (h_out * w) ** 2 / 8 * peak + 0.03e-3 * 2 * peak / (1 - 0.2)
        err = np.max(np.abs(ours - ref.vectors[name].real))
        assert err < tol, (name, err, tol)


UIC = """a charged line released (IC, uic)
R1 a 0 50
T1 a 0 b 0 Z0=50 TD=1n IC=1,0,1,0
R2 b 0 150
.tran 0.05n 6n uic
.save all
.end
"""


@pytest.mark.ngspice
def test_initial_conditions_with_uic(ngspice):
    net = parse_string(UIC)
    r = tran(net)
    ref = run(UIC, executable=ngspice).plot("tran")
    tt = ref.vectors["time"].real
    # the released line jumps at t = 0 and at each multiple of TD (ngspice in one tiny
    # step, here within one output step): compare the plateaus between, which are exact
    away = np.abs(tt - 1e-9 * np.round(tt / 1e-9)) > 0.06e-9
    for name in ("v(a)", "v(b)"):
        err = np.abs(np.interp(tt, r.time, r[name]) - ref.vectors[name].real)
        assert np.max(err[away]) < 1e-12, name
    assert r["v(a)"][r.time > 5e-9] == pytest.approx(0.0, abs=1e-12)


AC = """T lines in AC, op and noise
V1 in 0 DC 1 AC 1
Rs in a 25
T1 a 0 b 0 Z0=50 TD=2n
RL b 0 200
CL b 0 1p
Rs2 in c 75
T2 c e d 0 Z0=75 F=100meg NL=0.5
Re e 0 10
T3 d 0 f 0 ZO=30 TD=0.7n
RL2 f 0 1k
.op
.ac lin 301 1meg 2g
.noise v(f) V1 lin 21 1meg 2g
.dc V1 0 2 1
.save all
.end
"""
AC_OUTS = ["v(a)", "v(b)", "v(c)", "v(d)", "v(e)", "v(f)"]


@pytest.mark.ngspice
def test_ac_over_several_wavelengths_op_dc_and_noise(ngspice):
    net = parse_string(AC)
    res = run(AC, executable=ngspice)
    x = op(net)  # DC: each line a lossless wire between its ports
    for name in AC_OUTS:
        assert x[name] == pytest.approx(res.op[name][0], rel=1e-11, abs=1e-15), name
    from analog.dc import dc
    pdc, rdc = res.plot("dc"), dc(net)
    for name in AC_OUTS:  # ngspice's DC rows carry (1 − gmin)·Z0: 1e-12 relative
        assert np.allclose(rdc[name], pdc.vectors[name].real, rtol=1e-11, atol=1e-15), name
    pac = res.plot("ac")
    # 2 GHz is 4 wavelengths of T1 (TD = 2 ns): the chain matrix is exact at each point
    r = ac(net, pac.vectors["frequency"].real, probes=AC_OUTS)
    for name in AC_OUTS:
        assert np.allclose(r[name], pac.vectors[name], rtol=1e-9, atol=1e-15), name
    back = run(to_ngspice(net), executable=ngspice).plot("ac")  # F/NL written as TD
    assert np.allclose(back.vectors["v(f)"], pac.vectors["v(f)"], rtol=1e-12)
    pn = res.plot("noise")
    n = noise(net)
    # ngspice's Boltzmann constant (1.38064852e-23) differs by 3.5e-7 from the exact
    # SI value used here: 1.7e-7 in the noise voltage
    np.testing.assert_allclose(n.onoise, pn.vectors["onoise_spectrum"].real, rtol=3e-7)


@pytest.mark.ngspice
def test_dc_sensitivity_through_a_line(ngspice):
    deck = AC.replace(".ac lin 301 1meg 2g\n.noise v(f) V1 lin 21 1meg 2g\n", ".sens v(f)\n")
    ref = run(deck, executable=ngspice).plots[-1]
    net = parse_string(deck)
    s = sens(net)
    net_z0 = {e.name.lower(): e.z0 for e in net.elements if hasattr(e, "z0")}
    vf = op(net)["v(f)"]
    for name in s.names:  # ngspice perturbs by 1e-6 relative: its values to ~1e-6
        want = ref.vectors[f"v({name})"].real[0]
        if name.endswith("_z0"):
            # a lossless wire at DC: ours 0 exactly; ngspice's number is no derivative of
            # the line (tests/test_tline_tran.py) and moves v(f) by < 1e-6 relative
            z0 = net_z0[name[:-3]]
            assert s[name] == 0.0 and abs(want) * z0 < 1e-6 * abs(vf), name
            continue
        assert s[name] == pytest.approx(want, rel=2e-5, abs=1e-12), name


def test_defaults_and_written_back():
    net = parse_string("t\nV1 a 0 1\nR1 b 0 1\nT1 a 0 b 0 Z0=50\nT2 a 0 b 0 Z0=75 F=1g NL=1"
                       "\nT3 a 0 b 0 z0=10 TD=3n F=1 NL=1\n.end\n")
    assert [net.element(n).td for n in ("T1", "T2", "T3")] == [0.25e-9, 1e-9, 3e-9]
    back = parse_string(to_net(net))
    assert back.elements == net.elements


@pytest.mark.parametrize("card, words", [
    ("T9 a 0 b 0 TD=1n", "Z0 must be given"),
    ("T9 a 0 b 0 Z0=0 TD=1n", "Z0 must be > 0 Ohm"),
    ("T9 a 0 b 0 Z0=50 TD=0", "TD must be > 0 s"),
    ("T9 a 0 b 0 Z0=50 LEN=1", "unknown parameter 'LEN' of T9"),
    ("T9 a 0 b Z0=50", "expected T9 n1 n2 n3 n4 Z0=Ohm TD=s"),
    ("T9 a 0 b 0 Z0=50 TD=1n IC=1,2,3,4,5", "IC takes up to 4 values"),
])
def test_malformed_lines_are_located(card, words):
    with pytest.raises(NetlistError) as err:
        parse_string(f"t\nV1 a 0 1\nR1 b 0 1\n{card}\n.end\n", "deck.cir")
    assert "deck.cir:4:" in str(err.value) and words in str(err.value), str(err.value)


def test_pz_and_exact_transient_refuse_a_line():
    net = parse_string(PULSE.replace(".end", ".pz in 0 d 0 vol pz\n.end"), "deck.cir")
    with pytest.raises(AnalysisError, match=r"deck.cir:4:1: .pz: T1 is a transmission line, "
                       "whose transfer functions are not rational in s"):
        pz(net)
    with pytest.raises(AnalysisError, match="transient method 'exact' cannot hold the delay "
                       "of a T line"):
        tran(net, method="exact")
    spec = dataclasses.replace(net.analyses[0], tstep=0.1e-9)
    assert tran(net, spec).method == "adaptive"
    # bounded time and memory: a delay far shorter than the run is refused, not stepped
    long = dataclasses.replace(spec, tstop=1e-2)
    with pytest.raises(AnalysisError, match=r"deck.cir:7:1: T2: TD = 1.5e-09 s is 6.67e\+06 "
                       "times shorter than the run"):
        tran(net, long)


def test_rational_only_paths_refuse_a_line():
    from analog.statespace import state_space
    from circuits.immittance import PortError, port_immittance

    net = parse_string(PULSE, "deck.cir")
    with pytest.raises(PortError, match="deck.cir:4:1: T1 is a transmission line, whose "
                       "immittance is not rational in s"):
        port_immittance(net, "in")
    with pytest.raises(AnalysisError, match="a T line .* has no state-space form"):
        from analog.mna import assemble
        state_space(assemble(net))


# (up to 1.95 GHz: at 2 GHz T1 is two wavelengths long and its Y-parameters are infinite,
# which ngspice 39 gives as NaN)
SP = """a line between two ports: 50 Ohm matched, and 75 Ohm between 50 Ohm ports
V1 a 0 dc 0 ac 1 portnum 1 z0 50
V2 b 0 dc 0 ac 1 portnum 2 z0 50
T1 a 0 b 0 Z0=50 TD=1n
V3 c 0 dc 0 ac 1 portnum 3 z0 50
V4 d 0 dc 0 ac 1 portnum 4 z0 50
T2 c 0 d 0 Z0=75 TD=0.3n
.sp lin 41 1meg 1.95g
.end
"""


@pytest.mark.ngspice
def test_s_parameters_of_lines(ngspice):
    from analog.sp import sp

    res = sp(parse_string(SP))
    w = 2 * np.pi * res.freqs
    # matched: the wave passes with its delay only, nothing reflects
    np.testing.assert_allclose(res.S[:, 1, 0], np.exp(-1j * w * 1e-9), rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.S[:, 0, 0], 0, atol=1e-12)
    plot = run(SP, executable=ngspice).plot("sp")
    for n, v in res.vectors().items():
        want = plot[f"v({n.lower()})"]
        # relative to the largest entry of its matrix (|S| <= 1 here: a lossless network),
        # since a matched port's S11 is zero to rounding on both sides
        scale = 1.0 if n.startswith("S") else np.abs(want).max()
        assert np.abs(v - want).max() <= 1e-9 * scale, n


def test_ac_sensitivity_through_lines_matches_central_differences():
    """ngspice 39's AC .sens drifts beyond the sweep's first frequency (analog.sens), so
    the derivatives are checked against central differences of the AC solution here:
    error O(h²) with h = 1e-4 relative, i.e. ~1e-8 of the derivative."""
    deck = AC.replace(".ac lin 301 1meg 2g", ".sens v(f) ac lin 7 1meg 1.5g")
    s = sens(parse_string(deck))
    for card, val in (("Rs2 in c 75", 75.0), ("Re e 0 10", 10.0), ("RL2 f 0 1k", 1e3)):
        name, h = card.split()[0].lower(), val * 1e-4
        ys = [ac(parse_string(deck.replace(card, f"{card.rsplit(' ', 1)[0]} {val + d!r}")),
                 s.freqs, probes=["v(f)"])["v(f)"] for d in (h, -h)]
        fd = (ys[0] - ys[1]) / (2 * h)
        assert np.max(np.abs(s[name] - fd)) <= 1e-6 * np.max(np.abs(fd)), name


# the construct of Xyce_Regression's BUG_1284/BUG_442/BUG_1317 decks: a matched line fed
# by a pulse whose corners (0.1 ns edges) fall between the output points (tstep 0.25 ns),
# into its second period; at ngspice 39's default step its grid misses the delayed corners and
# its quadratic read of the history errs by 4.2e-3 of the range (checked live), so the
# reference is held to 20 ps steps, where ngspice is exact to rounding
OFF_GRID = """matched line, pulse corners off the output grid
VIN 1 0 PULSE(0 5 0 0.1N 0.1N 5N 25N)
RIN 1 2 50
TLINE 2 0 3 0 Z0=50 TD=10N
RL 3 0 50
.TRAN 0.25N 36N 0 0.02N
.end
"""


@pytest.mark.ngspice
def test_delayed_corners_between_output_points(ngspice):
    ref = run(OFF_GRID, executable=ngspice).plot("tran")
    tt = ref.vectors["time"].real
    r = tran(parse_string(OFF_GRID), probes=["v(2)", "v(3)"], times=tt)

    def half_pulse(t):  # matched: the port sees half the source, the far end TD later
        return 2.5 * np.interp(np.mod(np.maximum(t, 0), 25e-9),
                               [0, 0.1e-9, 5.1e-9, 5.2e-9, 25e-9], [0, 1, 1, 0, 0])
    for name, delay in (("v(2)", 0.0), ("v(3)", 10e-9)):
        exact = np.where(tt >= delay, half_pulse(tt - delay), 0.0)
        assert np.max(np.abs(r[name] - exact)) < 1e-12, name
        assert np.max(np.abs(r[name] - ref.vectors[name].real)) < 1e-12, name


PARALLEL = """two lines in parallel: ngspice's DC rows give each gmin*Z0, not an undetermined split
VIN 1 0 PULSE(0 5 0 0.1N 0.1N 5N 25N)
RIN 1 2 50
T1 2 0 3 0 Z0=50 NL=10
T2 2 0 3 0 Z0=50 TD=10ns F=1GHZ NL=10
RL 3 0 50
.tran 0.25n 50n 0 5p
.end
"""


def test_lines_in_parallel_have_ngspices_dc_form(ngspice):
    # Xyce's TRANSLINE/ErrorMessageTest2.cir: v1 − v2 = gmin·Z0·i1 (traload.c, MODEDC)
    net = parse_string(PARALLEL.replace("PULSE(0 5", "DC 1 PULSE(0 5"))
    x = op(net)
    ref = run(PARALLEL.replace("PULSE(0 5", "DC 1 PULSE(0 5").replace(".tran 0.25n 50n 0 5p",
                                                                      ".op"), executable=ngspice).op
    for p in ("v(2)", "v(3)", "i(vin)"):
        assert x[p] == pytest.approx(ref[p][0], rel=1e-12), p
    # 5 mA through each line's gmin*Z0 = 5e-11 Ohm; the difference of two 0.5 V values
    # carries a few eps*0.5 V of rounding
    assert x["v(2)"] - x["v(3)"] == pytest.approx(0.005 * 1e-12 * 50, abs=8 * 0.5 * 2.2e-16)
    # in time: two lines of 50 Ohm in parallel are one of 25 Ohm (the same delay), up to
    # the gmin*Z0 of the operating point (ngspice's own run differs by its quadratic read
    # across the delayed corners, as test_delayed_corners_between_output_points shows)
    one = tran(parse_string(PARALLEL.replace("T2 2 0 3 0 Z0=50 TD=10ns F=1GHZ NL=10\n", "")
                            .replace("Z0=50 NL=10", "Z0=25 NL=10")), probes=["v(2)", "v(3)"])
    two = tran(parse_string(PARALLEL), probes=["v(2)", "v(3)"], times=one.time)
    for p in ("v(2)", "v(3)"):
        assert np.max(np.abs(two[p] - one[p])) <= 1e-9 * np.ptp(one[p]), p
