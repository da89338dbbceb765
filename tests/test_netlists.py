"""Bundled netlists: each parses, runs unmodified in ngspice, and matches its closed form."""
from pathlib import Path

import numpy as np
import pytest
from rounding import EPS, NGSPICE_PRINT, ac_direct_bound

import circuits
from analog.ac import ac
from analog.mna import assemble
from analog.ngspice import run

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"
FILES = sorted(NETLISTS.glob("*.net"))
KINDS = {"ac": "ac", "tran": "tran", "noise": "noise", "op": "op"}


def _ids(p: Path) -> str:
    return p.name


def _readme_table() -> dict[str, str]:
    """file → circuit description, from the table of netlists/README.md."""
    lines = (NETLISTS / "README.md").read_text().splitlines()
    start = lines.index("| file | circuit | closed form |")
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0].strip("`")] = cells[1]
    return rows


def test_every_netlist_is_documented_and_every_documented_file_exists():
    rows = _readme_table()
    listed = {name for name in rows if name.endswith(".net")}
    assert listed == {p.name for p in FILES}
    for name in rows:
        assert (NETLISTS / name).is_file(), name


@pytest.mark.parametrize("path", FILES, ids=_ids)
def test_parses(path):
    net = circuits.parse_file(path)  # raises NetlistError on any error
    assert net.elements and net.analyses
    spec = next(a for a in net.analyses if isinstance(a, circuits.AcSpec))
    # every .print ac output is a quantity the simulator computes: finite at the sweep's start
    probes = [p for pr in net.prints if pr.analysis == "ac" for p in pr.outputs]
    assert probes, "no .print ac"
    res = ac(net, np.array([spec.fstart]), probes=[p.text for p in probes])
    for p in probes:
        assert np.all(np.isfinite(res[p.text])), p.text


# README: "Every seat netlist declares its roles ... the input source, the body-part velocity
# probes, the working-space nodes, the transmissibility pair and the network T(s);
# quarter_car.net declares its road source and its output v(body)".
SEATS = [p for p in FILES if "seat" in p.stem]


@pytest.mark.parametrize("path", SEATS + [NETLISTS / "quarter_car.net"], ids=_ids)
def test_declared_roles_name_parts_of_the_circuit(path):
    from isd.seat.roles import roles_of

    net = circuits.parse_file(path)
    roles = roles_of(net)
    system = assemble(net)
    assert roles.source.lower() in {x.lower() for x in system.inputs}
    nodes = {n.lower() for n in system.nodes}
    if path.stem == "quarter_car":
        assert roles.output == "v(body)" and "body" in nodes
        return
    assert {"seat", "base"} <= set(roles.probes)
    for probe in roles.probes.values():
        q = circuits.Probe.from_text(probe)
        assert q.quantity == "v" and all(a.lower() in nodes for a in q.args), probe
    assert all(n.lower() in nodes for n in roles.sws)
    assert set(roles.transmissibility) <= set(roles.probes)
    if roles.network:   # the members are elements or instances of the netlist
        names = {e.key.lower() for e in net.elements} | {i.name.lower() for i in net.instances}
        assert {m.lower() for m in roles.network} <= names


@pytest.mark.ngspice
@pytest.mark.parametrize("path", FILES, ids=_ids)
def test_ngspice_solution_satisfies_our_equations(ngspice, path):
    """ngspice's AC solution (every node voltage and branch current it writes, at each of
    its frequencies) put into *our* MNA equations (G + jωC) x = b: the residual is what an
    independent solve of the same equations leaves, so any difference between our reading
    of the netlist (elements, values, subcircuits, controlled sources) and ngspice's shows.

    Bound: a backward-stable solve (ngspice's sparse LU, growth taken ≤ 1) leaves row i a
    residual ≤ 8n·eps·Σ_j |M_ij|·z_j + |b_i|·eps, z_j the largest |x| of unknowns of j's kind
    (voltages or currents), and the rawfile's 16 printed digits add NGSPICE_PRINT·Σ_j |M_ij||x_j|.
    """
    net = circuits.parse_file(path)
    ref = run(path, executable=ngspice).ac
    f = ref["frequency"]
    system = assemble(net)
    G, C = system.dense()
    n = system.size
    b = system.B @ system.ac_vector()
    names = ([f"v({x.lower()})" for x in system.nodes]
             + [f"i({x.lower()})" for x in system.branches])
    assert set(names) <= set(ref.vectors), set(names) - set(ref.vectors)
    X = np.stack([ref[k] for k in names], axis=1)
    M = G[None] + (2j * np.pi * f)[:, None, None] * C[None]
    r = np.abs(np.einsum("fij,fj->fi", M, X) - b[None])
    kind = np.array([0] * len(system.nodes) + [1] * len(system.branches))
    z = np.stack([np.abs(X[:, kind == k]).max(axis=1, initial=0.0) for k in (0, 1)], axis=1)[:, kind]
    absM = np.abs(M)
    bound = (8 * n * EPS * np.einsum("fij,fj->fi", absM, z) + EPS * np.abs(b)[None]
             + NGSPICE_PRINT * np.einsum("fij,fj->fi", absM, np.abs(X)))
    worst = np.unravel_index(np.argmax(r - bound), r.shape)
    assert np.all(r <= bound), f"row {worst[1]} at {f[worst[0]]:.4g} Hz: {r[worst]:.3g} > {bound[worst]:.3g}"


@pytest.mark.ngspice
@pytest.mark.parametrize("path", FILES, ids=_ids)
def test_runs_in_ngspice(ngspice, path):
    net = circuits.parse_file(path)
    res = run(path, executable=ngspice)
    # every analysis card we parsed produced a plot of that kind, in the same order
    kinds = [p.kind for p in res.plots if p.kind != "noise_total"]
    assert kinds == [KINDS[a.kind] for a in net.analyses]
    for spec, plot in zip(net.analyses, (p for p in res.plots if p.kind != "noise_total")):
        if isinstance(spec, (circuits.AcSpec, circuits.NoiseSpec)):
            _check_sweep(plot["frequency"], spec)
        elif isinstance(spec, circuits.TranSpec):
            assert plot["time"][-1] == pytest.approx(spec.tstop, rel=1e-9)
    # every single-node or branch-current .print output is a vector ngspice names alike
    for pr in net.prints:
        plot = res.plot(pr.analysis)
        for probe in pr.outputs:
            if probe.quantity in ("v", "i") and len(probe.args) == 1:
                assert f"{probe.quantity}({probe.args[0]})" in plot, probe.text


def _check_sweep(f, spec):
    # both programs parse the same text for fstart: a few roundings apart
    assert f[0] == pytest.approx(spec.fstart, rel=8 * EPS)
    if spec.sweep == "lin":
        step = np.diff(f)
        assert len(f) == spec.points and np.allclose(step, step[0], rtol=1e-9)
    else:
        base = 10.0 if spec.sweep == "dec" else 2.0
        assert np.allclose(f[1:] / f[:-1], base ** (1 / spec.points), rtol=1e-9)
    assert abs(f[-1] - spec.fstop) <= max(np.diff(f)[-1], 1e-12 * spec.fstop)


# --------------------------------------------------------------------------- closed forms
def _rc(s):
    r, c = 1e3, 159.15e-9
    return {"v(out)": 1 / (1 + s * r * c)}


def _rlc(s):
    w0, q, l1 = 2 * np.pi * 1e3, 10.0, 0.1
    h = (w0 / q) * s / (s ** 2 + (w0 / q) * s + w0 ** 2)
    return {"v(out)": h, "i(l1)": h / (w0 * l1 / q)}  # i = v(out)/R, R = w0*L/Q


def _gyrator(s):
    w0, q, rg, cg = 2 * np.pi * 1e3, 10.0, 1e3, 100e-9
    lsim = rg ** 2 * cg
    c1 = 1 / (w0 ** 2 * lsim)
    rs = q * np.sqrt(lsim / c1)
    z = 1 / (1 / (s * lsim) + s * c1)
    h = z / (rs + z)
    # port 1 current i1 = v(top)/(s*lsim) flows into the gyrator; v(p2) = rg*i1
    return {"v(top)": h, "v(g)": rg * h / (s * lsim)}


def _transformer(s):
    n, rsrc, rload = 4.0, 50.0, 800.0
    assert rload / n ** 2 == rsrc  # the matched condition the file is about
    one = np.ones_like(s)
    return {"v(pri)": 0.5 * one, "v(load)": n * 0.5 * one, "i(v1)": -one / (2 * rsrc)}


def _msd(s):
    m, k, c = 80.0, 40e3, 700.0
    t = (c * s + k) / (m * s ** 2 + c * s + k)
    return {"v(mass)": t, "i(lk)": k * (1 - t) / s}  # spring force = k * relative displacement


def _t_network(s):
    # Table 3: c11 ∥ [k11 — (c33 ∥ (c22 — b1))], composed from its admittances (k/s, c, b·s)
    c11, c22, c33, k11, b1 = 633.29, 45.09, 1.1, 16291.0, 439.0
    branch = 1 / (s / k11 + 1 / (c33 + 1 / (1 / c22 + 1 / (b1 * s))))
    t = c11 + branch
    return {"v(base)": 1 / t, "i(lk11)": branch / t}  # a unit force into base


CLOSED_FORMS = {
    "rc_lowpass.net": (_rc, {"r1": 1e3, "c1": 159.15e-9}),
    "rlc_bandpass.net": (_rlc, {"f0": 1e3, "q": 10, "l1": 0.1, "r1": 2 * np.pi * 10}),
    "gyrator_inductor.net": (_gyrator, {"rg": 1e3, "cg": 100e-9, "lsim": 0.1, "q": 10}),
    "transformer_match.net": (_transformer, {"rsrc": 50, "rload": 800, "n": 4}),
    "mass_spring_damper.net": (_msd, {"m": 80, "k": 40e3, "c": 700}),
    "t_network.net": (_t_network, {"c11": 633.29, "c22": 45.09, "c33": 1.1, "k11": 16291,
                                   "b1": 439}),
}


@pytest.mark.parametrize("name", sorted(CLOSED_FORMS))
def test_design_values(name):
    net = circuits.parse_file(NETLISTS / name)
    assert not net.warnings, [str(w) for w in net.warnings]
    # the netlists' expressions are a few operations (lsim = rg²·cg, r1 = 2π·10), in
    # another order than the literals here
    for pname, value in CLOSED_FORMS[name][1].items():
        assert net.param(pname) == pytest.approx(value, rel=4 * EPS), pname


@pytest.mark.ngspice
@pytest.mark.parametrize("name", sorted(CLOSED_FORMS))
def test_ac_matches_closed_form(ngspice, name):
    ac = run(NETLISTS / name, executable=ngspice).ac
    f = ac["frequency"]
    expected = CLOSED_FORMS[name][0](2j * np.pi * f)
    for vec, h in expected.items():
        rel = np.abs(ac[vec] - h) / np.abs(h)
        assert rel.max() <= 1e-6, f"{vec}: max relative error {rel.max():.3g} " \
                                  f"at {f[rel.argmax()]:.4g} Hz"


def _product_ac(name, f):
    """The simulator's direct AC solve of a bundled netlist at ``f`` and its Skeel bound."""
    system = assemble(circuits.parse_file(NETLISTS / name))
    res = ac(system, np.atleast_1d(np.asarray(f, dtype=float)), method="direct")
    return system, res, ac_direct_bound(system, res.freqs, res.x)


def _at(system, res, bound, node):
    row = system.node_row(node)
    return res.x[:, row], bound[:, row]


def test_netlists_have_the_documented_physics():
    """README's statements about each circuit, checked on the simulator's own AC solution
    (not on the closed forms above) to the solve's Skeel bound plus the rounding of the
    design values the netlists compute (a few operations each)."""
    # rlc_bandpass, gyrator_inductor: designed for resonance at f0 = 1 kHz, |H(f0)| = 1; the
    # computed design values shift ω0 by a few eps, which moves |H(f0)| by (Q·δ)²: nothing
    for name, node in (("rlc_bandpass.net", "out"), ("gyrator_inductor.net", "top")):
        system, res, bound = _product_ac(name, 1e3)
        v, e = _at(system, res, bound, node)
        assert abs(abs(v[0]) - 1) <= e[0] + 8 * EPS, name
    # rc_lowpass: fc = 1/(2πRC) = 1 kHz with C printed as 159.15 nF: fc is good to the
    # print's half unit, δ = 0.005/159.15, and |H(1 kHz)| = 1/√2 to δ/2
    system, res, bound = _product_ac("rc_lowpass.net", 1e3)
    v, e = _at(system, res, bound, "out")
    assert abs(np.sqrt(2) * abs(v[0]) - 1) <= 0.5 * 0.005 / 159.15 + np.sqrt(2) * e[0] + 4 * EPS
    # transformer_match: 800 Ω/n² = 50 Ω, matched: the load takes the available power
    # V²/(8·50 Ω) = 2.5 mW for V = 1 V, at every frequency
    system, res, bound = _product_ac("transformer_match.net", [10.0, 1e3, 1e5])
    v, e = _at(system, res, bound, "load")
    p_load = np.abs(v) ** 2 / (2 * 800)
    assert np.all(np.abs(p_load - 1 / (8 * 50)) <= 2 * np.abs(v) * e / (2 * 800) + 4 * EPS * p_load)
    # mass_spring_damper: the transmissibility amplifies at the undamped natural frequency
    fn = np.sqrt(40e3 / 80) / (2 * np.pi)
    system, res, bound = _product_ac("mass_spring_damper.net", fn)
    v, e = _at(system, res, bound, "mass")
    assert abs(v[0]) - e[0] > 1


@pytest.mark.ngspice
def test_gyrator_dc_point_needs_no_shunt(ngspice):
    """With port 2 grounded the gyrator fixes v(top) = 0 and v(g) = rg*V1/rs at DC."""
    text = (NETLISTS / "gyrator_inductor.net").read_text()
    text = text.replace("V1 in 0 dc 0 ac 1", "V1 in 0 dc 1 ac 1").replace(".ac ", ".op\n.ac ")
    op = run(text, cwd=NETLISTS, executable=ngspice).op  # fails on any singular-matrix warning
    rs = 10 * 2 * np.pi * 1e3 * 0.1  # Q * w0 * lsim
    # v(top) is fixed by one equation, the port-2 KCL −gm·v(top) = 0 (cg open): a singleton
    # row, which any elimination (Markowitz's first) solves exactly, so no rounding at all
    # (its Skeel bound |G⁻¹||G||x| is 0)
    assert abs(op["v(top)"][0]) == 0.0
    assert op["v(g)"][0] == pytest.approx(1e3 / rs, rel=1e-9)
