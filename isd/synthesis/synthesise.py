"""``synthesise(T, form=...)``: certificate → network → exact round trip.

Forms (:data:`FORMS`): ``auto`` (the simplest valid realisation: a closed form
for degree ≤ 1 and for regular biquadratics, else the general engine),
``five-A1`` … ``five-D4`` and ``foster-y-*``/``foster-z-*`` (closed-form
five-element networks, :mod:`.catalogue`), ``first-order``, ``extraction``
(Foster preamble + damper extraction; fails unless every step is at ω = 0/∞),
``bott-duffin`` (the general engine, any PR function), ``foster1``/``foster2``
and ``cauer1``/``cauer2`` (lossless, damper–spring and damper–inerter
functions).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..positive_real import Certificate, certify
from .catalogue import FIVE_ELEMENT, first_order, five_element_forms
from .foster import foster
from .general import EngineStats, SynthesisFailure, realise
from .network import Network, from_tree

__all__ = ["FORMS", "Synthesis", "SynthesisError", "NotPositiveReal", "FormNotApplicable",
           "synthesise", "round_trip_residual"]

#: Form name → description (``--form`` values).
FORMS: dict[str, str] = {
    "auto": "simplest valid realisation (closed form if one applies, else the general engine)",
    **{f.name: f.structure for f in FIVE_ELEMENT},
    "first-order": "degree ≤ 1: damper, spring, inerter, their pairs, or a bilinear 3-element network",
    "extraction": "Foster preamble + damper extraction at ω = 0 or ∞ (regular functions, any order)",
    "bott-duffin": "general engine: preamble, extraction, Bott–Duffin cycles (any PR function)",
    "foster1": "Foster I: impedance partial fractions, blocks in series",
    "foster2": "Foster II: admittance partial fractions, branches in parallel",
    "cauer1": "Cauer I: continued fraction about s = ∞",
    "cauer2": "Cauer II: continued fraction about s = 0",
}
#: Round-trip residual above which a realisation is rejected.
RESIDUAL_LIMIT = 1e-9


class SynthesisError(ValueError):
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
        Exact round-trip residual (:func:`round_trip_residual`).
    bott_duffin_cycles : int
    """

    network: Network
    form: str
    realisation: str
    certificate: Certificate
    alternatives: tuple[tuple[str, Network], ...]
    residual: float
    bott_duffin_cycles: int = 0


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


def synthesise(numerator, denominator, form: str = "auto") -> Synthesis:
    """Realise the mechanical admittance T(s) = n(s)/d(s) [N·s/m].

    Parameters
    ----------
    numerator, denominator : sequence of float
        Coefficients, highest power first.
    form : str
        A :data:`FORMS` key.

    Returns
    -------
    Synthesis
        The network, verified: exact round-trip residual ≤ 1e-9.

    Raises
    ------
    NotPositiveReal
        With the certificate (violated condition, witness).
    FormNotApplicable
        The requested form does not realise T(s) (unknown forms too, listing
        the known ones).
    ValueError
        Malformed coefficients.
    """
    if form not in FORMS:
        raise FormNotApplicable(f"unknown form '{form}'; known forms: {', '.join(FORMS)}")
    cert = certify(numerator, denominator)
    if not cert.positive_real:
        raise NotPositiveReal(f"T(s) is not positive real: {cert.violated}: {cert.reason}", cert)
    n, d = cert.exact_numerator, cert.exact_denominator  # exact: closed forms stay rational
    closed: list[tuple[str, str, Network]] = []
    if len(n) <= 2 and len(d) <= 2:
        closed += [("first-order", name, from_tree(t)) for name, t in first_order(n, d)]
    if len(n) == 3 and len(d) == 3:
        closed += [(f.name, "five-element: " + f.structure, from_tree(t))
                   for f, t in five_element_forms(n, d)]
    closed = [c for c in closed if round_trip_residual(c[2], n, d) <= RESIDUAL_LIMIT]
    closed.sort(key=lambda c: len(c[2]))  # stable: catalogue order breaks ties

    def result(name: str, label: str, net: Network, cycles: int = 0) -> Synthesis:
        res = round_trip_residual(net, cert.numerator, cert.denominator)
        if not res <= RESIDUAL_LIMIT:
            raise FormNotApplicable(f"form '{name}': round-trip residual {res:.3g} exceeds "
                                    f"{RESIDUAL_LIMIT:g}", cert)
        alts = tuple((f"{c[0]}" if c[0] != "first-order" else c[1], c[2])
                     for c in closed if c[2] is not net)
        return Synthesis(net, name, _class(label, net, cycles), cert, alts, res, cycles)

    def engine(policy: str, allow_bd: bool) -> tuple[Network, int]:
        st = EngineStats()
        try:
            net = from_tree(realise(n, d, True, policy, st))
        except (SynthesisFailure, ValueError) as exc:
            raise FormNotApplicable(f"form '{form}' does not realise T(s): {exc}", cert) from None
        if st.bott_duffin and not allow_bd:
            raise FormNotApplicable(f"form '{form}': T(s) is not regular; a Bott–Duffin cycle "
                                    "is needed (use --form bott-duffin or auto)", cert)
        return net, st.bott_duffin

    if form == "auto":
        if cert.lossless:
            return result("foster2", "lossless, Foster II", from_tree(foster(n, d, True)))
        net, cyc = engine("auto", True)
        if closed and len(closed[0][2]) <= len(net):
            c = closed[0]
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
    if form in ("extraction", "bott-duffin"):
        net, cyc = engine("auto", form == "bott-duffin")
        return result(form, FORMS[form].split(":")[0], net, cyc)
    if form in ("cauer1", "cauer2"):
        net, _ = engine(form, False)
        return result(form, "Cauer " + ("I" if form == "cauer1" else "II"), net)
    try:
        tree = foster(n, d, True) if form == "foster2" else foster(d, n, False)
    except SynthesisFailure as exc:
        raise FormNotApplicable(f"form '{form}' does not realise T(s): {exc}", cert) from None
    return result(form, "Foster " + ("II" if form == "foster2" else "I"), from_tree(tree))
