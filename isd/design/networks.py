"""Network classes of springs, dampers and inerters as parameterised subcircuits.

A *class* is a series–parallel topology with one parameter per element: the
22 five-element forms of :mod:`isd.synthesis.catalogue` (families A–D with the
bilinear variants 1–4, and the six Foster forms; ``five-A1`` is the study's
c11 ∥ [k11 — (c33 ∥ (c22 — b1))]) and the small first-order forms of
:func:`isd.synthesis.catalogue.first_order` (a damper, damper ∥ spring,
spring — damper, inerter ∥ damper, damper — inerter and the three-element
bilinear networks V1–V4).  The topologies are not written here: each class's
tree is the catalogue's own, obtained by running its closed form on a fixed
grid of admittances until it applies (every form applies on some grid point);
the element names are the catalogue's.

Element parameters are in SI units: damper c [N·s/m], spring k [N/m],
inerter b [kg].  In the mobility analogy a damper is ``R = {1/c}``, a spring
``L = {1/k}`` and an inerter ``C = {b}`` between two nodes, so the
subcircuit's admittance between its ports ``p`` and ``n`` is the mechanical
admittance T(s) = F/v [N·s/m].

``netlists/lib/networks.lib`` (:func:`library_text`) holds one subcircuit
``tnet_<class>`` per class whose parameters default to global ``.param``
``<class>_<element>`` (e.g. ``five_a1_c11``): a netlist picks a class by the
subcircuit name of a parameter-free instance line, and the design loop
(:mod:`isd.design.space`) varies the globals.  Default values are the class's
realisation of the study's T(s) (Table 3, read from ``lib/paper_params.lib``)
when it has one, otherwise :data:`TYPICAL`.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from functools import lru_cache
from itertools import product
from pathlib import Path
from typing import Mapping

import netlists
from circuits.library import lib_params
from isd.design.space import Variable
from isd.synthesis.catalogue import FIVE_ELEMENT, first_order
from isd.synthesis.network import (
    UNITS,
    Kind,
    Network,
    Tree,
    from_tree,
    leaves,
    tree_admittance,
    with_values,
)

__all__ = ["TYPICAL", "RANGES", "Parameter", "NetworkClass", "classes", "network_class", "tnet",
           "library_text", "seat_text", "LIBRARY_FILE", "SEAT_FILE"]

#: Default element values where the class cannot realise the study's T(s).
TYPICAL: dict[str, float] = {"damper": 1000.0, "spring": 1.0e4, "inerter": 100.0}
#: Default design ranges (log scale) per kind [N·s/m, N/m, kg], those of the study's search.
RANGES: dict[str, tuple[float, float]] = {"damper": (0.1, 2.0e4), "spring": (100.0, 1.0e6),
                                          "inerter": (1.0, 2000.0)}
#: The generated library, relative to ``netlists/lib``.
LIBRARY_FILE = "networks.lib"
#: The generic seat whose ``Xt`` line selects the class, in ``netlists/``.
SEAT_FILE = "seat_tnet.net"
#: Admittance coefficients the closed forms are run on to find their trees (a2 a1 a0 b1 b0, b2 = 1).
_GRID = (0.1, 1.0, 10.0)
#: First-order forms of the catalogue that are classes (a lone spring or inerter is not:
#: it only adds to a seat's k1 or b0) and their class names.
_FIRST_ORDER = {"damper": "damper", "damper∥spring": "ck-parallel",
                "spring—damper": "ck-series", "inerter∥damper": "cb-parallel",
                "damper—inerter": "cb-series"}
_ASCII = {"∥": "||", "—": "-"}


@dataclass(frozen=True)
class Parameter:
    """One element parameter of a class.

    Attributes
    ----------
    name : str
        The catalogue's element name inside the subcircuit, e.g. ``c11``.
    kind : {"damper", "spring", "inerter"}
    default : float
        Default value [:attr:`unit`].
    """

    name: str
    kind: Kind
    default: float

    @property
    def unit(self) -> str:
        """SI unit: ``N*s/m``, ``N/m`` or ``kg``."""
        return UNITS[self.kind]


@dataclass(frozen=True)
class NetworkClass:
    """A parameterised series–parallel network (see the module docstring).

    Attributes
    ----------
    name : str
        Class name, e.g. ``five-A1``, ``foster-y-kb``, ``damper``.
    tree : Tree
        The catalogue's tree, leaves named, carrying the default values.
    origin : str
        ``five-element`` or ``first-order`` (the catalogue routine it comes from).
    """

    name: str
    tree: Tree
    origin: str

    @property
    def slug(self) -> str:
        """The name as a SPICE identifier part: ``five-A1`` → ``five_a1``."""
        return re.sub(r"[^a-z0-9]+", "_", self.name.lower())

    @property
    def subckt_name(self) -> str:
        """Its subcircuit in ``networks.lib``: ``tnet_five_a1``."""
        return "tnet_" + self.slug

    @property
    def structure(self) -> str:
        """The topology, e.g. ``c11 ∥ [k11 — (c33 ∥ [c22 — b1])]``."""
        return self.network().describe()

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """The element parameters in tree order."""
        return tuple(Parameter(e.name, e.kind, e.value) for e in self.network().elements)

    def global_name(self, parameter: str) -> str:
        """The global ``.param`` of ``networks.lib`` behind an element: ``five_a1_c11``."""
        return f"{self.slug}_{parameter.lower()}"

    @property
    def globals(self) -> dict[str, str]:
        """Element parameter → its global ``.param`` name."""
        return {p.name: self.global_name(p.name) for p in self.parameters}

    def network(self, values: Mapping[str, float] | None = None) -> Network:
        """The network between ports ``p`` and ``n`` at element values [SI]
        (defaults for those not given).

        Raises
        ------
        KeyError
            A value names no element of the class.
        ValueError
            A value is not positive and finite.
        """
        if values:
            unknown = set(values) - {lf.name for lf in leaves(self.tree)}
            if unknown:
                raise KeyError(f"{self.name} has no element '{sorted(unknown)[0]}' (elements: "
                               f"{', '.join(lf.name for lf in leaves(self.tree))})")
        return from_tree(with_values(self.tree, values or {}))

    def subckt(self, name: str = "TNET", values: Mapping[str, float] | None = None) -> str:
        """``.subckt NAME p n params: …`` with numeric defaults (:meth:`Network.subckt`)."""
        return self.network(values).subckt(name)

    def variables(self, ranges: Mapping[str, tuple[float, float]] | None = None) -> list[Variable]:
        """Design variables over the class's global ``.param`` names, log-scaled.

        Parameters
        ----------
        ranges : mapping, optional
            Kind → (low, high) [SI]; by default :data:`RANGES`.
        """
        r = dict(RANGES, **(ranges or {}))
        return [Variable(self.global_name(p.name), *r[p.kind]) for p in self.parameters]

    def values_of(self, design: Mapping[str, float]) -> dict[str, float]:
        """Element values from a design keyed by global names (others: defaults)."""
        return {p.name: float(design.get(self.global_name(p.name), p.default))
                for p in self.parameters}


def tnet(name: str, values: Mapping[str, float] | None = None,
         subckt: str = "TNET") -> tuple[str, tuple[Parameter, ...]]:
    """The subcircuit of a class and its element parameters.

    Parameters
    ----------
    name : str
        Class name (``five-A1``, ``five_a1`` or ``tnet_five_a1``; any case).
    values : mapping, optional
        Element name → value [SI] used as the defaults (else the class's).
    subckt : str
        Subcircuit name.

    Returns
    -------
    text : str
        ``.subckt TNET p n params: c11=… k11=…`` … ``.ends TNET``; elements
        ``R… {1/c}``, ``L… {1/k}``, ``C… {b}``.
    parameters : tuple of Parameter
        Name, kind and default of each element parameter.
    """
    cls = network_class(name)
    return cls.subckt(subckt, values), tuple(
        Parameter(e.name, e.kind, e.value) for e in cls.network(values).elements)


def network_class(name: str) -> NetworkClass:
    """Look a class up by name, slug or subcircuit name (case-insensitive).

    Raises
    ------
    KeyError
        No such class; the message lists the classes.
    """
    key = re.sub(r"[^a-z0-9]+", "_", name.lower())
    key = key[5:] if key.startswith("tnet_") else key
    for cls in classes().values():
        if cls.slug == key:
            return cls
    raise KeyError(f"no network class '{name}' (classes: {', '.join(classes())})")


@lru_cache(maxsize=None)
def classes() -> dict[str, NetworkClass]:
    """Every class by name: the five-element forms in catalogue order, then the
    first-order ones."""
    out: dict[str, NetworkClass] = {}
    study_t = _study_admittance()
    for form, tree in _five_element_trees().items():
        realised = _realise(form, study_t)
        out[form] = NetworkClass(form, with_values(tree, realised or {}, TYPICAL), "five-element")
    for name, tree in _first_order_trees().items():
        out[name] = NetworkClass(name, with_values(tree, {}, TYPICAL), "first-order")
    return out


def library_text() -> str:
    """The text of ``netlists/lib/networks.lib``: every class as ``tnet_<class>``
    with its parameters defaulting to global ``.param <class>_<element>``."""
    head = [
        "* Mechanical networks T(s) of springs, dampers and inerters: one subcircuit per class.",
        "* Generated from isd/networks.py (the classes of isd/synthesis/catalogue.py) by",
        "*   python -m isd.networks --write -o netlists/lib/networks.lib",
        "* Do not edit: tests/test_networks.py checks this file against the generator.",
        "* Mobility analogy: damper c -> R = 1/c, spring k -> L = 1/k, inerter b -> C = b;",
        "* units N*s/m, N/m, kg.  Use:  Xt a b tnet_<class>   (force from a to b is",
        "* T(s)*(v(a) - v(b))).  The element parameters default to the global .params",
        "* <class>_<element> below (e.g. five_a1_c11), which a design study varies; an",
        "* instance may also set them itself (Xt a b tnet_five_a1 c11=700).",
        "* Defaults: the class's realisation of the study's T(s) (Table 3 of",
        "* paper_params.lib) when it has one, else dampers {damper:g} N*s/m, springs "
        "{spring:g} N/m,".format(**TYPICAL),
        "* inerters {inerter:g} kg.".format(**TYPICAL),
    ]
    blocks = ["\n".join(head)]
    for cls in classes().values():
        net = cls.network()
        lines = [f"* --- {cls.name}: {_ascii(net.describe())}"]
        for e in net.elements:
            lines.append(f".param {cls.global_name(e.name)}={_number(e.value)} ; {e.kind} "
                         f"[{UNITS[e.kind]}]")
        mech = net.to_mechanical().renamed({net.p: "p", net.n: "n"})
        # one .param per element, in element order: each defaults to its class global
        defaults = {p: f"{{{cls.global_name(e.name)}}}" for p, e in zip(mech.params(),
                                                                      net.elements)}
        lines.append(mech.subckt_text(cls.subckt_name, ("p", "n"), defaults,
                                      comments=False).rstrip("\n"))
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks) + "\n"


def seat_text(name: str, path: str | os.PathLike | None = None, instance: str = "Xt",
              absolute: bool = False) -> str:
    """A netlist's text with its ``instance`` line switched to another class.

    Parameters
    ----------
    name : str
        The class (any spelling :func:`network_class` accepts).
    path : path, optional
        The netlist; by default the bundled ``seat_tnet.net``.
    instance : str
        The ``X`` card whose subcircuit (a ``tnet_…`` name) is replaced.
    absolute : bool
        Make relative ``.include`` paths absolute, so that the text runs from
        any directory.

    Raises
    ------
    ValueError
        The netlist has no ``instance`` line naming a ``tnet_…`` subcircuit.
    """
    from isd.seat.models import NETLISTS

    file = Path(path) if path is not None else NETLISTS / SEAT_FILE
    text = file.read_text(encoding="utf-8")
    pattern = re.compile(rf"^({re.escape(instance)}(?:\s+\S+)*?\s+)tnet_\w+", re.I | re.M)
    if not pattern.search(text):
        raise ValueError(f"{file}: no line '{instance} ... tnet_<class>' to switch")
    text = pattern.sub(lambda m: m.group(1) + network_class(name).subckt_name, text, count=1)
    if absolute:
        def resolve(m: re.Match) -> str:
            target = Path(m.group(2))
            return m.group(1) + str(target if target.is_absolute() else file.parent / target)
        text = re.sub(r"^(\.include\s+)(\S+)", resolve, text, flags=re.I | re.M)
    return text


# --------------------------------------------------------------------------- trees
@lru_cache(maxsize=None)
def _five_element_trees() -> dict[str, Tree]:
    """Each five-element form's tree, from its own closed form on :data:`_GRID`.

    A form whose structure text lists its element names (the Foster forms, whose
    branch order follows the residues' signs) takes the first tree named in that
    order; the others take the first five-element tree they give.
    """
    out: dict[str, Tree] = {}
    for form in FIVE_ELEMENT:
        wanted = re.findall(r"[kcb]\d+", form.structure)
        found = None
        for a2, a1, a0, b1, b0 in product(_GRID, repeat=5):
            try:
                tree = form.build((a2, a1, a0), (1.0, b1, b0))
            except ZeroDivisionError:  # a residue exactly 0 (pole-zero cancellation) on the grid
                continue
            names = [lf.name for lf in leaves(tree)] if tree is not None else []
            if len(names) != 5:  # not applicable, or a degenerate four-element case
                continue
            if found is None:
                found = tree
            if names == wanted:
                found = tree
                break
        if found is None:
            raise RuntimeError(f"catalogue form {form.name} applies to no grid admittance")
        out[form.name] = found
    return out


@lru_cache(maxsize=None)
def _first_order_trees() -> dict[str, Tree]:
    """The first-order forms' trees, from :func:`first_order` on a grid of degree-1
    admittances (coefficient 0 included, for the two-element cases)."""
    out: dict[str, Tree] = {}
    for a1, a0, b1, b0 in product((0.0,) + _GRID, repeat=4):
        if (a1 == 0 and a0 == 0) or (b1 == 0 and b0 == 0) or (a0 == 0 and b0 == 0):
            continue  # zero, infinite, or not reduced (a common factor s)
        for name, tree in first_order((a1, a0), (b1, b0)):
            name = _FIRST_ORDER.get(name, name.split()[0])
            if name in _FIRST_ORDER.values() or name.startswith("bilinear-"):
                out.setdefault(name, tree)
    order = list(_FIRST_ORDER.values()) + [f"bilinear-V{v}" for v in range(1, 5)]
    missing = [n for n in order if n not in out]
    if missing:
        raise RuntimeError(f"first-order forms not found on the grid: {missing}")
    return {n: out[n] for n in order}


@lru_cache(maxsize=None)
def _study_admittance() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The study's T(s) coefficients: the five-A1 tree at Table 3's values."""
    p = lib_params(netlists.lib("paper_params.lib"))
    tree = _five_element_trees()["five-A1"]
    num, den = tree_admittance(with_values(tree, {lf.name: p[lf.name] for lf in leaves(tree)}))
    return tuple(float(c) for c in num.all_coeffs()), tuple(float(c) for c in den.all_coeffs())


def _realise(form: str, t: tuple[tuple[float, ...], tuple[float, ...]]) -> dict[str, float] | None:
    """Element values (6 significant digits) of the form's realisation of T, if any."""
    f = next(x for x in FIVE_ELEMENT if x.name == form)
    tree = f.build(*t)
    if tree is None:
        return None
    found = list(leaves(tree))
    return {lf.name: float(f"{lf.value:.6g}") for lf in found} if len(found) == 5 else None


def _number(v: float) -> str:
    """Shortest exact text of a float (``16291``, ``1.1``, ``1e-05``)."""
    r = repr(float(v))
    return r[:-2] if r.endswith(".0") else r


def _ascii(text: str) -> str:
    for a, b in _ASCII.items():
        text = text.replace(a, b)
    return text
