"""The teaching page: one self-contained HTML file that shows the analogy.

``python -m circuits.analogy FILE --html OUT.html`` writes it (:func:`page_html`): the
mechanism, the mobility circuit and its force–voltage dual side by side (drawn by
:mod:`circuits.drawing`); clicking or hovering an element highlights it in every view
and in the table and shows its reading; the table of correspondences (the reading's
own records and the :data:`~circuits.analogy.mechanics.ANALOGY` table); the node map;
the driving-point immittance as MathML (:mod:`.page_math`); the transmissibility plot
of the declared probes (:mod:`.page_plot`).  A netlist the mechanical reading cannot
fully read still gets its page: the refused elements are drawn in the circuit views
and listed in ``ul#unread`` with the reason.

The file parses as XML after its doctype (inline SVG, CSS and a little JavaScript
without ``<`` or ``&``); nothing is fetched from the network.
"""
from __future__ import annotations

import html
import json
import re
from dataclasses import dataclass

from ..netlist import Netlist
from . import page_math, page_plot
from . import text as tx
from .mechanics import (
    ANALOGY,
    AnalogyRow,
    MechanicalElement,
    MechanicalError,
    MechatronicInerter,
)
from .nonlinear import NonlinearElement
from .reading import Reading, read_mechanical
from .response import ResponseProvider, provider

__all__ = ["Page", "page_html"]

_NOT_GIVEN = object()


@dataclass(frozen=True)
class Page:
    """A written page and what the command says about it.

    Attributes
    ----------
    html : str
        The whole file.
    notes : tuple of str
        One line each: the port chosen, why a formula or plot is missing, the unread.
    """

    html: str
    notes: tuple[str, ...]


def page_html(netlist: Netlist, port: tuple[str, str] | None = None, *,
              formula_limit: int = page_math.FORMULA_LIMIT,
              response: ResponseProvider | None | object = _NOT_GIVEN) -> Page:
    """The teaching page of a mobility netlist.

    Parameters
    ----------
    netlist : Netlist
        A parsed force–current (mobility) netlist: voltage = velocity [m/s],
        current = force [N], node 0 = the inertial frame.
    port : (str, str), optional
        Nodes of the immittance; by default the declared one (see :mod:`.page_math`).
    formula_limit : int
        Most elements whose immittance is solved exactly.
    response : ResponseProvider or None, optional
        The frequency response; by default the registered provider (None: no plot).

    Returns
    -------
    Page

    Raises
    ------
    NetlistError
        Only for a reading the tolerant mode cannot make (never for an unread element).
    """
    reading = read_mechanical(netlist, strict=False)
    chosen = page_math.choose_port(netlist, port)
    f = page_math.formula(netlist, chosen, formula_limit) if not reading.nonlinear else \
        page_math.Formula(chosen, reason="nonlinear elements (" + ", ".join(
            f"{m.kind} {m.name}" for m in reading.nonlinear) + ") have no immittance Y(s); "
            "they have one only linearised about an operating point")
    figure = page_plot.plot(netlist, provider() if response is _NOT_GIVEN else response)
    views, left_out = _views(reading)
    notes = [f"port {chosen.p} – {chosen.n}: {chosen.why}" if chosen else "no port"]
    notes += [f"no formula: {f.reason}"] if f.reason else []
    notes += [] if figure.svg else [f"no plot: {figure.caption}"]
    notes += [f"{u.loc.path}:{u.loc.line}:{u.loc.col}: no mechanical reading: {u.key}: "
              f"{u.reason}" for u in reading.unread]
    body = "\n".join([
        _header(netlist),
        '<section id="views">' + "".join(views) + "</section>",
        '<div id="reading" aria-live="polite">Click or hover an element to read it.</div>',
        _unread(reading, left_out), _table(reading), _nodes(reading),
        _formula_section(f), _plot_section(figure), _notes(reading)])
    title = html.escape(netlist.title or netlist.path)
    page = (f'<!DOCTYPE html>\n<html xmlns="http://www.w3.org/1999/xhtml" lang="en">\n<head>\n'
            '<meta charset="utf-8"/>\n'
            '<meta name="viewport" content="width=device-width, initial-scale=1"/>\n'
            f"<title>{title} — the analogy</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            f"{body}\n{_json('readings', _readings(reading))}\n<script>{_JS}</script>\n"
            "</body>\n</html>\n")
    return Page(page, tuple(notes))


# --------------------------------------------------------------------------- views
def _views(reading: Reading) -> tuple[list[str], tuple[tuple[str, str], ...]]:
    """The three drawings, each in a figure, and the (key, reason) the mechanism left out."""
    from ..drawing import mechanical_drawing, schematic_svg, to_svg, views  # only for pages

    try:
        v = views(reading)
        mech, mob, dual = (to_svg(d) for d in (v.mechanical, v.mobility, v.force_voltage))
        left_out = v.mechanical.unread
    except MechanicalError as exc:   # no dual of this network: the view says why
        drawing = mechanical_drawing(reading)
        mech, left_out = to_svg(drawing), drawing.unread
        mob = schematic_svg(reading.netlist, view="mobility")
        dual = ('<svg xmlns="http://www.w3.org/2000/svg" data-view="force-voltage" '
                f'viewBox="0 0 480 24"><text x="4" y="16" font-size="11">no force–voltage '
                f"dual: {html.escape(str(exc))}</text></svg>")
    keys = _keys(reading)
    nonlinear = {r.key for r in reading.elements
                 if r.element in {m.name for m in reading.nonlinear}}
    missing = [(k, "nonlinear: no force–voltage dual is written for it" if k in nonlinear
                else "no force–voltage analogue (no mechanical reading)")
               for k in keys if f'data-el="{html.escape(k)}"' not in dual]
    shown = [("Mechanism", "the netlist read as masses, springs, dampers and inerters", mech),
             ("Mobility circuit (force–current)", "velocity = voltage, force = current", mob),
             ("Force–voltage dual", "force = voltage, velocity = current",
              _with_missing(dual, missing))]
    return ([f'<figure class="view"><figcaption><b>{a}</b> — {b}</figcaption>{svg}</figure>'
             for a, b, svg in shown], tuple(left_out))


def _keys(reading: Reading) -> list[str]:
    """Every element key of the page, in file order (read ones, then the unread)."""
    out = [r.key for r in reading.elements] + [u.key for u in reading.unread]
    return list(dict.fromkeys(out))


def _with_missing(svg: str, keys: list[tuple[str, str]]) -> str:
    """Boxes below the drawing for elements with no force–voltage analogue (unread or
    nonlinear ones, each ``(key, why)``): each key is in every view once, the dual says
    why it has none."""
    box = re.search(r'viewBox="([-\d.e]+) ([-\d.e]+) ([-\d.e]+) ([-\d.e]+)"', svg)
    if not keys or box is None:
        return svg
    x0, y0, w, h = (float(v) for v in box.groups())
    rows = []
    for i, (k, why) in enumerate(keys):
        y = y0 + h + 8 + 22 * i
        rows.append(f'<g class="el" data-el="{html.escape(k)}"><rect x="{x0 + 4:g}" y="{y:g}" '
                    f'width="{max(w - 8, 60):g}" height="18" fill="#fff4f4" stroke="#b55"/>'
                    f'<text x="{x0 + 10:g}" y="{y + 13:g}" font-size="11">{html.escape(k)}: '
                    f"{html.escape(why)}</text></g>")
    grown = 8 + 22 * len(keys)
    svg = svg[:box.start()] + f'viewBox="{x0:g} {y0:g} {w:g} {h + grown:g}"' + svg[box.end():]
    svg = re.sub(r'(<svg[^>]*?\sheight=")([-\d.e]+)"',
                 lambda m: f'{m.group(1)}{float(m.group(2)) + grown:g}"', svg, count=1)
    end = svg.rfind("</svg>")
    return svg[:end] + "".join(rows) + svg[end:]


# --------------------------------------------------------------------------- sections
def _header(netlist: Netlist) -> str:
    return (f"<header><h1>{html.escape(netlist.title or netlist.path)}</h1>"
            f'<p>Netlist <code id="netlist-file">{html.escape(netlist.path)}</code>, read in the '
            "force–current (mobility) analogy: node voltage = velocity [m/s], current = force "
            "[N], node 0 = the inertial frame. Click an element in any drawing or in the table."
            "</p></header>")


def _unread(reading: Reading, left_out: tuple[tuple[str, str], ...]) -> str:
    """``ul#unread``: every key the mechanism leaves out, with the reading's reason."""
    where = {u.key: f" ({u.loc.path}:{u.loc.line})" for u in reading.unread}
    items = "".join(f'<li data-el="{html.escape(k)}">{html.escape(why)}'
                    f"{html.escape(where.get(k, ''))}</li>" for k, why in left_out)
    lead = ("These elements have no mechanical reading; they are drawn in the circuit views "
            "only:" if left_out else "Every element has a mechanical reading.")
    return f'<section><h2>No mechanical reading</h2><p>{lead}</p><ul id="unread">{items}</ul>' \
           "</section>"


def _row_of(mech: MechanicalElement | None, key: str) -> AnalogyRow | None:
    """The analogy-table row a card stands in (a motor's ball-screw C is an inerter)."""
    if mech is None:
        return None
    kind = mech.kind
    if isinstance(mech, MechatronicInerter):
        kind = "motor" if key.startswith("x") else "inerter"
    return next((r for r in ANALOGY if r.kind == kind or r.kind.startswith(kind + " ")), None)


def _table(reading: Reading) -> str:
    by_name = {m.name.lower(): m for m in reading.network.elements + reading.nonlinear}
    rows = []
    for r in reading.elements:
        mech = by_name.get((r.element or "").lower())
        row = _row_of(mech, r.key)
        if mech is None:
            what, value = "— (" + ("electrical" if "motor" in r.statement else "none") + ")", ""
        elif isinstance(mech, MechatronicInerter) and not r.key.startswith("x"):
            what, value = f"ball screw of {mech.kind} {mech.name}", f"b = {tx.q(mech.inertance)} kg"
        else:
            value, unit = tx.value_unit(mech)
            what, value = f"{mech.kind} {mech.name}", f"{value} {unit}".strip()
        mob, fv = (row.mobility, row.impedance) if row else (
            ("itself", "itself, behind the motor's gyrator") if "motor" in r.statement else
            (f"B sources of lib/nonlinear.lib ({mech.subckt})", "none written (nonlinear)")
            if isinstance(mech, NonlinearElement) else ("", ""))
        cells = (r.card, what, value, mob, fv)
        rows.append(f'<tr data-el="{html.escape(r.key)}">'
                    + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    for u in reading.unread:
        rows.append(f'<tr data-el="{html.escape(u.key)}" class="unread"><td>'
                    f"{html.escape(_card(reading, u.key))}</td><td>no mechanical reading</td>"
                    f'<td colspan="3">{html.escape(u.reason)}</td></tr>')
    head = "".join(f"<th>{h}</th>" for h in ("card", "mechanical element", "value",
                                              "mobility (force–current)", "force–voltage"))
    return (f'<section><h2>Correspondences</h2><table id="correspondence"><thead><tr>{head}</tr>'
            f"</thead><tbody>{''.join(rows)}</tbody></table></section>")


def _nodes(reading: Reading) -> str:
    rows = "".join(f'<tr data-node="{html.escape(n.node)}"><td><code>{html.escape(n.node)}</code>'
                   f"</td><td>{html.escape(n.statement)}</td><td>{n.domain}</td></tr>"
                   for n in reading.nodes)
    return ('<section><h2>Node map</h2><table id="nodes"><thead><tr><th>node</th>'
            "<th>node voltage = velocity of</th><th>domain</th></tr></thead>"
            f"<tbody>{rows}</tbody></table></section>")


def _formula_section(f: page_math.Formula) -> str:
    port = (f"<p>Port <code>{html.escape(f.port.p)}</code> – <code>{html.escape(f.port.n)}"
            f"</code>: {html.escape(f.port.why)}. Y = F/v [N·s/m], the force into "
            f"{html.escape(f.port.p)} per velocity across the port; independent sources set "
            f"to zero{'; ' + html.escape(f.scope) if f.scope else ''}.</p>") if f.port else ""
    shown = f.mathml or f'<p class="why">No formula: {html.escape(f.reason)}</p>'
    return f'<section id="immittance"><h2>Driving-point admittance</h2>{port}{shown}</section>'


def _plot_section(p: page_plot.Plot) -> str:
    body = p.svg if p.svg else ""
    return (f'<section id="transmissibility"><h2>Transmissibility</h2>{body}'
            f'<p class="caption">{html.escape(p.caption)}</p></section>')


def _notes(reading: Reading) -> str:
    if not reading.notes:
        return ""
    items = "".join(f"<li>{html.escape(t)}</li>" for t in reading.notes)
    return f"<section><h2>How ambiguous cards were read</h2><ul>{items}</ul></section>"


# --------------------------------------------------------------------------- script
def _card(reading: Reading, key: str) -> str:
    net = reading.netlist
    obj = next((e for e in net.elements if e.key == key), None) or next(
        (i for i in net.instances if i.name == key), None)
    return tx.card(obj) if obj is not None else key


def _readings(reading: Reading) -> dict[str, str]:
    """Key → its reading, as the page shows it ("Cm1 seat 0 80 → mass m = 80 kg: …")."""
    out = {r.key: f"{r.card} {tx.ARROW} {r.statement}" for r in reading.elements}
    out.update({u.key: f"{_card(reading, u.key)} {tx.ARROW} no mechanical reading: {u.reason}"
                for u in reading.unread})
    return out


def _json(ident: str, data: object) -> str:
    """JSON in a script element; ``<``, ``>`` and ``&`` escaped so it is XML and HTML alike."""
    blob = json.dumps(data, ensure_ascii=False)
    blob = blob.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return f'<script type="application/json" id="{ident}">{blob}</script>'


_CSS = """
body{font-family:system-ui,sans-serif;margin:1rem 2rem;color:#222}
#views{display:grid;grid-template-columns:repeat(auto-fit,minmax(320px,1fr));gap:1rem}
figure.view{margin:0;border:1px solid #ccc;border-radius:6px;padding:.5rem;overflow:auto}
figure.view svg{width:100%;height:auto}
#reading{position:sticky;top:0;background:#fffbe6;border:1px solid #e6d48a;padding:.5rem;
  margin:1rem 0;min-height:1.4em;z-index:2}
g.el{cursor:pointer}
g.el.hl *{stroke:#d62728 !important}
g.el.hl text{fill:#d62728 !important;stroke:none !important}
g.inst{cursor:pointer}
g.expansion{display:none}
g.expansion.open{display:inline}
tr.hl,li.hl{background:#ffe3e3}
table{border-collapse:collapse;margin:.5rem 0}
td,th{border:1px solid #ddd;padding:.2rem .5rem;text-align:left;vertical-align:top}
svg.plot{max-width:720px;width:100%;height:auto}
.why,.caption{color:#555}
"""

# No "<" and no "&" in the script: the page stays well-formed XML.
_JS = """
(function () {
  var text = JSON.parse(document.getElementById('readings').textContent);
  var out = document.getElementById('reading');
  var all = Array.prototype.slice.call(document.querySelectorAll('[data-el]'));
  function pick(key) {
    all.forEach(function (e) {
      if (e.getAttribute('data-el') === key) { e.classList.add('hl'); }
      else { e.classList.remove('hl'); }
    });
    out.textContent = text[key] || key;
  }
  all.forEach(function (e) {
    var key = e.getAttribute('data-el');
    if (!key) { return; }
    e.addEventListener('click', function (ev) { ev.stopPropagation(); pick(key); });
    e.addEventListener('mouseenter', function () { pick(key); });
  });
  document.querySelectorAll('g.inst[data-inst]').forEach(function (box) {
    box.addEventListener('click', function (ev) {
      ev.stopPropagation();
      var name = box.getAttribute('data-inst');
      var svg = box.closest('svg');
      svg.querySelectorAll('g.expansion').forEach(function (x) {
        if (x.getAttribute('data-inst') !== name) { return; }
        var open = !x.classList.contains('open');
        x.classList.toggle('open', open);
        x.style.display = open ? 'inline' : 'none';
      });
    });
  });
})();
"""
