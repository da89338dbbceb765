"""The lossless transmission line ``T``, as ngspice 39 reads it.

``T<name> n1 n2 n3 n4 Z0=Ω [TD=s | F=Hz [NL=λ]] [IC=v1, i1, v2, i2] [REL=…] [ABS=…]``:
port 1 is ``(n1, n2)``, port 2 ``(n3, n4)``.  As ngspice 39 (``tra`` device, checked in
its source and live): ``Z0`` (also spelled ``ZO``) must be given; ``TD`` wins over ``F``;
without ``TD`` the delay is ``NL/F`` with ``NL = 0.25`` and ``F = 1 GHz`` by default;
``IC`` is used with ``uic`` only.  ``REL``/``ABS`` steer where ngspice sets breakpoints
for delayed corners; here every delayed corner is a breakpoint, so they are accepted and
have no effect.

The element owns two branch currents ``i1`` (into ``n1``) and ``i2`` (into ``n3``).  Its
stamp is the DC form of the line as ngspice 39 writes it (traload.c, MODEDC): ``i1 = −i2``
and ``v1 − v2 = gmin·Z0·i1``, a wire of gmin·Z0 (5e-11 Ω for 50 Ω), so lines in parallel
share a DC current as in ngspice instead of leaving it undetermined; the AC analysis replaces those two rows by the line's exact chain matrix
at each frequency and the transient by the method of characteristics
(:mod:`analog.tline`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from . import elements as el

NL_DEFAULT = 0.25
#: ngspice's default gmin [S]: its DC rows are ``v1 − Z0·i1 = v2 + (1 − gmin)·Z0·i2``
DC_GMIN = 1e-12
F_DEFAULT = 1e9  # Hz


@dataclass(frozen=True)
class TransmissionLine(el.Element):
    """Lossless line of characteristic impedance ``z0`` [Ω] and one-way delay ``td`` [s].

    ``ic`` is ``(v1, i1, v2, i2)`` [V, A, V, A] (used with ``uic``).
    """

    z0: float = 50.0
    td: float = 0.0
    ic: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    letter: ClassVar[str] = "t"
    n_branches: ClassVar[int] = 2
    unit: ClassVar[str] = "Ohm"
    description: ClassVar[str] = ("T-line    T<name> n1 n2 n3 n4 Z0=Ohm [TD=s | F=Hz [NL=0.25]] "
                                  "[IC=v1,i1,v2,i2]")

    @property
    def branch_names(self) -> tuple[str, str]:
        """Names of the two branch currents (into ``n1`` and into ``n3``)."""
        return f"{self.name}#i1", f"{self.name}#i2"

    @property
    def dc_resistance(self) -> float:
        """The DC form's resistance between the ports, gmin·Z0 [Ω] (see the module)."""
        return DC_GMIN * self.z0

    def stamp(self, s: el.Stamper) -> None:
        n1, n2, n3, n4 = (s.node(n) for n in self.nodes)
        k1, k2 = (s.branch(b) for b in self.branch_names)
        for node, k, sign in ((n1, k1, 1.0), (n2, k1, -1.0), (n3, k2, 1.0), (n4, k2, -1.0)):
            s.add_g(node, k, sign)
        # DC: v(n1,n2) − v(n3,n4) − gmin·Z0·i1 = 0 and i1 + i2 = 0 (ngspice 39's MODEDC)
        for node, sign in ((n1, 1.0), (n2, -1.0), (n3, -1.0), (n4, 1.0)):
            s.add_g(k1, node, sign)
        s.add_g(k1, k1, -self.dc_resistance)
        s.add_g(k2, k1, 1.0)
        s.add_g(k2, k2, 1.0)

    def card_text(self, number) -> str:
        ic = "" if not any(self.ic) else " IC=" + ",".join(number(x) for x in self.ic)
        return (f"{self.name} {' '.join(self.nodes)} Z0={number(self.z0)} "
                f"TD={number(self.td)}{ic}")


def build(tokens, name: str, nodes_of, scope, loc, path: str) -> TransmissionLine:
    """Build a ``T`` card (``scope``: the card builder's Scope; errors abort the card)."""
    if (len(tokens) < 5 or any(t.kind != "word" for t in tokens[1:5])
            or (len(tokens) > 5 and tokens[5].text == "=")):
        scope.fail(tokens[min(len(tokens) - 1, 4)].loc,
                   f"too few fields: expected {tokens[0].text} n1 n2 n3 n4 Z0=Ohm TD=s")
    nodes = nodes_of(tokens[1:5])
    rest = tokens[5:]
    given: dict[str, tuple[float, object]] = {}
    ic: list[float] = []
    i = 0
    while i < len(rest):
        key = rest[i]
        if i + 2 >= len(rest) or rest[i + 1].text != "=":
            scope.fail(key.loc, f"expected key=value in {tokens[0].text}, got '{key.text}'")
        low = {"zo": "z0"}.get(key.lower, key.lower)
        if low == "ic":
            i += 2
            while i < len(rest) and (rest[i].text == "," or not (
                    i + 1 < len(rest) and rest[i + 1].text == "=")):
                if rest[i].text != ",":
                    ic.append(scope.value(rest[i], f"IC value {len(ic) + 1}")[0])
                i += 1
            if not 1 <= len(ic) <= 4:
                scope.fail(key.loc, f"IC takes up to 4 values (v1, i1, v2, i2), got {len(ic)}")
            continue
        if low not in ("z0", "td", "f", "nl", "rel", "abs"):
            scope.fail(key.loc, f"unknown parameter '{key.text}' of {tokens[0].text} (lossless "
                       "line: Z0, TD, F, NL, IC, REL, ABS)")
        given[low] = (scope.value(rest[i + 2], f"{tokens[0].text} {key.text}")[0], rest[i + 2])
        i += 3
    if "z0" not in given:
        scope.fail(tokens[0].loc, f"{tokens[0].text}: Z0 must be given (ngspice 39: "
                   "'transmission line z0 must be given'); write Z0=50")
    z0, z0_tok = given["z0"]
    if z0 <= 0:
        scope.fail(z0_tok.loc, f"Z0 must be > 0 Ohm, got {z0:g}")
    if "td" in given:
        td, td_tok = given["td"]
    else:
        f, td_tok = given.get("f", (F_DEFAULT, tokens[0]))
        nl = given.get("nl", (NL_DEFAULT, None))[0]
        if f <= 0 or nl <= 0:
            scope.fail(td_tok.loc, f"F and NL must be > 0 (the delay is NL/F), got F={f:g}, "
                       f"NL={nl:g}")
        td = nl / f
    if td <= 0:
        scope.fail(td_tok.loc, f"TD must be > 0 s, got {td:g}; a line without delay is a "
                   "wire: write a 0 V source")
    ic += [0.0] * (4 - len(ic))
    return TransmissionLine(name=name, nodes=nodes, loc=loc, scope=path, z0=z0, td=td,
                            ic=tuple(ic))
