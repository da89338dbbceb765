"""Cross-check of every analysis against ngspice 39 on the golden netlists (tests/golden/).

ngspice runs live on each file (nothing is recorded); its rawfile is the reference.

Tolerances, each relative to a stated scale:

* AC: every vector ngspice wrote (all node voltages and branch currents, hence every
  ``.print ac`` output) at ngspice's own frequencies, ``max_f |ours - ngspice|`` ≤ 1e-6
  of ``max_f |ngspice|`` for that vector.
* noise: ``onoise`` and ``inoise`` spectral densities [V/√Hz or A/√Hz, ngspice stores the
  square root of the PSD] ≤ 1e-5 relative at every frequency.
* transient (``method="exact"``): every ``.print tran`` output at ngspice's adaptive time
  points ≤ 1e-4 of the output's range (max − min of ngspice's waveform).  Our exact solution
  at those times is obtained by propagating the exact solver's grid state over the partial
  step exactly (a matrix exponential per time point), so no interpolation error enters.
* transient (``method="trap"``/``"gear2"``): fixed-step integrators with the step ``h`` of the
  ``.tran`` card.  They are checked against the exact solution on their own grid: both are
  second order (halving ``h`` divides the error by ≈ 4) and, where ``h·max|λ| ≤ 0.01``, trap
  is within 1e-4 of the range.  Measured at the golden steps (whole runs): trap is within
  1.1e-5 of the exact solution wherever ``h·max|λ| ≤ 0.01``, 8.5e-5 … 1.2e-3 where
  0.03 ≤ ``h·max|λ|`` ≤ 0.4 (cccs_mirror, twin_t_notch, transformer_rl,
  all_controlled_sources, rc_ladder10, coupled_inductors) and 3.5e-3 on stiff_rc
  (``h·max|λ|`` = 1000, its 1 ms mode sampled at 1 ms); gear2 (BDF2) is 4–90× less accurate
  than trap at the same step, TR-BDF2 (two stages, one LU) 2.0–2.1× more accurate.  ngspice reaches 1e-4 only because it adapts its step; the
  exact solver does not depend on the step.
* op: node voltages ≤ 1e-9 of the largest node voltage, branch currents ≤ 1e-9 of the
  largest branch current (an all-zero group is scaled through the largest conductance).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from rounding import EPS

from analog.ac import ac
from analog.mna import MnaSystem, assemble
from analog.ngspice import Plot, run
from analog.noise import noise
from analog.op import op
from analog.statespace import state_space
from analog.transient import tran
from circuits import Exp, NoiseSpec, OpSpec, Probe, Sin, TranSpec, parse_file

GOLDEN = Path(__file__).resolve().parent / "golden"
FILES = sorted(GOLDEN.glob("*.cir"))
AC_TOL, NOISE_TOL, TRAN_TOL, OP_TOL = 1e-6, 1e-5, 1e-4, 1e-9

def _ids(p: Path) -> str:
    return p.stem


@pytest.fixture(scope="module")
def case(ngspice):
    """Lazily parsed, assembled and ngspice-simulated golden files, one run per file."""
    cache: dict[Path, tuple] = {}

    def get(path: Path):
        if path not in cache:
            net = parse_file(path)
            cache[path] = (net, assemble(net), run(path, executable=ngspice))
        return cache[path]
    return get


def ng_value(plot: Plot, probe: Probe) -> np.ndarray:
    """The ngspice vector for ``v(a)``, ``v(a,b)`` or ``i(X)`` (node 0 is ground)."""
    if probe.quantity == "i":
        return plot[f"i({probe.args[0]})"]
    a, *rest = probe.args
    va = plot[f"v({a})"] if a != "0" else 0.0
    vb = plot[f"v({rest[0]})"] if rest and rest[0] != "0" else 0.0
    return va - vb


def _probes(net, analysis: str) -> list[Probe]:
    return [Probe(p.quantity, p.args) for pr in net.prints if pr.analysis == analysis
            for p in pr.outputs]


def _spec(net, kind):
    specs = [a for a in net.analyses if isinstance(a, kind)]
    return specs[0] if specs else None


# --------------------------------------------------------------------------- the golden set
def _golden_table() -> dict[str, str]:
    """file → what it covers, from the table "The circuits" of tests/golden/README.md."""
    lines = (GOLDEN / "README.md").read_text().splitlines()
    start = lines.index("| file | covers |")
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        name, covers = (c.strip() for c in line.strip().strip("|").split("|", 1))
        rows[name.strip("`")] = covers
    return rows


#: What a README row claims → how to see it in the parsed netlist.
_CLAIMS = {
    r"\bPULSE\b|`pulse\(": lambda n: _has_wave(n, "Pulse"),
    r"\bSIN\b": lambda n: _has_wave(n, "Sin"),
    r"\bPWL\b": lambda n: _has_wave(n, "Pwl"),
    r"\bEXP\b": lambda n: _has_wave(n, "Exp"),
    r"(?<![\w.`(])E(?=:|,)": lambda n: "VCVS" in n.counts(),
    r"(?<![\w.`(])G(?=:|,)": lambda n: "VCCS" in n.counts(),
    r"(?<![\w.`(])F(?=:|,| and)": lambda n: "CCCS" in n.counts(),
    r"(?<![\w.`(])H(?=:|,| in one)": lambda n: "CCVS" in n.counts(),
    r"library `gyrator`": lambda n: any(i.subckt == "gyrator" for i in n.instances),
    r"library `transformer`": lambda n: any(i.subckt == "transformer" for i in n.instances),
    r"coupled inductors": lambda n: "Mutual" in n.counts(),
    r"current source": lambda n: "CurrentSource" in n.counts(),
    r"AC phases?": lambda n: any(getattr(e, "ac_phase", 0) != 0 for e in n.elements),
    r"`\.op \.ac \.tran \.noise`": lambda n: {a.kind for a in n.analyses} == {"op", "ac", "tran", "noise"},
    r"\bRLC\b": lambda n: {"Resistor", "Inductor", "Capacitor"} <= set(n.counts()),
    r"\bRC\b|\bCR\b": lambda n: {"Resistor", "Capacitor"} <= set(n.counts()),
    r"\bRL\b": lambda n: {"Resistor", "Inductor"} <= set(n.counts()),
    r"ten-section": lambda n: n.counts()["Capacitor"] == 10 and n.counts()["Resistor"] >= 10,
    r"1 GΩ resistor": lambda n: any(type(e).__name__ == "Resistor" and e.value == 1e9
                                    for e in n.elements),
    r"inerter \(capacitor between two nodes\)": lambda n: any(
        type(e).__name__ == "Capacitor" and "0" not in e.nodes for e in n.elements),
}


def _has_wave(net, kind: str) -> bool:
    return any(type(getattr(e, "waveform", None)).__name__ == kind for e in net.elements)


def test_golden_set_covers_the_brief():
    import re

    rows = _golden_table()
    assert set(rows) == {p.name for p in FILES}       # each file documented, each documented file there
    nets = {p.stem: parse_file(p) for p in FILES}
    for name, covers in rows.items():                  # each file has what its row says it covers
        for pattern, holds in _CLAIMS.items():
            if re.search(pattern, covers):
                assert holds(nets[name.removesuffix(".cir")]), (name, pattern)
    kinds = set().union(*(set(n.counts()) for n in nets.values()))
    assert {"Resistor", "Capacitor", "Inductor", "Mutual", "VoltageSource", "CurrentSource",
            "VCVS", "VCCS", "CCCS", "CCVS"} <= kinds
    subckts = {i.subckt for n in nets.values() for i in n.instances}
    assert {"gyrator", "transformer"} <= subckts
    waves = {type(e.waveform).__name__ for n in nets.values() for e in n.elements
             if getattr(e, "waveform", None) is not None}
    assert {"Sin", "Pulse", "Pwl"} <= waves
    assert any(e.ac_phase != 0 for n in nets.values() for e in n.elements
               if hasattr(e, "ac_phase"))
    for name, net in nets.items():
        assert any(a.kind == "ac" for a in net.analyses), name
        assert _probes(net, "ac"), f"{name} has no .print ac"
        if _spec(net, TranSpec):
            assert _probes(net, "tran"), f"{name} has no .print tran"
            assert net.option("reltol") == pytest.approx(1e-7), name


# --------------------------------------------------------------------------- AC
@pytest.mark.slow
@pytest.mark.ngspice
@pytest.mark.parametrize("path", FILES, ids=_ids)
def test_ac(case, path):
    net, system, ref = case(path)
    f = ref.ac["frequency"]
    # our sweep of the card is ngspice's, spans that are not whole decades or octaves
    # included (ngspice multiplies its step in: ≤ 2·N ulps apart)
    mine = ac(system, probes=[Probe("v", (system.nodes[0],))]).freqs
    np.testing.assert_allclose(mine, f, rtol=2 * len(f) * EPS, atol=0)
    ours = ac(system, f)
    names = [k for k in ref.ac.vectors if k != "frequency"]
    printed = {f"{p.quantity}({p.args[0]})" for p in _probes(net, "ac") if len(p.args) == 1}
    assert printed <= set(names)
    # a vector that is identically zero in ngspice (the node between a 0 V sense source
    # and ground) is held to the rounding a backward-stable reduction or solve may carry
    # into any component, n·eps of the largest vector of its kind, instead
    largest = {q: max(np.abs(ref.ac[n]).max() for n in names if n[0] == q) for q in "vi"}
    for name in names:
        want = ref.ac[name]
        got = ours[name]
        scale = np.abs(want).max()
        if scale == 0:
            assert np.abs(got).max() <= 8 * system.size * EPS * largest[name[0]], name
            continue
        err = np.abs(got - want).max() / scale
        assert err <= AC_TOL, f"{name}: {err:.2e} of max |{name}| = {scale:.3g}"
    for p in _probes(net, "ac"):  # differential outputs, through the same probe path
        want = ng_value(ref.ac, p)
        assert np.abs(ours[p] - want).max() <= AC_TOL * np.abs(want).max(), p.text


# --------------------------------------------------------------------------- noise
@pytest.mark.ngspice
@pytest.mark.parametrize("path", [p for p in FILES if _spec(parse_file(p), NoiseSpec)],
                         ids=_ids)
def test_noise(case, path):
    _, system, ref = case(path)
    ours = noise(system)
    # ngspice steps a decade sweep by repeated multiplication (acan.c): its k-th frequency
    # carries k roundings of the product and of the step factor, ≤ k·eps relative
    fk = ref.noise["frequency"]
    np.testing.assert_allclose(ours.freqs, fk, rtol=2 * len(fk) * EPS, atol=0)
    err = np.abs(ours.onoise / ref.noise["onoise_spectrum"] - 1).max()
    assert err <= NOISE_TOL, f"onoise: {err:.2e} relative"
    # ngspice divides by max(|gain|², N_MINGAIN = 1e-20) (noisean.c): where the gain from the
    # input source falls below 1e-10 its inoise is onoise/1e-10, ours the true onoise/|gain|
    gain = np.abs(ours.gain)
    # inoise = onoise/|gain|: the ratio returns |gain| to two roundings (and without the
    # default atol, which would hide the smallest gains)
    np.testing.assert_allclose(ours.onoise / ours.inoise, gain, rtol=2 * EPS, atol=0)
    floored = gain < 1e-10
    want = ref.noise["inoise_spectrum"]
    got = np.where(floored, ours.onoise / 1e-10, ours.inoise)
    err = np.abs(got / want - 1).max()
    assert err <= NOISE_TOL, f"inoise: {err:.2e} relative ({floored.sum()} points floored)"


# --------------------------------------------------------------------------- op
@pytest.mark.ngspice
@pytest.mark.parametrize("path", [p for p in FILES if _spec(parse_file(p), OpSpec)],
                         ids=_ids)
def test_op(case, path):
    _, system, ref = case(path)
    ours = op(system)
    names = list(ref.op.vectors)
    assert {n for n in names if n.startswith("v(")} == {f"v({n})" for n in system.nodes}
    want = {q: np.array([ref.op[n][0] for n in names if n[0] == q]) for q in "vi"}
    got = {q: np.array([ours[n] for n in names if n[0] == q]) for q in "vi"}
    peak = {q: np.abs(want[q]).max() if len(want[q]) else 0.0 for q in "vi"}
    assert max(peak.values()) > 0  # every golden .op has a non-trivial solution
    # A group that is all zero (no DC current through a capacitive ladder, no voltage across
    # a shorted tank) is measured against the other group through the largest conductance.
    n = len(system.nodes)
    gmax = np.abs(system.dense()[0][:n, :n]).max()
    scale = {"v": max(peak["v"], peak["i"] / gmax), "i": max(peak["i"], peak["v"] * gmax)}
    for q in "vi":
        err = np.abs(got[q] - want[q])
        assert np.all(err <= OP_TOL * scale[q]), \
            dict(zip([m for m in names if m[0] == q], err / scale[q]))


# --------------------------------------------------------------------------- transient
def _all_unknowns(system: MnaSystem) -> list[Probe]:
    return ([Probe("v", (n,)) for n in system.nodes]
            + [Probe("i", (b,)) for b in system.branches])


def _phi12(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ1(x) = (eˣ − 1)/x and φ2(x) = (eˣ − 1 − x)/x² (Taylor series near 0)."""
    small = np.abs(x) < 1e-2
    xs = np.where(small, 1.0, x)
    series1 = 1 + x / 2 + x ** 2 / 6 + x ** 3 / 24 + x ** 4 / 120 + x ** 5 / 720
    series2 = 0.5 + x / 6 + x ** 2 / 24 + x ** 3 / 120 + x ** 4 / 720 + x ** 5 / 5040
    return (np.where(small, series1, np.expm1(xs) / xs),
            np.where(small, series2, (np.expm1(xs) - xs) / xs ** 2))


def _generators(system: MnaSystem, spec: TranSpec, t: np.ndarray):
    """SIN and EXP inputs as linear generators ``g' = Ω g``, written from ngspice's
    definitions: the source is ``(its piecewise-linear part) + coef·g₁``.

    * SIN, ``τ = t − td ≥ 0``: ``vo + va·g₁`` with ``g = e^{−θτ}·[sin(ωτ + φ), cos(ωτ + φ)]``.
    * EXP: ``v1 + Δ·[t > td1] − Δ·[t > td2] − Δ·e^{−(t−td1)/τ1} + Δ·e^{−(t−td2)/τ2}``
      (``Δ = v2 − v1``, the second edge only after the first); two one-state generators.

    Returns ``[(j, coef, Ω, g(t))]`` with ``g = 0`` where the generator is not yet on.
    """
    out = []
    on_at = lambda t0: (t >= t0 - 1e-12 * spec.tstop)  # noqa: E731
    for j, name in enumerate(system.inputs):
        w = system.source(name).waveform
        if isinstance(w, Sin):
            omega = 2 * np.pi * (w.freq or 1.0 / spec.tstop)
            tau = t - w.td
            env = np.exp(-w.theta * np.maximum(tau, 0.0)) * on_at(w.td)
            arg = omega * tau + np.deg2rad(w.phase)
            g = np.column_stack([env * np.sin(arg), env * np.cos(arg)])
            out.append((j, w.va, np.array([[-w.theta, omega], [-omega, -w.theta]]), g))
        elif isinstance(w, Exp):
            # ngspice 39 defaults, fields omitted or zero (checked by this file set)
            td1 = w.td1 or spec.tstep
            tau1, tau2 = w.tau1 or spec.tstep, w.tau2 or spec.tstep
            td2 = w.td2 or td1 + spec.tstep
            dv = w.v2 - w.v1
            first = on_at(td1)
            both = first & on_at(td2)
            g1 = (np.exp(-np.maximum(t - td1, 0.0) / tau1) * first)[:, None]
            g2 = (np.exp(-np.maximum(t - td2, 0.0) / tau2) * both)[:, None]
            out.append((j, -dv, np.array([[-1.0 / tau1]]), g1))
            out.append((j, dv, np.array([[-1.0 / tau2]]), g2))
    return out


def exact_at(system: MnaSystem, spec: TranSpec, probes: list[Probe], times: np.ndarray,
             method: str = "exact", base: np.ndarray | None = None) -> np.ndarray:
    """Outputs at arbitrary ``times`` from a :func:`tran` run on its uniform grid.

    From the grid state ``x_k`` at ``t_k <= t`` the state space ``w' = A w + B u`` is
    propagated exactly over ``dt = t - t_k``: the piecewise-linear part of the input joined
    linearly towards ``u_{k+1}``; in modal coordinates ``A = V Λ V⁻¹``
    ``z(t) = e^{λ dt} z_k + dt φ1(λ dt) b̃ u_k + dt² φ2(λ dt) b̃ u̇_k``.  A SIN source is a
    linear generator ``g' = Ω g`` whose response comes from one matrix exponential of
    ``[[A, va·b e₁ᵀ], [0, Ω]]·dt`` (Van Loan), independent of the solver's closed form.
    ``base`` overrides the grid index ``k`` each time is propagated from (default: the last
    one at or before it).
    """
    unknowns = _all_unknowns(system)
    res = tran(system, spec, probes=unknowns, method=method)
    t, u = res.time, res.inputs
    h = t[1] - t[0]
    assert np.allclose(np.diff(t), h, rtol=1e-9), "golden .tran grids are uniform"
    X = np.column_stack([res[p] for p in unknowns])
    ss = state_space(system)
    w = X @ ss.W.T
    sines = _generators(system, spec, t)
    # the linear part at each interval's start and (from the left) at its end: the
    # generator jumps from 0 at the delay, so its end value is propagated from the start
    lin, lin_end = u.copy(), u[1:].copy()
    for j, va, Om, g in sines:
        lin[:, j] -= va * g[:, 0]
        lin_end[:, j] -= va * (g[:-1] @ sla.expm(Om * h).T)[:, 0]
    rate = np.zeros_like(u)
    rate[:-1] = (lin_end - lin[:-1]) / h
    rate[-1] = rate[-2]
    k = np.clip(np.floor(times / h + 1e-9).astype(int), 0, len(t) - 1) if base is None else base
    dt = times - t[k]
    assert dt.min() >= -1e-9 * h and dt.max() <= h * (1 + 1e-9)
    lam, V = np.linalg.eig(ss.A)
    if np.linalg.cond(V) < 1e8:
        z = np.linalg.solve(V, w.T.astype(complex)).T  # (K, r)
        Bt = np.linalg.solve(V, ss.B.astype(complex))
        x = lam[None, :] * dt[:, None]
        p1, p2 = _phi12(x)
        wt = (V @ (np.exp(x) * z[k] + dt[:, None] * p1 * (lin[k] @ Bt.T)
                   + dt[:, None] ** 2 * p2 * (rate[k] @ Bt.T)).T).T.real
    else:  # defective A (repeated poles, e.g. two equal RC sections): Van Loan expm per point
        r, m = ss.B.shape
        aug = np.zeros((r + 2 * m, r + 2 * m))
        aug[:r, :r], aug[:r, r:r + m], aug[r:r + m, r + m:] = ss.A, ss.B, np.eye(m)
        E = sla.expm(aug[None] * dt[:, None, None])
        wt = (np.einsum("kij,kj->ki", E[:, :r, :r], w[k])
              + np.einsum("kij,kj->ki", E[:, :r, r:r + m], lin[k])
              + np.einsum("kij,kj->ki", E[:, :r, r + m:], rate[k]))
    u_t, du_t = lin[k] + rate[k] * dt[:, None], rate[k].copy()
    r = ss.order
    for j, va, Om, g in sines:
        n = len(Om)
        M = np.zeros((r + n, r + n))
        M[:r, :r], M[:r, r], M[r:, r:] = ss.A, va * ss.B[:, j], Om
        E = sla.expm(M[None] * dt[:, None, None])
        gk = g[k]
        wt = wt + np.einsum("kij,kj->ki", E[:, :r, r:], gk)
        g_t = np.einsum("kij,kj->ki", E[:, r:, r:], gk)
        u_t[:, j] += va * g_t[:, 0]
        du_t[:, j] += va * (g_t @ Om.T)[:, 0]
    state = wt @ ss.P.T + u_t @ ss.M[0].T
    if len(ss.M) > 1:
        state = state + du_t @ ss.M[1].T
    assert len(ss.M) <= 2, "golden files have at most first-derivative feedthrough"
    return state @ system.output_matrix(probes).T


TRAN_FILES = [p for p in FILES if _spec(parse_file(p), TranSpec)]


@pytest.mark.slow
@pytest.mark.ngspice
@pytest.mark.parametrize("path", TRAN_FILES, ids=_ids)
def test_tran_exact(case, path):
    net, system, ref = case(path)
    spec = _spec(net, TranSpec)
    probes = _probes(net, "tran")
    t = ref.tran["time"]
    # ngspice ends once its time is within 100 ulps of tstop (AlmostEqualUlps in dctran.c)
    assert t[0] == 0 and t[-1] == pytest.approx(spec.tstop, rel=100 * EPS)
    ours = exact_at(system, spec, probes, t)
    grid = tran(system, spec, probes=probes)
    # propagated over one full step, the solver's samples reproduce the next sample
    again = exact_at(system, spec, probes, grid.time[1:], base=np.arange(len(grid.time) - 1))
    for i, p in enumerate(probes):
        want = ng_value(ref.tran, p)
        span = np.ptp(want)
        assert span > 0, p.text
        assert np.abs(again[:, i] - grid[p][1:]).max() <= 1e-9 * span, p.text
        err = np.abs(ours[:, i] - want)
        j = int(np.argmax(err))
        assert err[j] <= TRAN_TOL * span, (f"{p.text}: {err[j] / span:.2e} of its range at "
                                           f"t = {t[j]:.6g} s")


def _h_lambda(system: MnaSystem, spec: TranSpec) -> float:
    lam = np.linalg.eigvals(state_space(system).A)
    return min(spec.tstep, spec.tmax or spec.tstep) * float(np.abs(lam).max())


#: The order test integrates the first this many steps (every golden file's corners lie there).
ORDER_STEPS = 2000


def _fixed_step_error(system, spec, probes, method: str, div: int) -> float:
    h = min(spec.tstep, spec.tmax or spec.tstep)
    fine = dataclasses.replace(spec, tstop=min(spec.tstop, ORDER_STEPS * h), tstep=h / div,
                               tmax=h / div)
    ex, fs = tran(system, fine, probes=probes), tran(system, fine, probes=probes, method=method)
    return max(np.abs(fs[p][::div] - ex[p][::div]).max() / np.ptp(ex[p]) for p in probes)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["trap", "gear2", "trbdf2"])
@pytest.mark.parametrize("path", TRAN_FILES, ids=_ids)
def test_tran_fixed_step_order(path, method):
    net = parse_file(path)
    system = assemble(net)
    spec = _spec(net, TranSpec)
    probes = _probes(net, "tran")
    from circuits import Pulse

    def step_dependent(w) -> bool:
        return ((isinstance(w, Pulse) and None in (w.tr, w.tf))
                or (isinstance(w, Exp) and 0 in (w.td1, w.tau1, w.td2, w.tau2)))
    if any(step_dependent(getattr(e, "waveform", None)) for e in net.elements):
        pytest.skip("PULSE or EXP with fields defaulted to tstep: the waveform changes with the step")
    rho = _h_lambda(system, spec)
    if rho > 0.5:
        pytest.skip(f"h*max|lambda| = {rho:.3g}: the fastest mode is not resolved by the step")
    e1 = _fixed_step_error(system, spec, probes, method, 1)
    e2 = _fixed_step_error(system, spec, probes, method, 2)
    # second order: halving the step divides the error by 4 (BDF2 reaches it more slowly,
    # its first step is trapezoidal and its error constant larger)
    low, high = (3.8, 4.2) if method != "gear2" else (2.8, 4.2)
    assert low <= e1 / e2 <= high, f"error ratio {e1 / e2:.3f} ({e1:.2e} -> {e2:.2e})"
    if method in ("trap", "trbdf2") and rho <= 0.01:
        assert e1 <= TRAN_TOL, f"{method}: {e1:.2e} of the range at h*max|lambda| = {rho:.3g}"


def test_stiff_exact_is_step_independent():
    """With breakpoints on both grids the exact solver gives the same samples at 1 ms and 10 ms."""
    net = parse_file(GOLDEN / "stiff_rc.cir")
    system = assemble(net)
    spec = _spec(net, TranSpec)
    probes = _probes(net, "tran")
    assert _h_lambda(system, spec) > 100  # far outside any fixed-step integrator's comfort
    coarse = dataclasses.replace(spec, tstep=10 * spec.tstep, tmax=10 * spec.tmax)
    fine, big = tran(system, spec, probes=probes), tran(system, coarse, probes=probes)
    # k·(10h) against (10k)·h: two roundings of the same time each
    np.testing.assert_allclose(big.time, fine.time[::10], rtol=4 * EPS, atol=0)
    for p in probes:
        assert np.abs(big[p] - fine[p][::10]).max() <= 1e-9 * np.ptp(fine[p]), p.text
    trap = tran(system, coarse, probes=probes, method="trap")
    assert max(np.abs(trap[p] - fine[p][::10]).max() / np.ptp(fine[p]) for p in probes) > 1e-3
