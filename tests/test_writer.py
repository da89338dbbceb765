"""Writers: .net round trips, ngspice decks that run, lcapy text checked against closed forms."""
import dataclasses
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import circuits.elements as el
from circuits import AcSpec, NoiseSpec, OpSpec, PrintSpec, Probe, TranSpec, parse_string
from circuits.netlist import Netlist, Param
from circuits.writer import to_lcapy, to_net, to_ngspice

ROOT = Path(__file__).resolve().parent.parent
LIB = ROOT / "netlists" / "lib" / "twoports.lib"


def key(n: Netlist):
    """What a round trip must preserve (element equality ignores loc, scope, expr)."""
    return (n.title, n.elements, n.instances, n.analyses, n.prints, n.options,
            tuple((p.name, p.value) for p in n.params))


def no_files(n: Netlist):
    """Elements with PWL provenance (the file name) dropped: the points are what count."""
    def strip(e):
        if isinstance(e, el.Source) and isinstance(e.waveform, el.Pwl):
            return dataclasses.replace(e, waveform=dataclasses.replace(e.waveform, file=None))
        return e
    return tuple(strip(e) for e in n.elements)


HIER = f"""Hierarchy, parameters, sources and couplings
.include {LIB}
.param r1=1k fc=2k
.param c1={{1/(2*pi*r1*1k)}}
.param nt = 2 + 1
.subckt rc a b params: r=1 c=1u
R1 a b {{r}}
C1 b 0 {{c}}
.ends rc
.subckt stage in out params: g=2 r=1k
.param rr={{2*r}}
X1 in mid rc r={{rr}} c={{1/(2*pi*rr*1k)}}
E1 out 0 mid 0 {{g}}
L1 mid t 1m ic=1m
L2 t 0 2m ic=1m
K1 L1 L2 0.25
.ends stage
.subckt unused a b
R1 a b 1
.ends unused
V1 in 0 DC 1 AC 1 30 SIN(0 1 1k 1m 10 45)
Xs in s1 stage g={{nt}}
R2 s1 0 {{r1}}
C2 s1 0 {{c1}}
Rcx go cx 1k
Cx cx 0 1n ic=0.5
Rt s1 s2 100
X2 s2 0 p2 0 transformer n={{nt}}
Rl p2 0 50
X3 p2 0 g3 0 gyrator r=1k
Cg g3 0 1u
I1 0 in PULSE(0 1m 1u 2u)
Vp pw 0 PWL(0 0 1m 1 2m 0)
Rp pw 0 1meg
Vn nz 0 TRNOISE(1m 10u 0 0)
Rn nz 0 1k
Vs in sx 0
Rsx sx 0 1k
F1 0 fo Vs 2
Rf fo 0 1k
H1 ho 0 Vs {{r1}}
G1 0 go in 0 1m
Rg go 0 1k
Ra in la 10
La la lb 1m
Lb lb 0 4m
K2 La Lb {{0.5/nt*3}}
.ac dec 10 1 100k
.tran 1u 1m 0.1m 2u uic
.noise v(s1,p2) V1 oct 4 10 10k 2
.op
.print ac vm(s1) vdb(p2,0) vp(go) i(Vs)
.print tran v(s1) i(l.xs.l1)
.print noise onoise inoise
.options reltol=1e-6 method=gear noopiter
.end
"""


@pytest.fixture(scope="module")
def hier() -> Netlist:
    return parse_string(HIER)


# --------------------------------------------------------------------------- .net round trips
def test_round_trip_hierarchy(hier):
    text = to_net(hier)
    again = parse_string(text)
    assert key(again) == key(hier)
    assert to_net(again) == text  # canonical: a fixed point
    assert len(hier.elements) == 35 and len(hier.instances) == 4  # the property is not empty


def test_net_text_keeps_expressions_and_inlines_used_subckts(hier):
    text = to_net(hier)
    lines = text.splitlines()
    assert lines[0] == hier.title and lines[-1] == ".end"
    assert ".param c1={1/(2*pi*r1*1k)}" in lines
    assert ".param nt={2 + 1}" in lines
    assert "R2 s1 0 {r1}" in lines and "C2 s1 0 {c1}" in lines and "Cx cx 0 1n ic=500m" in lines
    assert "Xs in s1 stage g={nt}" in lines and "X2 s2 0 p2 0 transformer n={nt}" in lines
    assert ".include" not in text
    heads = [ln.split()[1] for ln in lines if ln.startswith(".subckt")]
    assert heads == ["transformer", "gyrator", "rc", "stage"]  # not motor, motor_fv, unused
    assert "V1 in 0 DC 1 AC 1 30 SIN(0 1 1k 1m 10 45)" in lines
    assert "I1 0 in PULSE(0 1m 1u 2u)" in lines  # trailing omitted fields stay omitted
    assert "Vn nz 0 TRNOISE(1m 10u 0 0)" in lines


def test_element_order_survives_instances():
    net = parse_string("t\nR1 a 0 1\nX1 a b rc\nR2 b 0 2\n.subckt rc p q\nR1 p q 3\n"
                       "C1 q 0 1u\n.ends\n")
    again = parse_string(to_net(net))
    assert [e.name for e in again.elements] == ["R1", "r.x1.r1", "c.x1.c1", "R2"]


def test_pwl_from_file_is_inlined(tmp_path):
    (tmp_path / "road.txt").write_text("0 0\n1m 2.5\n# comment\n3m -1\n")
    src = tmp_path / "in.net"
    src.write_text("pwl\nV1 a 0 PWL file=road.txt\nR1 a 0 1\n.tran 1u 3m\n")
    from circuits import parse_file
    net = parse_file(src)
    assert net.elements[0].waveform.file is not None
    text = to_net(net)
    assert "file" not in text and "PWL(0 0 1m 2.5 3m -1)" in text
    assert no_files(parse_string(text)) == no_files(net)


def test_long_cards_continue_on_plus_lines():
    pts = " ".join(f"{k}m {k % 7}" for k in range(200))
    total = " + ".join(str(k) for k in range(1, 40))  # one {expression} longer than a line
    net = parse_string(f"long\n.param p={{{total}}}\nV1 a 0 PWL({pts})\nR1 a 0 {{p}}\n")
    text = to_net(net)
    assert any(x.startswith("+ ") for x in text.splitlines())
    assert f".param p={{{total}}}" in text  # braces are never split
    assert max(len(x) for x in text.splitlines() if "{" not in x) <= 100
    assert key(parse_string(text)) == key(net)


def test_pulse_with_a_gap_is_refused():
    net = Netlist("t", (el.VoltageSource("V1", ("a", "0"),
                                         waveform=el.Pulse(0, 1, 0, None, 1e-9)),))
    with pytest.raises(ValueError, match="positional"):
        to_net(net)


# hypothesis: netlists built directly from elements, every float exactly representable
finite = st.floats(allow_nan=False, allow_infinity=False)  # subnormals and 1e308 included
nonzero = finite.filter(lambda x: x != 0)
positive = st.floats(min_value=1e-300, max_value=1e300)
NODES = ["0", "a", "b", "in", "out", "x1.mid", "n_2"]
node = st.sampled_from(NODES)


@st.composite
def waveforms(draw):
    kind = draw(st.sampled_from(["sin", "pulse", "pwl", "trnoise"]))
    if kind == "sin":
        vals = draw(st.lists(finite, min_size=2, max_size=6))
        return el.Sin(*vals)
    if kind == "pulse":
        vals = draw(st.lists(finite, min_size=2, max_size=8))
        if len(vals) > 3:  # a negative rise time is refused (ngspice aborts on it)
            vals[3] = abs(vals[3])
        return el.Pulse(*vals)
    if kind == "trnoise":
        return el.TrNoise(draw(finite), draw(positive))
    times = draw(st.lists(st.floats(0, 1e3), min_size=1, max_size=12, unique=True))
    return el.Pwl(tuple(sorted(times)), tuple(draw(st.lists(finite, min_size=len(times),
                                                            max_size=len(times)))))


@st.composite
def netlists(draw):
    params: list[Param] = []
    for i in range(draw(st.integers(0, 3))):
        if params and draw(st.booleans()):
            params.append(Param(f"p{i}", 2 * params[-1].value, f"2*p{i - 1}"))
        else:
            v = draw(st.floats(-1e300, 1e300, allow_nan=False))
            params.append(Param(f"p{i}", v, repr(v)))
    elements: list[el.Element] = []
    for i, kind in enumerate(draw(st.lists(st.sampled_from("rlcvieg"), min_size=1, max_size=8))):
        name = f"{kind.upper()}{i}"
        n2 = (draw(node), draw(node))
        expr = None
        value = draw(nonzero if kind == "r" else finite)
        if params and draw(st.booleans()):
            p = draw(st.sampled_from(params))
            if kind != "r" or p.value != 0:
                value, expr = p.value, p.name
        if kind in "rlc":
            ic = draw(st.none() | finite) if kind != "r" else None
            cls = el.KINDS[kind]
            kw = {"ic": ic} if kind != "r" else {}
            elements.append(cls(name, n2, value=value, expr=expr, **kw))
        elif kind in "vi":
            ac = draw(st.none() | st.tuples(finite, finite))
            elements.append(el.KINDS[kind](
                name, n2, dc=draw(st.none() | finite), ac_mag=ac[0] if ac else 0.0,
                ac_phase=ac[1] if ac else 0.0, waveform=draw(st.none() | waveforms())))
        else:
            elements.append(el.KINDS[kind](name, n2 + (draw(node), draw(node)), value=value,
                                           expr=expr))
    vs = [e for e in elements if isinstance(e, el.VoltageSource)]
    ls = [e for e in elements if isinstance(e, el.Inductor)]
    if vs:
        ctl = draw(st.sampled_from(vs)).name
        elements.append(el.CCCS("Fx", (draw(node), draw(node)), control=ctl, value=draw(finite)))
        elements.append(el.CCVS("Hx", (draw(node), draw(node)), control=ctl, value=draw(finite)))
    if len(ls) >= 2:
        a, b = draw(st.permutations(ls))[:2]
        elements.append(el.Mutual("Kx", (), inductors=(a.name, b.name),
                                  value=draw(st.floats(0, 1, exclude_min=True)),
                                  inductances=(a.value, b.value)))
    used = sorted({n for e in elements for n in e.nodes})
    analyses = [OpSpec()]
    f1 = draw(positive)
    kind, pts, ratio = (draw(st.sampled_from(["dec", "oct", "lin"])), draw(st.integers(1, 10**6)),
                        draw(st.floats(1, 1e3)))
    if kind == "dec" and math.floor(pts * math.log10(f1 * ratio / f1)) < 1:
        ratio = 100.0  # a dec span needs one step at least (ngspice 39 computes no point)
    analyses.append(AcSpec(kind, pts, f1, f1 * ratio))
    t1 = draw(positive.filter(lambda x: x < 1e290))
    # at most 1e6 output steps (the parser refuses more than 1e7)
    analyses.append(TranSpec(t1 * 10 / draw(st.floats(1, 1e6)), t1 * 10, draw(st.sampled_from([0.0, t1])),
                             draw(st.none() | positive), draw(st.booleans())))
    prints = [PrintSpec("tran", (Probe("v", (draw(st.sampled_from(used)),)),))]
    sources = [e for e in elements if isinstance(e, el.Source)]
    if sources and [n for n in used if n != "0"]:
        out = draw(st.sampled_from([n for n in used if n != "0"]))
        analyses.append(NoiseSpec(out, draw(st.sampled_from(used)), draw(st.sampled_from(sources))
                                  .name, "dec", 5, 1.0, 1e3, draw(st.none() | st.integers(1, 9))))
        prints.append(PrintSpec("noise", (Probe("noise", ("onoise",)),)))
    if vs:
        prints.append(PrintSpec("ac", (Probe("i", (vs[0].key,), "db"),
                                       Probe("v", (used[-1], used[0]), "p"))))
    values = {"reltol": [True, 1e-9, 123.0], "seed": [True, 123.0], "method": [True, "gear", 1e-9]}
    options = tuple((k, draw(st.sampled_from(values[k])))  # numeric options take numbers
                    for k in draw(st.lists(st.sampled_from(sorted(values)), max_size=3)))
    title = draw(st.text("abcXYZ 0123-_(),=", max_size=30))
    return Netlist(title, tuple(elements), params=tuple(params), analyses=tuple(analyses),
                   prints=tuple(prints), options=options)


@pytest.mark.slow
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(netlists())
def test_round_trip_property(net):
    assert key(parse_string(to_net(net))) == key(net)


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-12, 1e12), st.floats(1e-12, 1e12), st.floats(1e-12, 1e12))
def test_round_trip_property_hierarchical(n, r, g):
    text = (f"t\n.include {LIB}\n.param nn={n!r}\n.subckt amp a b params: g=1\n"
            f"G1 b 0 a 0 {{g}}\nR1 b 0 {{1/g}}\n.ends\nV1 a 0 AC 1\nX1 a 0 m 0 transformer "
            f"n={{nn}}\nXg m 0 q 0 gyrator r={r!r}\nXa q o amp g={g!r}\nRo o 0 1\n")
    net = parse_string(text)
    assert key(parse_string(to_net(net))) == key(net)


# --------------------------------------------------------------------------- ngspice
RC_HIER = """RC stage behind a transformer, coupled inductors
.include {lib}
.param r0=1k fc=300 rl=2k n=2 rs=50
.subckt rc a b params: r=1 c=1
R1 a b {{r}}
C1 b 0 {{c}}
.ends
.subckt sec in mid out params: r=1 fc=1 n=1
X1 in mid rc r={{r}} c={{1/(2*pi*r*fc)}}
X2 out 0 mid 0 transformer n={{n}}
.ends
.subckt coupled a b params: l1=1m l2=4m k=0.5
L1 a 0 {{l1}}
L2 b 0 {{l2}}
K1 L1 L2 {{k}}
.ends
V1 in 0 AC 1
X1 in mid out sec r={{r0}} fc={{fc}} n={{n}}
Rl out 0 {{rl}}
Rs in a {{rs}}
X2 a b coupled
Rb b 0 {{rl}}
.ac dec 5 10 100k
.print ac v(out) v(b)
.end
"""


def _oracle(f):
    """Closed forms of RC_HIER: v(out) and v(b) for a 1 V source."""
    s = 2j * np.pi * f
    r0, fc, rl, n, rs = 1e3, 300.0, 2e3, 2.0, 50.0
    c = 1 / (2 * np.pi * r0 * fc)
    zp = (rl / n**2) / (1 + s * c * rl / n**2)   # C || (load seen through the transformer)
    out = n * zp / (r0 + zp)
    l1, l2 = 1e-3, 4e-3
    m = 0.5 * math.sqrt(l1 * l2)
    vb = []
    for sk in np.atleast_1d(s):  # [rs + s l1, s m; s m, s l2 + rl] [i1; i2] = [1; 0], v(b) = -rl i2
        i1, i2 = np.linalg.solve([[rs + sk * l1, sk * m], [sk * m, sk * l2 + rl]], [1, 0])
        vb.append(-rl * i2)
    return out, np.array(vb)


@pytest.mark.ngspice
def test_ngspice_flat_and_hierarchical_agree_with_closed_form(ngspice):
    from analog.ngspice import run
    net = parse_string(RC_HIER.format(lib=LIB))
    flat, hier = to_ngspice(net), to_ngspice(net, flatten=False)
    assert "e.x1.x2.e1 out x1.x2.x mid 0 2" in flat and "f.x1.x2.f1 0 mid v.x1.x2.vsense 2" in flat
    assert "k.x2.k1 l.x2.l1 l.x2.l2 500m" in flat
    assert ".subckt" not in flat and ".param" not in flat and "{" not in flat
    assert ".subckt sec in mid out" in hier and "pi" not in hier.replace("params", "")
    a, b = run(flat, executable=ngspice), run(hier, executable=ngspice)
    f = a.ac["frequency"].real
    out, vb = _oracle(f)
    for res in (a, b):
        np.testing.assert_allclose(res.ac["v(out)"], out, rtol=1e-9)
        np.testing.assert_allclose(res.ac["v(b)"], vb, rtol=1e-9)
    # one set of equations, perhaps numbered differently by ngspice's flattening: each run
    # within the LU rounding bound (Skeel's, on our MNA of the same circuit, ~2e-13)
    from rounding import ac_direct_bound

    from analog.ac import ac
    from analog.mna import assemble
    system = assemble(net)
    x = ac(system, f, method="direct").x
    tol = 2 * ac_direct_bound(system, f, x)[:, system.node_row("out")]
    assert np.all(np.abs(a.ac["v(out)"] - b.ac["v(out)"]) <= tol)


@pytest.mark.ngspice
def test_ngspice_runs_every_card_kind(ngspice, hier, tmp_path):
    from analog.ngspice import run
    for k, deck in enumerate((to_ngspice(hier), to_ngspice(hier, flatten=False))):
        assert ".print noise all" in deck and ".print op" not in deck
        res = run(deck, executable=ngspice)  # raises on any ngspice error line
        assert {p.kind for p in res.plots} >= {"op", "ac", "tran", "noise"}
        # SIN with td = 1 ms: v(in) is the offset (0 V) plus sin(45 deg) before td
        assert res.tran["v(in)"][0].real == pytest.approx(math.sin(math.pi / 4), rel=1e-9)
        # plain 'ngspice -b' (no rawfile) parses and honours every .print card
        path = tmp_path / f"deck{k}.cir"
        path.write_text(deck)
        proc = subprocess.run([ngspice, "-b", str(path)], capture_output=True, text=True,
                              timeout=60, stdin=subprocess.DEVNULL)
        log = proc.stdout + proc.stderr
        assert proc.returncode == 0, log
        assert not re.search(r"error|warning|can't parse", log, re.IGNORECASE), log
        for head in ("vm(s1)", "vdb(p2)", "vs#branch", "l.xs.l1#branch", "onoise_spectrum",
                     "inoise_total"):
            assert re.search(rf"^Index\s.*{re.escape(head)}", log, re.MULTILINE), head


# --------------------------------------------------------------------------- lcapy
@pytest.fixture(scope="module")
def lcapy():
    import lcapy  # a runtime dependency; imported lazily because its import is slow
    return lcapy


def _z_at(expr, freqs):
    """Evaluate an lcapy s-domain expression at s = j 2 pi f."""
    import lcapy
    import sympy
    fn = sympy.lambdify(lcapy.s.sympy, expr.sympy, "numpy")
    return np.array([complex(fn(2j * np.pi * f)) for f in freqs])


FREQS = (10.0, 1234.5, 1e5)
RLC = """RLC network with coupled inductors
.param f=10 gamma=1m n=100 cap={1/(2*pi*1k*1k)}
I1 0 in AC 2 30
R1 in x1.mid {f}
L1 x1.mid out {gamma}
C1 out 0 {cap}
R2 out 0 {n}
Ra in la 10
La la lb 1m
Lb lb 0 4m
K1 La Lb 0.5
"""


def _rlc_oracle(freqs):
    s = 2j * np.pi * np.asarray(freqs)
    c = 1 / (2 * np.pi * 1e6)
    z1 = 10 + s * 1e-3 + 1 / (s * c + 1 / 100)
    z2 = 10 + s * (1e-3 + 4e-3 + 2 * 0.5 * math.sqrt(4e-6))   # Ra + series-aiding pair
    return z1 * z2 / (z1 + z2)


@pytest.mark.slow
def test_lcapy_rlc_impedance_matches_closed_form(lcapy):
    net = parse_string(RLC)
    text = to_lcapy(net)
    assert "x1_mid" in text and "." not in "".join(re.findall(r"x1\S*", text))
    cct = lcapy.Circuit(text)
    np.testing.assert_allclose(_z_at(cct.impedance("in", 0), FREQS), _rlc_oracle(FREQS),
                               rtol=1e-9)
    # I1 0 in AC 2 30 (SPICE) injects 2 A at 30 degrees into 'in': V(in) = 2 e^(j pi/6) Z
    np.testing.assert_allclose(_z_at(cct["in"].V(lcapy.s), FREQS),
                               2 * np.exp(1j * np.pi / 6) * _rlc_oracle(FREQS), rtol=1e-9)

    sym_text, subs = to_lcapy(net, symbolic=True)
    assert subs == {"p_f": 10.0, "p_gamma": 1e-3, "p_n": 100.0, "cap": net.param("cap")}
    assert "{p_f}" in sym_text and "{p_gamma}" in sym_text
    z = lcapy.Circuit(sym_text).impedance("in", 0)
    assert {str(x) for x in z.sympy.free_symbols} == {"s", "p_f", "p_gamma", "p_n", "cap"}
    np.testing.assert_allclose(_z_at(z.subs(subs), FREQS), _rlc_oracle(FREQS), rtol=1e-9)


def test_lcapy_controlled_sources_follow_spice_signs(lcapy):
    net = parse_string("""signs
V1 a 0 DC 2
R1 a 0 1k
I1 0 b DC 1m
RV1 b 0 1k
G1 0 c a 0 1m
Rc c 0 1k
E1 d 0 b 0 3
F1 0 e V1 2
Re e 0 1k
VM1 g h DC 0
H1 h 0 V1 500
Rg g 0 1k
""")
    text = to_lcapy(net)
    assert "R_V1 b 0" in text and "V_M1 g h" in text  # not a potentiometer / voltmeter
    cct = lcapy.Circuit(text)
    assert type(cct.elements["R_V1"]).__name__ == "R"
    # SPICE: i(V1) = -2 mA; v(b) = 1 V; v(c) = 2 V; v(d) = 3 V; v(e) = 2 i(V1) 1k; v(g) = 500 i(V1)
    want = {"b": 1, "c": 2, "d": 3, "e": -4, "g": -1}
    got = {k: float(cct[k].V.dc.sympy) for k in want}
    # lcapy solves in exact rationals: the voltages are these integers, rounded once
    assert got == pytest.approx(want, rel=1e-12)


def test_lcapy_longer_prefixes_match_lcapy_grammar(lcapy):
    from lcapy.grammar import rules

    from circuits import lcapy_writer as writer
    types = {ln.split(":", 1)[1].split(";")[0].split()[0][:-4]
             for ln in rules.splitlines() if ":" in ln and ln.split(":", 1)[1].split()}
    for letter in el.KINDS:
        longer = {t for t in types if t[0] == letter.upper() and len(t) > 1}
        assert longer == set(writer._LCAPY_LONGER.get(letter, ())), letter


COPIES = re.sub(r"\.(subckt|ends) (\w+)", r".\1 \2_copy", LIB.read_text())


@pytest.mark.parametrize("sub,par,lc", [("transformer", "n=3", "TF"), ("gyrator", "r=7", "GY"),
                                        ("motor", "km=9", "TF"), ("motor_fv", "km=16", "GY")])
def test_lcapy_two_ports_equal_their_expansion(lcapy, sub, par, lc):
    zs, vs = [], []
    for name in (sub, sub + "_copy"):
        net = parse_string(f"t\n.include {LIB}\nI1 0 p AC 1\nRs p 0 2\nX1 p 0 q 0 {name} "
                           f"{par}\nRl q 0 5\nCl q 0 1m\n{COPIES}")
        text = to_lcapy(net)
        assert (f"{lc}x1 " in text) == (name == sub)
        cct = lcapy.Circuit(text)
        zs.append(_z_at(cct.impedance("p", 0), FREQS))
        vs.append(_z_at(cct["q"].V(lcapy.s), FREQS))  # AC 1 A into p: transimpedance
    np.testing.assert_allclose(zs[0], zs[1], rtol=1e-9)
    np.testing.assert_allclose(vs[0], vs[1], rtol=1e-9)  # the transfer fixes the sign too


def test_lcapy_keeps_a_redefined_two_port_expanded():
    net = parse_string("t\n.subckt transformer p1 n1 p2 n2 params: n=1\nE1 p1 x p2 n2 {2*n}\n"
                       "Vsense x n1 0\nF1 n2 p2 Vsense {n}\n.ends\nV1 a 0 AC 1\n"
                       "X1 a 0 b 0 transformer\nR1 b 0 1\n")
    text = to_lcapy(net)
    assert "TF" not in text and "E_x1_e1 a x1_x b 0 2.0" in text


# --------------------------------------------------------------------------- hygiene
def test_import_pulls_neither_lcapy_nor_matplotlib():
    code = ("import sys, circuits.writer, circuits.cli\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('lcapy', 'matplotlib', 'sympy', 'networkx', 'analog', 'isd')]\n"
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True)
