"""Transient analysis of linear circuits.

``method="exact"`` (default) integrates the state-space form *exactly* for the
chosen hold of the input between samples: ``"foh"`` (the exact waveforms:
piecewise-linear parts joined linearly between breakpoints, SIN and EXP in
closed form as complex exponentials) or ``"zoh"`` (every source sampled and
held constant).  The
discretisation comes from one matrix exponential of an augmented matrix (Van
Loan); the recurrence runs per mode as first-order filters when the modal basis
is well conditioned, and as a direct matrix recurrence otherwise.

``method="adaptive"`` integrates the descriptor system by TR-BDF2 with local
truncation error control (:func:`analog.integrators.adaptive_trbdf2`): what
``auto`` runs beyond the exact solver's dense limit.

``method="trap"`` / ``"gear2"`` / ``"trbdf2"`` are fixed-step trapezoidal and BDF2 integrators
on the descriptor system itself, as SPICE uses (for cross-checks and teaching).

``method="ngspice"`` asks for ngspice 39's own answer, truncation error included: its
variable-step DCtran at its tolerances (:mod:`analog.nonlinear.tran`, ``.options method=
reltol= trtol= …`` as ngspice reads them), output at its accepted time points as its
rawfile holds them.  On the public decks whose default ngspice run is 0.003–0.04 of the
range from the exact answer it reproduces ngspice's points one for one
(``docs/public-decks.md``); the default stays the exact solution.

Initial state: the DC operating point of the sources at t = 0 (as ngspice
without ``uic``), or, with ``uic``, zero apart from capacitor/inductor ``ic=``.
"""
from __future__ import annotations

import math
from typing import Literal, Sequence

import numpy as np
import scipy.linalg as sla

from circuits import Netlist, Probe, TranSpec

from .defaults import (
    MODAL_COND_LIMIT,
    RELTOL,
    SCAN_BLOCK,
    TRAN_ABSTOL,
    TRAN_EXACT_LIMIT,
    TRAN_LTE_FRACTION,
    TRAN_VNTOL,
)
from .mna import MnaSystem, assemble, is_nonlinear
from .op import solve_dc
from .results import TranResult, _probe, default_probes, tran_spec
from .statespace import StateSpace, state_space
from .trnoise import NoisePath, noise_paths
from .waveforms import ExpTerms, breakpoints, exponential_terms, linear_part

Method = Literal["auto", "exact", "adaptive", "trap", "gear2", "trbdf2", "ngspice"]
Hold = Literal["foh", "zoh"]


def time_grid(spec: TranSpec, breaks: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Internal times from 0 and the indices of the output times ``tstart + k·tstep``.

    The internal grid has step ``min(tstep, tmax)`` and also holds the sources'
    breakpoints (PULSE corners, PWL points, TRNOISE samples), so that a
    first-order hold reproduces those waveforms exactly.
    """
    sub = 1 if spec.tmax is None or spec.tmax >= spec.tstep else math.ceil(spec.tstep / spec.tmax - 1e-9)
    h = spec.tstep / sub
    steps = math.floor(spec.tstop / h + 1e-9)
    grid = h * np.arange(steps + 1)
    if grid[-1] < spec.tstop * (1 - 1e-12):
        grid = np.append(grid, spec.tstop)
    # output times count from tstart (as ngspice's interpolated output), which need not
    # be a multiple of the step: those times join the grid like breakpoints
    n_out = math.floor((spec.tstop - spec.tstart) / spec.tstep + 1e-9)
    tout = spec.tstart + spec.tstep * np.arange(n_out + 1)
    if spec.tstop - tout[-1] > 1e-9 * spec.tstep:
        tout = np.append(tout, spec.tstop)
    tol = 1e-9 * h
    extra = np.concatenate([tout, np.asarray(breaks if breaks is not None else [], dtype=float)])
    extra = extra[(extra > tol) & (extra < spec.tstop - tol)]
    near = np.abs(extra - h * np.round(extra / h)) <= tol
    extra = np.unique(extra[~near])
    if len(extra):
        extra = extra[np.concatenate([[True], np.diff(extra) > tol])]
        grid = np.sort(np.concatenate([grid, extra]))
    return grid, np.searchsorted(grid, tout - tol)


def noise_rng(system: MnaSystem, rng: np.random.Generator | None) -> np.random.Generator:
    """``rng``, or by default a generator seeded from ``.options seed=`` (else 0)."""
    return rng if rng is not None else np.random.default_rng(int(system.netlist.option("seed", 0) or 0))


def input_parts(system: MnaSystem, t: np.ndarray, spec: TranSpec,
                rng: np.random.Generator | None,
                paths: dict[int, NoisePath] | None = None) -> tuple[np.ndarray, ExpTerms | None]:
    """The sources on the grid ``t`` as a part linear between the grid points, shape
    (K, m), plus the exponential parts of SIN and EXP sources (``None`` if none).
    ``paths`` are the TRNOISE realisations (default: drawn from ``rng``)."""
    sources = [system.source(name) for name in system.inputs]
    rng = noise_rng(system, rng)
    if paths is None:
        paths = noise_paths(sources, spec.tstep, spec.tstop, rng)
    u = np.empty((len(t), len(system.inputs)))
    for j, src in enumerate(sources):
        u[:, j] = paths[j](t) if j in paths else linear_part(src, t, spec.tstep, spec.tstop, rng)
    return u, exponential_terms(sources, t, spec.tstep, spec.tstop)


def initial_state(system: MnaSystem, u0: np.ndarray, uic: bool) -> np.ndarray:
    """MNA vector the transient integrates from at t = 0: DC operating point (``.ic`` nodes
    held), or, with ``uic``, the ``.ic`` node voltages with the elements' ``ic=`` values
    (:mod:`analog.initial`)."""
    return _initial(system, u0, uic)[0]


def _initial(system: MnaSystem, u0: np.ndarray, uic: bool
             ) -> tuple[np.ndarray, np.ndarray | None]:
    """(:func:`initial_state`, the held operating point ngspice writes at t = 0 when
    ``.ic`` holds nodes without ``uic``, else None)."""
    from .initial import held_op, uic_state

    if not uic:
        if system.netlist.ic:
            return held_op(system, system.B @ u0)
        return solve_dc(system, system.B @ u0, "tran"), None
    return uic_state(system), None


def discretize(ss: StateSpace, h: float, hold: Hold = "foh") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation ``w⁺ = Φ w + Γ0 u + Γ1 u̇`` for a step ``h`` [s], ``u̇ = (u⁺ − u)/h``.

    ``Γ1`` is zero for a zero-order hold.  One ``expm`` of the augmented
    matrix [[A, B, 0], [0, 0, I], [0, 0, 0]]·h (Van Loan).
    """
    r, m = ss.B.shape
    Maug = np.zeros((r + 2 * m, r + 2 * m))
    Maug[:r, :r] = ss.A
    Maug[:r, r:r + m] = ss.B
    Maug[r:r + m, r + m:] = np.eye(m)
    E = sla.expm(Maug * h)
    Phi, G0, G1 = E[:r, :r], E[:r, r:r + m], E[:r, r + m:]
    if hold == "zoh":
        G1 = np.zeros_like(G1)
    return Phi, G0, G1


def tran(circuit: Netlist | MnaSystem, spec: TranSpec | None = None, *,
         probes: Sequence[Probe | str] | None = None, method: Method = "auto",
         hold: Hold = "foh", rng: np.random.Generator | None = None,
         times: np.ndarray | None = None) -> TranResult:
    """Transient analysis.

    Parameters
    ----------
    circuit : Netlist or MnaSystem
    spec : TranSpec, optional
        Time step, stop time [s], ... (default: the netlist's ``.tran`` card).
    probes : sequence of Probe or str, optional
        Outputs (default: ``.print tran`` outputs, else all node voltages).
    method : {"auto", "exact", "adaptive", "trap", "gear2", "trbdf2", "ngspice"}
        Exact discretisation of the linear system, TR-BDF2 under local-error control,
        a fixed-step integrator on the descriptor system (:mod:`analog.integrators`), or
        ngspice's own variable-step DCtran with its output points (see the module).
        ``auto`` (default) is ``exact`` while every independent block has at most
        :data:`TRAN_EXACT_LIMIT` unknowns and ``adaptive`` (sparse LU) beyond;
        ``result.method`` says which ran.  A circuit with diodes, switches or behavioural
        sources is integrated as ngspice integrates it (:mod:`analog.nonlinear.tran`):
        ``auto`` takes ``.options method=``, ``trap`` and ``gear2`` override it, the
        others are refused.
    hold : {"foh", "zoh"}
        How inputs vary between internal samples (``exact`` only).
    rng : numpy.random.Generator, optional
        Source of TRNOISE samples (default: seeded from ``.options seed=``, else 0).
    times : array of float, optional
        Output times [s] in ``[0, tstop]`` instead of ``tstart + k·tstep``: each joins the
        internal grid as a breakpoint does, so the solution is computed there, not
        interpolated (e.g. at another simulator's own steps).
    """
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    if method == "ngspice" or is_nonlinear(system.netlist):  # ngspice's DCtran
        from .nonlinear.tran import tran as nonlinear_tran
        return nonlinear_tran(system, spec, probes=probes, times=times, rng=rng,
                              at_steps=method == "ngspice" and times is None,
                              method=None if method in ("auto", "ngspice") else method)
    spec = tran_spec(system, spec)
    plist = [_probe(p) for p in probes] if probes else default_probes(system, "tran")
    L = system.output_matrix(plist)
    paths = noise_paths([system.source(n) for n in system.inputs], spec.tstep, spec.tstop,
                        noise_rng(system, rng))
    breaks = np.concatenate([paths[j].times if j in paths else
                             breakpoints(system.source(n), spec.tstep, spec.tstop)
                             for j, n in enumerate(system.inputs)] + [np.zeros(0)])
    from .tline import has_lines
    with_lines = has_lines(system.netlist)
    if with_lines:  # T lines: the method of characteristics on its own grid (analog.tline)
        from .tline import line_grid
        method, spec_grid, breaks = line_grid(system, spec, method, breaks)
    if times is not None:
        times = np.asarray(times, dtype=float)
        breaks = np.concatenate([breaks, times])
    t, out_idx = time_grid(spec_grid if with_lines else spec, breaks)
    if times is not None:  # the grid point each time became (merged within 1e-9 of a step)
        hi = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
        out_idx = np.where(np.abs(t[hi - 1] - times) <= np.abs(t[hi] - times), hi - 1, hi)
    u_lin, terms = input_parts(system, t, spec, rng, paths)
    u = u_lin if terms is None else u_lin + terms.values(u_lin.shape[1])
    if method not in ("auto", "exact", "adaptive", "trap", "gear2", "trbdf2"):
        raise ValueError(f"unknown method {method!r} "
                         "(known: auto, exact, adaptive, trap, gear2, trbdf2)")
    if method == "auto":
        from .blocks import split
        largest = max((len(b.rows) for b in split(system)), default=0)
        method = "exact" if largest <= TRAN_EXACT_LIMIT else "adaptive"
    x0, x_op = _initial(system, u[0], spec.uic)
    if method == "exact":
        # a zero-order hold samples every waveform; the first-order hold is exact for
        # piecewise-linear parts and takes SIN/EXP parts in closed form
        y = _exact(system, L, x0, u, t, hold) if hold == "zoh" or terms is None else \
            _exact(system, L, x0, u_lin, t, hold, terms)
    elif method == "adaptive":
        y = _adaptive(system, L, x0, u_lin, terms, t,
                      (spec.uic, breaks) if with_lines else None)
    else:
        from .integrators import GAMMA, fixed_step
        u_mid = None
        if method == "trbdf2" and len(t) > 1:
            u_mid = (1 - GAMMA) * u_lin[:-1] + GAMMA * u_lin[1:]
            if terms is not None:
                u_mid += terms.at_fraction(np.diff(t), GAMMA, u_lin.shape[1])
        y = fixed_step(system, L, x0, u, t, method, u_mid)
    if x_op is not None:
        y[0] = L @ x_op  # ngspice writes the held operating point itself at t = 0
    keep = out_idx if times is not None else out_idx[t[out_idx] >= spec.tstart - 1e-12 * spec.tstop]
    values = {p.text: y[keep, k] for k, p in enumerate(plist)}
    return TranResult(t[keep], values, u[keep], system, method)


def _exact(system: MnaSystem, L: np.ndarray, x0: np.ndarray, u: np.ndarray, t: np.ndarray,
           hold: Hold, terms: ExpTerms | None = None) -> np.ndarray:
    """Outputs ``L x`` at ``t``, independent sub-circuits reduced and run separately.

    ``u`` holds the inputs' parts that follow the hold between samples; ``terms``
    their exponential parts (first-order hold only).
    """
    from .blocks import split

    # input-major copies: each block then reads and writes contiguous rows
    yT = np.zeros((L.shape[0], len(t)))
    m = u.shape[1]
    # derivatives of the inputs at the samples, as limits from the left (ngspice reports a
    # sample at a corner as the end of the step that reaches it; t = 0 is the DC state, at
    # rest): the hold's slope plus those of the exponential parts; orders ≥ 2 feed improper
    # outputs (D2 ü, ...)
    h = np.diff(t)
    derivs = [np.ascontiguousarray(u.T), np.zeros((m, len(t)))]
    if len(t) > 1 and hold == "foh":
        derivs[1][:, 1:] = np.diff(derivs[0], axis=1) / h[None, :]
    if terms is not None:
        derivs[0] = derivs[0] + terms.values(m).T
        derivs[1] += terms.left_derivative(1, m, h).T
    reduced: dict[str, StateSpace] = {}
    for block in split(system):
        Lb = L[:, block.rows]
        rows = np.flatnonzero(np.any(Lb != 0, axis=1))  # outputs this block feeds
        if not len(rows):
            continue
        if block.key not in reduced:
            reduced[block.key] = state_space(block.system)
        ss = reduced[block.key]
        bterms = None if terms is None else terms.subset(block.inputs)
        C, D = ss.output(Lb[rows])
        ybT = recurrence(ss, ss.W @ x0[block.rows], u[:, block.inputs], t, hold, C=C,
                         terms=bterms).T
        for order, Dk in enumerate(D):
            if not np.any(Dk):
                continue
            while len(derivs) <= order:
                # impulses of a piecewise-linear input's higher derivatives are not sampled
                derivs.append(np.zeros((m, len(t))) if terms is None
                              else terms.left_derivative(len(derivs), m, h).T)
            ybT += Dk @ derivs[order][block.inputs]
        yT[rows] += ybT
    return yT.T


def _adaptive(system: MnaSystem, L: np.ndarray, x0: np.ndarray, u_lin: np.ndarray,
              terms: ExpTerms | None, t: np.ndarray, lines_: tuple | None = None
              ) -> np.ndarray:
    """Outputs at ``t`` by TR-BDF2 under local-error control (:func:`adaptive_trbdf2`),
    to the tolerances of :mod:`analog.defaults` (``reltol`` tightened by the deck's).

    ``lines_`` is None without T lines, else the run's ``(uic, breakpoints)``: the lines
    then enter by the method of characteristics (:func:`analog.tline.step_lines`)."""
    from .integrators import adaptive_trbdf2

    H = np.diff(t)

    def source(k: int, f: float) -> np.ndarray:
        # the grid's linear part, plus SIN/EXP parts in closed form
        u = u_lin[k] + f * (u_lin[k + 1] - u_lin[k]) if f else u_lin[k].copy()
        if terms is not None:
            for q, j in enumerate(terms.inputs):
                u[j] += (terms.amp[q, k] * np.exp(terms.sigma[q] * f * H[k])).real
        return u

    opt = system.netlist.option
    reltol = min(float(opt("reltol", RELTOL) or RELTOL), RELTOL)
    atol = np.full(system.size, float(opt("abstol", TRAN_ABSTOL) or TRAN_ABSTOL))
    atol[:len(system.nodes)] = float(opt("vntol", TRAN_VNTOL) or TRAN_VNTOL)
    if lines_ is not None:
        from .tline import step_lines
        return step_lines(system, L, x0, t, source, TRAN_LTE_FRACTION * reltol, atol, *lines_)
    y, _ = adaptive_trbdf2(system, L, x0, t, source, TRAN_LTE_FRACTION * reltol, atol)
    return y


def _phi(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ1(x) = (eˣ−1)/x and φ2(x) = (eˣ−1−x)/x², accurate for small |x| too."""
    small = np.abs(x) < 1e-3
    xs = np.where(small, 0.0, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        p1 = np.where(small, 1 + x / 2 + x * x / 6 + x ** 3 / 24, np.expm1(xs) / np.where(small, 1, xs))
        p2 = np.where(small, 0.5 + x / 6 + x * x / 24 + x ** 3 / 120,
                      (np.expm1(xs) - xs) / np.where(small, 1, xs) ** 2)
    return p1, p2


def _psi(lam: np.ndarray, sigma: complex, h: np.ndarray) -> np.ndarray:
    """``∫₀ʰ e^{λ(h−s)} e^{σs} ds`` [s], exact also when σ = λ (resonant drive)."""
    d = (sigma - lam) * h
    p1, _ = _phi(d)
    near = np.abs(d) <= 1.0
    with np.errstate(over="ignore", invalid="ignore"):
        # h e^{λh} φ1(d) cannot overflow for |d| ≤ 1; the difference form is safe beyond
        far = (np.exp(sigma * h) - np.exp(lam * h)) / np.where(near, 1.0, sigma - lam)
    return np.where(near, h * np.exp(lam * h) * p1, far)




def _row_chunks(rows: int, n: int) -> list[slice]:
    """Slices of modes so that one block of the scan holds ≤ SCAN_BLOCK numbers."""
    per = max(1, SCAN_BLOCK // max(n, 1))
    return [slice(i, min(i + per, rows)) for i in range(0, rows, per)]


def _scan(x: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``Y[:, k] = Σ_{j≤k} e^{(k−j)·x} X[:, j]``: the recursion ``Y_k = e^{x} Y_{k−1} + X_k``
    of each row, by a doubling (Hillis–Steele) scan: ⌈log₂ n⌉ vectorised passes.

    Each pass multiplies by ``e^{d·x}`` evaluated directly (not by repeated
    squaring), so for decaying and oscillating modes every factor has modulus ≤ 1
    and the rounding stays that of a sum of ``log₂ n`` terms.  (A blocked variant
    with fewer passes measured slower: the passes are memory-bound either way.)
    """
    Y = np.array(X, dtype=complex)
    n = Y.shape[1]
    d = 1
    while d < n:
        # the product is formed before the in-place add, so it reads the previous pass
        Y[:, d:] += np.exp(d * x)[:, None] * Y[:, :-d]
        d *= 2
    return Y


def recurrence(ss: StateSpace, w0: np.ndarray, u: np.ndarray, t: np.ndarray,
               hold: Hold = "foh", C: np.ndarray | None = None,
               terms: ExpTerms | None = None) -> np.ndarray:
    """Exact states (or outputs ``C w``) at the times ``t`` (K,) for inputs ``u`` (K, m).

    Between samples the input follows the hold, plus the exponential parts in
    ``terms`` (first-order hold).  In modal coordinates (``A = V Λ V⁻¹``) each
    step is ``z⁺ = e^{λh} z + h φ1(λh) b̃ u + h² φ2(λh) b̃ u̇ + Σ_q b̃ a_q ψ(λ, σ_q, h)``
    with ``ψ = ∫₀ʰ e^{λ(h−s)} e^{σ_q s} ds``; runs of equal steps are evaluated
    as first-order recursive filters, one per real mode or conjugate pair.  An
    ill-conditioned modal basis falls back to ``expm`` and a direct recurrence.

    Returns
    -------
    ndarray, shape (K, r), or (K, p) when ``C`` (p, r) is given.
    """
    K, r = len(u), ss.order
    Cout = np.eye(r) if C is None else C
    if r == 0:
        return np.zeros((K, Cout.shape[0]))
    if K == 1:
        return (Cout @ w0)[None, :]
    h = np.diff(t)
    lam, V = np.linalg.eig(ss.A)
    if np.linalg.cond(V) >= MODAL_COND_LIMIT:
        rate = np.diff(u, axis=0) / h[:, None] if hold == "foh" else np.zeros((K - 1, u.shape[1]))
        return _direct(ss, w0, u, h, rate, terms) @ Cout.T
    # a real system's modes come in exact conjugate pairs: propagate one of each pair
    keep = np.flatnonzero(lam.imag >= 0)
    weight = np.where(lam[keep].imag > 0, 2.0, 1.0)
    lam_k = lam[keep]
    Bt = np.linalg.solve(V, ss.B.astype(complex))[keep]  # (r', m)
    out = (Cout @ V)[:, keep] * weight[None, :]  # (p, r')
    z = np.empty((len(keep), K), dtype=complex)
    z[:, 0] = np.linalg.solve(V, w0.astype(complex))[keep]
    # the exponential parts' forcing of each kept mode over each step
    force = None
    if terms is not None and len(terms.inputs):
        force = np.zeros((len(keep), K - 1), dtype=complex)
        for q, j in enumerate(terms.inputs):
            if np.any(Bt[:, j] != 0):
                force += (Bt[:, j, None] * terms.amp[q, None, :-1]
                          * _psi(lam_k[:, None], terms.sigma[q], h[None, :]))
    # runs of equal steps share one scan per mode
    # (steps of the uniform grid differ only by the round-off of t = k·h)
    edges = np.flatnonzero(np.abs(np.diff(h)) > 1e-7 * h[1:]) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [len(h)]])
    for a, b in zip(starts, stops):
        hk = h[a]
        x = lam_k * hk
        p1, p2 = _phi(x)
        # z⁺ = μ z + α u + β (u⁺ − u)/h  =  μ z + (α − β/h) u + (β/h) u⁺
        alpha, beta = hk * p1, (hk * p2 if hold == "foh" else 0.0 * p2)
        c_new, c_old = beta, alpha - beta
        for rows in _row_chunks(len(keep), b - a):
            X = ((Bt[rows] * c_new[rows, None]) @ u[a + 1:b + 1].T
                 + (Bt[rows] * c_old[rows, None]) @ u[a:b].T)
            if force is not None:
                X += force[rows, a:b]
            X[:, 0] += np.exp(x[rows]) * z[rows, a]  # the run's initial state
            z[rows, a + 1:b + 1] = _scan(x[rows], X)
    return (out @ z).real.T


def _direct(ss: StateSpace, w0: np.ndarray, u: np.ndarray, h: np.ndarray,
            rate: np.ndarray, terms: ExpTerms | None = None) -> np.ndarray:
    w = np.empty((len(u), ss.order))
    w[0] = w0
    r = ss.order
    cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    # ∫₀ʰ e^{A(h−s)} b_j e^{σ s} ds from one expm of [[A, b_j], [0, σ]]·h (Van Loan)
    psi_cache: dict[tuple[float, int], np.ndarray] = {}

    def psi(hk: float, q: int) -> np.ndarray:
        if (hk, q) not in psi_cache:
            M = np.zeros((r + 1, r + 1), dtype=complex)
            M[:r, :r] = ss.A
            M[:r, r] = ss.B[:, terms.inputs[q]]
            M[r, r] = terms.sigma[q]
            psi_cache[hk, q] = sla.expm(M * hk)[:r, r]
        return psi_cache[hk, q]

    for k in range(1, len(u)):
        hk = float(h[k - 1])
        if hk not in cache:
            cache[hk] = discretize(ss, hk, "foh")
        Phi, G0, G1 = cache[hk]
        w[k] = Phi @ w[k - 1] + G0 @ u[k - 1] + G1 @ rate[k - 1]
        if terms is not None:
            for q in np.flatnonzero(terms.amp[:, k - 1]):
                w[k] += (psi(hk, q) * terms.amp[q, k - 1]).real
    return w
