"""Card patterns the mechanical reading recognises as one element, and where a card's
fields are (for located errors).

A displacement source has no single SPICE card: ``x(t)`` amperes into a 1 H inductor
give ``dx/dt`` volts, which a unity-gain E imposes as a velocity
(:class:`~circuits.analogy.mechanics.DisplacementSource`).
"""
from __future__ import annotations

import re
from collections import defaultdict

from .. import elements as el
from ..errors import SourceLoc

__all__ = ["displacement_patterns", "field_loc"]


def displacement_patterns(rest: list[el.Element], owner: dict[str, str]):
    """E key → (E, I, L): a unity E sensing a node that only a current source into a 1 H
    inductor to ground drives — the derivative circuit of a displacement source."""
    touching: dict[str, list[el.Element]] = defaultdict(list)
    sensing: dict[str, list[el.Element]] = defaultdict(list)
    for e in rest:
        for n in e.nodes[:2]:
            touching[n].append(e)
        if isinstance(e, (el.VCVS, el.VCCS)):
            for n in e.nodes[2:]:
                sensing[n].append(e)
    found = {}
    for e in rest:
        if not (isinstance(e, el.VCVS) and e.value == 1.0 and e.nodes[3] == el.GROUND):
            continue
        x = e.nodes[2]
        if x == el.GROUND or x in owner or len(sensing[x]) != 1:
            continue
        others = [t for t in touching[x]]
        srcs = [t for t in others if isinstance(t, el.CurrentSource)
                and t.nodes == (el.GROUND, x)]
        inds = [t for t in others if isinstance(t, el.Inductor) and t.value == 1.0
                and t.ic is None and set(t.nodes) == {x, el.GROUND}]
        if len(others) == 2 and len(srcs) == 1 and len(inds) == 1:
            found[e.key] = (e, srcs[0], inds[0])
    return found


def field_loc(e: el.Element, k: int) -> SourceLoc:
    """Location of whitespace-separated field ``k`` of the element's card line."""
    line = e.loc.text
    start = max(e.loc.col - 1, 0)
    tokens = list(re.finditer(r"\{[^}]*\}|'[^']*'|[^\s;]+", line[start:]))
    if k < len(tokens) and not line[start:].lstrip().startswith("+"):
        return e.loc.at_col(start + tokens[k].start() + 1)
    return e.loc
