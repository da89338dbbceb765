"""A part of a netlist named by its elements, instances or subcircuit: ``--only``.

:func:`select` resolves names, as written and case-insensitive, to the flattened
elements they stand for:

* an element's name (``Rc11``; inside a subcircuit its flattened key, ``c.xh.cm1``);
* a subcircuit instance (``Xh``): every element inside it, nested instances included;
* a subcircuit definition (``seat_human``) that has exactly one instance: that instance;
* :data:`NETWORK` (``@network``), alone: the members of the netlist's declared
  ``*@ network …`` annotation (elements or instances, read by :mod:`circuits.roles`),
  each located in the file.

A K coupling comes with its two inductors when both are selected.  A controlled source
whose controlling current or voltage lies outside the selection is an error (its
meaning would change), as is a name that is none of the above, with the closest names.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Sequence

from . import elements as el
from .errors import CircuitError, SourceLoc
from .netlist import Netlist
from .roles import declared_roles

__all__ = ["NETWORK", "Selection", "SelectionError", "select"]

#: The ``--only`` word that stands for the netlist's ``*@ network`` annotation.
NETWORK = "@network"


class SelectionError(CircuitError, ValueError):
    """A name that selects nothing, or a selection that cannot stand on its own."""


@dataclass(frozen=True)
class Selection:
    """Elements chosen from a netlist.

    Attributes
    ----------
    names : tuple of str
        The names asked for, as written.
    elements : tuple of Element
        What they stand for, in netlist order.
    origin : str
        Where the names came from: ``"--only"`` or ``"*@ network at FILE:LINE:COL"``.
    """

    names: tuple[str, ...]
    elements: tuple[el.Element, ...]
    origin: str = "--only"

    @property
    def nodes(self) -> frozenset[str]:
        """The nodes the selected elements join (ground ``"0"`` included)."""
        return frozenset(x for e in self.elements for x in _terminals(e))


def _terminals(e: el.Element) -> tuple[str, ...]:
    if isinstance(e, (el.VCVS, el.VCCS)):
        return e.nodes[:2]
    return () if isinstance(e, el.Mutual) else e.nodes


def select(netlist: Netlist, names: Sequence[str]) -> Selection:
    """The elements ``names`` stand for (see the module notes).

    Parameters
    ----------
    netlist : Netlist
    names : sequence of str
        Element, instance or definition names, or ``["@network"]``.

    Returns
    -------
    Selection

    Raises
    ------
    SelectionError
        An unknown name (``--only NAME: …``, or ``FILE:LINE:COL: …`` for a member of
        the annotation), no ``*@ network`` declared, a definition with no or several
        instances, or a controlled source whose control is left out.
    """
    names = tuple(names)
    if not names:
        raise SelectionError("--only needs at least one name")
    origin = "--only"
    located: list[tuple[str, SourceLoc | None]] = [(x, None) for x in names]
    if any(x.lower() == NETWORK for x in names):
        if len(names) > 1:
            raise SelectionError(f"--only {NETWORK} stands alone (it names the declared "
                                 "network); drop the other names or list them all")
        roles = declared_roles(netlist.annotations, strict=False)
        lines = {a.loc for a in netlist.annotations if a.key == "network"}
        bad = [d.format() for d in roles.problems if d.loc in lines]
        if bad:   # a malformed or repeated declaration: which network is meant is unclear
            raise SelectionError("\n".join(bad))
        if roles.network is None:
            raise SelectionError(f"--only {NETWORK}: {netlist.path} declares no network "
                                 "(a comment line '*@ network NAME ...')")
        located = list(zip(roles.network, roles.member_locs))
        origin = f"*@ network at {roles.locs['network']}"
    chosen: set[str] = set()
    for name, loc in located:
        chosen |= _resolve(netlist, name, loc)
    picked = [e for e in netlist.elements if e.key in chosen or (
        isinstance(e, el.Mutual) and all(x.lower() in chosen for x in e.inductors))]
    _check_controls(picked)
    return Selection(tuple(x for x, _ in located), tuple(picked), origin)


def _resolve(netlist: Netlist, name: str, loc: SourceLoc | None) -> set[str]:
    low = name.lower()
    if low in netlist:
        return {low}
    insts = {i.name: i for i in netlist.instances}
    if low not in insts:
        users = [i for i in netlist.instances if i.subckt == low]
        if len(users) == 1:
            low = users[0].name
        elif users:
            raise SelectionError(f"{_where(name, loc)}: the subcircuit '{name}' has "
                                 f"{len(users)} instances ({', '.join(i.name for i in users)})"
                                 ": name one of them")
        elif any(s.name == low for s in netlist.subckts):
            raise SelectionError(f"{_where(name, loc)}: the subcircuit '{name}' is defined "
                                 "but has no instance in the netlist")
        else:
            known = [e.key for e in netlist.elements] + list(insts)
            close = difflib.get_close_matches(low, known, n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise SelectionError(f"{_where(name, loc)}: no element, subcircuit instance or "
                                 f"definition of {netlist.path} is called '{name}'{hint}")
    return {e.key for e in netlist.elements
            if e.scope == low or e.scope.startswith(low + ".")}


def _where(name: str, loc: SourceLoc | None) -> str:
    return str(loc) if loc is not None else f"--only {name}"


def _check_controls(picked: Sequence[el.Element]) -> None:
    keys = {e.key for e in picked}
    nodes = {x for e in picked for x in _terminals(e)} | {el.GROUND}
    for e in picked:
        missing = [c for c in e.controls() if c.lower() not in keys]
        if isinstance(e, (el.VCVS, el.VCCS)):
            missing += [f"v({x})" for x in e.nodes[2:] if x not in nodes]
        if missing and not isinstance(e, el.Mutual):
            raise SelectionError(f"{e.loc}: {e.name} reads {', '.join(missing)}, which the "
                                 "selection leaves out: add it to --only")
