"""Seat-acceleration transmissibility of the study's seats: passive, ISD network, mechatronic.

With a unit base velocity the AC node voltage of a body is its velocity
transmissibility, and because a(jω) = jω·v(jω) for base and body alike it is
also the acceleration transmissibility |a_body/a_base| = |v_body/v_base|.

Command line::

    python -m isd.transmissibility [-o DIR] [--fmin 0.5] [--fmax 20] [--force]

writes ``transmissibility.png`` (seat, head and viscera side by side) and one
``transmissibility_<body>.png`` per body into DIR (default ``out``), and prints
each curve's peak.  matplotlib is imported only to plot.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

import netlists
from analog.ac import ac
from circuits import Netlist, Probe, parse_file
from isd.errors import RoleError
from isd.seat.roles import Roles, roles_of

NETLISTS = netlists.directory()
#: Design label → netlist file (in ``netlists/``).
DESIGNS: dict[str, str] = {
    "passive (k1 ∥ c1)": "seat_passive.net",
    "ISD network (k1 ∥ b0 ∥ T(s), Table 3)": "seat_isd_network.net",
    "mechatronic (k1 ∥ b0 ∥ motor + Table 4)": "seat_mechatronic.net",
}
#: The declared probes (``*@ probe``) whose transmissibility is plotted, by role name.
PARTS: tuple[str, ...] = ("seat", "head", "viscera")


def transmissibility(netlist: Netlist, freqs: np.ndarray, parts: Sequence[str] = PARTS,
                     roles: Roles | None = None) -> dict[str, np.ndarray]:
    """|a_part / a_base| = |v_part / v_base| of declared probes over ``freqs`` (one AC sweep).

    The one transmissibility sweep of the project (the study's figures and this command
    use it).  Because a(jω) = jω·v(jω) for base and body alike, the velocity ratio is the
    acceleration transmissibility.

    Parameters
    ----------
    netlist : Netlist
        A mobility netlist (force–current analogy: node voltage = velocity [m/s]) whose
        base is driven by an AC source.
    freqs : ndarray
        Frequencies [Hz].
    parts : sequence of str
        Names of ``*@ probe`` declarations (the body parts).
    roles : Roles, optional
        By default the netlist's own declarations; the base is the second name of its
        ``*@ transmissibility SEAT BASE``.

    Returns
    -------
    dict of str to ndarray
        Transmissibility of each part [-].
    """
    roles = roles_of(netlist) if roles is None else roles
    roles.require("probes", "transmissibility")
    base = roles.transmissibility[1]
    missing = [p for p in (*parts, base) if p not in roles.probes]
    if missing:
        raise RoleError(f"no '*@ probe {missing[0]}=...' declared (probes: "
                        f"{', '.join(roles.probes) or 'none'})")
    texts = {p: Probe.from_text(roles.probes[p]).text for p in (*parts, base)}
    res = ac(netlist, np.asarray(freqs, dtype=float), probes=list(dict.fromkeys(texts.values())))
    vb = res[texts[base]]
    return {p: np.abs(res[texts[p]] / vb) for p in parts}


def curves(freqs: np.ndarray, netlists: Path = NETLISTS,
           designs: Mapping[str, str] = DESIGNS,
           parts: Sequence[str] = PARTS) -> dict[str, dict[str, np.ndarray]]:
    """Transmissibility of every part for every design: ``curves[design][part]``."""
    return {label: transmissibility(parse_file(netlists / name), freqs, parts)
            for label, name in designs.items()}


def plot(data: Mapping[str, Mapping[str, np.ndarray]], freqs: np.ndarray) -> dict[str, bytes]:
    """The combined and the per-part figures as PNG bytes, by file name."""
    import io

    from matplotlib.figure import Figure  # lazily: only plotting needs matplotlib

    bodies = list(next(iter(data.values())))
    files: dict[str, bytes] = {}

    def png(fig) -> bytes:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=120)
        return buf.getvalue()

    def draw(ax, body: str) -> None:
        styles = ("-", "-", "--", ":", "-.")  # the mechatronic curve lies on the ISD one
        for k, (label, per_body) in enumerate(data.items()):
            ax.semilogx(freqs, per_body[body], styles[k % len(styles)], label=label)
        ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|a_{body} / a_base|")
        ax.set_title(f"{body} acceleration transmissibility")
        ax.grid(True, which="both", alpha=0.3)

    fig = Figure(figsize=(5 * len(bodies), 4), layout="constrained")
    for k, body in enumerate(bodies):
        draw(fig.add_subplot(1, len(bodies), k + 1), body)
    fig.axes[0].legend(fontsize=8)
    files["transmissibility.png"] = png(fig)
    for body in bodies:
        fig = Figure(figsize=(6, 4), layout="constrained")
        ax = fig.add_subplot()
        draw(ax, body)
        ax.legend(fontsize=8)
        files[f"transmissibility_{body}.png"] = png(fig)
    return files
