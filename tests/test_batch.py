"""Batched MNA stamping, exact structure-based reduction and stationary variances
(analog.batch, analog.reduction, analog.lyapunov) against the one-design path.

Oracle: for every design separately, the netlist with scalar element values through
``state_space(assemble(net))`` (generalized Schur) and ``stationary`` (Bartels–Stewart):
another reduction and another Lyapunov solver.  Second methods: the spring force for
an integrated relative velocity, finite differences for complex-step derivatives, an
equivalent single spring for two parallel springs.

Tolerances between the two paths are the sum of two rounding scales, both computed
from the data (see :func:`_tolerance`).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from oracles import psd_variance
from rounding import EPS, lu_solve_bound

from analog.batch import BatchAssembler, assemble_batch
from analog.errors import SingularCircuitError
from analog.lyapunov import (
    cascade_variances,
    dc_gain_vanishes,
    output_systems,
    variances,
    weighted_gradient,
)
from analog.mna import assemble
from analog.reduction import Reducer, reduce_driven
from analog.statespace import state_space
from analog.stochastic import ShapingFilter, stationary
from circuits import Probe, parse_file, parse_string
from circuits.elements import Mutual

NETLISTS = Path(__file__).resolve().parent.parent / "netlists"


# --------------------------------------------------------------------------- filters
def lowpass2(f: float, zeta: float = 0.4, psd: float = 0.7) -> ShapingFilter:
    """Second-order low-pass, u = x1: C B = 0, so u' carries no white noise (u'' does)."""
    w = 2 * np.pi * f
    return ShapingFilter(np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]]),
                         np.array([[0.0], [w * w]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)), psd)


def lowpass3(f: float, zeta: float = 0.3, psd: float = 0.05) -> ShapingFilter:
    """First-order pole at 2w into a second-order section: u'' carries no white noise, as
    an index-2 circuit needs for the rates behind an inerter across the source."""
    w = 2 * np.pi * f
    A = np.array([[-2 * w, 0.0, 0.0], [0.0, 0.0, 1.0], [w * w, -w * w, -2 * zeta * w]])
    return ShapingFilter(A, np.array([[2 * w], [0.0], [0.0]]), np.array([[0.0, 1.0, 0.0]]),
                         np.zeros((1, 1)), psd)


def feedthrough(f: float, d: float = 0.5, psd: float = 1.3) -> ShapingFilter:
    """One state and D ≠ 0: white noise reaches the source directly."""
    w = 2 * np.pi * f
    return ShapingFilter(np.array([[-w]]), np.array([[w]]), np.array([[2.0]]), np.array([[d]]), psd)


FILTERS = {"lp2": lowpass2, "lp3": lowpass3, "feed": feedthrough}


# --------------------------------------------------------------------------- circuits
@dataclass(frozen=True)
class Case:
    source: str
    varying: tuple[str, ...]
    zero: str            # a capacitor set to exactly 0 in the last design: another structure
    probes: tuple[str, ...]
    freq: float          # filter corner [Hz], near the circuit's own modes
    filters: tuple[str, ...]
    text: str = ""
    file: str = ""
    spread: float = 0.4  # element values × exp(U(-spread, spread))

    def netlist(self):
        return parse_file(NETLISTS / self.file) if self.file else parse_string(self.text)


CASES = {
    "rc_ladder": Case("V1", ("r1", "c2", "r3"), "c2", ("v(c)", "v(a)", "i(V1)", "v(a,b)"), 60,
                      ("lp2", "feed"), text="""RC ladder driven through a resistor (index 1)
V1 in 0 dc 0
R1 in a 1k
C1 a 0 1u
R2 a b 2k
C2 b 0 2u
R3 b c 500
C3 c 0 1u
.end
"""),
    "v_across_c": Case("V1", ("c1", "r1", "c2"), "c1", ("v(b)", "i(V1)", "v(a,b)"), 100,
                       ("lp2", "lp3"), text="""a voltage source directly across a capacitor (index 2)
V1 a 0 dc 0
C1 a 0 1u
R1 a b 1k
C2 b 0 1u
R2 b 0 3k
.end
"""),
    "inerter_mass": Case("Vb", ("cb", "cm", "lk", "rc"), "cm",
                         ("v(m)", "i(Vb)", "i(Lk)", "v(base,m)"), 3, ("lp2", "lp3"),
                         text="""velocity source, inerter, mass (a V-C loop, index 2)
Vb base 0 dc 0
Cb base m 50
Cm m 0 20
Lk m 0 {1/20000}
Rc m 0 {1/800}
.end
"""),
    "floating_inerter": Case("Vb", ("r1", "cb", "r2", "lk", "cm"), "cm",
                             ("v(m)", "v(a,b)", "i(Vb)", "v(a)"), 3, ("lp2", "lp3"),
                             text="""inerter between two massless nodes, dampers in series
Vb base 0 dc 0
R1 base a {1/500}
Cb a b 40
R2 b m {1/900}
Cm m 0 20
Lk m 0 {1/15000}
.end
"""),
    "controlled": Case("V1", ("c1", "e1", "g1", "f1", "h1", "l1", "k1", "c2"), "c2",
                       ("v(f)", "v(k)", "i(Vs)", "i(L2)", "v(c)"), 150, ("lp2", "feed"),
                       spread=0.25, text="""E, G, F, H sources and coupled inductors
V1 in 0 dc 0
R1 in a 1k
C1 a 0 1u
E1 b 0 a 0 2
R2 b c 200
C2 c 0 1u
G1 0 d c 0 1m
R3 d e 1k
C3 d 0 5u
Vs e 0 0
F1 0 f Vs 2
Rf f 0 500
Cf f 0 1u
H1 g 0 Vs 500
Rg g h 50
L1 h 0 0.1
L2 k 0 0.2
Rk k 0 2k
K1 L1 L2 0.6
.end
"""),
    "seat_isd_network": Case("Vbase", ("lk1", "cb0", "rc11", "lk11", "rc33", "rc22", "cb1"), "cb0",
                             ("v(seat)", "v(xh.head)", "i(Lk1)", "v(base,seat)", "i(Vbase)"), 2,
                             ("lp2", "lp3"), file="seat_isd_network.net"),
    "seat_mechatronic": Case("Vbase", ("lk1", "cb0", "re1", "le", "re2", "ce"), "cb0",
                             ("v(seat)", "v(xh.head)", "i(Lk1)", "v(e)", "i(Vbase)"), 2,
                             ("lp2", "lp3"), file="seat_mechatronic.net"),
    "vehicle_seat_coupled_isd": Case("Vroad", ("lk1", "cb0", "rc11", "lk11", "cb1", "cms", "cmu"),
                                     "cmu", ("v(seat)", "v(xh.head)", "v(body)", "i(Lk1)",
                                             "v(body,seat)"), 2, ("lp2", "feed"),
                                     file="vehicle_seat_coupled_isd.net"),
}


def random_values(net, case: Case, n: int, seed: int) -> dict[str, np.ndarray]:
    """n random designs around the netlist's values, then one with ``case.zero`` = 0."""
    rng = np.random.default_rng(seed)
    vals = {}
    for key in case.varying:
        v = net.element(key).value * np.exp(rng.uniform(-case.spread, case.spread, n + 1))
        vals[key] = v
    vals[case.zero][-1] = 0.0
    return vals


def with_values(net, vals: dict[str, np.ndarray], k: int | None = None):
    """The netlist's elements with the designs' values (all, or design k as scalars);
    a coupling follows the values of its inductors."""
    pick = (lambda v: v) if k is None else (lambda v: float(v[k]))
    out = [dataclasses.replace(e, value=pick(vals[e.key])) if e.key in vals else e
           for e in net.elements]
    values = {e.key: getattr(e, "value", None) for e in out}
    return tuple(dataclasses.replace(e, inductances=tuple(values[i.lower()] for i in e.inductors))
                 if isinstance(e, Mutual) else e for e in out)


def one_design(net, vals, k):
    return state_space(assemble(dataclasses.replace(net, elements=with_values(net, vals, k))))


# --------------------------------------------------------------------------- tolerances
def modal_scale(A, B, C, q, psd):
    """Relative rounding scale of the batched variance of each output row.

    ``cascade_variances`` sums modal terms of the filter block and of the circuit block;
    rounding is relative to the sum of their magnitudes, not to the (possibly cancelled)
    result, and the eigenvector bases amplify it by their condition number:
    ``n·κ(V)·Σ|c̃_i||P̃_ij||c̃_j| / var`` (P̃: the covariance in the block-modal bases)."""
    P = sla.solve_continuous_lyapunov(A, -0.5 * psd * (B @ B.T))
    var = np.einsum("pi,ij,pj->p", C, P, C)
    Vf, Vs = np.linalg.eig(A[:q, :q])[1], np.linalg.eig(A[q:, q:])[1]
    Vfi, Vsi = np.linalg.inv(Vf), np.linalg.inv(Vs)
    kappa = max(np.linalg.cond(Vf), np.linalg.cond(Vs))
    cf, cs = np.abs(C[:, :q] @ Vf), np.abs(C[:, q:] @ Vs)
    zff = np.abs(Vfi @ P[:q, :q] @ Vfi.T)
    zsf = np.abs(Vsi @ P[q:, :q] @ Vfi.T)
    zss = np.abs(Vsi @ P[q:, q:] @ Vsi.T)
    total = (np.einsum("pi,ij,pj->p", cf, zff, cf) + 2 * np.einsum("pi,ij,pj->p", cs, zsf, cf)
             + np.einsum("pi,ij,pj->p", cs, zss, cs))
    return A.shape[0] * kappa * total / var


def reference(ss, source, filt, row, derivative):
    """``stationary`` for one output row: (variance, error estimate), or None where it
    refuses (white noise in the output, or not asymptotically stable).

    The error estimate is one step of iterative refinement: the residual of the
    computed covariance, solved once more, gives the first-order correction."""
    try:
        st = stationary(ss, source, filt, row, derivative=derivative)
    except ValueError:
        return None
    Q = 0.5 * filt.psd * (st.B @ st.B.T)
    R = st.A @ st.covariance + st.covariance @ st.A.T + Q
    correction = (st.C @ sla.solve_continuous_lyapunov(st.A, -R) @ st.C.T)[0, 0]
    return st.variance[0], abs(correction)


def tolerance(scale, var, correction):
    """Relative tolerance between the two paths: 64·eps·(modal scale) for the batched one
    (it also covers the reductions, whose backward errors are eps-relative perturbations of
    the matrices and move the variance through the same modal sums) plus 4× the
    reference's refinement correction (a first-order estimate of its Bartels–Stewart
    error, which for the vehicle chains is ~1e-8, far above the batched path's)."""
    return 64 * EPS * scale + 4 * correction / var


def integral_tolerance(A, B, C, q, cP, psd):
    """Relative rounding scale between an integral row (``C[0] = c·A⁻¹``) and a value row
    (``C[1]``) of one system: both modal scales, plus the LU solve of ``Aᵀ x = (c P)ᵀ``
    (componentwise bound δx), which moves the variance by at most ``2|δx||P||x|ᵀ``."""
    scale = modal_scale(A, B, C, q, psd)
    dx = lu_solve_bound(A.T, np.linalg.solve(A.T, cP))
    P = sla.solve_continuous_lyapunov(A, -0.5 * psd * (B @ B.T))
    lu = 2 * (dx @ np.abs(P) @ np.abs(C[0])) / (C[0] @ P @ C[0])
    return 64 * EPS * (scale[0] + scale[1]) + lu


# --------------------------------------------------------------------------- 1. variances
PAIRS = [(name, f) for name, c in CASES.items() for f in c.filters]


@pytest.mark.slow
@pytest.mark.parametrize("name,fname", PAIRS, ids=[f"{n}-{f}" for n, f in PAIRS])
def test_batched_variances_equal_the_one_design_path(name, fname):
    """Five random designs and one with a capacitor of exactly 0 (its own structure group):
    value and rate variances equal ``stationary`` per design, and both paths agree on which
    outputs have no finite variance (white noise in the output or its derivative)."""
    case = CASES[name]
    net = case.netlist()
    vals = random_values(net, case, 5, seed=5)
    N = 6
    filt = FILTERS[fname](case.freq)
    batch = BatchAssembler(net, vals)(with_values(net, vals), N)
    assert batch.G.shape == (N, batch.size, batch.size)
    bss = Reducer(case.source, filt)(batch)
    assert bss.valid.all()
    # the design with a zero capacitor has a structure of its own
    alone = [g[0] for g in bss.groups if N - 1 in g[0]]
    assert len(alone) == 1 and list(alone[0]) == [N - 1]
    L = batch.output_matrix(list(case.probes))
    q = filt.A.shape[0]
    refs = [one_design(net, vals, k) for k in range(N)]
    oracle: dict = {}
    for kind in ("value", "rate"):
        kinds = [kind] * len(case.probes)
        var = variances(bss, L, kinds)
        systems, _ = output_systems(bss, L, kinds)
        compared = 0
        for idx, A, B, C in systems:
            for j, k in enumerate(idx):
                scale = None
                for i, probe in enumerate(case.probes):
                    ref = reference(refs[k], case.source, filt, L[[i]], kind == "rate")
                    assert (ref is None) == np.isnan(var[k, i]), (kind, k, probe, var[k, i], ref)
                    if ref is None:
                        continue
                    if scale is None:
                        scale = modal_scale(A[j], B[j], C[j], q, filt.psd)
                    if case.file and case.file.startswith("vehicle"):
                        # the one-design reduction of the vehicle chain is the weaker path
                        # (~1e-9, depending on the BLAS kernel): the frequency integral of
                        # direct MNA solves is the oracle there, converged to `err`
                        if (k, kind) not in oracle:
                            net_k = dataclasses.replace(net, elements=with_values(net, vals, k))
                            oracle[k, kind] = psd_variance(net_k, case.source, filt,
                                                           list(case.probes), kind)
                        v, err = oracle[k, kind][0][i], oracle[k, kind][1][i]
                        ref = (v, err * v)
                    tol = tolerance(scale[i], *ref)
                    assert tol < 1e-6, (kind, k, probe, tol)  # the bound has teeth
                    assert abs(var[k, i] - ref[0]) <= tol * ref[0], (kind, k, probe, var[k, i], ref)
                    compared += 1
        assert compared > 0
        if fname == "lp2" and kind == "value":
            assert compared == N * len(case.probes)


def test_index_2_with_white_noise_on_the_source_is_invalid_not_wrong():
    """White noise straight onto a source across an inerter: the constrained states follow
    the noise, so those designs are marked invalid (NaN); the design without the V–C loop
    (a massless node) is reduced and equals the one-design path."""
    case = CASES["inerter_mass"]
    net = case.netlist()
    vals = random_values(net, case, 3, seed=2)
    filt = feedthrough(case.freq)
    batch = assemble_batch(net, with_values(net, vals))
    bss = reduce_driven(batch, case.source, filt)
    assert bss.valid.tolist() == [False, False, False, True]
    L = batch.output_matrix(["i(Lk)", "v(base,m)"])
    var = variances(bss, L, ["value", "value"])
    assert np.isnan(var[:3]).all()
    (idx, A, B, C), = output_systems(bss, L, ["value", "value"])[0]
    assert idx.tolist() == [3]
    scale = modal_scale(A[0], B[0], C[0], 1, filt.psd)
    ss = one_design(net, vals, 3)
    for i in range(2):
        want, corr = reference(ss, case.source, filt, L[[i]], False)
        assert abs(var[3, i] - want) <= tolerance(scale[i], want, corr) * want


# --------------------------------------------------------------------------- 2. integrals
SPRING_CASES = {
    "seat_isd_network": ("v(base,seat)", "i(Lk1)", "lk1"),
    "spring_damper": ("v(base,m)", "i(Lk)", "lk"),
}
SPRING_DAMPER = """mass on a spring and a damper from the base
Vb base 0 dc 0
Lk base m {1/8000}
Rc base m {1/600}
Cm m 0 30
.end
"""


@pytest.mark.parametrize("name", list(SPRING_CASES))
def test_integrated_relative_velocity_across_a_spring_is_the_spring_force_over_k(name):
    """RMS ∫(v(a) − v(b)) dt = RMS(i(L))·L = RMS(spring force)/k: the integral row c·A⁻¹
    against the spring's branch current, in one batch and against the one-design path."""
    pair, force, spring = SPRING_CASES[name]
    if name == "seat_isd_network":
        net, source, filt = CASES[name].netlist(), "Vbase", lowpass2(2)
        keys = ("lk1", "cb0", "cb1", "lk11")
    else:
        net, source, filt = parse_string(SPRING_DAMPER), "Vb", lowpass2(2)
        keys = ("lk", "rc", "cm")
    rng = np.random.default_rng(11)
    vals = {k: net.element(k).value * np.exp(rng.uniform(-0.4, 0.4, 5)) for k in keys}
    batch = BatchAssembler(net, keys)(with_values(net, vals), 5)
    bss = Reducer(source, filt)(batch)
    L = batch.output_matrix([pair, force])
    kinds = ["integral", "value"]
    var = variances(bss, L, kinds)
    systems, finite = output_systems(bss, L, kinds)
    assert finite.all()
    q = filt.A.shape[0]
    Lz = np.hstack([np.zeros((2, q)), L])
    for g, (idx, A, B, C) in zip(bss.groups, systems):
        for j, k in enumerate(idx):
            tol = integral_tolerance(A[j], B[j], C[j], q, Lz[0] @ g[3][j], filt.psd)
            lk = vals[spring][k]
            assert tol < 1e-9
            assert abs(var[k, 0] - var[k, 1] * lk ** 2) <= tol * var[k, 0]
            want, corr = reference(one_design(net, vals, k), source, filt, L[[1]], False)
            assert abs(var[k, 0] - want * lk ** 2) <= (tol + 4 * corr / want) * var[k, 0]


def test_integral_without_a_restoring_spring_is_not_finite():
    """A mass between two dampers (base and ground): v(base, m) has a DC gain c_g/(c_b + c_g),
    so its integral drifts: finite False, NaN.  With a spring from the base it is finite;
    absolute displacements of the seat netlist (v(seat), v(base)) drift too."""
    cb, cg = 600.0, 250.0
    text = f"""mass between two dampers
Vb base 0 dc 0
Rb base m {{1/{cb}}}
Rg m 0 {{1/{cg}}}
Cm m 0 30
.end
"""
    filt = lowpass2(2)
    net = parse_string(text)
    system = assemble(net)
    # the DC gain from the MNA at s = 0 (a second method): c_g/(c_b + c_g), not 0
    x0 = np.linalg.solve(system.G, system.B[:, 0])
    L = system.output_matrix([Probe.from_text("v(base,m)")])
    assert (L @ x0)[0] == pytest.approx(cg / (cb + cg), rel=1e-12)
    bss = reduce_driven(assemble_batch(net), "Vb", filt)
    _, finite = output_systems(bss, L, ["integral"])
    assert not finite.any()
    assert np.isnan(variances(bss, L, ["integral"])).all()
    # adding a spring across the pair makes the relative displacement stationary
    sprung = assemble_batch(parse_string(text.replace("Cm m 0 30", "Cm m 0 30\nLk base m {1/8000}")))
    bss = reduce_driven(sprung, "Vb", filt)
    assert np.isfinite(variances(bss, sprung.output_matrix(["v(base,m)"]), ["integral"])).all()
    seat = CASES["seat_isd_network"].netlist()
    batch = assemble_batch(seat)
    bss = reduce_driven(batch, "Vbase", filt)
    rows = batch.output_matrix(["v(seat)", "v(base)", "v(base,seat)", "v(xh.head,seat)"])
    var = variances(bss, rows, ["integral"] * 4)
    assert np.isnan(var[0, :2]).all() and np.isfinite(var[0, 2:]).all()


# --------------------------------------------------------------------------- 3. invalid designs
def _compare_with_reference(net, vals, bss, L, kinds, source, filt, designs):
    """Each listed design's variances equal the one-design path (tolerance as in test 1)."""
    var = variances(bss, L, kinds)
    systems, _ = output_systems(bss, L, kinds)
    q = filt.A.shape[0]
    for idx, A, B, C in systems:
        for j, k in enumerate(idx):
            if k not in designs:
                continue
            scale = modal_scale(A[j], B[j], C[j], q, filt.psd)
            ss = one_design(net, vals, k)
            for i, kind in enumerate(kinds):
                want, corr = reference(ss, source, filt, L[[i]], kind == "rate")
                assert abs(var[k, i] - want) <= tolerance(scale[i], want, corr) * want
    return var


def test_an_unstable_design_is_nan_and_leaves_the_others_alone():
    """A negative resistance puts a pole in the right half-plane (node c: C3 v' = (v_b − v_c)/R3)."""
    case = CASES["rc_ladder"]
    net = case.netlist()
    vals = random_values(net, case, 4, seed=3)
    vals["r3"][2] *= -1.0
    filt = lowpass2(case.freq)
    batch = BatchAssembler(net, vals)(with_values(net, vals), 5)
    bss = Reducer("V1", filt)(batch)
    assert bss.valid.all()  # reducible: only unstable
    ss = one_design(net, vals, 2)
    assert np.linalg.eigvals(ss.A).real.max() > 0
    L = batch.output_matrix(list(case.probes))
    with pytest.raises(ValueError, match="not asymptotically stable"):
        stationary(ss, "V1", filt, L)
    var = _compare_with_reference(net, vals, bss, L, ["value", "rate", "value", "rate"], "V1", filt,
                                  designs=(0, 1, 3, 4))
    assert np.isnan(var[2]).all()
    assert np.isfinite(np.delete(var, 2, axis=0)).all()


def test_a_design_with_a_singular_pencil_is_marked_invalid():
    """R3 open (1/R = 0) and C3 = 0 leave node c unconnected: G + sC is singular for every s.
    The one-design path refuses it too; the other designs are unaffected."""
    case = CASES["rc_ladder"]
    net = case.netlist()
    vals = random_values(net, case, 4, seed=4)
    vals["c3"] = np.full(5, net.element("c3").value)
    vals["r3"][1], vals["c3"][1] = np.inf, 0.0
    with pytest.raises(SingularCircuitError):
        one_design(net, vals, 1)
    filt = lowpass2(case.freq)
    batch = BatchAssembler(net, vals)(with_values(net, vals), 5)
    bss = Reducer("V1", filt)(batch)
    assert bss.valid.tolist() == [True, False, True, True, True]
    assert all(1 not in g[0] for g in bss.groups)
    L = batch.output_matrix(["v(b)", "v(a)", "i(V1)"])
    var = _compare_with_reference(net, vals, bss, L, ["value", "rate", "value"], "V1", filt,
                                  designs=(0, 2, 3, 4))
    assert np.isnan(var[1]).all()
    assert np.isfinite(np.delete(var, 1, axis=0)).all()


ISOLATED = """a spring-damper mass, and a second mass hung from it by a damper
Vb base 0 dc 0
Lk base m {1/8000}
Rc base m {1/600}
Cm m 0 30
Rx m m2 {1/200}
Cm2 m2 0 5
.end
"""


def test_an_isolated_mass_is_relaxed_and_equals_the_circuit_without_it():
    """Rx open (1/R = 0): mass m2 is isolated and keeps its momentum (an undriven mode at
    s = 0).  That design has another sparsity pattern, hence its own plan, which relaxes the
    mode (m2 at rest): its variances equal those of the netlist without Rx and Cm2 (one
    design, no mode at s = 0), and the others' integrals equal the spring force over k
    from the one-design path."""
    net = parse_string(ISOLATED)
    vals = {"rx": np.array([1 / 200, np.inf, 1 / 300])}
    filt = lowpass2(2)
    batch = BatchAssembler(net, vals)(with_values(net, vals), 3)
    bss = Reducer("Vb", filt)(batch)
    assert bss.valid.all() and sorted(len(g[0]) for g in bss.groups) == [1, 2]
    assert [g[1].shape[1] for g in bss.groups if 1 in g[0]] == [filt.A.shape[0] + 2]
    L = batch.output_matrix(["v(base,m)", "i(Lk)"])
    var = variances(bss, L, ["integral", "value"])
    assert np.isfinite(var).all()
    lk = net.element("lk").value
    Lz = np.hstack([np.zeros((2, 2)), L])
    systems = output_systems(bss, L, ["integral", "value"])[0]
    for (idx, A, B, C), group in zip(systems, bss.groups):
        for j, k in enumerate(idx):
            tol = integral_tolerance(A[j], B[j], C[j], 2, Lz[0] @ group[3][j], filt.psd)
            if k == 1:  # the relaxed design against the circuit that has no m2 at all
                alone = parse_string("\n".join(ln for ln in ISOLATED.splitlines()
                                                if not ln.startswith(("Rx", "Cm2"))))
                ss = state_space(assemble(alone))
                rows = ss.system.output_matrix([Probe.from_text("i(Lk)")])
                assert ss.order == 2  # Lk and Cm: no mode at s = 0 left to relax
                want, corr = reference(ss, "Vb", filt, rows, False)
            else:
                want, corr = reference(one_design(net, vals, k), "Vb", filt, L[[1]], False)
            assert abs(var[k, 1] - want) <= (tol + 4 * corr / want) * want
            assert abs(var[k, 0] - want * lk ** 2) <= (tol + 4 * corr / want) * var[k, 0]


def test_the_integral_decision_does_not_depend_on_a_degenerate_first_design():
    """The isolated-mass design gives the same answer whether it comes first or not."""
    net = parse_string(ISOLATED)
    filt = lowpass2(2)
    asm, red, cache = BatchAssembler(net, ["rx"]), Reducer("Vb", filt), {}
    L = asm.template.output_matrix([Probe.from_text("v(base,m)")])
    seen = []
    for rx in ([np.inf, 1 / 200, 1 / 300], [1 / 200, 1 / 300], [1 / 300, np.inf]):
        vals = {"rx": np.array(rx)}
        bss = red(asm(with_values(net, vals), len(rx)))
        _, finite = output_systems(bss, L, ["integral"], cache)
        assert finite[:, 0].all()
        var = variances(bss, L, ["integral"])[:, 0]
        seen += [v for r, v in zip(rx, var) if r == np.inf]
    assert seen[0] == pytest.approx(seen[1], rel=1e-12)


# --------------------------------------------------------------------------- 4. derivatives
H_STEP = 1e-30  # complex step, relative to the value (as isd.design.space uses)


def _complex_step_systems(net, case, keys, probes, kinds, filt):
    """Design 0 at the netlist's values, design 1 + j with a complex step in element j:
    the reduced ``(A, B, C)`` and their derivatives (imaginary part / step)."""
    d = len(keys)
    vals = {}
    for j, key in enumerate(keys):
        col = np.full(d + 1, net.element(key).value, dtype=complex)
        col[1 + j] += 1j * H_STEP * net.element(key).value
        vals[key] = col
    batch = BatchAssembler(net, keys)(with_values(net, vals), d + 1)
    assert np.iscomplexobj(batch.G)
    bss = Reducer(case.source, filt)(batch)
    L = batch.output_matrix(probes)
    systems, finite = output_systems(bss, L, kinds)
    assert len(systems) == 1 and finite.all()
    idx, A, B, C = systems[0]
    order = np.argsort(idx)
    A, B, C = A[order], B[order], C[order]
    steps = np.array([H_STEP * net.element(k).value for k in keys])[:, None, None]
    return L, (A[0].real, B[0].real, C[0].real), (A[1:].imag / steps, B[1:].imag / steps,
                                                  C[1:].imag / steps)


def richardson(f, v0, d):
    """Central differences at δ and δ/2, extrapolated: error O(δ⁴)."""
    d1 = (f(v0 + d) - f(v0 - d)) / (2 * d)
    d2 = (f(v0 + d / 2) - f(v0 - d / 2)) / d
    return (4 * d2 - d1) / 3


DERIVATIVE_CASES = {
    "seat_isd_network": (("cb0", "lk1", "rc11"), ("v(seat)", "v(xh.head)"), ("rate", "rate"), "lp3"),
    "rc_ladder": (("r1", "c2", "r3"), ("v(c)", "v(a,b)"), ("value", "rate"), "lp2"),
    "controlled": (("l1", "k1", "h1"), ("v(k)", "i(L2)"), ("value", "rate"), "lp2"),
}


@pytest.mark.parametrize("name", list(DERIVATIVE_CASES))
def test_complex_step_through_the_reduction_gives_exact_gradients(name):
    """Complex steps through BatchAssembler + Reducer give dA, dB, dC; the adjoint gradient
    (weighted_gradient) of each variance equals Richardson central differences of the
    one-design path.

    The complex step has no cancellation (its error is O(h²) ~ 1e-60).  Richardson with
    δ = v/100 leaves O((δ/v)⁴) ~ 1e-8 (the variance is rational in v with no singularity
    nearer than v = 0), allowed 1e-7; the reference's relative errors ε (4× its refinement
    correction) enter as 3ε/(δ/v · s), s = |v/var · ∂var/∂v| its sensitivity."""
    keys, probes, kinds, fname = DERIVATIVE_CASES[name]
    case = CASES[name]
    net = case.netlist()
    filt = FILTERS[fname](case.freq)
    L, (A, B, C), (dA, dB, dC) = _complex_step_systems(net, case, keys, probes, kinds, filt)
    for i, kind in enumerate(kinds):
        w = np.zeros(len(probes))
        w[i] = 1.0
        var, grad = weighted_gradient(A, B, C, dA, dB, dC, w, filt.psd)
        for j, key in enumerate(keys):
            v0 = net.element(key).value
            errors = []

            def f(v):
                want, corr = reference(one_design(net, {key: np.array([v])}, 0), case.source, filt,
                                       L[[i]], kind == "rate")
                errors.append(4 * corr / want)
                return want

            fd = richardson(f, v0, 1e-2 * v0)
            sens = abs(v0 * fd / var[i])
            tol = 1e-7 + 3 * max(errors) / (1e-2 * sens)
            assert tol < 1e-6, (key, probes[i], sens)
            assert abs(grad[j] - fd) <= tol * abs(fd), (key, probes[i], grad[j], fd)


def test_weighted_gradient_equals_differences_of_cascade_variances():
    """A random stable filter-driven system (q = 2, block lower-triangular) and three random
    directions that keep the structure: the adjoint gradient of Σ w_i var_i against
    Richardson differences of cascade_variances (a modal evaluation, not a Lyapunov solve).

    Tolerance 1e-7 of max|grad|: δ = 1e-2 leaves O(δ⁴) = 1e-8 (all eigenvalues of A + θ dA
    stay in Re λ < −0.3 for |θ| ≤ δ, asserted), rounding 1e-14/δ = 1e-12."""
    rng = np.random.default_rng(8)
    q, n, p, d = 2, 7, 3, 3

    def structured(shape):
        M = rng.standard_normal(shape)
        M[..., :q, q:] = 0.0
        return M

    A = structured((n, n))
    A -= (np.linalg.eigvals(A[:q, :q]).real.max() + 1.0) * np.diag([1.0] * q + [0.0] * (n - q))
    A[q:, q:] -= (np.linalg.eigvals(A[q:, q:]).real.max() + 1.0) * np.eye(n - q)
    B, C = rng.standard_normal((n, 1)), rng.standard_normal((p, n))
    dA = 0.3 * structured((d, n, n))
    dB, dC = rng.standard_normal((d, n, 1)), rng.standard_normal((d, p, n))
    w = np.array([0.5, 2.0, 1.0])
    psd = 0.8

    def J(theta):
        At = A + np.tensordot(theta, dA, 1)
        assert np.linalg.eigvals(At).real.max() < -0.3
        var = cascade_variances(At[None], (B + np.tensordot(theta, dB, 1))[None],
                                (C + np.tensordot(theta, dC, 1))[None], q, psd)[0]
        return w @ var

    var, grad = weighted_gradient(A, B, C, dA, dB, dC, w, psd)
    assert w @ var == pytest.approx(J(np.zeros(d)), rel=1e-12)
    fd = np.array([richardson(lambda t: J(t * np.eye(d)[k]), 0.0, 1e-2) for k in range(d)])
    assert np.max(np.abs(grad - fd)) <= 1e-7 * np.max(np.abs(fd))


def bss_of(net, case, key, v, filt):
    vals = {key: np.array([v])}
    return Reducer(case.source, filt)(BatchAssembler(net, [key])(with_values(net, vals), 1))


# --------------------------------------------------------------------------- 5. block structure
@pytest.mark.parametrize("name,fname", [("rc_ladder", "lp2"), ("v_across_c", "lp3"),
                                        ("inerter_mass", "lp3"), ("floating_inerter", "lp2"),
                                        ("seat_isd_network", "lp3")])
def test_reduced_systems_keep_the_filter_block_untouched(name, fname):
    """ξ = [filter states; circuit states]: A[:q, q:] and P[:q, q:] are exactly zero (the
    circuit never drives the filter), P[:q, :q] is a diagonal power-of-two scaling D, and
    A[:q, :q] is D⁻¹ Af D: the filter's eigenvalues, to the rounding of two eig calls
    (|δλ| ≤ 8·q·eps·κ(V)·‖Af‖, Bauer–Fike with a backward-stable eig)."""
    case = CASES[name]
    net = case.netlist()
    vals = random_values(net, case, 4, seed=9)
    filt = FILTERS[fname](case.freq)
    bss = Reducer(case.source, filt)(BatchAssembler(net, vals)(with_values(net, vals), 5))
    assert len(bss.groups) == 2  # the zero-capacitor design has its own structure
    q = filt.A.shape[0]
    lam_f, Vf = np.linalg.eig(filt.A)
    bound = 8 * q * EPS * np.linalg.cond(Vf) * np.linalg.norm(filt.A, 2)
    for g in bss.groups:
        A, B, P = g[1], g[2], g[3]
        assert A.shape[1] > q
        assert np.all(A[:, :q, q:] == 0.0) and np.all(P[:, :q, q:] == 0.0)
        D = P[:, :q, :q]
        d = np.diagonal(D, axis1=1, axis2=2)
        assert np.all(D == d[:, :, None] * np.eye(q)[None])
        assert np.all(np.log2(np.abs(d)) == np.round(np.log2(np.abs(d))))
        similar = filt.A[None] * d[:, None, :] / d[:, :, None]
        np.testing.assert_allclose(A[:, :q, :q], similar, rtol=4 * EPS, atol=0)
        np.testing.assert_allclose(B[:, :q, :], filt.B[None] / d[:, :, None], rtol=4 * EPS, atol=0)
        for Ak in A:
            lam = np.linalg.eigvals(Ak[:q, :q])
            dist = np.abs(lam[:, None] - lam_f[None, :]).min(axis=1)
            assert np.all(dist <= bound), (dist, bound)


# --------------------------------------------------------------------------- 6. DC gain
def _system_of(text, source, probe, filt):
    batch = assemble_batch(parse_string(text))
    bss = reduce_driven(batch, source, filt)
    g = bss.groups[0]
    q = filt.A.shape[0]
    row = np.hstack([np.zeros(q), batch.output_matrix([probe])[0]])
    return g[1][0], g[2][0], (row @ g[3][0])[None, :]


def test_dc_gain_vanishes_for_a_relative_velocity_across_a_spring():
    filt = lowpass2(2)
    A, B, C = _system_of(SPRING_DAMPER, "Vb", "v(base,m)", filt)
    assert dc_gain_vanishes(A, B, C)
    A, B, C = _system_of(SPRING_DAMPER, "Vb", "v(m)", filt)  # the mass follows the base: gain 1
    assert not dc_gain_vanishes(A, B, C)
    # second method: the reduced system's DC gain itself, −C A⁻¹ B (filter DC gain 1)
    assert -(C @ np.linalg.solve(A, B))[0, 0] == pytest.approx(1.0, rel=1e-12)


FORCED = """a mass pushed by a force through a damper{ground}
I1 0 a dc 0
Rd a m {{1/300}}
Cm m 0 10
{extra}
.end
"""


def test_dc_gain_does_not_vanish_for_a_mass_pushed_through_a_damper():
    filt = lowpass2(2)
    # a damper to ground: v(m) = F/c_g at DC
    A, B, C = _system_of(FORCED.format(ground=", damper to ground", extra="Rg m 0 {1/50}"),
                         "I1", "v(m)", filt)
    assert -(C @ np.linalg.solve(A, B))[0, 0] == pytest.approx(1 / 50, rel=1e-12)
    assert not dc_gain_vanishes(A, B, C)
    # a free mass: a pole at s = 0, the DC gain is infinite
    A, B, C = _system_of(FORCED.format(ground="", extra=""), "I1", "v(m)", filt)
    assert np.any(np.abs(np.linalg.eigvals(A)) == 0.0)
    assert not dc_gain_vanishes(A, B, C)


# --------------------------------------------------------------------------- known defects
def test_rate_of_a_state_is_finite_behind_a_massless_chain():
    """Massless m: base → R1 → inerter → R2 → spring in series.  The inerter's velocity
    difference v(a,b) is its capacitor voltage, its rate i(Lk)/Cb a state: finite even with
    white noise on the source (the one-design path agrees)."""
    case = CASES["floating_inerter"]
    net = case.netlist()
    rng = np.random.default_rng(1)
    vals = {k: net.element(k).value * np.exp(rng.uniform(-0.4, 0.4, 8)) for k in ("r1", "cb", "r2")}
    vals["cm"] = np.zeros(8)
    filt = feedthrough(case.freq)
    batch = BatchAssembler(net, vals)(with_values(net, vals), 8)
    bss = Reducer("Vb", filt)(batch)
    L = batch.output_matrix(["v(a,b)"])
    for k in range(8):
        assert reference(one_design(net, vals, k), "Vb", filt, L, True) is not None
    _, finite = output_systems(bss, L, ["rate"])
    assert finite.all()


TWO_SPRINGS = """mass on two parallel springs (an inductor loop) and a damper
Vb base 0 dc 0
Rc base m {1/600}
Cm m 0 30
Lk1 m 0 {1/8000}
Lk2 m 0 {1/12000}
.end
"""
ONE_SPRING = """the same with one spring k1 + k2
Vb base 0 dc 0
Rc base m {1/600}
Cm m 0 30
Lk m 0 {1/20000}
.end
"""


def test_two_parallel_springs_are_nan_or_right():
    """Oracle: the equivalent single spring; the parallel springs share its deflection, so
    the force in spring 1 is k1/(k1 + k2) of the total."""
    net, one = parse_string(TWO_SPRINGS), parse_string(ONE_SPRING)
    rng = np.random.default_rng(0)
    N = 40
    vals = {k: net.element(k).value * np.exp(rng.uniform(-0.4, 0.4, N)) for k in ("rc", "lk1", "lk2")}
    filt = lowpass2(2)
    batch = BatchAssembler(net, vals)(with_values(net, vals), N)
    bss = Reducer("Vb", filt)(batch)
    L = batch.output_matrix(["v(m)", "i(Lk1)"])
    var = variances(bss, L, ["value", "value"])
    L1 = assemble(one).output_matrix([Probe.from_text(p) for p in ("v(m)", "i(Lk)")])
    for k in range(N):
        k1, k2 = 1 / vals["lk1"][k], 1 / vals["lk2"][k]
        eq = {"rc": vals["rc"][k:k + 1], "lk": np.array([1 / (k1 + k2)])}
        ss = one_design(one, eq, 0)
        want = [reference(ss, "Vb", filt, L1[[i]], False)[0] for i in range(2)]
        want[1] *= (k1 / (k1 + k2)) ** 2
        if np.isfinite(var[k]).any():
            np.testing.assert_allclose(var[k], want, rtol=1e-9)


def _buffered_chain(taus_ms) -> str:
    lines = ["buffered RC sections with nearly equal poles, then a high-pass", "V1 n0 0 dc 0"]
    for k, t in enumerate(taus_ms):
        lines += [f"E{k} b{k} 0 n{k} 0 1", f"R{k} b{k} n{k + 1} 1k", f"C{k} n{k + 1} 0 {t}u"]
    return "\n".join(lines + [f"Ch n{len(taus_ms)} hp 1u", "Rh hp 0 1k", ".end"]) + "\n"


def test_cascade_variances_for_nearly_equal_fast_poles_driven_slowly():
    """The problem is well conditioned: Bartels–Stewart on the batched (A, B, C) and the
    one-design path agree to ~1e-10, so 1e-8 leaves a wide margin for the batched value."""
    net = parse_string(_buffered_chain([1.0, 1.05, 1.1, 1.15, 1.2]))
    filt = lowpass2(2)
    batch = assemble_batch(net)
    L = batch.output_matrix(["v(hp)"])
    (idx, A, B, C), = output_systems(reduce_driven(batch, "V1", filt), L, ["rate"])[0]
    P = sla.solve_continuous_lyapunov(A[0], -0.5 * filt.psd * (B[0] @ B[0].T))
    want, corr = reference(state_space(assemble(net)), "V1", filt, L, True)
    assert abs((C[0] @ P @ C[0].T)[0, 0] - want) <= 1e-8 * want  # the premise
    assert abs(cascade_variances(A, B, C, 2, filt.psd)[0, 0] - want) <= 1e-8 * want
