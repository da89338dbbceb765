"""Roles of a netlist in a seat study, declared in the netlist itself.

A seat netlist says which source the road (or the cab floor) drives, which
node voltages are body-part velocities, and across which nodes the suspension
working space is measured, with annotation comments (``*@``, ignored by SPICE):

.. code-block:: spice

    *@ input Vbase
    *@ probe seat=v(seat) pelvis=v(xh.pelvis) head=v(xh.head)
    *@ sws base seat
    *@ transmissibility seat base

* ``input SOURCE`` — the independent source driven by the random input;
* ``probe NAME=v(node) ...`` — velocities [m/s] whose accelerations are rated
  (metrics ``rms.NAME`` and ``wk.NAME``);
* ``sws A B`` — working space: the RMS of ``∫ (v(A) − v(B)) dt`` [m], the
  relative displacement integrated from the velocities (never from a spring's
  parameter, so any suspension network is measured the same way);
* ``transmissibility SEAT BASE`` — probe names: ``rms.SEAT / rms.BASE``;
* ``output v(node)`` — for a vehicle netlist that drives a seat one-way: its
  output velocity becomes the seat's input;
* ``network NAME ...`` — the elements (or subcircuit instances) that form the
  suspension's network T(s) between the ``sws`` nodes (what is synthesised).

The syntax of the annotations is read by :func:`circuits.roles.declared_roles` (the one
reader, which the teaching page and ``--only @network`` use too); this module adds what
the application needs: a configuration may override any role, and every role is
validated against the netlist with a located error (``path:line:col``, or the
configuration key).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Mapping

from circuits import Netlist, Probe, Source
from circuits.roles import EXAMPLES as _EXAMPLES
from circuits.roles import KEYS, DeclaredRoles, RoleSyntaxError, declared_roles, probe_problem
from isd.errors import RoleError

__all__ = ["KEYS", "Roles", "roles_of"]

_NAME = re.compile(r"[a-z_][a-z0-9_]*\Z")


@dataclass(frozen=True)
class Roles:
    """What a netlist is for in a seat study (see the module docstring).

    Attributes
    ----------
    source : str or None
        The input source.
    probes : dict of str to str
        Body-part name → velocity probe text (``v(node)``), in declaration order.
    sws : tuple of two str, or None
        Nodes ``(a, b)`` of the working space ``∫ v(a) − v(b) dt`` [m].
    transmissibility : tuple of two str, or None
        Probe names ``(seat, base)``.
    output : str or None
        Output probe of a driving (vehicle) netlist.
    network : tuple of str or None
        Elements or instances forming the suspension network T(s).
    where : dict of str to str
        Where each role was declared (``path:line:col`` or a config key).
    """

    source: str | None = None
    probes: dict[str, str] = field(default_factory=dict)
    sws: tuple[str, str] | None = None
    transmissibility: tuple[str, str] | None = None
    output: str | None = None
    network: tuple[str, ...] | None = None
    where: dict[str, str] = field(default_factory=dict, compare=False)

    def override(self, config: Mapping[str, object], key: str = "roles") -> "Roles":
        """Roles replaced by a configuration table (``{"input": "Vbase", "probes": {...}}``).

        Errors name the configuration key (``roles.probes.head``).
        """
        known = {"input", "probes", "sws", "transmissibility", "output", "network"}
        unknown = sorted(set(config) - known)
        if unknown:
            raise RoleError(f"{key}.{unknown[0]}: unknown role (known: {', '.join(sorted(known))})")
        roles, where = self, dict(self.where)
        kw: dict[str, object] = {}
        if "input" in config:
            kw["source"] = _word(config["input"], f"{key}.input", "a source name")
            where["input"] = f"{key}.input"
        if "probes" in config:
            table = config["probes"]
            if not isinstance(table, Mapping) or not table:
                raise RoleError(f"{key}.probes: expected a table of name = \"v(node)\"")
            probes = {}
            for name, text in table.items():
                probes[_probe_name(name, f"{key}.probes.{name}")] = _probe_text(
                    text, f"{key}.probes.{name}")
                where[f"probe.{name.lower()}"] = f"{key}.probes.{name}"
            kw["probes"] = probes
        for role in ("sws", "transmissibility"):
            if role in config:
                pair = config[role]
                if not (isinstance(pair, (list, tuple)) and len(pair) == 2):
                    raise RoleError(f"{key}.{role}: expected two names, e.g. [\"base\", \"seat\"]")
                names = tuple(_word(x, f"{key}.{role}", "a name") for x in pair)
                # probe names are case-insensitive, as in the annotations
                kw[role] = tuple(x.lower() for x in names) if role == "transmissibility" else names
                where[role] = f"{key}.{role}"
        if "network" in config:
            members = config["network"]
            if not (isinstance(members, (list, tuple)) and members):
                raise RoleError(f"{key}.network: expected a list of element or instance names")
            kw["network"] = tuple(_word(x, f"{key}.network", "a name") for x in members)
            where["network"] = f"{key}.network"
        if "output" in config:
            kw["output"] = _probe_text(config["output"], f"{key}.output")
            where["output"] = f"{key}.output"
        from dataclasses import replace
        return replace(roles, **kw, where=where)

    def require(self, *roles: str) -> None:
        """Fail with a clear message when a needed role is not declared."""
        missing = [r for r in roles if not getattr(self, r if r != "input" else "source")]
        if missing:
            raise RoleError(f"{self.where.get('file', 'the netlist')}: no '{missing[0]}' role "
                            f"declared; add a line such as  {_EXAMPLES[missing[0]]}  (or set "
                            f"roles.{ 'probes' if missing[0] == 'probes' else missing[0]} in the "
                            "configuration)")

    def validate(self, netlist: Netlist) -> None:
        """Check every declared role against the netlist (located errors, all at once)."""
        errors: list[str] = []
        sources = {e.key: e for e in netlist.elements if isinstance(e, Source)}
        if self.source is not None and self.source.lower() not in sources:
            errors.append(self._msg("input", f"no independent source '{self.source}' in "
                                             f"{netlist.path} (sources: "
                                             f"{', '.join(e.name for e in sources.values()) or 'none'})"))
        nodes = set(netlist.nodes) | {"0"}
        for name, text in self.probes.items():
            bad = _probe_problem(text, nodes)
            if bad:
                errors.append(self._msg(f"probe.{name}", f"probe '{name}={text}': {bad}"))
        if self.output is not None:
            bad = _probe_problem(self.output, nodes)
            if bad:
                errors.append(self._msg("output", f"output {self.output}: {bad}"))
        if self.sws is not None:
            for node in self.sws:
                if node.lower() not in nodes:
                    errors.append(self._msg("sws", f"working-space node '{node}' is not a node "
                                                   f"of {netlist.path}"))
        if self.network is not None:
            names = {e.key for e in netlist.elements} | {i.name for i in netlist.instances}
            for name in self.network:
                if name.lower() not in names:
                    errors.append(self._msg("network", f"network member '{name}' is neither an "
                                                       f"element nor an instance of {netlist.path}"))
        if self.transmissibility is not None:
            for name in self.transmissibility:
                if name not in self.probes:
                    errors.append(self._msg("transmissibility", f"'{name}' is not a declared "
                                            f"probe (probes: {', '.join(self.probes) or 'none'})"))
        if errors:
            raise RoleError("\n".join(errors))

    def _msg(self, role: str, message: str) -> str:
        where = self.where.get(role, "")
        return f"{where}: error: {message}" if where else f"error: {message}"


def roles_of(netlist: Netlist) -> Roles:
    """The roles declared in a netlist's ``*@`` annotations, validated against it.

    The annotations are those the parser kept on the netlist (a netlist parsed
    from a string has them too); nothing is read from disk.

    Raises
    ------
    RoleError
        Every malformed or inconsistent declaration, each at its ``path:line:col``.
    """
    try:
        declared = declared_roles(netlist.annotations)
    except RoleSyntaxError as exc:
        raise RoleError(str(exc)) from None
    roles = _from_declared(declared, netlist.path)
    roles.validate(netlist)
    return roles


def _from_declared(d: DeclaredRoles, path: str) -> Roles:
    """The application's record of the declared roles, their locations as text."""
    where = {"file": path, **{k: str(loc) for k, loc in d.locs.items()}}
    return Roles(d.source, dict(d.probes), d.sws, d.transmissibility, d.output, d.network, where)


def _probe_problem(text: str, nodes: set[str]) -> str | None:
    bad = probe_problem(text)
    if bad:
        return bad
    p = Probe.from_text(text)
    missing = [n for n in p.args if n.lower() not in nodes and n.lower() != "gnd"]
    if missing:
        return f"node '{missing[0]}' is not in the netlist"
    return None


def _word(value: object, key: str, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise RoleError(f"{key}: expected {what}, got {value!r}")
    return value.strip()


def _probe_name(name: object, key: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name.lower()):
        raise RoleError(f"{key}: a probe name is letters, digits and '_', got {name!r}")
    return name.lower()


def _probe_text(text: object, key: str) -> str:
    if not isinstance(text, str):
        raise RoleError(f"{key}: expected a probe such as \"v(seat)\", got {text!r}")
    return text.strip()
