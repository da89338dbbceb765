"""The mechatronic inerter: mechanical network ⇄ the motor's external R/L/C network.

A ball-screw inerter (inertance b0) turns a rotary motor (back-emf e = K·v,
force F = K·i, Km = K² [H·N/m]; winding losses neglected).  The motor branch
has mechanical admittance F/v = Km·Y_e(s), Y_e the admittance of the external
electrical network, so a mechanical network T(s) maps onto the same topology
with (study's Formula 14)

    R = Km/c,   L = Km/k,   C = b/Km

(damper c ↔ resistor R, spring k ↔ inductor L, inerter b ↔ capacitor C).  The
physical inerter b0 stays mechanical, in parallel: the whole device has
admittance b0·s + T(s).  In the mobility analogy the motor is an ideal
transformer of ratio K (subcircuit ``motor``), never a gyrator.

The study's numbers are read from ``netlists/lib/paper_params.lib``, the
source the netlists include: :func:`km_study`, :func:`b0_study`, :func:`table2`
(T(s) as printed, three significant figures), :func:`table3` (the Fig. 3
element values the models use) and :func:`table4` (the electrical values as
printed; the netlists derive theirs from Table 3 by Formula 14).  The old
constant names ``KM_STUDY``, ``B0_STUDY``, ``TABLE2``, ``TABLE3``, ``TABLE4``
remain as aliases of these functions' values.  :func:`table3_to_table2` and
:func:`table3_to_table4` reproduce the printed tables; :func:`conditioning`
shows why Table 2 → Table 3 cannot be recovered.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import netlists
from circuits.analogy import (
    ElectricalElement,
    MechanicalNetwork,
    MechatronicInerter,
    VelocitySource,
)
from circuits.elements import GROUND
from circuits.library import lib_param
from isd.synthesis.netlists import AC_CARD, NOOPAC
from isd.synthesis.network import (
    Leaf,
    Network,
    Parallel,
    Series,
    Tree,
    element,
    leaves,
    with_values,
)

__all__ = ["PAPER_PARAMS", "paper_param", "km_study", "b0_study", "table2", "table3", "table4",
           "KM_STUDY", "B0_STUDY", "TABLE2", "TABLE3", "TABLE4", "ElectricalElement",
           "ElectricalNetwork", "to_electrical", "to_mechanical", "formula13", "table3_network",
           "table3_to_table2", "table3_to_table4", "conditioning", "electrical_netlist",
           "mechatronic_lib", "E_KIND", "E_UNIT"]

#: The library file (bundled ``lib/`` of :mod:`netlists`) holding the study's parameters.
PAPER_PARAMS = "paper_params.lib"


# --------------------------------------------------------------------------- the study's numbers
def paper_param(name: str) -> float:
    """``.param name`` of the bundled ``lib/paper_params.lib`` (SI units; read once).

    Raises
    ------
    circuits.library.LibraryError
        The library file is absent, or has no such ``.param`` (the message names
        the file and the parameter).
    """
    return lib_param(netlists.lib(PAPER_PARAMS), name)


def km_study() -> float:
    """The study's motor constant Km = K² [H·N/m] (``.param km``)."""
    return paper_param("km")


def b0_study() -> float:
    """The study's physical inerter b0 [kg] (Table 2, ``.param b0``)."""
    return paper_param("b0")


def table2() -> dict[str, tuple[float, float, float]]:
    """Table 2 as printed: T(s) = (A2 s² + A1 s + A0)/(B2 s² + B1 s + B0) [N·s/m].

    Returns
    -------
    dict
        ``numerator`` (A2, A1, A0) and ``denominator`` (B2, B1, B0), highest
        power first, from ``.param t2_a2`` … ``t2_b0`` (three significant figures).
    """
    return {"numerator": tuple(paper_param(f"t2_a{i}") for i in (2, 1, 0)),
            "denominator": tuple(paper_param(f"t2_b{i}") for i in (2, 1, 0))}


def table3() -> dict[str, float]:
    """Table 3: the Fig. 3 network c11 ∥ [k11 — (c33 ∥ (c22 — b1))] [N·s/m, N/m, kg].

    These are the model values (``.param c11, c22, c33, k11, b1``).
    """
    return {k: paper_param(k) for k in ("c11", "c22", "c33", "k11", "b1")}


def table4() -> dict[str, float]:
    """Table 4 as printed: the external network R1, R2, R3 [Ω], L [H], C [F].

    R1 ↔ c11, R2 ↔ c22, R3 ↔ c33, L ↔ k11, C ↔ b1, from ``.param t4_r1`` …
    ``t4_c``.  Used only to check the reproduction: the netlists derive the
    network from Table 3 by Formula 14 (``.param re1`` … ``ce``).
    """
    return {k: paper_param("t4_" + k.lower()) for k in ("R1", "R2", "R3", "L", "C")}


# the former constants, computed on first access (they come from the library file)
_ALIASES = {"KM_STUDY": km_study, "B0_STUDY": b0_study, "TABLE2": table2, "TABLE3": table3,
            "TABLE4": table4}


def __getattr__(name: str):
    if name in _ALIASES:
        return _ALIASES[name]()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# --------------------------------------------------------------------------- Formula 14
#: Formula 14's pairs: damper ↔ resistor, spring ↔ inductor, inerter ↔ capacitor.
_E_LETTER = {"damper": "R", "spring": "L", "inerter": "C"}
_M_KIND = {v: k for k, v in _E_LETTER.items()}
_M_PREFIX = {"damper": "c", "spring": "k", "inerter": "b"}
#: Kind word and ASCII SI unit of each electrical element letter (for reports).
E_KIND: dict[str, str] = {"R": "resistor", "L": "inductor", "C": "capacitor"}
E_UNIT: dict[str, str] = {"R": "Ohm", "L": "H", "C": "F"}


@dataclass(frozen=True)
class ElectricalNetwork:
    """The motor's external network (same topology as the mechanical one).

    Attributes
    ----------
    elements : tuple of circuits.analogy.ElectricalElement
        R [Ω], L [H], C [F]; netlist name ``kind + name`` (``R11``).
    km : float
        Motor constant used for the mapping [H·N/m].
    p, n : str
        Terminals (motor + and − terminals).
    """

    elements: tuple[ElectricalElement, ...]
    km: float
    p: str = "p"
    n: str = "n"
    tree: Tree | None = field(default=None, compare=False, repr=False)

    def values(self) -> dict[str, float]:
        """Card name (``R11``, ``L11``, ``C1``) → value [Ω, H, F]."""
        return {e.card_name: e.value for e in self.elements}

    def admittance(self):
        """Y_e(s) [S] as a sympy expression: T(s)/Km."""
        import sympy as sp

        return sp.cancel(to_mechanical(self).admittance() / sp.Rational(self.km))

    def motor(self, name: str, a: str, b: str, b0: float) -> MechatronicInerter:
        """The mechatronic inerter ``name`` between ``a`` and ``b``: ball screw ``b0``
        [kg] (card ``Cb0``) ∥ motor ``km`` closed by this network, whose terminals
        are the motor's ``e`` and ground and whose other nodes get the prefix ``e_``."""
        ren = {self.p: "e", self.n: GROUND}
        net = tuple(dataclasses.replace(x, n1=ren.get(x.n1, "e_" + x.n1),
                                        n2=ren.get(x.n2, "e_" + x.n2)) for x in self.elements)
        return MechatronicInerter(name, a, b, self.km, net, ("e", GROUND), b0, "b0")


def to_electrical(net: Network, km: float | None = None) -> ElectricalNetwork:
    """Formula 14: R = Km/c, L = Km/k, C = b/Km on the same nodes (``c11`` → ``R11``,
    ``k11`` → ``L11``, ``b1`` → ``C1``); ``km`` [H·N/m] defaults to :func:`km_study`."""
    if km is None:
        km = km_study()
    if not (km > 0 and math.isfinite(km)):
        raise ValueError(f"km must be positive and finite, got {km!r}")
    out = []
    for e in net.elements:
        v = e.value / km if e.kind == "inerter" else km / e.value
        if not (0.0 < v < math.inf):  # a T(s) too small or too large for doubles
            formula = f"{e.name}/km" if e.kind == "inerter" else f"km/{e.name}"
            raise ValueError(f"{_E_LETTER[e.kind]}{e.name[1:]} = {formula} = {v!r} overflows the "
                             f"float range ({e.name} = {e.value!r}, km = {km!r}); T(s) is too "
                             "small or too large to map onto an R/L/C network")
        out.append(ElectricalElement(_E_LETTER[e.kind], e.name[1:], e.a, e.b, v))
    return ElectricalNetwork(tuple(out), km, net.p, net.n, net.tree)


def to_mechanical(enet: ElectricalNetwork) -> Network:
    """Inverse of :func:`to_electrical`: c = Km/R, k = Km/L, b = Km·C."""
    km = enet.km
    elems = []
    for e in enet.elements:
        kind = _M_KIND[e.kind]
        v = e.value * km if kind == "inerter" else km / e.value
        elems.append(element(kind, _M_PREFIX[kind] + e.name, e.n1, e.n2, v))
    values = {e.name: e.value for e in elems}
    tree = enet.tree
    if tree is not None and not all(lf.name in values for lf in leaves(tree)):
        tree = None  # the tree names elements this network does not have
    return Network(tuple(elems), enet.p, enet.n,
                   None if tree is None else with_values(tree, values))


# --------------------------------------------------------------------------- the study
def formula13(c11: float, c22: float, c33: float, k11: float, b1: float):
    """Study's Formula 13: coefficients of T(s) of c11 ∥ [k11 — (c33 ∥ (c22 — b1))].

    Returns
    -------
    (num, den) : tuple of three floats each, highest power first [N·s/m scaling].
    """
    num = (b1 * c11 * (c22 + c33), c11 * c22 * c33 + (c11 + c22 + c33) * k11 * b1,
           k11 * c22 * (c11 + c33))
    den = (b1 * (c22 + c33), c22 * c33 + k11 * b1, k11 * c22)
    return num, den


def table3_network() -> Network:
    """Table 3's element values on the Fig. 3 topology."""
    from isd.synthesis.network import from_tree

    t = table3()
    tree = Parallel((Leaf("damper", t["c11"], "c11"),
                     Series((Leaf("spring", t["k11"], "k11"),
                             Parallel((Leaf("damper", t["c33"], "c33"),
                                       Series((Leaf("damper", t["c22"], "c22"),
                                               Leaf("inerter", t["b1"], "b1")))))))))
    return from_tree(tree)


def _sig(x: float, n: int = 3) -> float:
    return float(f"{x:.{n - 1}e}")


def _printed_digits(x: float) -> int:
    """Significant figures of a value as the library writes it (``3686.4`` → 5).

    Trailing zeros of an integer part count as not significant: the printed
    tables have none, so the count is exact for them.
    """
    digits = repr(float(x)).lower().split("e")[0].lstrip("-")
    digits = digits.removesuffix(".0").replace(".", "")
    return max(1, len(digits.strip("0")))


def table3_to_table2() -> dict:
    """Formula 13 on Table 3: exact coefficients, rounded to 3 s.f., and whether the
    rounding equals Table 2."""
    num, den = formula13(**table3())
    rounded = (tuple(map(_sig, num)), tuple(map(_sig, den)))
    t2 = table2()
    return {"numerator": num, "denominator": den, "rounded": rounded,
            "matches": rounded == (t2["numerator"], t2["denominator"])}


def table3_to_table4(km: float | None = None) -> dict:
    """Formula 14 on Table 3: R1 = Km/c11, R2 = Km/c22, R3 = Km/c33, L = Km/k11,
    C = b1/Km, and their agreement with the printed Table 4 at its printed precision.

    Parameters
    ----------
    km : float, optional
        Motor constant [H·N/m]; default :func:`km_study`.

    Returns
    -------
    dict
        ``values`` (R1, R2, R3 [Ω], L [H], C [F]), ``digits`` (significant
        figures of each printed value) and ``matches`` (value rounded to those
        figures equals the printed one).
    """
    km = km_study() if km is None else km
    t, printed = table3(), table4()
    vals = {"R1": km / t["c11"], "R2": km / t["c22"], "R3": km / t["c33"], "L": km / t["k11"],
            "C": t["b1"] / km}
    digits = {k: _printed_digits(v) for k, v in printed.items()}
    match = {k: _sig(v, digits[k]) == _sig(printed[k], digits[k]) for k, v in vals.items()}
    return {"values": vals, "digits": digits, "matches": match}


def conditioning() -> dict:
    """Why Table 2 → Table 3 is ill-conditioned.

    In the Fig. 3 closed form c33 = A0/B0 − A2/B2 = T(0) − T(∞): two numbers
    near 632 N·s/m whose difference is ~1 N·s/m.  Its relative condition number
    κ = (|A0/B0| + |A2/B2|)·2 / |c33| (each of the four coefficients enters with
    weight one) amplifies the ±0.5-unit rounding of three significant figures.

    Returns
    -------
    dict
        ``c33_from_table2`` (closed form on the rounded Table 2), ``kappa``
        (at Table 3's exact coefficients), ``c33_range`` (min and max of c33
        over every coefficient set that rounds to Table 2: c33 is monotone in
        each coefficient, so the extremes are at interval corners), and the
        synthesised Fig. 3 values from Table 2.
    """
    from isd.synthesis.catalogue import FIVE_ELEMENT

    t2, t3 = table2(), table3()
    (a2, _, a0), (b2, _, b0) = t2["numerator"], t2["denominator"]
    c33 = a0 / b0 - a2 / b2
    num, den = formula13(**t3)
    kappa = 2 * (num[2] / den[2] + num[0] / den[0]) / t3["c33"]

    def half_ulp(x: float) -> float:
        return 0.5 * 10 ** (math.floor(math.log10(abs(x))) - 2)

    lo = (a0 - half_ulp(a0)) / (b0 + half_ulp(b0)) - (a2 + half_ulp(a2)) / (b2 - half_ulp(b2))
    hi = (a0 + half_ulp(a0)) / (b0 - half_ulp(b0)) - (a2 - half_ulp(a2)) / (b2 + half_ulp(b2))
    tree = FIVE_ELEMENT[0].build(t2["numerator"], t2["denominator"])
    from isd.synthesis.network import from_tree

    values = from_tree(tree).values() if tree is not None else {}
    return {"c33_from_table2": c33, "kappa": kappa, "c33_range": (lo, hi),
            "synthesised": values, "relative_rounding": max(half_ulp(x) / x for x in
                                                              (a0, b0, a2, b2))}


# --------------------------------------------------------------------------- netlists
def electrical_netlist(enet: ElectricalNetwork, b0: float, title: str = "mechatronic inerter",
                       ac_card: str = AC_CARD) -> str:
    """Runnable ``.net``: unit velocity source across b0 ∥ motor(km) closed by the
    R/L/C network; ``i(Vseat) = b0·jω + T(jω)`` [N·s/m], ``v(e)`` the motor voltage [V].

    Written by :meth:`circuits.analogy.MechanicalNetwork.to_net` from the
    mechatronic inerter ``m`` (:meth:`ElectricalNetwork.motor`) between ``base``
    and ``seat``; ``b0`` [kg] is the ball screw's inertance.
    """
    mech = MechanicalNetwork((VelocitySource("base", "base", dc=0.0, ac=1.0),
                              VelocitySource("seat", "seat", dc=0.0),
                              enet.motor("m", "base", "seat", b0)), title)
    return mech.to_net((ac_card, NOOPAC), ["i(vseat)", "i(vbase)", "v(e)"],
                       notes=["b0 is the physical inerter; the motor is closed by the external",
                              f"R/L/C network [Ohm, H, F] (Formula 14).  km = {enet.km!r} H*N/m."])


def mechatronic_lib(enet: ElectricalNetwork, b0: float, name: str = "TMECH") -> str:
    """``.subckt TMECH p n``: inerter b0 [kg] ∥ motor closed by the network; admittance
    b0·s + T(s) [N·s/m].  The motor's electrical side is referenced to ground node 0
    (the motor's controlled sources isolate it from the mechanical side).  Written by
    :meth:`circuits.analogy.MechanicalNetwork.subckt_text`, values as ``params:``."""
    head = [f"* {name}: mechatronic inerter, admittance b0*s + T(s) [N*s/m], mobility analogy",
            f"* b0 = {b0!r} kg, km = {enet.km!r} H*N/m; external network [Ohm, H, F]:",
            *[f"*   {e.card_name} = {e.value:.6g} {E_UNIT[e.kind]}" for e in enet.elements]]
    mech = MechanicalNetwork((enet.motor("m", "p", "n", b0),))
    return "\n".join(head) + "\n" + mech.subckt_text(name, ("p", "n"))
