"""Cards and forms of the ngspice 39 manual, each against ngspice 39 run live: ``M=``,
nodes and ports named ``gnd``, ``.ic`` (with and without ``uic``), ``.nodeset``,
``.func``, ``.csparam`` and ``.lib FILE SECTION``.  One deck per construct, every
value of it compared in one run."""
import os
import re

import numpy as np
import pytest

import analog
from analog.ngspice import NgspiceError, run
from circuits import NetlistError, TranSpec, parse_file, parse_string

# SPICE's own print precision is not involved (binary rawfile); an operating point of a
# well-conditioned linear deck agrees to rounding, amplified by the condition number of
# the MNA matrix (resistors within 1e3 of each other: < 1e4)
OP_RTOL = 1e-12


def _op_agrees(text: str, ng_text: str | None = None) -> dict:
    ours = analog.op(parse_string(text))
    ref = run(ng_text or text).op.vectors
    for name, value in ref.items():
        assert ours[name] == pytest.approx(value[0], rel=OP_RTOL, abs=1e-15), name
    return ref


# ----------------------------------------------------------------------------- M=
MULT = """m= on every element that takes it
.param mm=2
V1 1 0 dc 1 ac 1
R1 1 2 1k m=2
C1 2 0 1u m=3
L1 2 3 1m m={mm*2}
R3 3 0 1k
G1 4 0 1 0 1m m=2
R4 4 0 1k
F1 5 0 V1 2 m=3
R5 5 0 1
I1 7 0 dc 1m ac 2m m=2
R7 7 0 1k
X1 1 9 sub m={mm}
R9 9 0 1k
X2 1 10 sub2 m=3
R10 10 0 1k
X3 1 11 sub2
R11 11 0 1k
.subckt sub a b
R1 a b 1k
R2 b 0 1k m=2
C1 b 0 1u
L1 b 0 10m
G1 0 b a 0 1m
.ends
.subckt sub2 a b
X1 a b sub m=7
.ends
.op
.ac dec 4 10 100k
.end
"""


@pytest.mark.ngspice
def test_multiplier_on_r_l_c_g_f_i_and_nested_x_as_ngspice(ngspice):
    # ngspice 39 replaces every m= inside a subcircuit by the top-level instance's m
    # (X2 m=3: the inner X1 m=7 and R2 m=2 are overridden; X3: all are 1)
    net = parse_string(MULT)
    assert sum("replaced by the instance's multiplier" in w.message for w in net.warnings) >= 2
    ng = run(MULT)
    ours = analog.op(net)
    for name, value in ng.op.vectors.items():
        assert ours[name] == pytest.approx(value[0], rel=OP_RTOL, abs=1e-15), name
    ac = analog.ac(net)
    ref = ng.ac.vectors
    assert ac.freqs == pytest.approx(ref["frequency"].real, rel=1e-12)
    for name in ("v(2)", "v(3)", "v(4)", "v(5)", "v(7)", "v(9)", "v(10)", "v(11)", "i(v1)"):
        assert ac[name] == pytest.approx(ref[name], rel=1e-9, abs=1e-15), name


MULT_KEPT = """m= inside subcircuits that no X card multiplies
V1 1 0 1
R0 1 2 1
X1 2 0 t
R8 1 3 1
X2 3 0 p
R9 1 4 1
X3 4 0 q m=3
R10 1 5 1
X4 5 0 q
.subckt t a b
R1 a b 1 m=5
.ends
.subckt p a b
R1 a b 1 m=2
X1 a b q m=2
X2 a b t
.ends
.subckt q a b
R1 a b 1 m=5
.ends
.op
.end
"""


@pytest.mark.ngspice
def test_multiplier_inside_a_subcircuit_stands_unless_an_x_card_multiplies_it(ngspice):
    # ngspice 39 appends the instance's m only to subcircuits some X card with m=
    # instantiates (inp_fix_subckt_multiplier): t and p keep their elements' m= (X1:
    # 0.2 ohm, as Xyce's ISSUE_267/test_a0.cir), q takes its instance's (X3: 1/3, X4: 1,
    # p's inner X1: 1/2 in parallel with p's own 1/2 and t's 1/5)
    net = parse_string(MULT_KEPT)
    ref = _op_agrees(MULT_KEPT)
    assert ref["v(2)"][0] == pytest.approx(0.2 / 1.2, rel=1e-12)
    assert ref["v(3)"][0] == pytest.approx(1 / 9 / (1 + 1 / 9), rel=1e-12)
    assert ref["v(4)"][0] == pytest.approx(0.25, rel=1e-12)
    assert ref["v(5)"][0] == pytest.approx(0.5, rel=1e-12)
    replaced = [w.message for w in net.warnings if "replaced by the instance's" in w.message]
    assert len(replaced) == 3  # q's R1 m=5 under X3 (m=3), X4 (m=1) and p's X1 (m=2)

@pytest.mark.ngspice
@pytest.mark.parametrize("card", ["E1 6 0 1 0 2 m=3", "H1 6 0 V1 2 m=3", "V3 6 0 1 m=2",
                                  "K1 L1 L2 0.5 m=2"])
def test_multiplier_refused_where_ngspice_refuses_it(ngspice, card):
    text = f"m refused\nV1 1 0 1\nR1 1 0 1\nL1 2 0 1\nL2 2 3 1\nR3 3 0 1\nR6 6 0 1\n{card}\n.op\n"
    with pytest.raises(NgspiceError, match=r"unknown parameter \(m\)"):
        run(text)
    with pytest.raises(NetlistError) as info:
        parse_string(text)
    d = info.value.diagnostics[0]
    assert "ngspice 39 takes no m= on a" in d.message and "scale its value instead" in d.message
    assert (d.loc.line, d.loc.col) == (8, card.index("m=") + 1)


# ----------------------------------------------------------------------------- gnd
GND = """nodes and ports named gnd
V1 1 gnd dc 1
R1 1 2 1k
R2 2 GND 1k
X1 1 3 sub
R5 3 1 1k
R6 3 0 1meg
X2 1 5 sub0
R7 5 1 1k
R8 5 0 1meg
X3 1 4 sub2
R4 4 0 1k
.subckt sub a gnd
R1 a gnd 1k
.ends
.subckt sub0 a 0
R1 a 0 2k
.ends
.subckt sub2 a b
R1 a b 1k
R2 b Gnd 3k
.ends
.op
.end
"""


@pytest.mark.ngspice
def test_gnd_is_ground_at_top_level_in_a_port_and_inside_a_subcircuit(ngspice):
    # a port named gnd (or 0) is ground inside: node 3 and node 5 are not connected to
    # the subcircuits, only to R5/R6 and R7/R8 (checked live: v(3) = 1 V·1meg/(1meg+1k))
    net = parse_string(GND)
    assert sum("is ground inside the subcircuit" in w.message for w in net.warnings) == 2
    ref = _op_agrees(GND)
    assert ref["v(3)"][0] == pytest.approx(1e6 / (1e6 + 1e3), rel=1e-12)


# ----------------------------------------------------------------------------- .ic
IC = """.ic with element ic=
V1 1 0 dc 1
R1 1 2 1k
C1 2 0 1u
R2 2 3 2k
C2 3 0 2u ic=0.1
L1 3 4 10m ic=1m
R4 4 0 500
I1 0 5 1m
R5 5 0 1k
C5 5 0 1u
R6 5 6 1k
C6 6 0 1u ic=0.7
.ic v(2)=0.3 v(3)=-0.2
+ v(5)=2 v(6)=0.4
.tran 20u 4m 0 1u{uic}
.options reltol=1e-7 abstol=1e-14 vntol=1e-10
.print tran v(2) v(3) v(4) v(5) v(6)
.end
"""
OUTS = ("v(2)", "v(3)", "v(4)", "v(5)", "v(6)")


@pytest.mark.ngspice
@pytest.mark.parametrize("uic", ["", " uic"])
def test_ic_with_and_without_uic_as_ngspice(ngspice, uic):
    """Without uic: the operating point with the .ic nodes held (element ic= ignored);
    with uic: .ic node voltages, each element's own ic= winning for it."""
    text = IC.format(uic=uic)
    ng = run(text).tran.vectors
    net = parse_string(text)
    t_ref = ng["time"]
    # ngspice's own error under LTE control with reltol=1e-7 (trtol=7): a few 1e-6 of the
    # range; the uic start is a jump (v(4) moves 2 mV in ngspice's first 0.1 us) that its
    # first steps resolve to ~5e-5 of the range
    tol = 5e-6 if not uic else 1e-4
    # ngspice steps at most 1 us (tmax) for its accuracy; here the exact path needs no
    # such limit and the adaptive one controls its own error
    spec = TranSpec(20e-6, 4e-3, uic=bool(uic))
    for method in ("exact", "adaptive"):
        r = analog.tran(net, spec, method=method)
        keep = r.time >= t_ref[0]  # with uic ngspice writes no t = 0 point
        for k in OUTS:
            ref = np.interp(r.time[keep], t_ref, ng[k])
            err = np.abs(r[k][keep] - ref).max() / np.ptp(ng[k])
            assert err < tol, (method, k, err)
    # every integrator starts from the same state: the held nodes, or with uic the
    # .ic values where no element ic= overrides them (C2's 0.1 V; v(4) = 500 Ω·i(L1) is
    # no state, so the integrators' t = 0 row need not show L1's ic=)
    start = {"": (0.3, -0.2, 2.0, 0.4), " uic": (0.3, 0.1, 2.0, 0.7)}[uic]
    first = TranSpec(20e-6, 100e-6, uic=bool(uic))
    for method in ("exact", "trap", "gear2", "trbdf2", "adaptive"):
        r = analog.tran(net, first, method=method)
        assert [r[k][0] for k in ("v(2)", "v(3)", "v(5)", "v(6)")] == pytest.approx(
            start, rel=1e-9, abs=1e-12), method
    if uic:
        assert analog.tran(net, first, method="exact")["v(4)"][0] == pytest.approx(0.5, rel=1e-9)


@pytest.mark.ngspice
def test_ic_on_a_node_driven_by_a_source_follows_ngspice_penalty(ngspice):
    # ngspice 39 cannot clear a branch current from the node's row: it adds 1e10 S, so
    # the source wins (v(1) = 1 V) and the .ic is absorbed by a -5e9 A current at t = 0
    text = ("ic on a source node\nV1 1 0 1\nR1 1 2 1k\nC1 2 0 1u\n.ic v(1)=0.5\n"
            ".tran 1u 10u\n.print tran v(1) v(2)\n")
    ref = run(text).tran.vectors
    for method in ("exact", "trap", "adaptive"):
        r = analog.tran(parse_string(text), method=method)
        for k in ("v(1)", "v(2)"):
            assert r[k] == pytest.approx(np.interp(r.time, ref["time"], ref[k]), rel=1e-12)


@pytest.mark.ngspice
@pytest.mark.parametrize("text", [
    # the held node's row holds the inductor's current: ngspice adds 1e10 S there
    "ic through an inductor\nV1 1 0 1\nR1 1 2 1\nL1 2 3 1u\nR2 3 0 1\nV2 4 0 2\nR4 4 0 1k\n"
    ".ic v(3)=0.9\n.tran 0.5u 5u\n.print tran i(v1) i(v2) i(l1) v(2) v(3)\n",
    # the held node is a source's: its current absorbs 1e10·(0.5 − 1) = −5e9 A
    "ic on a source node\nV1 1 0 1\nR1 1 2 1k\nC1 2 0 1u\n.ic v(1)=0.5\n"
    ".tran 1u 10u\n.print tran i(v1) v(1) v(2)\n"])
def test_the_first_point_is_ngspices_held_operating_point_source_currents_included(ngspice,
                                                                                    text):
    """At t = 0 ngspice 39 writes the operating point with the .ic nodes held, every
    unknown of it; the transient then integrates from the states (a source's current is
    recomputed, not carried)."""
    ref = run(text).tran.vectors
    net = parse_string(text)
    names = [k for k in ref if k != "time"]
    for method in ("exact", "trap", "gear2", "adaptive"):
        r = analog.tran(net, method=method, probes=names)
        for k in names:
            assert r[k][0] == pytest.approx(ref[k][0].real, rel=1e-9, abs=1e-12), (method, k)


IC_SUB = """.ic inside a subcircuit: per instance, local node names
V1 1 0 1
X1 1 2 sub
X2 1 3 sub
.subckt sub a b
R1 a n 1k
C1 n 0 1u
R2 n b 1k
.ic v(n)=0.7 v(b)=0.1
.ends
R3 2 0 1k
R4 3 0 2k
C4 3 0 2u
.tran 10u 1m 0 1u
.options reltol=1e-7 abstol=1e-14 vntol=1e-10
.print tran v(x1.n) v(2) v(x2.n) v(3)
.end
"""


@pytest.mark.ngspice
def test_ic_inside_a_subcircuit_holds_each_instance_node(ngspice):
    net = parse_string(IC_SUB)
    assert dict(net.ic) == {"x1.n": 0.7, "2": 0.1, "x2.n": 0.7, "3": 0.1}
    ng = run(IC_SUB).tran.vectors
    r = analog.tran(net, TranSpec(10e-6, 1e-3), method="exact")
    for k in ("v(x1.n)", "v(2)", "v(x2.n)", "v(3)"):
        ref = np.interp(r.time, ng["time"], ng[k])
        assert np.abs(r[k] - ref).max() < 5e-6 * np.ptp(ng[k]), k  # as in the .ic test


# ----------------------------------------------------------------------------- .nodeset
NODESET = """nodeset changes nothing in a linear circuit
V1 1 0 dc 1
R1 1 2 1k
R2 2 0 3k
C1 2 0 1u
.nodeset v(2)=0.1 v(1)=5
.op
.end
"""


@pytest.mark.ngspice
def test_nodeset_is_accepted_and_changes_no_answer(ngspice):
    net = parse_string(NODESET)
    assert net.nodeset == (("2", 0.1), ("1", 5.0))
    ref = _op_agrees(NODESET)
    assert ref["v(2)"][0] == pytest.approx(0.75, rel=1e-12)  # the unique solution


# ----------------------------------------------------------------------------- .func
FUNC = """user functions
.func sq(x) = {x*x}
.func hyp(a, b) {sqrt(sq(a) + sq(b))}
.func twice(x) 2*x
.func par(r1, r2) = {r1*r2/(r1+r2)}
.func k0() {7}
.param r1={hyp(3, 4)*1k} r2={par(2k, twice(1k))}
V1 1 0 {twice(0.5)}
R1 1 2 {r1}
R2 2 0 {sq(2)*1k}
R3 2 3 {r2}
R4 3 0 {par(r1, sq(3)*100)}
X1 3 4 sub
R5 4 0 {sq(30)+k0()}
.subckt sub a b
.func sq(x) = {x*x*x}
.func g(y) {sq(y)+1k}
R1 a b {g(10)}
.ends
.op
.end
"""


@pytest.mark.ngspice
def test_func_nested_in_param_and_element_values(ngspice):
    net = parse_string(FUNC)
    assert net.param("r1") == 5000.0 and net.param("r2") == 1000.0
    assert "par(" not in net.element("R4").expr  # the expansion, readable by any consumer
    assert "par(" not in dict((p.name, p.expr) for p in net.params)["r2"]
    # a body's .func is local to it (sq is a cube there) and shadows the file's
    assert net.element("R.X1.R1").value == 2000.0 and net.element("R5").value == 907.0
    _op_agrees(FUNC)


# ----------------------------------------------------------------------------- .csparam
CSPARAM = """csparam
.param r1=1k
.csparam rr={2*r1} q=5
V1 1 0 1
R1 1 2 {r1}
R2 2 0 1k
.op
.end
"""


@pytest.mark.ngspice
def test_csparam_is_evaluated_but_not_a_netlist_parameter(ngspice):
    _op_agrees(CSPARAM)
    # ngspice 39: '.csparam' values exist for the control language only
    used = CSPARAM.replace("R2 2 0 1k", "R2 2 0 {rr}")
    with pytest.raises(NgspiceError, match="Undefined parameter"):
        run(used)
    with pytest.raises(NetlistError, match="undefined parameter 'rr'"):
        parse_string(used)
    broken = CSPARAM.replace("{2*r1}", "{2*zz}")
    with pytest.raises(NgspiceError):
        run(broken)
    with pytest.raises(NetlistError, match="parameter 'rr': undefined parameter 'zz'"):
        parse_string(broken)


# ----------------------------------------------------------------------------- .lib
MODELS = """* a library with sections
.lib tt
.param rv=1k
.subckt rr a b
R1 a b {rv}
.ends
.lib 'other.lib' common
.endl tt
.lib FF
.param rv=500
.subckt rr a b
R1 a b {rv}
.ends
.endl
"""
OTHER = "* second library\n.lib common\nR9 n9 0 3k\n.endl\n"
MAIN = """lib test
.lib 'sub/models.lib' {sec}
V1 1 0 1
X1 1 2 rr
R2 2 0 1k
V9 n9 0 1
.op
.end
"""


@pytest.fixture
def libdir(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "models.lib").write_text(MODELS)
    (tmp_path / "sub" / "other.lib").write_text(OTHER)
    (tmp_path / "elsewhere").mkdir()
    return tmp_path


@pytest.mark.ngspice
@pytest.mark.parametrize("sec", ["tt", "ff", "tt-cwd"])
def test_lib_section_nested_and_relative_to_its_file(ngspice, libdir, sec, monkeypatch):
    if sec == "tt-cwd":  # ngspice 39 looks in the working directory first: 1 mA in V9
        (libdir / "elsewhere" / "other.lib").write_text(OTHER.replace("3k", "1k"))
        sec = "tt"
    main = libdir / "main.cir"
    main.write_text(MAIN.format(sec=sec))
    if sec == "ff":  # the ff section has no R9: give n9 its load here
        main.write_text(MAIN.format(sec=sec).replace("V9 n9 0 1", "V9 n9 0 1\nR9 n9 0 3k"))
    # ngspice resolves the nested 'other.lib' next to models.lib, not in the working dir
    monkeypatch.chdir(libdir / "elsewhere")
    ref = run(os.fspath(main), cwd=libdir / "elsewhere").op.vectors
    net = parse_file(main)
    assert any(f.endswith("models.lib") for f in net.files)
    ours = analog.op(net)
    for name, value in ref.items():
        assert ours[name] == pytest.approx(value[0], rel=OP_RTOL, abs=1e-15), name
    assert ref["v(2)"][0] == pytest.approx({"tt": 0.5, "ff": 2 / 3}[sec], rel=1e-12)
    cwd_copy = (libdir / "elsewhere" / "other.lib").exists()
    assert ref["i(v9)"][0] == pytest.approx(-1e-3 if cwd_copy else -1 / 3e3, rel=1e-12)


@pytest.mark.ngspice
def test_lib_errors_as_ngspice_refuses(ngspice, libdir):
    cases = {
        ".lib 'sub/models.lib' xx": ("section definition xx not found",
                                     r"library file 'sub/models.lib' has no section 'xx' "
                                     r"\(its sections: ff, tt\)", 2, 23),
        ".lib sub/models.lib": (None, r"'\.lib sub/models\.lib' names a file but no section: "
                                r"write \.lib sub/models\.lib SECTION \(its sections: ff, tt\)",
                                2, 6),
        ".include sub/models.lib": ("unimplemented control card",
                                    r"'\.lib tt' defines a library section, which only a file "
                                    r"read by '\.lib FILE SECTION' may hold", 2, 1),
        ".lib nofile.lib tt": ("nofile.lib", r"cannot read library file 'nofile\.lib'", 2, 6),
    }
    for card, (ng_msg, pattern, line, col) in cases.items():
        main = libdir / "bad.cir"
        main.write_text(MAIN.format(sec="tt").replace(".lib 'sub/models.lib' tt", card))
        if ng_msg is not None:
            with pytest.raises(NgspiceError):
                run(os.fspath(main))
        with pytest.raises(NetlistError) as info:
            parse_file(main)
        d = info.value.diagnostics[0]
        assert re.search(pattern, d.message), (card, d.message)
        assert (d.loc.line, d.loc.col) == (line, col), (card, d.format())


# ----------------------------------------------------------------------------- .sp noise
SP_NOISE = """noisy two-port between 50 and 75 ohm ports
V1 in 0 dc 0 ac 1 portnum 1 z0 50
V2 out 0 dc 0 ac 1 portnum 2 z0 75
R1 in m 20
L1 m n 100n
C1 n 0 40p
R2 n 0 1k
L2 n out 100n
R3 out 0 5k
.sp lin 7 1meg 200meg 1
.end
"""
SP3_NOISE = """three ports on a resistive star: CY only
V1 a 0 dc 0 ac 1 portnum 1 z0 50
V2 b 0 dc 0 ac 1 portnum 2 z0 75
V3 c 0 dc 0 ac 1 portnum 3 z0 25
R1 a s 20
R2 b s 30
R3 c s 10
C1 s 0 1n
R4 s 0 200
.sp dec 3 1meg 1g 1
.end
"""
#: ngspice 39's CONSTboltz [J/K] (CODATA 2014); the noise sources here use the exact SI
#: value, so ngspice's CY is this much smaller, exactly
NGSPICE_BOLTZMANN = 1.38064852e-23


@pytest.mark.ngspice
@pytest.mark.parametrize("deck", [SP_NOISE, SP3_NOISE], ids=["two_port", "three_ports"])
def test_sp_noise_flag_writes_ngspice_39_noise_vectors(ngspice, deck):
    from analog.sp import sp
    from circuits.elements import BOLTZMANN

    res = sp(parse_string(deck))
    ref = run(deck).plot("sp").vectors
    ours = res.vectors()
    noise = [n for n in ours if n.startswith("CY_") or n in ("NF", "Sopt", "NFmin", "Rn")]
    assert {f"v({n.lower()})" for n in noise} == {n for n in ref if n.startswith(
        ("v(cy_", "v(nf", "v(sopt", "v(rn"))}
    assert len(noise) == (4 + 4 if "two-port" in deck else 9)
    for name in noise:
        want = ref[f"v({name.lower()})"]
        if name.startswith("CY_"):
            want = want * (BOLTZMANN / NGSPICE_BOLTZMANN)
        # sums of a few products of well-conditioned solves: rounding, ×1e3 for the
        # cancellations in Ycor and Gu
        assert ours[name] == pytest.approx(want, rel=1e-11, abs=1e-36), name
