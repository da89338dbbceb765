"""The teaching page's transmissibility plot: declared probes, log–log, inline SVG.

What is plotted comes from the netlist's own declarations: ``*@ probe NAME=v(node)
…`` and ``*@ output v(node)`` (the curves), ``*@ input SOURCE`` (the source driven
with a unit phasor) and ``*@ transmissibility SEAT BASE`` (each curve is then
divided by the BASE probe: |v/v_base| = |a/a_base|, since a = jω·v for both).  The
response itself comes from a :class:`~circuits.analogy.response.ResponseProvider`
(``analog``'s, found by entry point): ``circuits`` computes nothing numeric here.
The declarations are read by :mod:`circuits.roles` (the one reader, which the
seat study uses too); a malformed one is left out, and the caption says where.
"""
from __future__ import annotations

import html
import json
import math
from dataclasses import dataclass, field

from ..directives import Probe
from ..netlist import Netlist
from ..roles import declared_roles
from .response import GROUP, ResponseProvider

__all__ = ["Declared", "Plot", "declared", "plot"]

_W, _H, _L, _R, _T, _B = 560.0, 320.0, 64.0, 120.0, 16.0, 44.0   # size and margins [px]
_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")


@dataclass(frozen=True)
class Declared:
    """The plot's declarations: curve name → probe text, the input source, the base."""

    probes: dict[str, str] = field(default_factory=dict)
    source: str | None = None
    base: str | None = None
    skipped: tuple[str, ...] = ()


@dataclass(frozen=True)
class Plot:
    """The plot's SVG (empty when there is none) and the sentence saying what it is or why not."""

    svg: str
    caption: str
    data: dict = field(default_factory=dict)


def declared(netlist: Netlist) -> Declared:
    """The curves of a netlist's declared roles (:func:`circuits.roles.declared_roles`).

    The probes, then the ``*@ output`` (as the curve ``output``); a malformed declaration
    is left out and named in ``skipped`` with its location (the page still draws).
    """
    roles = declared_roles(netlist.annotations, strict=False)
    probes = {name: Probe.from_text(text).text for name, text in roles.probes.items()}
    if roles.output is not None:
        probes.setdefault("output", Probe.from_text(roles.output).text)
    base = roles.transmissibility[1] if roles.transmissibility else None
    skipped = tuple(f"{d.message} ({d.loc})" for d in roles.problems)
    return Declared(probes, roles.source, base if base in probes else None, skipped)


def plot(netlist: Netlist, provider: ResponseProvider | None) -> Plot:
    """The transmissibility plot of the declared probes, or the reason there is none."""
    d = declared(netlist)
    if not d.probes:
        return Plot("", "No probes declared: add  *@ probe seat=v(seat)  (and  *@ input "
                        "SOURCE) to plot a transmissibility.")
    if provider is None:
        return Plot("", "The transmissibility plot needs the analog package (no frequency-"
                        f"response provider is registered under the entry-point group {GROUP}).")
    try:
        r = provider(netlist, list(dict.fromkeys(d.probes.values())), d.source)
    except Exception as exc:   # a singular circuit, an unknown source: said, never a traceback
        return Plot("", f"The frequency response could not be computed: {exc}")
    curves = {}
    for name, text in d.probes.items():
        if name == d.base:
            continue
        ref = r.values[d.probes[d.base]] if d.base else None
        curves[name] = [abs(v / ref[k]) if ref else abs(v) for k, v in enumerate(r.values[text])]
    if not curves:
        return Plot("", "Only the base probe is declared: nothing to plot against it.")
    what = (f"|v/v({d.base})| = |a/a_{d.base}|" if d.base else
            f"|v| per unit {d.source or 'AC input'}")
    data = {"freqs": list(r.freqs), "curves": curves, "quantity": what,
            "probes": {k: d.probes[k] for k in curves}, "base": d.base, "source": d.source}
    caption = (f"Transmissibility {what} of the declared probes over frequency [Hz]"
               + (f", driven by {d.source}" if d.source else "")
               + (f" ({r.method} solve)" if r.method else "") + "."
               + (f" Skipped: {'; '.join(d.skipped)}." if d.skipped else ""))
    return Plot(_svg(r.freqs, curves, what, data), caption, data)


def _ticks(lo: float, hi: float) -> list[int]:
    return list(range(math.floor(lo), math.ceil(hi) + 1))


def _svg(freqs, curves: dict[str, list[float]], what: str, data: dict) -> str:
    tiny = 1e-300   # log of an exact zero (an open probe): drawn at the bottom
    f = [math.log10(x) for x in freqs]
    ys = {k: [math.log10(max(v, tiny)) for v in vs] for k, vs in curves.items()}
    finite = [y for vs in ys.values() for y in vs if y > -290]
    ylo, yhi = (min(finite), max(finite)) if finite else (-1.0, 1.0)
    ylo, yhi = math.floor(ylo), max(math.ceil(yhi), math.floor(ylo) + 1)
    xlo, xhi = f[0], f[-1] if f[-1] > f[0] else f[0] + 1
    pw, ph = _W - _L - _R, _H - _T - _B

    def x(v): return _L + (v - xlo) / (xhi - xlo) * pw
    def y(v): return _T + (yhi - min(max(v, ylo), yhi)) / (yhi - ylo) * ph

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" class="plot" viewBox="0 0 {_W:g} {_H:g}" '
           f'role="img" aria-label="{html.escape(what)}">',
           f'<rect x="{_L:g}" y="{_T:g}" width="{pw:g}" height="{ph:g}" fill="none" '
           'stroke="#444"/>']
    for k in _ticks(xlo, xhi):
        if xlo - 1e-9 <= k <= xhi + 1e-9:
            out.append(f'<line x1="{x(k):.1f}" y1="{_T:g}" x2="{x(k):.1f}" y2="{_T + ph:g}" '
                       f'stroke="#ddd"/><text x="{x(k):.1f}" y="{_T + ph + 16:g}" '
                       f'text-anchor="middle" font-size="11">{10.0 ** k:g}</text>')
    for k in _ticks(ylo, yhi):
        out.append(f'<line x1="{_L:g}" y1="{y(k):.1f}" x2="{_L + pw:g}" y2="{y(k):.1f}" '
                   f'stroke="#ddd"/><text x="{_L - 6:g}" y="{y(k) + 4:.1f}" text-anchor="end" '
                   f'font-size="11">{10.0 ** k:g}</text>')
    out.append(f'<text x="{_L + pw / 2:g}" y="{_H - 6:g}" text-anchor="middle" '
               'font-size="12">frequency [Hz]</text>')
    out.append(f'<text transform="translate(14 {_T + ph / 2:g}) rotate(-90)" '
               f'text-anchor="middle" font-size="12">{html.escape(what)}</text>')
    for i, (name, vs) in enumerate(ys.items()):
        colour = _COLOURS[i % len(_COLOURS)]
        pts = " ".join(f"{x(a):.2f},{y(b):.2f}" for a, b in zip(f, vs))
        out.append(f'<polyline class="curve" data-probe="{html.escape(name)}" fill="none" '
                   f'stroke="{colour}" stroke-width="1.5" points="{pts}"/>')
        ly = _T + 14 + 16 * i
        out.append(f'<line x1="{_L + pw + 10:g}" y1="{ly - 4:g}" x2="{_L + pw + 28:g}" '
                   f'y2="{ly - 4:g}" stroke="{colour}" stroke-width="2"/>'
                   f'<text x="{_L + pw + 32:g}" y="{ly:g}" font-size="11">'
                   f"{html.escape(name)}</text>")
    blob = json.dumps(data).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    out.append("</svg>")
    out.append(f'<script type="application/json" id="plot-data">{blob}</script>')
    return "\n".join(out)
