"""The roles a netlist declares in its ``*@`` annotations: the one reader of their syntax.

A netlist says what it is for with annotation comments (:mod:`circuits.annotations`,
ignored by SPICE):

.. code-block:: spice

    *@ input Vbase
    *@ probe seat=v(seat) pelvis=v(xh.pelvis) head=v(xh.head)
    *@ sws base seat
    *@ transmissibility seat base
    *@ network Rc11 Lk11 Cb1

* ``input SOURCE`` — the independent source driven by the input;
* ``probe NAME=v(node) ...`` — named node velocities [m/s];
* ``sws A B`` — the two nodes across which the working space ``∫ v(A) − v(B) dt`` [m]
  is measured (and the port of the suspension);
* ``transmissibility SEAT BASE`` — two probe names (case-insensitive);
* ``output v(node)`` — the output velocity of a netlist that drives another one-way;
* ``network NAME ...`` — the elements or subcircuit instances forming the suspension.

:func:`declared_roles` reads them into a frozen :class:`DeclaredRoles` with the location
of every declaration.  It judges the syntax only (known keys, argument counts, ``name=``
forms, velocity probes, nothing declared twice); whether a source, node or member exists
is the application's check against the netlist (``isd.seat.roles``).  Every consumer —
the seat study, ``--only @network``, the teaching page — reads the roles here.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Sequence

from .annotations import ORPHAN, Annotation
from .directives import Probe
from .errors import CircuitError, Diagnostic, SourceLoc

__all__ = ["EXAMPLES", "KEYS", "DeclaredRoles", "RoleSyntaxError", "declared_roles",
           "probe_problem"]

#: The annotation keys a netlist may declare.
KEYS = ("input", "probe", "sws", "transmissibility", "output", "network")
#: One example line per role (by the role's name), for messages that suggest a fix.
EXAMPLES = {"input": "*@ input Vbase", "probes": "*@ probe seat=v(seat) head=v(xh.head)",
            "sws": "*@ sws base seat", "transmissibility": "*@ transmissibility seat base",
            "output": "*@ output v(body)", "network": "*@ network Rc11 Lk11 Cb1"}

_NAME = re.compile(r"[a-z_][a-z0-9_]*\Z")
_ARITY = {"input": 1, "output": 1, "sws": 2, "transmissibility": 2}


class RoleSyntaxError(CircuitError, ValueError):
    """Malformed ``*@`` role declarations: every problem of the file, each located."""

    def __init__(self, problems: Sequence[Diagnostic]):
        self.problems = tuple(problems)
        super().__init__("\n".join(d.format() for d in self.problems))


@dataclass(frozen=True)
class DeclaredRoles:
    """The roles a netlist declares (see the module notes), each with where it was declared.

    Attributes
    ----------
    source : str or None
        The input source, as written.
    probes : dict of str to str
        Probe name (lower case) → velocity probe text (``v(node)``, as written),
        in declaration order.
    sws : tuple of two str, or None
        Nodes ``(a, b)`` of the working space ``∫ v(a) − v(b) dt`` [m], as written.
    transmissibility : tuple of two str, or None
        Probe names ``(seat, base)``, lower case.
    output : str or None
        The output velocity probe text.
    network : tuple of str, or None
        Element or instance names of the suspension network, as written.
    locs : dict of str to SourceLoc
        Where each role was declared: ``"input"``, ``"sws"``, ``"transmissibility"``,
        ``"output"``, ``"network"`` at their key, ``"probe.NAME"`` at its argument.
    member_locs : tuple of SourceLoc
        Where each ``network`` member is written (aligned with ``network``).
    problems : tuple of Diagnostic
        The malformed declarations left out (empty unless read with ``strict=False``).
    """

    source: str | None = None
    probes: dict[str, str] = field(default_factory=dict)
    sws: tuple[str, str] | None = None
    transmissibility: tuple[str, str] | None = None
    output: str | None = None
    network: tuple[str, ...] | None = None
    locs: dict[str, SourceLoc] = field(default_factory=dict, compare=False)
    member_locs: tuple[SourceLoc, ...] = field(default=(), compare=False)
    problems: tuple[Diagnostic, ...] = field(default=(), compare=False)


def probe_problem(text: str) -> str | None:
    """Why ``text`` is not a node-velocity probe (``v(node)`` or ``v(a,b)``), or None."""
    try:
        p = Probe.from_text(text)
    except (ValueError, KeyError) as exc:
        return f"not a probe ({exc})"
    if p.quantity != "v" or p.modifier:
        return "must be a node velocity v(node) or v(a,b)"
    return None


def declared_roles(annotations: Sequence[Annotation], *, strict: bool = True) -> DeclaredRoles:
    """The roles of a netlist's annotations (``Netlist.annotations``).

    Parameters
    ----------
    annotations : sequence of Annotation
        As the parser kept them on the netlist, in file order.
    strict : bool
        Raise on any malformed declaration (the default); else leave it out and
        record it in :attr:`DeclaredRoles.problems`.

    Returns
    -------
    DeclaredRoles

    Raises
    ------
    RoleSyntaxError
        When ``strict``: every malformed declaration, each at its ``path:line:col``.
    """
    errors: list[Diagnostic] = []
    kw: dict[str, object] = {}
    probes: dict[str, str] = {}
    locs: dict[str, SourceLoc] = {}
    members: tuple[SourceLoc, ...] = ()

    def err(loc: SourceLoc, message: str) -> None:
        errors.append(Diagnostic(loc, message))

    for a in annotations:
        if a.key == ORPHAN:
            err(a.loc, "'*@+' continues an annotation, but no '*@' line comes before it")
        elif a.key not in KEYS:
            err(a.loc, f"unknown annotation '*@ {a.key}' (known: {', '.join(KEYS)})")
        elif a.key == "probe":
            _probes(a, probes, locs, err)
        elif a.key in kw or (a.key == "input" and "source" in kw):
            err(a.loc, f"'*@ {a.key}' declared twice (first at {locs[a.key]})")
        elif a.key == "network":
            if not a.args:
                err(a.loc, "'*@ network' needs the names of its elements or instances")
            else:
                kw["network"], locs["network"], members = tuple(a.args), a.loc, a.arg_locs
        elif len(a.args) != _ARITY[a.key]:
            err(a.loc, f"'*@ {a.key}' takes {_ARITY[a.key]} argument(s), got {len(a.args)}: "
                       f"e.g. {EXAMPLES[a.key]}")
        elif a.key == "output" and probe_problem(a.args[0]):
            err(a.arg_locs[0], f"output {a.args[0]}: {probe_problem(a.args[0])}")
        else:
            value: object = a.args[0] if len(a.args) == 1 else tuple(a.args)
            if a.key == "transmissibility":   # probe names are case-insensitive
                value = tuple(x.lower() for x in a.args)
            kw["source" if a.key == "input" else a.key] = value
            locs[a.key] = a.loc
    if errors and strict:
        raise RoleSyntaxError(errors)
    return DeclaredRoles(probes=probes, locs=locs, member_locs=tuple(members),
                         problems=tuple(errors), **kw)


def _probes(a: Annotation, probes: dict[str, str], locs: dict[str, SourceLoc], err) -> None:
    """The ``name=v(node)`` arguments of one ``*@ probe`` line."""
    if not a.args:
        err(a.loc, "'*@ probe' needs name=v(node) ...")
    for arg, loc in zip(a.args, a.arg_locs):
        name, sep, text = arg.partition("=")
        name = name.lower()
        if not sep or not _NAME.match(name) or not text:
            err(loc, f"expected name=v(node), got '{arg}'")
        elif name in probes:
            err(loc, f"probe '{name}' declared twice (first at {locs['probe.' + name]})")
        elif probe_problem(text):
            err(loc, f"probe '{arg}': {probe_problem(text)}")
        else:
            probes[name] = text
            locs[f"probe.{name}"] = loc
