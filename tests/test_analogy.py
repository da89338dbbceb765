"""circuits.analogy: mechanical elements, both analogies, reading netlists back, the CLI.

Oracles: closed-form transfer functions written here from Newton's law, the
mobility netlist solved by our MNA solver (for the force-voltage dual), ngspice,
and networkx's planarity test (to show the dual needs no planar graph).
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rounding import EPS, ac_direct_bound

import circuits
from analog.ac import ac
from analog.ngspice import run
from circuits import NetlistError, parse_file, parse_string
from circuits.analogy import (
    Damper,
    ElectricalElement,
    Follower,
    Inerter,
    Mass,
    MechanicalError,
    MechanicalNetwork,
    MechatronicInerter,
    Spring,
    VelocitySource,
    read_mechanical,
)
from circuits.analogy.cli import main
from circuits.analogy.reading import NOTE_INERTER, NOTE_MASS
from circuits.analogy.spice import two_port_text
from circuits.graph import to_graph
from circuits.lexer import card_text
from circuits.library import LibraryError

ROOT = Path(__file__).resolve().parent.parent
NETLISTS = ROOT / "netlists"
F = np.logspace(-1, 2, 61)          # Hz
S = 2j * np.pi * F
M, K, C = 80.0, 40e3, 700.0          # the mass-spring-damper of mass_spring_damper.net


def line_of(text: str, start: str) -> int:
    hits = [i for i, ln in enumerate(text.splitlines(), 1) if ln.startswith(start)]
    assert len(hits) == 1, (start, hits)
    return hits[0]


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(b)))


def msd(drive: str = "velocity") -> MechanicalNetwork:
    net = MechanicalNetwork(title="mass on spring and damper")
    if drive == "velocity":
        net = net.velocity("base", "base", ac=1)
    else:
        net = net.displacement("zr", "base", ac=1)
    return net.spring("k", "base", "mass", K).damper("c", "base", "mass", C).mass("m", "mass", M)


def both(net: MechanicalNetwork, freqs=F):
    """Our solver on the mobility netlist and on the force-voltage netlist."""
    fv = net.to_force_voltage()
    return (ac(net.to_netlist(), freqs, method="direct"),
            ac(fv.netlist(), freqs, method="direct"), fv)


# --------------------------------------------------------------------------- elements
@pytest.mark.parametrize("make, match", [
    (lambda: Mass("m", "0", 1.0), "inertial frame"),
    (lambda: Mass("m", "a", -1.0), "mass m = -1 kg is impossible"),
    (lambda: Spring("k", "a", "b", 0.0), "spring k = 0 N/m is impossible"),
    (lambda: Damper("c", "a", "a", 1.0), "both ends on node 'a'"),
    (lambda: Inerter("b", "a", "b", float("nan")), "finite"),
    (lambda: VelocitySource("v", "a", "a"), "node and reference"),
    (lambda: Spring("k", "a b", "c", 1.0), "not a valid node name"),
    (lambda: Follower("f", "a", "b", ctrl_ref="b"), "itself"),
    (lambda: MechatronicInerter("x", "a", "b", -1.0), "motor constant km"),
    (lambda: ElectricalElement("Q", "1", "e", "0", 1.0), "R, L or C"),
    (lambda: MechanicalNetwork((Mass("m", "a", 1), Spring("M", "a", "0", 1))), "duplicate"),
    (lambda: MechanicalNetwork((Follower("f", "a", "body"), Spring("k", "a", "0", 1))),
     "follows point 'body'"),
    (lambda: MechanicalNetwork((MechatronicInerter("x", "a", "0", 1.0, (
        ElectricalElement("R", "1", "a", "0", 1.0),), ("a", "0")),)), "also mechanical"),
])
def test_impossible_elements_are_refused(make, match):
    with pytest.raises(MechanicalError, match=re.escape(match)):
        make()


def test_nodes_are_normalised_like_spice():
    s = Spring("k", "Seat", "GND", 1.0)
    assert s.nodes == ("seat", "0")
    assert MechanicalNetwork((s, Mass("m", "SEAT", 2.0))).nodes == ("seat",)


def test_each_element_maps_to_its_circuit_element_in_both_analogies():
    net = (MechanicalNetwork().velocity("v", "a", ac=1).mass("m", "b", 3.0)
           .spring("k", "a", "b", 4.0).damper("c", "a", "b", 5.0).inerter("b", "a", "b", 6.0)
           .force("f", "b", ac=2))
    mob = net.to_netlist()
    assert isinstance(mob.element("Cm"), circuits.Capacitor) and mob.element("Cm").nodes == ("b", "0")
    assert mob.element("Cm").value == 3.0
    assert isinstance(mob.element("Lk"), circuits.Inductor) and mob.element("Lk").value == 1 / 4.0
    assert isinstance(mob.element("Rc"), circuits.Resistor) and mob.element("Rc").value == 1 / 5.0
    cb = mob.element("Cb")
    assert isinstance(cb, circuits.Capacitor) and cb.nodes == ("a", "b") and cb.value == 6.0
    assert isinstance(mob.element("Vv"), circuits.VoltageSource)
    assert mob.element("If").nodes == ("0", "b")       # drives the force into b
    fv = net.to_force_voltage().netlist()
    assert isinstance(fv.element("Lm"), circuits.Inductor) and fv.element("Lm").value == 3.0
    assert isinstance(fv.element("Ck"), circuits.Capacitor) and fv.element("Ck").value == 1 / 4.0
    assert isinstance(fv.element("Rc"), circuits.Resistor) and fv.element("Rc").value == 5.0
    assert isinstance(fv.element("Lb"), circuits.Inductor) and fv.element("Lb").value == 6.0
    assert isinstance(fv.element("Iv"), circuits.CurrentSource)
    assert isinstance(fv.element("Vf"), circuits.VoltageSource)


TWO_PORT_NAMES = ("transformer", "gyrator", "motor", "motor_fv")


def lib_block(name: str) -> str:
    """The ``.subckt name`` … ``.ends name`` lines of twoports.lib, found here by regex."""
    lib = (NETLISTS / "lib" / "twoports.lib").read_text()
    return re.search(rf"^\.subckt {name} .*?^\.ends {name}$", lib, re.M | re.S).group(0)


def test_two_port_text_is_the_library_block():
    lib = parse_file(NETLISTS / "lib" / "twoports.lib")
    for name in TWO_PORT_NAMES:
        text = two_port_text(name)
        assert text == lib_block(name) and two_port_text(name.upper()) == text
        ours = parse_string("t\n" + text + "\n").subckt(name)
        theirs = lib.subckt(name)
        assert ours.ports == theirs.ports and ours.default_text == theirs.default_text
        assert [card_text(c.tokens) for c in ours.body] == [card_text(c.tokens)
                                                            for c in theirs.body]


def test_writers_inline_the_library_two_ports():
    net = full_network()
    mob, fv = net.to_net(), net.to_force_voltage().text
    for text, names in ((mob, ["motor"]), (fv, ["transformer", "motor_fv"])):
        for name in names:
            assert text.count(f".subckt {name} ") == 1, name
            assert "\n" + lib_block(name) + "\n" in text, name
    assert ".include" not in mob + fv                  # written files stay self-contained


def test_missing_two_port_library_is_a_clear_error(tmp_path, monkeypatch):
    import netlists

    monkeypatch.setattr(netlists, "lib", lambda name: tmp_path / name)
    with pytest.raises(FileNotFoundError, match="twoports.lib not found"):
        two_port_text("motor")
    (tmp_path / "twoports.lib").write_text("* partial\n" + lib_block("transformer") + "\n")
    assert two_port_text("transformer") == lib_block("transformer")
    with pytest.raises(LibraryError, match="defines no subcircuit 'motor' \\(it has: transformer\\)"):
        full_network().to_net()


# --------------------------------------------------------------------------- closed forms
def test_mass_spring_damper_both_analogies_match_the_closed_form():
    mob, fv_res, fv = both(msd())
    t = (C * S + K) / (M * S ** 2 + C * S + K)
    assert rel(mob["v(mass)"], t) <= 1e-9
    assert rel(fv_res[fv.velocity["mass"]], t) <= 1e-9
    spring = K * (1 - t) / S                       # k × relative displacement
    assert rel(mob["i(lk)"], spring) <= 1e-9
    assert rel(fv_res[fv.element_force["k"]], spring) <= 1e-9
    probe, sign = fv.element_velocity["k"]
    assert rel(sign * fv_res[probe], 1 - t) <= 1e-9


def test_displacement_source_is_its_derivative():
    mob, fv_res, fv = both(msd("displacement"))
    t = (C * S + K) / (M * S ** 2 + C * S + K)
    # velocity = jω·X for X = 1 m, to the rounding of the LU solve (Skeel's componentwise
    # bound, ≈ 8e-13 relative here) and of jω itself
    bound = ac_direct_bound(mob.system, F, mob.x)[:, mob.system.node_row("base")]
    assert np.all(np.abs(mob["v(base)"] - S) <= bound + 2 * EPS * np.abs(S))
    assert rel(mob["v(mass)"], S * t) <= 1e-9
    assert rel(fv_res[fv.velocity["mass"]], S * t) <= 1e-9


def test_force_source_gives_the_driving_point_mobility():
    net = (MechanicalNetwork().force("push", "mass", ac=1).mass("m", "mass", M)
           .spring("k", "mass", "0", K).damper("c", "0", "mass", C))
    mob, fv_res, fv = both(net)
    y = 1 / (M * S + C + K / S)
    assert rel(mob["v(mass)"], y) <= 1e-9
    assert rel(fv_res[fv.velocity["mass"]], y) <= 1e-9
    # the source's force is 1 to the rounding of the LU solve (Skeel's bound, ≈ 1e-14)
    probe = circuits.Probe.from_text(fv.element_force["push"])
    row = fv_res.system.output_matrix([circuits.Probe(probe.quantity, probe.args)])
    bound = np.abs(row) @ ac_direct_bound(fv_res.system, F, fv_res.x).T
    assert np.all(np.abs(fv_res[fv.element_force["push"]] - 1) <= bound[0])


def test_follower_copies_a_velocity_without_reaction():
    net = (MechanicalNetwork().velocity("road", "road", ac=1).spring("kt", "road", "body", K)
           .mass("ms", "body", M).follower("base", "base", "body")
           .spring("k1", "base", "seat", 1e4).mass("m1", "seat", 20.0))
    mob, fv_res, fv = both(net)
    body = K / (M * S ** 2 + K)                     # unaffected by the seat (one-way)
    seat = body * 1e4 / (20.0 * S ** 2 + 1e4)
    for res, probe in ((mob, "v(body)"), (fv_res, fv.velocity["body"])):
        assert rel(res[probe], body) <= 1e-9
    for res, probe in ((mob, "v(seat)"), (fv_res, fv.velocity["seat"])):
        assert rel(res[probe], seat) <= 1e-9


def test_dual_needs_no_planarity():
    """K5 of dampers and springs (ground included): non-planar, so no graph dual."""
    pts = ["a", "b", "c", "d"]
    net = MechanicalNetwork().velocity("v", "a", ac=1)
    for k, p in enumerate(pts[1:]):
        net = net.mass(f"m{p}", p, 1.0 + k)
    for i, p in enumerate(pts):
        for q in pts[i + 1:]:
            net = net.spring(f"k{p}{q}", p, q, 1e3 * (1 + i)).damper(f"c{p}{q}", p, q, 5.0)
    net = net.inerter("bbd", "b", "d", 0.5).damper("cd0", "d", "0", 3.0)
    mob_net = net.to_netlist()
    assert not nx.check_planarity(nx.Graph(to_graph(mob_net)))[0]
    mob, fv_res, fv = both(net)
    for p in pts:
        assert rel(fv_res[fv.velocity[p]], mob[f"v({p})"]) <= 1e-9
    for e in net.elements:
        if isinstance(e, Damper):
            a, b = e.nodes
            v = mob[f"v({a})"] - (mob[f"v({b})"] if b != "0" else 0)
            assert rel(fv_res[fv.element_force[e.name]], e.c * v) <= 1e-9
        if isinstance(e, Spring):
            assert rel(fv_res[fv.element_force[e.name]], mob[f"i(l{e.name})"]) <= 1e-9


POINTS = ["p0", "p1", "p2", "p3"]
KINDS = {"spring": (Spring, 1e3, 1e5), "damper": (Damper, 10.0, 1e3),
         "inerter": (Inerter, 1.0, 100.0), "force": (None, 0.5, 2.0)}


@st.composite
def networks(draw):
    """Random networks on four points: each point has a mass, p0 is driven, and
    random springs, dampers, inerters and force sources join random pairs."""
    net = MechanicalNetwork().velocity("drive", "p0", ac=1)
    for p in POINTS[1:]:
        net = net.mass(f"m{p}", p, draw(st.floats(1.0, 100.0)))
    n = draw(st.integers(3, 9))
    for k in range(n):
        kind = draw(st.sampled_from(sorted(KINDS)))
        a, b = draw(st.permutations(POINTS + ["0"]))[:2]
        cls, lo, hi = KINDS[kind]
        x = draw(st.floats(lo, hi))
        if kind == "force":
            if b == "0":
                a, b = b, a
            net = net.force(f"f{k}", b, a, ac=x)
        elif kind == "inerter" and "0" in (a, b):   # to the frame it is a mass (and reads so)
            net = net.mass(f"i{k}", a if b == "0" else b, x)
        else:
            net = net.add(cls(f"{kind[0]}{k}", a, b, x))
    return net


@settings(max_examples=25, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(networks())
def test_random_networks_round_trip_and_dual(net):
    """mech → mobility netlist → mech is the identity; the dual has the same physics."""
    mob_net = net.to_netlist()
    assert read_mechanical(mob_net).network == net
    freqs = np.array([0.3, 3.0, 30.0])
    mob = ac(mob_net, freqs, method="direct")
    fv = net.to_force_voltage()
    dual = ac(fv.netlist(), freqs, method="direct")
    # some points may stand still (not connected to the drive): compare against the scale
    scale = np.max([np.abs(mob[f"v({p})"]) for p in net.nodes], axis=0)
    for p in net.nodes:
        assert np.all(np.abs(dual[fv.velocity[p]] - mob[f"v({p})"]) <= 1e-9 * scale), p
    for e in net.elements:
        if isinstance(e, Spring):
            f_mob = mob[f"i(l{e.name})"]
            fscale = np.maximum(np.abs(f_mob), e.k * scale / (2 * np.pi * freqs))
            assert np.all(np.abs(dual[fv.element_force[e.name]] - f_mob) <= 1e-9 * fscale)


# --------------------------------------------------------------------------- reading back
def full_network() -> MechanicalNetwork:
    ext = (ElectricalElement("R", "1", "e", "0", 6.4), ElectricalElement("L", "1", "e", "n", 0.25),
           ElectricalElement("C", "1", "n", "0", 0.11, ic=0.5))
    return (MechanicalNetwork(title="every element")
            .displacement("zr", "road", ac=1, waveform=circuits.Pwl((0.0, 1.0), (0.0, 0.01)))
            .spring("kt", "road", "wheel", 1.3e6, f0=2.0).mass("mu", "wheel", 150.0, v0=0.1)
            .damper("c", "wheel", "body", 1.4e4).mass("ms", "body", 1396.0)
            .follower("base", "base", "body").velocity("vseat", "seat", "base", dc=0.0)
            .inerter("b1", "wheel", "body", 40.0, v0=0.2)
            .mechatronic("m", "seat", "base", 4055.0, ext, ("e", "0"), 87.93, "b0")
            .force("push", "seat", ac=2.0, phase=30.0).mass("m1", "seat", 22.0))


def test_round_trip_mechanics_to_netlist_and_back():
    net = full_network()
    reading = read_mechanical(net.to_netlist())
    assert reading.network == net
    assert reading.network.element("m").inertance == 87.93   # Cb0 merged as the ball screw


@pytest.mark.ngspice
def test_round_trip_netlist_text_runs_in_both_solvers(ngspice):
    net = msd("displacement")
    res = run(net.to_net([".ac dec 10 0.1 100"]), executable=ngspice).ac
    t = (C * 2j * np.pi * res["frequency"] + K)
    s = 2j * np.pi * res["frequency"]
    assert rel(res["v(mass)"], s * t / (M * s ** 2 + C * s + K)) <= 1e-6
    fv = net.to_force_voltage([".ac dec 10 0.1 100"])
    res = run(fv.text, executable=ngspice).ac
    assert rel(res[fv.velocity["mass"]], s * t / (M * s ** 2 + C * s + K)) <= 1e-6


CAPS = """capacitors: masses and inerters
Vb base 0 ac 1
Lk base a 1m
C1 a 0 10
C2 0 b 5
C3 a b 2
Lk2 b 0 1m
Cz a b 0
.ac dec 1 1 10
"""


def test_a_capacitor_is_a_mass_to_ground_and_an_inerter_between_nodes():
    r = read_mechanical(parse_string(CAPS))
    assert r.network.element("1") == Mass("1", "a", 10.0)
    assert r.network.element("2") == Mass("2", "b", 5.0)       # either orientation
    assert r.network.element("3") == Inerter("3", "a", "b", 2.0)
    assert NOTE_MASS in r.notes and NOTE_INERTER in r.notes
    by_card = {x.card.split()[0]: x.statement for x in r.elements}
    assert "mass m = 10 kg at a" in by_card["C1"]
    assert "inerter b = 2 kg between a and b" in by_card["C3"]
    (w,) = r.warnings                                        # Cz: zero capacitance, dropped
    assert w.loc.line == line_of(CAPS, "Cz") and "zero capacitance" in w.message
    with pytest.raises(KeyError):
        r.network.element("z")


MOTOR = f"""motor and ball screw
.include {NETLISTS / 'lib' / 'twoports.lib'}
Vbase base 0 ac 1
Lk base seat 1m
Cm1 seat 0 20
Cb base seat 80
Xm base seat e 0 motor km=100
Re e 0 5
.ac dec 1 1 10
"""


def test_one_capacitor_between_motor_points_is_its_ball_screw():
    r = read_mechanical(parse_string(MOTOR))
    m = r.network.element("m")
    assert isinstance(m, MechatronicInerter) and m.inertance == 80.0 and m.inertance_name == "b"
    assert m.network == (ElectricalElement("R", "e", "e", "0", 5.0),)
    assert any("ball screw of m" in n for n in r.notes)
    two = read_mechanical(parse_string(MOTOR.replace("Re e 0 5", "Re e 0 5\nCb2 seat base 1")))
    assert two.network.element("m").inertance == 0.0
    assert any("none is taken as its ball screw" in n for n in two.notes)
    stmt = {x.card.split()[0]: x.statement for x in r.elements}["Re"]
    assert "damper c = km/R = 20 N·s/m" in stmt                 # Formula 14: 100/5


BAD = f"""impossible mechanics
.include {NETLISTS / 'lib' / 'twoports.lib'}
Vb base 0 ac 1
Rneg base a -5
Lzero a b 0
Cneg b 0 -2
Lk a 0 1
Lk2 b 0 1
K1 Lk Lk2 0.5
G1 a 0 b 0 1m
Vs a x 0
F1 a 0 Vs 2
H1 x 0 Vs 3
Eg a2 0 a 0 2
Rs a a 1
Xfv base a e1 0 motor_fv km=4055
Xtf base b e2 0 transformer n=2
Xgy base b e3 0 gyrator r=2
Re1 e1 0 1
Re2 e2 0 1
Re3 e3 0 1
Xm base a e4 0 motor km=9
Rlink e4 b 1
Xm2 base b e5 0 motor km=9
Ve5 e5 0 ac 1
.ac dec 1 1 10
"""


@pytest.mark.parametrize("card, col_field, message", [
    ("Rneg", 3, "negative damping: c = 1/R = -0.2 N·s/m is impossible"),
    ("Lzero", 3, "infinitely stiff spring (a rigid link)"),
    ("Cneg", 3, "negative mass or inertance: m = C = -2 kg"),
    ("K1", 0, "mutual inductance"),
    ("G1", 0, "VCCS (G) has no mechanical reading"),
    ("F1", 0, "CCCS (F) has no mechanical reading"),
    ("H1", 0, "CCVS (H) has no mechanical reading"),
    ("Eg", 5, "gain 2: only a unity-gain E"),
    ("Rs", 0, "both terminals on node 'a'"),
    ("Xfv", 0, "'motor_fv' is the motor's force-voltage (gyrator) form"),
    ("Xtf", 0, "would be a lever"),
    ("Xgy", 0, "a gyrator has no mechanical reading"),
    ("Xm ", 0, "is connected to its mechanical side"),
    ("Ve5", 0, "VoltageSource in the electrical network of motor m2"),
])
def test_impossible_readings_name_the_line(card, col_field, message):
    with pytest.raises(NetlistError) as exc:
        read_mechanical(parse_string(BAD, "bad.net"))
    line = line_of(BAD, card)
    col = 1 + [m.start() for m in re.finditer(r"\S+", BAD.splitlines()[line - 1])][col_field]
    hits = [d for d in exc.value.diagnostics if d.loc.line == line]
    assert len(hits) == 1, [str(d) for d in exc.value.diagnostics]
    assert message in hits[0].message and hits[0].loc.col == col
    assert str(hits[0]).startswith(f"bad.net:{line}:{col}: error: ")


def test_every_impossible_reading_is_reported_at_once():
    with pytest.raises(NetlistError) as exc:
        read_mechanical(parse_string(BAD, "bad.net"))
    assert len(exc.value.diagnostics) == 14


def test_reading_keeps_param_values_exactly():
    net = parse_file(NETLISTS / "mass_spring_damper.net")
    r = read_mechanical(net)
    assert r.network.element("k").k == net.param("k")          # not 1/(1/k)
    assert r.network.element("c").c == net.param("c")
    assert r.network.element("m").m == net.param("m")


# --------------------------------------------------------------------------- teaching netlists
# The closed forms are the ones each netlist's header states (written there from the
# equations of motion of its two masses); they are evaluated here at 40 digits (mpmath), so
# that the only rounding left is the simulator's own: the direct AC solve's Skeel bound
# 8n·eps·|M⁻¹||L||U||x| (which also covers each element value's ≤ 2 eps rounding, since
# |M| ≤ |L||U|).
def _two_mass(s, p):
    y1, y2 = p["c1"] * s + p["k1"], p["c2"] * s + p["k2"]
    d = ((p["m1"] * s ** 2 + (p["c1"] + p["c2"]) * s + p["k1"] + p["k2"])
         * (p["m2"] * s ** 2 + p["c2"] * s + p["k2"]) - y2 ** 2)
    return {"v(occupant)": y1 * y2 / d, "v(seat)": y1 * (p["m2"] * s ** 2 + p["c2"] * s
                                                          + p["k2"]) / d}


def _inerter_vs_mass(s, p):
    den = (p["m"] + p["b"]) * s ** 2 + p["c"] * s + p["k"]
    return {"v(pa)": (p["c"] * s + p["k"]) / den,
            "v(pb)": (p["b"] * s ** 2 + p["c"] * s + p["k"]) / den}


TEACHING = {"two_mass.net": _two_mass, "inerter_vs_mass.net": _inerter_vs_mass}


def _exact(form, freqs, p):
    import mpmath
    with mpmath.workdps(40):
        s = np.array([mpmath.mpc(0, 2 * mpmath.pi * mpmath.mpf(float(f))) for f in freqs],
                     dtype=object)
        out = form(s, {k: mpmath.mpf(v) for k, v in p.items()})
        return {k: np.array([complex(x) for x in v]) for k, v in out.items()}


@pytest.mark.parametrize("name", sorted(TEACHING))
def test_teaching_netlists_match_their_closed_forms(name):
    net = parse_file(NETLISTS / name)
    assert not net.warnings
    p = {x.name: x.value for x in net.params}
    res = ac(net, method="direct")
    bound = ac_direct_bound(res.system, res.freqs, res.x)
    for probe, h in _exact(TEACHING[name], res.freqs, p).items():
        node = probe[2:-1]
        tol = bound[:, res.system.node_row(node)] + EPS * np.abs(h)  # + the exact form's rounding
        assert np.all(np.abs(res[probe] - h) <= tol), probe


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(TEACHING))
def test_teaching_netlists_in_ngspice(ngspice, name):
    net = parse_file(NETLISTS / name)
    p = {x.name: x.value for x in net.params}
    res = run(NETLISTS / name, executable=ngspice).ac
    for probe, h in TEACHING[name](2j * np.pi * res["frequency"], p).items():
        assert rel(res[probe], h) <= 1e-6, probe


def _printed_tol(text: str) -> float:
    """Half a unit of the last digit of a number as the netlist's header prints it."""
    from decimal import Decimal
    return 0.5 * 10.0 ** Decimal(text).as_tuple().exponent


def _header_number(path: Path, pattern: str) -> list[str]:
    """The numbers a netlist's header comment states, as printed (the claims checked)."""
    header = " ".join(ln[1:].strip() for ln in path.read_text().splitlines() if ln.startswith("*"))
    hit = re.search(pattern, header)
    assert hit, pattern
    return list(hit.groups())


def test_inerter_vs_mass_states_true_physics():
    """The header's numbers, each checked to half a unit of its printed last digit: the
    natural frequencies from the parameters, the peaks, the antiresonance and the
    high-frequency floor from the simulator's own AC response (a 1e-4 Hz grid, far below
    the printed resolution of 0.01 Hz)."""
    path = NETLISTS / "inerter_vs_mass.net"
    net = parse_file(path)
    p = {x.name: x.value for x in net.params}
    (fn,) = _header_number(path, r"sqrt\(k/\(m\+b\)\)/\(2 pi\) = ([\d.]+) Hz")
    (fz,) = _header_number(path, r"sqrt\(k/b\)/\(2 pi\) = ([\d.]+) Hz")
    pa, fa, pb, fb = _header_number(path, r"peaks\s+([\d.]+) at ([\d.]+) Hz for A, ([\d.]+) at ([\d.]+) Hz")
    dip, fdip = _header_number(path, r"smallest, ([\d.]+), at ([\d.]+) Hz")
    (floor,) = _header_number(path, r"b/\(m\+b\) = ([\d.]+)")
    zeros = np.abs(np.roots([p["b"], p["c"], p["k"]])) / (2 * np.pi)
    poles = np.abs(np.roots([p["m"] + p["b"], p["c"], p["k"]])) / (2 * np.pi)
    assert np.all(np.abs(zeros - float(fz)) <= _printed_tol(fz))
    assert np.all(np.abs(poles - float(fn)) <= _printed_tol(fn))   # the same for A and B
    f = np.linspace(0.5, 20, 195001)
    res = ac(net, f, probes=["v(pa)", "v(pb)"])
    step = f[1] - f[0]
    for probe, (val, at), pick in (("v(pa)", (pa, fa), np.argmax), ("v(pb)", (pb, fb), np.argmax),
                                   ("v(pb)", (dip, fdip), np.argmin)):
        mag = np.abs(res[probe])
        k = pick(mag)
        assert 0 < k < len(f) - 1, probe                    # an interior extremum
        assert abs(f[k] - float(at)) <= _printed_tol(at) + step, (probe, f[k], at)
        assert abs(mag[k] - float(val)) <= _printed_tol(val), (probe, mag[k], val)
    high = ac(net, np.array([1e5]), probes=["v(pa)", "v(pb)"])
    assert abs(abs(high["v(pb)"][0]) - float(floor)) <= _printed_tol(floor)
    assert abs(high["v(pa)"][0]) < _printed_tol(floor)      # the mass copy has rolled off
    r = read_mechanical(net)
    assert isinstance(r.network.element("ba"), Mass)
    assert isinstance(r.network.element("bb"), Inerter)


def test_two_mass_states_true_physics():
    path = NETLISTS / "two_mass.net"
    net = parse_file(path)
    p = {x.name: x.value for x in net.params}
    f1, f2 = _header_number(path, r"natural frequencies ([\d.]+) Hz and ([\d.]+) Hz")
    peak, at = _header_number(path, r"peaks at ([\d.]+) near ([\d.]+) Hz")
    mk = np.array([[p["k1"] + p["k2"], -p["k2"]], [-p["k2"], p["k2"]]])
    w = np.sqrt(np.sort(np.linalg.eigvals(mk / np.array([[p["m1"]], [p["m2"]]]))))
    assert abs(w[0] / (2 * np.pi) - float(f1)) <= _printed_tol(f1)
    assert abs(w[1] / (2 * np.pi) - float(f2)) <= _printed_tol(f2)
    f = np.linspace(0.5, 5, 45001)
    mag = np.abs(ac(net, f, probes=["v(occupant)"])["v(occupant)"])
    k = np.argmax(mag)
    assert 0 < k < len(f) - 1
    assert abs(mag[k] - float(peak)) <= _printed_tol(peak)
    assert abs(f[k] - float(at)) <= _printed_tol(at) + (f[1] - f[0])


# --------------------------------------------------------------------------- command line
def test_cli_reading(capsys):
    assert main([str(NETLISTS / "seat_isd_network.net")]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^  Lk1 base seat 66\.7u +→  spring k = 15 000 N/m between base and seat$",
                     out, re.M)
    assert re.search(r"^  Cb0 base seat 87\.9 +→  inerter b = 87\.93 kg between base and seat",
                     out, re.M)
    assert re.search(r"^  seat +velocity of mass xh\.m1 \(22 kg\)$", out, re.M)
    assert re.search(r"^  n1 +massless point joining k11, c33, c22$", out, re.M)
    assert NOTE_MASS in out and NOTE_INERTER in out


def test_cli_dual_and_markdown(tmp_path, capsys):
    src = NETLISTS / "mass_spring_damper.net"
    out = tmp_path / "msd_fv.net"
    assert main([str(src), "--dual", "-o", str(out)]) == 0
    fv = parse_file(out)
    res = ac(fv)
    t = (C * 2j * np.pi * res.freqs + K) / (M * (2j * np.pi * res.freqs) ** 2
                                            + C * 2j * np.pi * res.freqs + K)
    assert rel(res["i(vv_mass)"], t) <= 1e-9
    assert main([str(src), "--dual", "-o", str(out)]) == 2         # exists: refused
    assert "already exists" in capsys.readouterr().err
    assert main([str(src), "--dual", "-o", str(out), "--force"]) == 0
    md = tmp_path / "msd.md"
    assert main([str(src), "--to", "mechanical", "-o", str(md)]) == 0
    text = md.read_text()
    assert "| k | spring | base – mass | k = 40 000 | N/m |" in text
    assert "| m | mass | mass – the frame | m = 80 | kg |" in text


def test_cli_refuses_bad_input(tmp_path, capsys):
    bad = tmp_path / "bad.net"
    bad.write_text(BAD.replace(f"{NETLISTS / 'lib' / 'twoports.lib'}",
                               str(NETLISTS / "lib" / "twoports.lib")))
    assert main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:{line_of(BAD, 'Rneg')}:13: error: Rneg: negative damping" in err
    assert "Traceback" not in err and err.rstrip().endswith("14 errors")
    assert main([str(tmp_path / "missing.net")]) == 2
    assert "missing.net" in capsys.readouterr().err
    src = tmp_path / "msd.net"
    src.write_text((NETLISTS / "mass_spring_damper.net").read_text())
    before = src.read_text()
    assert main([str(src), "--dual", "-o", str(src), "--force"]) == 2
    assert "input file" in capsys.readouterr().err and src.read_text() == before
    assert main([str(src), "--dual", "--to", "mechanical"]) == 2
    assert main(["--help"]) == 0
    assert "inerter b" in capsys.readouterr().out


def test_python_m_entry_point_and_import_hygiene():
    code = ("import sys, circuits.analogy; bad = [m for m in ('analog', 'isd', 'lcapy', "
            "'matplotlib') if m in sys.modules]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
    proc = subprocess.run([sys.executable, "-m", "circuits.analogy",
                           str(NETLISTS / "two_mass.net")], capture_output=True, text=True,
                          cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0 and "spring k = 49 340 N/m between seat and occupant" in proc.stdout
