"""The diode and switch device groups (analog.nonlinear.diode, .switch).

Operating points against ngspice 39 live, solved by the core's Newton on
``G x + f(x) = B u`` with the groups' own loads, Jacobians and limiting; the Jacobians
against central differences.
"""
import numpy as np
import pytest

from analog.mna import assemble
from analog.ngspice import run
from analog.nonlinear.device import EvalContext, Index, groups_for
from analog.nonlinear.newton import NewtonOptions
from analog.nonlinear.op import context, solve_op
from analog.nonlinear.switch import HYST_OFF, HYST_ON, REALLY_OFF, REALLY_ON
from analog.nonlinear.system import build
from circuits import parse_string

TIGHT = ".options reltol=1e-9 abstol=1e-18 vntol=1e-12\n"


def _setup(text):
    sys = assemble(parse_string(text), sparse=False)
    index = Index(sys.node_row, sys.branch_row, sys.size)
    return sys, groups_for(sys.netlist.elements, index)


def _op(text, temp=None):
    """The operating point by the core's Newton (ngspice's first-iteration junction start,
    pnjlim, the switches' state carried between iterations) at the deck's tolerances; the
    unknowns by name (``v(a)``, ``i(v1)``)."""
    nsys = build(assemble(parse_string(text), sparse=False))
    opts = NewtonOptions.of(nsys.mna.netlist)
    solved = solve_op(nsys, nsys.mna.B @ nsys.mna.dc_vector(), context(nsys.mna, opts, temp),
                      opts)
    return dict(zip(nsys.labels(), solved.x))


def _agree(text):
    ours, ref = _op(text), run(text).op.vectors
    for name, value in ref.items():
        # voltages to rounding of the MNA solve (both Newton iterations converge
        # quadratically far below the tolerances of TIGHT); a source current is the
        # difference of two such voltages over its resistor, V/ΔV ≈ 100 times worse
        rel, tol = (1e-11, 1e-17) if name.startswith("i(") else (1e-13, 1e-14)
        assert ours[name] == pytest.approx(value[0], rel=rel, abs=tol), name
    assert not [n for n in ours if "#" in n and n in ref]  # internal nodes: not in the rawfile


DIODES = """diodes: forward with RS and N, reverse, breakdown, area and m, temp= and dtemp=
V1 a1 0 0.7
R1 a1 b1 10
D1 b1 0 dfw
V2 a2 0 -5
R2 a2 b2 1k
D2 b2 0 drev
V3 a3 0 -20
R3 a3 b3 1k
D3 b3 0 dbrk
V4 a4 0 0.8
R4 a4 b4 10
D4 b4 0 dfw area=3 m=2
V5 a5 0 0.7
R5 a5 b5 100
D5 b5 0 dtmp temp=75
V6 a6 0 0.7
R6 a6 b6 100
D6 b6 0 dtmp dtemp=-30
V7 a7 0 5
R7 a7 b7 1
D7 b7 0 dfw
V8 a8 0 -12
R8 a8 b8 100
D8 b8 0 dsoft
V10 a10 0 -3
D10 a10 b10 dbrk
R10 b10 0 1k
.model dfw D (is=1e-14 rs=5 n=1.2)
.model drev d is=1e-12
.model dbrk d is=1e-13 bv=10 ibv=1m n=1.05
.model dsoft d is=1e-9 bv=8 ibv=1n nbv=2
.model dtmp d is=1e-15 n=1.1 eg=0.69 xti=2 rs=2 tnom=35
""" + TIGHT + ".op\n.end\n"


@pytest.mark.ngspice
def test_diode_operating_points_agree_with_ngspice(ngspice):
    # D7 (5 V on 1 Ohm) converges only through pnjlim; D8's IBV is below IS*BV/vt
    # (ngspice's knee is then BV itself); D10 is reverse-biased against its breakdown
    _agree(DIODES)
    # the circuit temperature moves IS and vt of every diode (.temp)
    warm = DIODES.replace(".op", ".temp 80\n.op")
    ours, ref = _op(warm, temp=80.0), run(warm).op.vectors
    for name in ("v(b1)", "v(b3)", "v(b5)", "v(b6)", "i(v4)"):
        assert ours[name] == pytest.approx(ref[name][0], rel=1e-12), name


def _numeric(fun, x, h=1e-7):
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((fun(x + e) - fun(x - e)) / (2 * h))
    return np.array(cols).T


def _dense(size, rows, cols, vals):
    m = np.zeros((size, size))
    np.add.at(m, (rows, cols), vals)
    return m


@pytest.mark.parametrize("v", [0.65, 0.05, -0.02, -0.5, -9.0, -10.5, 0.45])
def test_diode_jacobians_are_exact(v):
    """Forward, reverse (both sides of −3·vte), breakdown and the depletion charge on
    both sides of FC·VJ (0.45 V): ∂f/∂x and ∂q/∂x against central differences."""
    sys, (g,) = _setup("j\nV1 a 0 1\nR1 a b 1\nD1 b 0 dm area=2\n"
                       ".model dm d is=1e-14 n=1.3 rs=3 bv=10 ibv=1m cjo=2p vj=0.8 m=0.4 "
                       "fc=0.5 tt=10n\n")
    ctx = EvalContext()
    x = np.zeros(sys.size)
    x[sys.node_row("d1#internal")] = v

    def f(y):
        ld = g.load(y, ctx, None)
        return np.bincount(ld.f_rows, ld.f_vals, sys.size)

    def q(y):
        ld = g.load(y, ctx, None)
        return np.bincount(ld.q_rows, ld.q_vals, sys.size)

    ld = g.load(x, ctx, None)
    jf = _dense(sys.size, ld.j_rows, ld.j_cols, ld.j_vals)
    jq = _dense(sys.size, ld.c_rows, ld.c_cols, ld.c_vals)
    # central differences: truncation h²·f''' and rounding eps·|f|/h
    assert jf == pytest.approx(_numeric(f, x, 1e-6), rel=1e-6, abs=1e-12)
    assert jq == pytest.approx(_numeric(q, x, 1e-6), rel=1e-6, abs=1e-21)


def test_depletion_charge_closed_form():
    """Below FC·VJ the charge is VJ·CJO·(1 − (1 − v/VJ)^(1−M))/(1 − M), the integral of
    CJO/(1 − v/VJ)^M from 0; above it the capacitance's linear extension."""
    cjo, vj, m, fc = 2e-12, 0.8, 0.4, 0.5
    sys, (g,) = _setup(f"c\nV1 a 0 1\nD1 a 0 dm\n.model dm d cjo={cjo} vj={vj} m={m} "
                       "tnom=27\n")
    ctx = EvalContext()
    t = g.temps(27.0, 27.0, 1e-3)
    v = np.array([-3.0, 0.0, 0.3, fc * vj, 0.7])
    qv, cv = g.charge(v, t)
    low = v <= fc * vj
    assert qv[low] == pytest.approx(vj * cjo * (1 - (1 - v[low] / vj) ** (1 - m)) / (1 - m),
                                    rel=1e-13)
    assert cv[low] == pytest.approx(cjo / (1 - v[low] / vj) ** m, rel=1e-13)
    c_fc = cjo / (1 - fc) ** m
    slope = cjo * m / (vj * (1 - fc) ** (1 + m))
    assert cv[-1] == pytest.approx(c_fc + slope * (0.7 - fc * vj), rel=1e-13)
    assert ctx.temp == 27.0


SWITCHES = """switches: hysteresis both ways, flags, defaults, W
V9 s 0 1
Vc1 c1 0 1.0
R1 s o1 1k
S1 o1 0 c1 0 shp
S2 o2 0 c1 0 shp on
R2 s o2 1k
S3 o3 0 c1 0 shn
R3 s o3 1k
S4 o4 0 c1 0 shn off
R4 s o4 1k
Vc2 c2 0 1.5
S5 o5 0 c2 0 shp
R5 s o5 1k
Vc3 c3 0 0.5
S6 o6 0 c3 0 shp on
R6 s o6 1k
S7 o7 0 c2 c1 sdef
R7 s o7 1k
S8 o8 0 c1 c2 sdef
R8 s o8 1k
I1 0 w1 0.5m
Vw w1 0 0
W1 o9 0 Vw whp on
R9 s o9 1k
W2 o10 0 Vw whn
R10 s o10 1k
I2 0 w2 1m
Vw2 w2 0 0
W3 o11 0 Vw2 whp
R11 s o11 1k
.model shp sw vt=1 vh=0.3 ron=10 roff=1e5
.model shn sw vt=1 vh=-0.3 ron=10 roff=1e5
.model sdef sw vt=0.2
.model whp csw it=0.5m ih=0.2m ron=10 roff=1e5
.model whn csw it=0.5m ih=-0.2m ron=10 roff=1e5
""" + TIGHT + ".op\n.end\n"


@pytest.mark.ngspice
def test_switch_operating_points_agree_with_ngspice(ngspice):
    # in the band: S with VH > 0 follows its flag, with VH < 0 is on; W is off for
    # IH > 0 and on for IH < 0 whatever its flag; RON = 1, ROFF = 1/gmin by default
    _agree(SWITCHES)


def test_switch_hysteresis_loop():
    """A control swept up and down through VT ± |VH|, each point accepted."""
    sys, (g,) = _setup("h\nVc c 0 0\nS1 o 0 c 0 sp\nS2 o 0 c 0 sn\nR1 o 0 1\n"
                       ".model sp sw vt=1 vh=0.2\n.model sn sw vt=1 vh=-0.2\n")
    ctx = EvalContext()
    sweep = [0.0, 0.9, 1.1, 1.3, 1.1, 0.9, 0.7, 0.9, 1.3]
    state = g.initial_state()
    codes = []
    for v in sweep:
        x = np.zeros(sys.size)
        x[sys.node_row("c")] = v
        state = g.accept(x, ctx, state)
        codes.append(tuple(int(s) for s in state))
    sp, sn = zip(*codes)
    assert sp == (REALLY_OFF, REALLY_OFF, REALLY_OFF, REALLY_ON, REALLY_ON, REALLY_ON,
                  REALLY_OFF, REALLY_OFF, REALLY_ON)
    # VH < 0: entering the band from off turns on, from on turns off, then holds
    assert sn == (REALLY_OFF, HYST_ON, HYST_ON, REALLY_ON, HYST_OFF, HYST_OFF, REALLY_OFF,
                  HYST_ON, REALLY_ON)
    assert g.on(np.array(sn)).tolist() == [False, True, True, True, False, False, False,
                                           True, True]


def test_switch_step_limit_towards_the_band_edge():
    """ngspice's SWtrunc: approaching VT + VH from off at 0.1 V per 1 ms, with 0.6 V to
    go, the next step covers 3/4 of it plus 0.05 V: (0.45 + 0.05)/0.1 · 1 ms."""
    sys, (g,) = _setup("t\nVc c 0 0\nS1 o 0 c 0 sp\nR1 o 0 1\n.model sp sw vt=1 vh=0.2\n")
    x0, x1 = np.zeros(sys.size), np.zeros(sys.size)
    x0[sys.node_row("c")], x1[sys.node_row("c")] = 0.5, 0.6
    state = g.accept(x1, EvalContext(), g.initial_state())
    assert g.max_step(x1, x0, 1e-3, state) == pytest.approx(5e-3, rel=1e-12)
    assert g.max_step(x0, x1, 1e-3, state) == np.inf  # moving away: no limit
