"""The study's five netlists: load, topology checks, ngspice ≡ our solver, mechanical
reading, the force-voltage dual, the motor two-port, transmissibility curves.

Oracles: ngspice 39 (AC of every printed output), the equations of motion of the
brief (Formulas 1-5, written here as a 5×5 complex system), Table 2's T(s)
polynomial (as printed, ``t2_*`` of lib/paper_params.lib), and the closed forms
km·Y_e(s) and Z_e(s)/km of Table 4's network (Formula 14 of Table 3, written here).
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from rounding import ac_direct_bound

from analog.ac import ac
from analog.ngspice import run
from circuits import parse_file, parse_string
from circuits.analogy import (
    Damper,
    Follower,
    Inerter,
    Mass,
    MechatronicInerter,
    Spring,
    VelocitySource,
    read_mechanical,
)
from circuits.graph import check
from isd import transmissibility as tr_cli
from isd.seat import transmissibility as tr

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"
STUDY = ["quarter_car.net", "seat_passive.net", "seat_isd_network.net", "seat_mechatronic.net",
         "vehicle_seat_isd.net"]
PARAMS = {p.name: p.value for p in parse_file(NETLISTS / "seat_mechatronic.net").params}


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(b)))


@pytest.mark.parametrize("name", STUDY)
def test_study_netlist_loads_and_passes_the_graph_checks(name):
    net = parse_file(NETLISTS / name)
    assert not net.warnings, [str(w) for w in net.warnings]
    for analysis in (None, "ac", "ngspice"):
        assert check(net, analysis) == (), [str(d) for d in check(net, analysis)]


@pytest.mark.ngspice
@pytest.mark.parametrize("name", STUDY)
def test_study_netlist_ngspice_equals_our_solver(ngspice, name):
    net = parse_file(NETLISTS / name)
    ref = run(NETLISTS / name, executable=ngspice).ac
    ours = ac(net, ref["frequency"])
    probes = [p for pr in net.prints for p in pr.outputs]
    assert probes
    for p in probes:
        base = f"{p.quantity}({','.join(p.args)})"
        assert rel(ours[base], ref[base]) <= 1e-6, base


# --------------------------------------------------------------------------- reading
@pytest.mark.parametrize("name", STUDY)
def test_study_netlist_reads_back_as_the_same_mechanics(name):
    net = parse_file(NETLISTS / name)
    r = read_mechanical(net)
    again = r.network.to_netlist(outputs=[f"v({n})" for n in r.network.nodes])
    f = np.logspace(-1, 2, 31)
    a, b = ac(net, f, method="direct"), ac(again, f, method="direct")
    # the same equations, in whatever order the writer emits them and with values
    # re-derived to an ulp: each solve is within its componentwise (Skeel) bound of the
    # exact response (today both assemble to bitwise the same matrices and agree exactly)
    ba, bb = ac_direct_bound(a.system, f, a.x), ac_direct_bound(b.system, f, b.x)
    for n in r.network.nodes:
        tol = ba[:, a.system.node_row(n)] + bb[:, b.system.node_row(n)]
        assert np.all(np.abs(b[f"v({n})"] - a[f"v({n})"]) <= tol), n
    assert read_mechanical(again).network == r.network


def test_seat_model_reading_values():
    net = parse_file(NETLISTS / "seat_mechatronic.net")
    m = read_mechanical(net).network
    p = PARAMS
    assert m.element("k1") == Spring("k1", "base", "seat", p["k1"])
    assert m.element("xh.m1") == Mass("xh.m1", "seat", p["m1"])
    assert m.element("xh.c3") == Damper("xh.c3", "xh.pelvis", "xh.trunk", p["c3"])
    motor = m.element("m")
    assert isinstance(motor, MechatronicInerter)
    assert (motor.km, motor.inertance, motor.terminals) == (p["km"], p["b0"], ("e", "0"))
    assert sorted((x.card_name.lower(), x.value) for x in motor.network) == sorted(
        (k, p[k]) for k in ("re1", "re2", "re3", "le", "ce"))
    isd = read_mechanical(parse_file(NETLISTS / "seat_isd_network.net")).network
    assert isd.element("b0") == Inerter("b0", "base", "seat", p["b0"])
    assert isd.element("b1") == Inerter("b1", "n2", "seat", p["b1"])
    veh = read_mechanical(parse_file(NETLISTS / "vehicle_seat_isd.net")).network
    assert veh.element("base") == Follower("base", "base", "body")


# --------------------------------------------------------------------------- the dual
def _mobility_force(e, mob, s, card):
    """Force of an element from the mobility solution, by its element law."""
    a, b = e.nodes
    v = (mob[f"v({a})"] if a != "0" else 0) - (mob[f"v({b})"] if b != "0" else 0)
    if isinstance(e, (Spring, VelocitySource, Follower)):
        return mob[f"i({card})"]                    # the card's own branch current
    if isinstance(e, Damper):
        return e.c * v
    if isinstance(e, Mass):
        return s * e.m * v
    if isinstance(e, Inerter):
        return s * e.inertance * v
    if isinstance(e, MechatronicInerter):
        return (s * e.inertance + e.km * _ye(s)) * v
    raise AssertionError(e)


def _ye(s, p=PARAMS):
    """Admittance [S] of Table 4's network R1 ∥ [L + (R3 ∥ (R2 + 1/(sC)))]."""
    return 1 / p["re1"] + 1 / (s * p["le"] + 1 / (1 / p["re3"] + 1 / (p["re2"]
                                                                   + 1 / (s * p["ce"]))))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["seat_isd_network.net", "seat_mechatronic.net",
                                  "vehicle_seat_isd.net"])
def test_force_voltage_dual_gives_the_same_physics(name):
    """Velocities of every point and velocity and force of every element, ≤ 1e-9.

    Both netlists are solved by direct LU at each frequency: the modal path loses
    about 1e-7 on the force-voltage netlist (124 unknowns, condition ~2e3 of the
    modal basis), which is a property of that path, not of the construction.
    """
    net = parse_file(NETLISTS / name)
    reading = read_mechanical(net)
    mech = reading.network
    fv = mech.to_force_voltage()
    freqs = np.logspace(-1, 2, 301)                # the files' .ac sweep
    s = 2j * np.pi * freqs
    mob = ac(net, freqs, method="direct")
    dual = ac(fv.netlist(), freqs, method="direct")
    for n in mech.nodes:
        assert rel(dual[fv.velocity[n]], mob[f"v({n})"]) <= 1e-9, n
    for e in mech.elements:
        a, b = e.nodes
        v = (mob[f"v({a})"] if a != "0" else 0) - (mob[f"v({b})"] if b != "0" else 0)
        probe, sign = fv.element_velocity[e.name]
        assert rel(sign * dual[probe], v) <= 1e-9, e.name
        force = _mobility_force(e, mob, s, reading.cards_of(e.name)[-1])
        assert rel(dual[fv.element_force[e.name]], force) <= 1e-9, e.name


@pytest.mark.ngspice
def test_force_voltage_dual_in_ngspice(ngspice):
    net = parse_file(NETLISTS / "seat_isd_network.net")
    fv = read_mechanical(net).network.to_force_voltage()
    ref = run(NETLISTS / "seat_isd_network.net", executable=ngspice).ac
    dual = run(fv.text, executable=ngspice).ac
    for n, probe in fv.velocity.items():
        assert rel(dual[probe], ref[f"v({n})"]) <= 1e-6, n


# --------------------------------------------------------------------------- the motor
MOTOR = """motor on a velocity source, Table 4's network behind it
.include lib/paper_params.lib
.include lib/twoports.lib
Vx a 0 dc 0 ac 1
Xm a 0 e 0 {kind} km={km}
Re1 e 0 {re1}
Le e n1 {le}
Re3 n1 0 {re3}
Re2 n1 n2 {re2}
Ce n2 0 {ce}
.ac dec 50 0.01 1000
.print ac i(vx) v(e)
.end
"""
FREQS = np.logspace(-2, 3, 251)


def _table2(s, p=PARAMS):
    """Table 2 as printed: T(s) = (A2 s² + A1 s + A0)/(B2 s² + B1 s + B0)."""
    return ((p["t2_a2"] * s ** 2 + p["t2_a1"] * s + p["t2_a0"])
            / (p["t2_b2"] * s ** 2 + p["t2_b1"] * s + p["t2_b0"]))


def _motor_t(kind: str, freqs=FREQS, params=None):
    """F/v of the motor branch: the force is the current out of Vx's + terminal."""
    net = parse_string(MOTOR.replace("{kind}", kind), str(NETLISTS / "motor.net"), params=params)
    return -ac(net, freqs, method="direct")["i(vx)"]


def test_transformer_motor_reproduces_table_2():
    s = 2j * np.pi * FREQS
    t = _motor_t("motor")
    assert rel(t, PARAMS["km"] * _ye(s)) <= 1e-9      # F/v = km·Y_e(s), Formula 14
    assert rel(t, _formula13(s)) <= 1e-9               # = the Table 3 network exactly
    err = rel(t, _table2(s))
    assert err < 0.01                                  # three-figure rounding of Table 2
    assert err > 1e-3                                  # ... which is visible (0.44 %)


def test_printed_table_4_is_formula_14_rounded():
    # the printed R/L/C values (t4_*) in place of the derived ones: 0.1 % off the
    # Table 3 network, 0.48 % off Table 2 (docs/analogy.md)
    p = PARAMS
    printed = {"re1": p["t4_r1"], "re2": p["t4_r2"], "re3": p["t4_r3"], "le": p["t4_l"],
               "ce": p["t4_c"]}
    s = 2j * np.pi * FREQS
    t = _motor_t("motor", params=printed)
    assert rel(t, p["km"] * _ye(s, {**p, **printed})) <= 1e-9
    assert 5e-4 < rel(t, _formula13(s)) < 2e-3
    assert 4e-3 < rel(t, _table2(s)) < 6e-3


def test_gyrator_motor_in_a_mobility_netlist_is_orders_of_magnitude_off():
    s = 2j * np.pi * FREQS
    t = _motor_t("motor_fv")
    assert rel(t, 1 / (_ye(s) * PARAMS["km"])) <= 1e-9  # F/v = Z_e(s)/km
    ratio = np.abs(t / _table2(s))
    assert ratio.max() < 1e-5                          # ~2.2e-6 to 2.5e-6: 5.6 decades low


def test_mechatronic_element_api_builds_the_same_motor():
    from circuits.analogy import ElectricalElement, MechanicalNetwork

    p = PARAMS
    ext = (ElectricalElement("R", "e1", "e", "0", p["re1"]),
           ElectricalElement("L", "e", "e", "n1", p["le"]),
           ElectricalElement("R", "e3", "n1", "0", p["re3"]),
           ElectricalElement("R", "e2", "n1", "n2", p["re2"]),
           ElectricalElement("C", "e", "n2", "0", p["ce"]))
    net = MechanicalNetwork().velocity("x", "a", ac=1).mechatronic("m", "a", "0", p["km"], ext,
                                                                     ("e", "0"))
    s = 2j * np.pi * FREQS
    mob = ac(net.to_netlist(), FREQS, method="direct")
    assert rel(-mob["i(vx)"], p["km"] * _ye(s)) <= 1e-9
    fv = net.to_force_voltage()
    dual = ac(fv.netlist(), FREQS, method="direct")
    assert rel(dual[fv.element_force["m"]], p["km"] * _ye(s)) <= 1e-9


@pytest.mark.ngspice
def test_both_motor_forms_in_ngspice(ngspice):
    for kind in ("motor", "motor_fv"):
        ref = run(MOTOR.replace("{kind}", kind), cwd=NETLISTS, executable=ngspice).ac
        assert rel(-ref["i(vx)"], _motor_t(kind, ref["frequency"])) <= 1e-6, kind


# --------------------------------------------------------------------------- overrides
#: Mechanical values and km far from the study's: the electrical network must follow.
OVERRIDE = {"c11": 500.0, "c22": 60.0, "c33": 2.5, "k11": 2.0e4, "b1": 300.0, "km": 3000.0}
SEAT_FREQS = np.logspace(-1, 2, 61)


def test_every_motor_takes_km_from_the_library():
    # twoports.lib's km=4055 default is for ngspice only: no netlist may fall back on it
    motors = [(f.name, i) for f in sorted(NETLISTS.glob("*.net"))
              for i in parse_file(f).instances if i.subckt in ("motor", "motor_fv")]
    assert motors
    for name, inst in motors:
        assert dict(inst.param_text).get("km") == "km", (name, inst.name)


def _formula14(p):
    """Table 4's network from the mechanical values: R = Km/c, L = Km/k, C = b/Km."""
    km = p["km"]
    return {"re1": km / p["c11"], "re2": km / p["c22"], "re3": km / p["c33"],
            "le": km / p["k11"], "ce": p["b1"] / km}


def _branches(mech, isd, km, c11):
    """F/v of the motor branch of seat_mechatronic.net and of the T(s) network of
    seat_isd_network.net, from their solutions (dict-like of complex arrays).

    Motor: F = K·i with i the current through the motor's Vsense (K = √km), out of the
    base.  T network: c11·v through Rc11 plus the current of Lk11 (base → n1).
    """
    v_m = mech["v(base)"] - mech["v(seat)"]
    v_t = isd["v(base)"] - isd["v(seat)"]
    return -np.sqrt(km) * mech["i(v.xm.vsense)"] / v_m, c11 + isd["i(lk11)"] / v_t


def test_overrides_move_the_motor_network_with_the_mechanics():
    p = {**PARAMS, **OVERRIDE}
    mech = parse_file(NETLISTS / "seat_mechatronic.net", params=OVERRIDE)
    isd = parse_file(NETLISTS / "seat_isd_network.net", params=OVERRIDE)
    assert {k: mech.param(k) for k in ("re1", "re2", "re3", "le", "ce")} == pytest.approx(
        _formula14(p), rel=1e-15)
    assert read_mechanical(mech).network.element("m").km == OVERRIDE["km"]
    s = 2j * np.pi * SEAT_FREQS
    a = ac(mech, SEAT_FREQS, method="direct",
           probes=["v(base)", "v(seat)", "i(v.xm.vsense)", "v(xh.head)"])
    b = ac(isd, SEAT_FREQS, method="direct", probes=["v(base)", "v(seat)", "i(lk11)", "v(xh.head)"])
    motor, network = _branches(a, b, OVERRIDE["km"], OVERRIDE["c11"])
    ye = _ye(s, {**p, **_formula14(p)})
    assert rel(motor, OVERRIDE["km"] * ye) <= 1e-9    # F/v = km·Y_e(s)
    assert rel(motor, network) <= 1e-9                 # = the ISD seat's T(s) network
    assert rel(network, _formula13(s, p)) <= 1e-9
    assert rel(motor, _formula13(s)) > 0.1             # and it did move
    for body in ("v(seat)", "v(xh.head)"):             # hence the same seat response
        assert rel(a[body], b[body]) <= 1e-9, body


def _overridden_copy(tmp_path: Path, values: dict) -> Path:
    """netlists/ copied under tmp_path, with ``values`` written into lib/paper_params.lib
    (ngspice has no parameter overrides: the library file itself is edited)."""
    root = tmp_path / "netlists"
    shutil.copytree(NETLISTS / "lib", root / "lib")
    for name in ("seat_mechatronic.net", "seat_isd_network.net"):
        shutil.copy(NETLISTS / name, root / name)
    lib = root / "lib" / "paper_params.lib"
    text = lib.read_text()
    for name, v in values.items():
        text, n = re.subn(rf"^\.param {name}=\S+", f".param {name}={v!r}", text, flags=re.M)
        assert n == 1, name
    lib.write_text(text)
    return root


@pytest.mark.ngspice
def test_overrides_move_the_motor_network_in_ngspice(ngspice, tmp_path):
    root = _overridden_copy(tmp_path, OVERRIDE)
    mech = run(root / "seat_mechatronic.net", executable=ngspice).ac
    isd = run(root / "seat_isd_network.net", executable=ngspice).ac
    f = mech["frequency"]
    s = 2j * np.pi * f
    p = {**PARAMS, **OVERRIDE}
    motor, network = _branches(mech, isd, OVERRIDE["km"], OVERRIDE["c11"])
    assert rel(motor, OVERRIDE["km"] * _ye(s, {**p, **_formula14(p)})) <= 1e-9
    assert rel(motor, network) <= 1e-9
    assert rel(mech["v(xh.head)"], isd["v(xh.head)"]) <= 1e-9
    # the edited file and parse_file(..., params=OVERRIDE) are the same model
    ours = ac(parse_file(NETLISTS / "seat_mechatronic.net", params=OVERRIDE), f, method="direct")
    assert rel(ours["v(xh.head)"], mech["v(xh.head)"]) <= 1e-6


# --------------------------------------------------------------------------- transmissibility
def _five_dof(freqs, t_of_s, b0, p=PARAMS):
    """Velocities of m1..m5 for a unit base velocity: Formulas 1-5 divided by s."""
    s = 2j * np.pi * freqs
    y = {i: p[f"c{i}"] + p[f"k{i}"] / s for i in range(2, 6)}
    susp = t_of_s(s) + b0 * s + p["k1"] / s
    out = []
    for k, sk in enumerate(s):
        yk = {i: y[i][k] for i in y}
        a = np.array([
            [p["m1"] * sk + susp[k] + yk[2], -yk[2], 0, 0, 0],
            [-yk[2], p["m2"] * sk + yk[2] + yk[3], -yk[3], 0, 0],
            [0, -yk[3], p["m3"] * sk + yk[3] + yk[4] + yk[5], -yk[4], -yk[5]],
            [0, 0, -yk[4], p["m4"] * sk + yk[4], 0],
            [0, 0, -yk[5], 0, p["m5"] * sk + yk[5]]])
        out.append(np.linalg.solve(a, [susp[k], 0, 0, 0, 0]))
    v = np.array(out)
    return {"seat": np.abs(v[:, 0]), "head": np.abs(v[:, 4]), "viscera": np.abs(v[:, 3])}


def _formula13(s, p=PARAMS):
    """T(s) of c11 ∥ [k11 in series with (c33 ∥ (c22 in series with b1))], Table 3."""
    inner = p["c33"] + 1 / (1 / p["c22"] + 1 / (p["b1"] * s))
    return p["c11"] + 1 / (s / p["k11"] + 1 / inner)


def test_transmissibility_curves_match_the_equations_of_motion():
    freqs = np.geomspace(0.5, 20, 60)
    got = tr.curves(freqs)
    p = PARAMS
    want = {
        "passive": _five_dof(freqs, lambda s: p["c1"] + 0 * s, 0.0),
        "ISD": _five_dof(freqs, _formula13, p["b0"]),
        "mechatronic": _five_dof(freqs, lambda s: p["km"] * _ye(s), p["b0"]),
    }
    assert len(got) == 3
    for (label, curves), (key, ref) in zip(got.items(), want.items()):
        assert label.startswith(key)
        for body in ("seat", "head", "viscera"):
            assert rel(curves[body], ref[body]) <= 1e-9, (label, body)


@pytest.mark.slow
def test_transmissibility_command_writes_pngs(tmp_path, capsys):
    out = tmp_path / "plots"
    assert tr_cli.main(["-o", str(out), "--points", "40"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == ["transmissibility.png", "transmissibility_head.png",
                     "transmissibility_seat.png", "transmissibility_viscera.png"]
    assert all((out / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names)
    printed = capsys.readouterr().out
    assert printed.count("peak seat") == 3
    assert tr_cli.main(["-o", str(out)]) == 2              # refuses to replace
    assert "already exists" in capsys.readouterr().err
    assert tr_cli.main(["-o", str(out), "--points", "40", "--force"]) == 0
    assert tr_cli.main(["--fmin", "5", "--fmax", "1"]) == 2
