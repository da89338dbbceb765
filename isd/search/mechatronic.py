"""The best network of a search as a mechatronic inerter: b0 ∥ motor + R/L/C network.

The study's Formula 14 maps each mechanical element of the network onto the motor's
external network with the same topology: damper c → R = Km/c [Ω], spring k → L = Km/k
[H], inerter b → C = b/Km [F]; the ball-screw inertance b0 stays mechanical.  In the
mobility analogy the motor (``netlists/lib/twoports.lib``) is an ideal transformer of
ratio √Km, so the device's admittance is b0·s + Km·Y_e(s) = b0·s + T(s).
"""
from __future__ import annotations

import re

from circuits.analogy.spice import two_port_text

_CARD = re.compile(r"^([RLC])(\S*)\s+(\S+)\s+(\S+)\s+\{(.+)\}\s*$", re.I)
_MAP = {"r": ("1/", "{km/%s}"), "l": ("1/", "{km/%s}"), "c": ("", "{%s/km}")}


def mechatronic_subckt(tnet: str, b0: float, km: float, name: str = "TMECH") -> str:
    """``.subckt TMECH p n params: km=… <network parameters>``: b0 between p and n, the motor
    from p–n to its electrical port e–0, and the mapped R/L/C network on e–0.

    ``tnet`` is a ``.subckt TNET p n params: …`` text whose cards are ``R… a b {1/c}``,
    ``L… a b {1/k}``, ``C… a b {b}`` (as the search stores them).
    """
    header, cards = None, []
    for raw in tnet.splitlines():
        line = raw.strip()
        if not line or line.startswith("*") or line.lower().startswith(".ends"):
            continue
        if line.lower().startswith(".subckt"):
            header = line
            continue
        if line.startswith("+") and header is not None and not cards:
            header += " " + line[1:].strip()
            continue
        m = _CARD.match(line)
        if not m:
            raise ValueError(f"not a network card of the search: {line!r}")
        letter, rest, a, b, expr = m.groups()
        prefix, template = _MAP[letter.lower()]
        if not expr.startswith(prefix):
            raise ValueError(f"unexpected value {{{expr}}} on {line!r}")
        param = expr[len(prefix):]

        def node(x: str) -> str:  # the network's port p–n becomes the motor's e–0
            return {"p": "e", "n": "0"}.get(x.lower(), f"e_{x}")

        cards.append(f"{letter.upper()}e{rest} {node(a)} {node(b)} {template % param}")
    if header is None:
        raise ValueError("no .subckt line in the network text")
    params = header.split("params:", 1)[1].strip() if "params:" in header else ""
    motor = two_port_text("motor")
    return "\n".join(["* b0 ∥ motor (transformer of ratio sqrt(km)) closed by the network mapped by "
                      "Formula 14: R = km/c, L = km/k, C = b/km",
                      motor,
                      f".subckt {name} p n params: km={km!r} b0={b0!r} {params}".rstrip(),
                      "Cb0 p n {b0}",
                      "Xm p n e 0 motor km={km}",
                      *cards, f".ends {name}", ""])
