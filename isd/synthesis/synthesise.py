"""``synthesise(T, form=...)``: certificate → network → exact round trip.

Forms (:data:`FORMS`): ``auto`` (the simplest valid realisation: a closed form
for degree ≤ 1 and for regular biquadratics, else the general engine),
``five-A1`` … ``five-D4`` and ``foster-y-*``/``foster-z-*`` (closed-form
five-element networks, :mod:`.catalogue`), ``first-order``, ``extraction``
(Foster preamble + damper extraction; fails unless every step is at ω = 0/∞),
``bott-duffin`` (the general engine; any PR function that is not lossless), ``foster1``/``foster2``
and ``cauer1``/``cauer2`` (lossless, damper–spring and damper–inerter
functions).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from isd.errors import IsdError
from isd.synthesis.catalogue import FIVE_ELEMENT, first_order, five_element_forms
from isd.synthesis.exact import realise_exact
from isd.synthesis.foster import foster
from isd.synthesis.general import EngineStats, SynthesisFailure, realise
from isd.synthesis.network import Network, from_tree
from isd.synthesis.positive_real import Certificate, certify

__all__ = ["FORMS", "Synthesis", "SynthesisError", "NotPositiveReal", "FormNotApplicable",
           "synthesise", "round_trip_residual", "residual_limit"]

#: Form name → description (``--form`` values).
FORMS: dict[str, str] = {
    "auto": "simplest valid realisation (closed form if one applies, else the general engine)",
    **{f.name: f.structure for f in FIVE_ELEMENT},
    "first-order": "degree ≤ 1: damper, spring, inerter, their pairs, or a bilinear 3-element network",
    "extraction": "Foster preamble + damper extraction at ω = 0 or ∞ (regular functions, any order)",
    "bott-duffin": "general engine: preamble, extraction, Bott–Duffin cycles (any PR, not "
                   "lossless T)",
    "foster1": "Foster I: impedance partial fractions, blocks in series",
    "foster2": "Foster II: admittance partial fractions, branches in parallel",
    "cauer1": "Cauer I: continued fraction about s = ∞",
    "cauer2": "Cauer II: continued fraction about s = 0",
}
#: Round-trip residual above which a closed form is not even listed as an alternative
#: (the Foster-type forms compute in floats; the emitted network must pass the strict
#: :func:`residual_limit` instead).
ALTERNATIVE_LIMIT = 1e-9
_EPS = 2.0 ** -52


class SynthesisError(IsdError, ValueError):
    """T(s) cannot be realised (as the requested form); ``certificate`` attached."""

    def __init__(self, message: str, certificate: Certificate | None = None) -> None:
        super().__init__(message)
        self.certificate = certificate


class NotPositiveReal(SynthesisError):
    """T(s) is not positive real: no passive network realises it."""


class FormNotApplicable(SynthesisError):
    """T(s) is PR but the requested form does not realise it."""


@dataclass(frozen=True)
class Synthesis:
    """A verified realisation of T(s).

    Attributes
    ----------
    network : Network
    form : str
        The form used (a :data:`FORMS` key).
    realisation : str
        Its class in words (e.g. "five-element, two reactive elements").
    certificate : Certificate
    alternatives : tuple of (str, Network)
        Other valid closed forms, simplest first.
    residual : float
        Exact round-trip residual (:func:`round_trip_residual`), against the function
        realised (the repaired one in tolerance mode).
    bott_duffin_cycles : int
    repair : Repair or None
        Tolerance mode: what moved from the given T (:mod:`isd.synthesis.pr_distance`).
    """

    network: Network
    form: str
    realisation: str
    certificate: Certificate
    alternatives: tuple[tuple[str, Network], ...]
    residual: float
    bott_duffin_cycles: int = 0
    repair: object = None


def round_trip_residual(network: Network, numerator, denominator) -> float:
    """max_i |A_i − B_i| / max(|A_i|, |B_i|) over the coefficients of
    A = N_net·D_T and B = N_T·D_net, all exact rationals (N/D: numerators and
    denominators of the network's exact admittance and of T).  Zero iff the
    network's admittance equals T(s) exactly."""
    s = sp.Symbol("s")
    nn, dn = network.admittance_poly()
    nt = sp.Poly([sp.Rational(c) for c in numerator], s, domain="QQ")
    dt = sp.Poly([sp.Rational(c) for c in denominator], s, domain="QQ")
    A, B = (nn * dt).all_coeffs(), (nt * dn).all_coeffs()
    m = max(len(A), len(B))
    A = [0] * (m - len(A)) + A
    B = [0] * (m - len(B)) + B
    worst = sp.Rational(0)
    for a, b in zip(A, B):
        scale = max(abs(a), abs(b))
        if scale:
            worst = max(worst, abs(a - b) / scale)
    return float(worst)


def _class(tree_name: str, net: Network, cycles: int) -> str:
    if cycles:
        return f"Bott–Duffin ({cycles} cycle{'s' if cycles > 1 else ''}), {len(net)} elements"
    return f"{tree_name}, {len(net)} elements, {net.reactive} reactive"


def residual_limit(network: Network) -> float:
    """The strict bound on :func:`round_trip_residual` for ``network``.

    Every coefficient of a series–parallel network's admittance (and of T, PR, with
    its zeros and poles in the closed left half-plane) is a sum of non-negative
    products of at most N = len(network) element values; each value is the double
    nearest to the exact one (relative error ≤ eps/2), so each coefficient of
    N_net·D_T and of N_T·D_net is within N·eps/2 of the common exact value and the
    two differ by at most N·eps relative (first order; 1 % added for the second-order
    terms).  Exact (Fraction) element values give residual 0."""
    return 1.01 * len(network) * _EPS


def synthesise(numerator, denominator, form: str = "auto",
               tolerance: float | None = None) -> Synthesis:
    """Realise the mechanical admittance T(s) = n(s)/d(s) [N·s/m].

    Parameters
    ----------
    numerator, denominator : sequence of float, int or Fraction
        Coefficients, highest power first; taken exactly (a float at its binary
        value, a Fraction as is).
    form : str
        A :data:`FORMS` key.
    tolerance : float, optional
        Tolerance mode (:func:`isd.synthesis.pr_distance.nearest_pr`): when T is not PR but a
        PR function lies within this relative coefficient change, realise that one
        (``Synthesis.repair`` says what moved); near-common pole–zero factors within
        it are cancelled.  None (default): exact, T must be PR as given.

    Returns
    -------
    Synthesis
        The network, verified: exact round-trip residual ≤ :func:`residual_limit`.

    Raises
    ------
    NotPositiveReal
        With the certificate (violated condition, witness).
    FormNotApplicable
        The requested form does not realise T(s), the realisation fails its strict
        round trip, or the form is unknown (listing the known ones).
    ValueError
        Malformed coefficients or tolerance.
    """
    if form not in FORMS:
        raise FormNotApplicable(f"unknown form '{form}'; known forms: {', '.join(FORMS)}")
    repair = None
    if tolerance is not None:
        from isd.synthesis.pr_distance import nearest_pr

        repair, best = nearest_pr(numerator, denominator, tolerance)
        if repair is None:
            cert = certify(numerator, denominator)
            near = ("no PR candidate found" if best == float("inf")
                    else f"the nearest PR candidate found is {best:.3g} away")
            raise NotPositiveReal(f"T(s) is not positive real: {cert.violated}: {cert.reason}; "
                                  f"no PR function within relative coefficient change "
                                  f"{tolerance:g} ({near})", cert)
        cert = repair.certificate
    else:
        cert = certify(numerator, denominator)
    if not cert.positive_real:
        raise NotPositiveReal(f"T(s) is not positive real: {cert.violated}: {cert.reason}", cert)
    n, d = cert.exact_numerator, cert.exact_denominator  # exact: closed forms stay rational
    closed: list[tuple[str, str, Network]] = []
    cands: list[tuple[str, str, object]] = []
    if len(n) <= 2 and len(d) <= 2:
        cands += [("first-order", name, t) for name, t in first_order(n, d)]
    if len(n) == 3 and len(d) == 3:
        cands += [(f.name, "five-element: " + f.structure, t) for f, t in five_element_forms(n, d)]
    for name, label, t in cands:
        try:
            net = from_tree(t)
        except ValueError:  # a value that rounds to 0 or overflows as a double
            continue
        if round_trip_residual(net, n, d) <= ALTERNATIVE_LIMIT:
            closed.append((name, label, net))
    closed.sort(key=lambda c: len(c[2]))  # stable: catalogue order breaks ties
    # the emitted network must pass the strict check; float-valued closed forms (the
    # Foster-type ones) are listed as alternatives when within ALTERNATIVE_LIMIT
    strict = [c for c in closed if round_trip_residual(c[2], n, d) <= residual_limit(c[2])]

    def result(name: str, label: str, net: Network, cycles: int = 0) -> Synthesis:
        res = round_trip_residual(net, cert.numerator, cert.denominator)
        limit = residual_limit(net)
        if not res <= limit:
            raise FormNotApplicable(
                f"form '{name}': round-trip self-check failed: the network's exact admittance "
                f"differs from T(s) by {res:.3g} (relative, coefficient-wise), above the "
                f"rounding bound {limit:.3g} of its {len(net)} double-valued elements "
                "(T is numerically too close to a lower-order or non-PR function; "
                "see --tolerance)", cert)
        alts = tuple((f"{c[0]}" if c[0] != "first-order" else c[1], c[2])
                     for c in closed if c[2] is not net)
        return Synthesis(net, name, _class(label, net, cycles), cert, alts, res, cycles, repair)

    def engine(policy: str, allow_bd: bool) -> tuple[Network, int]:
        st = EngineStats()
        exact = realise_exact(n, d) if policy == "auto" else None  # rational steps, exactly
        if exact is not None:
            try:
                return from_tree(exact), 0
            except ValueError:  # a value outside the double range: the 60-digit engine
                pass
        try:
            net = from_tree(realise(n, d, True, policy, st))
        except (SynthesisFailure, ValueError, ZeroDivisionError) as exc:
            raise FormNotApplicable(f"form '{form}' does not realise T(s): {exc}", cert) from None
        if st.bott_duffin and not allow_bd:
            raise FormNotApplicable(f"form '{form}': T(s) is not regular; a Bott–Duffin cycle "
                                    "is needed (use --form bott-duffin or auto)", cert)
        return net, st.bott_duffin

    if form == "auto":
        if cert.lossless:
            return result("foster2", "lossless, Foster II", _foster_net(n, d, "foster2", cert))
        try:
            net, cyc = engine("auto", True)
        except FormNotApplicable:
            if not strict:
                raise
            net, cyc = None, 0
        if strict and (net is None or len(strict[0][2]) <= len(net)):
            c = strict[0]
            return result(c[0], c[1], c[2])
        return result("bott-duffin" if cyc else "extraction",
                      "general engine" if cyc else "Foster preamble + extraction", net, cyc)
    if form == "first-order" or form in {f.name for f in FIVE_ELEMENT}:
        for c in closed:
            if c[0] == form:
                return result(form, c[1], c[2])
        why = ("T(s) is not a biquadratic with positive coefficients" if form != "first-order"
               and not (len(n) == 3 and len(d) == 3 and min(n + d) > 0)
               else "some element value would be zero or negative")
        raise FormNotApplicable(f"form '{form}' ({FORMS[form]}) does not realise T(s): {why}", cert)
    if form == "extraction":
        net, cyc = engine("auto", False)
        return result(form, FORMS[form].split(":")[0], net, cyc)
    if form == "bott-duffin":
        return _bott_duffin_form(n, d, cert, result)
    if form in ("cauer1", "cauer2"):
        net, _ = engine(form, False)
        return result(form, "Cauer " + ("I" if form == "cauer1" else "II"), net)
    return result(form, "Foster " + ("II" if form == "foster2" else "I"),
                  _foster_net(n, d, form, cert))


def _foster_net(n, d, form: str, cert: Certificate) -> Network:
    try:
        tree = foster(n, d, True) if form == "foster2" else foster(d, n, False)
        return from_tree(tree)
    except (SynthesisFailure, ValueError) as exc:
        raise FormNotApplicable(f"form '{form}' does not realise T(s): {exc}", cert) from None


def _bott_duffin_form(n, d, cert: Certificate, result) -> Synthesis:
    """``--form bott-duffin``: the general engine with Bott–Duffin cycles allowed.

    Condition implemented: T is PR and not lossless (Re T(jω) ≢ 0; a lossless T has no
    resistive part to extract, and Foster/Cauer realise it).  The engine then runs its
    preamble (jω-axis poles/zeros), damper extractions at ω = 0/∞ and, where min
    Re T(jω) is inside (0, ∞), Bott–Duffin cycles; for a regular T no cycle is needed
    and the network says so (0 cycles)."""
    if cert.lossless:
        raise FormNotApplicable("form 'bott-duffin' does not apply: T(s) is lossless "
                                "(Re T(jω) ≡ 0, springs and inerters only); use --form "
                                "foster1, foster2, cauer1 or cauer2", cert)
    st = EngineStats()
    exact = realise_exact(n, d)
    try:
        net = from_tree(exact if exact is not None else realise(n, d, True, "auto", st))
    except (SynthesisFailure, ValueError, ZeroDivisionError) as exc:
        raise FormNotApplicable(f"form 'bott-duffin' does not realise T(s): {exc}", cert) from None
    label = "general engine" if st.bott_duffin else "general engine (regular: no Bott–Duffin cycle needed)"
    return result("bott-duffin", label, net, st.bott_duffin)
