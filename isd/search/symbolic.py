"""Symbolic admittances, McMillan degrees and admittance families of networks.

The admittance of a network (:mod:`isd.search.enumerate`) is built exactly as a
reduced fraction N(s)/D(s) of polynomials over the integers in ``s`` and the
element symbols (``c1, k1, b1, ...`` [N·s/m, N/m, kg]); N and D are coprime
(their polynomial gcd is divided out) and primitive with positive coefficients,
hence unique.

Three equivalences group networks into *families*, from fine to coarse:

* :func:`family_key` — **renaming**: the same rational function up to a
  renaming of same-kind element symbols (dampers among dampers, ...).  Exact:
  the keys are the canonical (permutation-minimal) term lists of N and D.  No
  two reduced networks of up to 6 elements share a key, so this rule groups
  nothing; it does not see re-parameterisations.
* :func:`same_family` / :func:`reparameterisation_classes` —
  **re-parameterisation**: the two networks realise the same *set* of functions
  as their element values range over the positive reals, e.g. ``c ∥ (c + k)``
  and ``c + (c ∥ k)`` both give every (a0 + a1·s)/(b0 + b1·s) with
  T(0) > T(∞) > 0, through different formulas for the coefficients.  Numerical
  evidence (least-squares fits of one network to random samples of the other,
  both ways, :func:`realises`), not a proof; see there for the limits.
* :func:`form_key` — **form**: the powers of s present in N and in D (hence
  the McMillan degree) and the family's dimension (the number of independent
  parameters of the realised functions; generic rank of the coefficient map).
  Equal forms are necessary for equal sets of functions, not sufficient
  (``c ∥ (c + b)`` rises with frequency, ``c ∥ (c + k)`` falls; both have the
  form {0, 1}/{0, 1}, dimension 3).
"""
from __future__ import annotations

import itertools
import math
import random
from functools import lru_cache
from typing import Callable, Hashable, Iterable

import numpy as np
from sympy import ZZ, Expr
from sympy.polys.matrices import DomainMatrix
from sympy.polys.rings import PolyElement, PolyRing, ring

from isd.search.enumerate import KINDS, Network, element_names, kind_counts, to_tree
from isd.synthesis.network import fold_admittance

#: Seed of the random integer point at which generic ranks are evaluated.
RANK_SEED = 20240531


def symbol_names(net: Network) -> list[str]:
    """The element symbols in canonical order: dampers, springs, inerters, each by
    index (``['c1', 'c2', 'c3', 'k1', 'b1']``)."""
    return sorted(element_names(net), key=lambda nm: (KINDS.index(nm[0]), int(nm[1:])))


@lru_cache(maxsize=None)
def _ring(names: tuple[str, ...]) -> PolyRing:
    return ring(("s",) + names, ZZ)[0]


@lru_cache(maxsize=None)
def admittance_poly(net: Network) -> tuple[PolyElement, PolyElement]:
    """The reduced admittance T(s) = N/D [N·s/m] as ring polynomials.

    Returns
    -------
    (N, D) : PolyElement
        Coprime, primitive polynomials over the integers in the generators
        ``s, *symbol_names(net)`` (generator 0 is s), D with positive leading
        coefficient.
    """
    R = _ring(tuple(symbol_names(net)))
    gen = dict(zip((str(g) for g in R.symbols), R.gens))

    def reduce(num: PolyElement, den: PolyElement) -> tuple[PolyElement, PolyElement]:
        # children share no element symbol, so a common factor of N and D is a
        # polynomial in s alone: divide out the gcd of their s-contents
        g = _s_content(num).gcd(_s_content(den))
        if g != 1:
            g = R.from_dict({(e,) + (0,) * (R.ngens - 1): c for (e,), c in g.terms()})
            num, den = num.exquo(g), den.exquo(g)
        return num, den

    # the one tree recursion (isd.synthesis.network), in the ring of s and the symbols
    num, den = fold_admittance(to_tree(net), lambda lf: gen[lf.name], gen["s"], R.one, reduce)
    g = math.gcd(int(num.content()), int(den.content()))
    if g > 1:
        num, den = num.exquo_ground(g), den.exquo_ground(g)
    if den.LC < 0:
        num, den = -num, -den
    return num, den


_S_RING, _S = ring("s", ZZ)


def _s_content(p: PolyElement) -> PolyElement:
    """The gcd (in Z[s]) of the coefficients of p in the element symbols."""
    parts: dict[tuple, dict[tuple, int]] = {}
    for m, c in p.terms():
        parts.setdefault(m[1:], {})[m[:1]] = int(c)
    if any(len(q) == 1 for q in parts.values()):   # a monomial part: the gcd is c·s^e
        e = min(m[0] for q in parts.values() for m in q)
        c = math.gcd(*(c for q in parts.values() for c in q.values()))
        return _S_RING.from_dict({(e,): c})
    g = _S_RING.zero
    for q in sorted(parts.values(), key=len):
        g = g.gcd(_S_RING.from_dict(q))
        if g == 1:
            break
    return g


def symbolic_admittance(net: Network) -> Expr:
    """T(s) [N·s/m] as a sympy expression N/D in ``s`` and the element symbols
    (plain sympy Symbols named ``s``, ``c1``, ...), reduced."""
    num, den = admittance_poly(net)
    return num.as_expr() / den.as_expr()


def mcmillan_degree(net: Network) -> int:
    """The McMillan degree of T(s): max(deg N, deg D) in s of the reduced
    fraction, for generic element values (the number of springs and inerters
    minus cancellations)."""
    num, den = admittance_poly(net)
    return max(num.degree(0), den.degree(0))


def reactive_count(net: Network) -> int:
    """The number of reactive elements (springs and inerters)."""
    _, nk, nb = kind_counts(net)
    return nk + nb


def _split(p: PolyElement) -> dict[int, dict[tuple, int]]:
    """The coefficients of the powers of s, each as ``{monomial: integer}``."""
    out: dict[int, dict[tuple, int]] = {}
    for m, c in p.terms():
        out.setdefault(m[0], {})[m[1:]] = int(c)
    return out


def family_key(net: Network) -> tuple:
    """The renaming class of T(s): equal keys ⇔ the same rational function up to
    a renaming of same-kind element symbols.

    The key is ``(kind counts, N terms, D terms)``, each term list sorted and
    minimised over all permutations of same-kind symbols (at most
    5!·... permutations up to 8 elements).
    """
    counts = kind_counts(net)
    num, den = admittance_poly(net)
    nt, dt = num.terms(), den.terms()
    blocks, start = [], 1
    for c in counts:
        blocks.append(list(range(start, start + c)))
        start += c
    best = None
    for perms in itertools.product(*(itertools.permutations(b) for b in blocks)):
        src = [0] + [i for p in perms for i in p]
        cand = (tuple(sorted((tuple(m[i] for i in src), int(c)) for m, c in nt)),
                tuple(sorted((tuple(m[i] for i in src), int(c)) for m, c in dt)))
        if best is None or cand < best:
            best = cand
    return (counts,) + best


def family_dimension(net: Network) -> int:
    """The dimension of the set of functions the network realises: the generic
    rank of the map from element values to T(s) (the projective point of N's and
    D's coefficients), at most the number of elements.

    Computed exactly (integer ranks) at a seeded random integer point.
    """
    num, den = admittance_poly(net)
    nvar = len(symbol_names(net))
    rng = random.Random(RANK_SEED + nvar)
    point = [rng.randint(2, 10 ** 6) for _ in range(nvar)]
    coeffs = [c for p in (num, den) for _, c in sorted(_split(p).items())]

    def value(terms: dict[tuple, int], j: int | None) -> int:
        total = 0
        for m, c in terms.items():
            if j is not None:
                if m[j] == 0:
                    continue
                c *= m[j]
                m = m[:j] + (m[j] - 1,) + m[j + 1:]
            total += c * math.prod(x ** e for x, e in zip(point, m))
        return total

    rows = [[ZZ(value(t, j)) for j in range(nvar)] + [ZZ(value(t, None))] for t in coeffs]
    return DomainMatrix(rows, (len(rows), nvar + 1), ZZ).rank() - 1


def form_key(net: Network) -> tuple:
    """The form of T(s): ``(powers of s in N, powers of s in D, dimension)``,
    e.g. ``((0, 1), (0, 1), 3)`` for ``c ∥ (c + k)``."""
    num, den = admittance_poly(net)
    return (tuple(sorted(_split(num))), tuple(sorted(_split(den))), family_dimension(net))


def group(nets: Iterable[Network], key: Callable[[Network], Hashable] = family_key
          ) -> dict[Hashable, list[Network]]:
    """Networks grouped by ``key`` (:func:`family_key` or :func:`form_key`), in
    order of first appearance."""
    out: dict[Hashable, list[Network]] = {}
    for net in nets:
        out.setdefault(key(net), []).append(net)
    return out


# --------------------------------------------------------------------------- re-parameterisation
#: Points of the open right half-plane [rad/s] at which :func:`realises` compares
#: admittances: magnitudes 0.01 ... 100 on the ray at 45° (off the jω axis, where
#: lossless functions have their poles).
FIT_S = np.logspace(-2, 2, 25) * np.exp(0.25j * np.pi)


class _Model:
    """T(s) at :data:`FIT_S` and its Jacobian in the log element values x
    (canonical symbol order), from the terms of the reduced N and D."""

    def __init__(self, net: Network):
        s = FIT_S
        self.parts = []
        for p in admittance_poly(net):
            terms = p.terms()
            expo = np.array([m[1:] for m, _ in terms], dtype=float)
            coef = np.array([float(c) for _, c in terms])
            powers = s[None, :] ** np.array([m[0] for m, _ in terms])[:, None]
            self.parts.append((expo, coef, powers))
        self.dim = len(symbol_names(net))

    def __call__(self, x: np.ndarray, jac: bool = False):
        x = np.clip(x, -30.0, 30.0)
        vals, ders = [], []
        for expo, coef, powers in self.parts:
            w = coef * np.exp(expo @ x)
            vals.append(w @ powers)
            if jac:
                ders.append((w[:, None] * expo).T @ powers)      # (dim, F)
        n, d = vals
        if not jac:
            return n / d
        return n / d, (ders[0] * d - n * ders[1]) / d ** 2


def realises(net: Network, target: Network, samples: int = 3, starts: int = 16,
             tol: float = 1e-7, seed: int = 0, nfev: int = 100) -> bool:
    """Whether ``net`` realises the functions of ``target`` (numerically).

    For ``samples`` random element values of ``target`` (log-uniform in
    e^±2 [N·s/m, N/m, kg]), the element values of ``net`` are fitted by
    Levenberg–Marquardt least squares (log-parameters, up to ``starts`` random
    starts) to ``target``'s T(s) at :data:`FIT_S`.

    Parameters
    ----------
    net, target : Network
    samples : int
        Random members of ``target``'s family that ``net`` must reproduce.
    starts : int
        Random starting points per sample before giving up.
    tol : float
        Largest accepted relative error of T(s) at any point of :data:`FIT_S`.
    seed : int
        Seed of the samples and starting points.
    nfev : int
        Residual evaluations per fit, per element of ``net``.

    Returns
    -------
    bool
        True when every sample is reproduced to ``tol``.

    Notes
    -----
    Limits: a fit stuck in local minima from every start, or a sample near the
    boundary of ``net``'s family, gives a false "no" (at 5 elements the classes
    of :func:`reparameterisation_classes` vary by about 1 % with ``seed``); a
    ``target`` family only partly inside ``net``'s passes when all samples fall
    inside.  Scaling all elements scales T(s) and scaling frequency maps each
    family to itself, so unit-centred values and |s| from 0.01 to 100 rad/s are
    no restriction of scale, but widely separated time constants are not drawn.
    """
    from scipy.optimize import least_squares
    rng = np.random.default_rng(seed)
    f_net, f_target = _Model(net), _Model(target)
    for _ in range(samples):
        y = f_target(rng.uniform(-2, 2, f_target.dim))
        scale = np.abs(y)

        def residual(x):
            with np.errstate(all="ignore"):
                d = (f_net(x) - y) / scale
            return np.nan_to_num(np.concatenate([d.real, d.imag]), nan=1e6, posinf=1e6,
                                 neginf=-1e6)

        def jacobian(x):
            with np.errstate(all="ignore"):
                j = f_net(x, jac=True)[1] / scale
            return np.nan_to_num(np.concatenate([j.real, j.imag], axis=1).T, nan=0.0,
                                 posinf=0.0, neginf=0.0)

        for _ in range(starts):
            r = least_squares(residual, rng.uniform(-3, 3, f_net.dim), jac=jacobian, method="lm",
                              xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=nfev * f_net.dim)
            if np.max(np.abs(residual(r.x))) <= tol:
                break
        else:
            return False
    return True


def same_family(a: Network, b: Network, **options) -> bool:
    """Whether ``a`` and ``b`` realise the same set of functions: equal forms
    (:func:`form_key`) and each :func:`realises` the other (options as there)."""
    return form_key(a) == form_key(b) and realises(a, b, **options) and realises(b, a, **options)


def reparameterisation_classes(nets: Iterable[Network], **options) -> list[list[Network]]:
    """Networks grouped by :func:`same_family`: within each form, a network joins
    the first class whose first member it is the same family as (greedy; the
    relation is assumed transitive).

    Slow beyond 4 elements (a few seconds at 4, minutes at 5: every rejection
    costs ``starts`` failed fits); ``options`` as for :func:`realises`.
    """
    classes: list[list[Network]] = []
    for bucket in group(nets, form_key).values():
        mine: list[list[Network]] = []
        for net in bucket:
            for cls in mine:
                if realises(cls[0], net, **options) and realises(net, cls[0], **options):
                    cls.append(net)
                    break
            else:
                mine.append([net])
        classes.extend(mine)
    return classes
