"""Driving-point admittance and impedance of a port of any circuit, as polynomials.

Two test benches are built from a copy of the circuit's MNA system, with every
other independent source set to zero (voltage sources short, current sources
open), as a driving-point immittance requires: a unit *voltage* source across
the port, and a unit *current* source into it.  Each is reduced exactly by
:func:`analog.statespace.state_space`.  The voltage-driven bench gives

    Y(s) = I/V = C (sI − A)⁻¹ B + Σ_k D_k s^k ,

where the ``D_k`` (k ≥ 1) are its derivative feed-through terms: a capacitor
straight across the port (an inerter, in the mobility analogy) gives
``D_1 = C``, an improper admittance.  ``I`` is the current driven into the
circuit at ``p`` (out at ``n``), so a passive port has Re Y(jω) ≥ 0.

Polynomials (highest power first) come from roots and one gain, not from
coefficient arithmetic.  The poles of Y are the natural frequencies of the
port short-circuited, the eigenvalues of the voltage bench's ``A``; its zeros
are those of the port open-circuited, the eigenvalues of the current bench's
state matrix.  The degrees are therefore the two benches' numbers of states,
decided by the reduction's own finite/infinite split of the MNA pencil, never
by a threshold on computed coefficients.  The gain follows from ``Y(σ0)`` at a
real σ0 > 0 beyond every root, where ``σ0 − λ`` has no cancellation for a root
in the left half-plane.  Both eigenvalue problems are backward stable, and
expanding a product of left-half-plane roots adds terms of one sign only, so
for passive networks every coefficient is accurate relative to itself, not just
relative to the largest one.

Common factors of the numerator and denominator are not cancelled: parts of the
circuit that the port cannot excite or observe (an isolated loop, a balanced
bridge) leave their modes in both polynomials.
"""
from __future__ import annotations

from typing import Union

import numpy as np

from circuits import Netlist

from .defaults import ZERO_ROOT_ULPS
from .errors import AnalysisError, SingularCircuitError
from .mna import MnaSystem, assemble
from .statespace import state_space

__all__ = ["admittance", "impedance", "port_system"]

Circuit = Union[Netlist, MnaSystem]
#: The gain is evaluated at σ0 = this factor times the largest root magnitude (or 1).
GAIN_POINT = 2.0


def port_system(circuit: Circuit, p: str, n: str = "0", drive: str = "voltage") -> MnaSystem:
    """The circuit with a unit source at the port as its only input.

    Parameters
    ----------
    circuit : Netlist or MnaSystem
    p, n : str
        Port nodes.
    drive : {"voltage", "current"}
        ``voltage``: a source ``v(p) − v(n) = u`` whose branch current, the last
        unknown (``branches[-1] == "v_port"``), flows into its ``+`` terminal,
        i.e. is ``−I``; ``current``: ``u`` amperes driven into ``p`` and out of
        ``n`` (no new unknown).

    A circuit that touches ground nowhere (a two-terminal network on its own)
    gets a conductance from ``n`` to ground: the only connection to ground, it
    carries no current and fixes the otherwise floating potential.

    Raises
    ------
    KeyError
        A port node is not in the circuit.
    AnalysisError
        ``p`` and ``n`` are the same node, or ``drive`` is unknown.
    """
    if drive not in ("voltage", "current"):
        raise AnalysisError(f"drive must be 'voltage' or 'current', got {drive!r}")
    system = circuit if isinstance(circuit, MnaSystem) else assemble(circuit)
    a, b = system.node_row(p), system.node_row(n)
    if a == b:
        raise AnalysisError(f"the port nodes '{p}' and '{n}' are the same node")
    G, C = system.dense()
    size = system.size
    extra = 1 if drive == "voltage" else 0
    G2 = np.zeros((size + extra, size + extra))
    C2 = np.zeros((size + extra, size + extra))
    G2[:size, :size], C2[:size, :size] = G, C
    if b is not None and not _touches_ground(G, C, len(system.nodes)):
        G2[b, b] += max(float(np.abs(np.diag(G)).max(initial=0.0)), 1.0)
    B2 = np.zeros((size + extra, 1))
    for row, sign in ((a, 1.0), (b, -1.0)):
        if row is None:
            continue
        if extra:  # the stamp of circuits.elements.VoltageSource: incidence, v(p) − v(n) = u
            G2[row, size] += sign
            G2[size, row] += sign
        else:  # KCL rows sum currents leaving a node: an injection is +u on the right
            B2[row, 0] += sign
    if extra:
        B2[size, 0] = 1.0
    branches = system.branches + (("v_port",) if extra else ())
    return MnaSystem(G2, C2, B2, system.nodes, branches, (f"{drive[0]}_port",), (),
                     system.netlist)


def admittance(circuit: Circuit, p: str, n: str = "0") -> tuple[np.ndarray, np.ndarray]:
    """Driving-point admittance ``Y(s) = I/V`` of the port ``p``–``n``.

    Parameters
    ----------
    circuit : Netlist or MnaSystem
        Any linear circuit; its independent sources are set to zero.
    p, n : str
        Port nodes (``n`` defaults to ground).  In the mobility analogy ``Y``
        is the mechanical admittance F/v [N·s/m] between the two points.

    Returns
    -------
    num, den : ndarray
        Real coefficients, highest power first, ``den`` monic; an open port
        (``Y ≡ 0``) is ``([0.], [1.])``.  Units: those of ``Y`` [S] times
        ``s^k`` per power.

    Raises
    ------
    SingularCircuitError
        The port is short-circuited (``Y`` infinite: e.g. a voltage source or a
        wire already across it).
    """
    short = state_space(port_system(circuit, p, n, "voltage"))
    try:
        open_ = state_space(port_system(circuit, p, n, "current"))
    except SingularCircuitError:  # no current can flow into the port: it is open
        return np.array([0.0]), np.array([1.0])
    # both benches hold the same elements: their rounding level is the larger norm
    scale = max(_norm(short.A), _norm(open_.A))
    poles, zeros = _roots(short.A, scale), _roots(open_.A, scale)
    L = np.zeros((1, short.system.size))
    L[0, -1] = -1.0  # the source's current flows into its + terminal: the port draws −i
    finite = np.abs(np.r_[poles, zeros])
    sigma = GAIN_POINT * (finite.max() if finite.size and finite.max() > 0 else 1.0)
    y = _evaluate(short, L, sigma)
    den = _expand(poles)
    monic = _expand(zeros)
    gain = y * np.polyval(den, sigma) / np.polyval(monic, sigma)
    num = gain * monic
    while len(num) > 1 and num[0] == 0.0:  # only a gain of exactly 0 (Y ≡ 0) can do this
        num = num[1:]
    return num, den


def impedance(circuit: Circuit, p: str, n: str = "0") -> tuple[np.ndarray, np.ndarray]:
    """Driving-point impedance ``Z(s) = V/I = 1/Y(s)`` of the port ``p``–``n``.

    Returns
    -------
    num, den : ndarray
        Highest power first, ``den`` monic [Ω times ``s^k`` per power; in the
        mobility analogy m/(N·s)].

    Raises
    ------
    ZeroDivisionError
        ``Y ≡ 0`` (an open port): the impedance is infinite.
    """
    num, den = admittance(circuit, p, n)
    if not np.any(num):
        raise ZeroDivisionError(f"the port {p}–{n} is open (Y ≡ 0): no finite impedance")
    return den / num[0], num / num[0]


def _touches_ground(G: np.ndarray, C: np.ndarray, nodes: int) -> bool:
    """Whether any stamp reaches ground: a stamp between two nodes adds entries that
    cancel in every column summed over the KCL rows; one to ground does not."""
    for M in (G, C):
        rows = M[:nodes, :]
        if np.any(np.abs(rows.sum(axis=0)) > 1e-13 * np.abs(rows).sum(axis=0)):
            return True
    return False


def _evaluate(ss, L: np.ndarray, sigma: float) -> float:
    """``L x`` per unit input at the real frequency s = σ: C (σI − A)⁻¹ B + Σ D_k σ^k."""
    C, D = ss.output(L)
    y = sum(float(Dk[0, 0]) * sigma ** k for k, Dk in enumerate(D))
    if ss.order:
        y += float((C @ np.linalg.solve(sigma * np.eye(ss.order) - ss.A, ss.B))[0, 0])
    return y


def _norm(A: np.ndarray) -> float:
    return float(np.abs(A).sum(axis=1).max(initial=0.0))


def _roots(A: np.ndarray, scale: float) -> np.ndarray:
    """Eigenvalues of a state matrix with the parts at the rounding level of
    ``scale`` [1/s] set to exactly 0: a root at the origin (a spring or inerter
    alone on a path) or on the imaginary axis (a lossless spring–inerter loop) is
    put there by the structure, and an eigenvalue solver cannot tell it from a
    neighbour that close."""
    if A.shape[0] == 0:
        return np.zeros(0, dtype=complex)
    lam = np.linalg.eigvals(A).astype(complex)
    tiny = ZERO_ROOT_ULPS * np.finfo(float).eps * scale
    re = np.where(np.abs(lam.real) <= tiny, 0.0, lam.real)
    return np.where(np.abs(lam) <= tiny, 0.0, re + 1j * lam.imag)


def _expand(roots: np.ndarray) -> np.ndarray:
    """Monic real coefficients of Π(s − r) (conjugate pairs give real products)."""
    if roots.size == 0:
        return np.array([1.0])
    return np.real(np.poly(roots))
