"""Reduced series–parallel one-ports of springs, dampers and inerters.

A network is a canonical immutable tree:

* a leaf is one of the kind letters ``'c'`` (damper), ``'k'`` (spring),
  ``'b'`` (inerter);
* an internal node is ``('S', children)`` (series) or ``('P', children)``
  (parallel), ``children`` a tuple of at least two sub-networks, each a leaf or
  an internal node of the *other* type (series and parallel are associative),
  sorted by :func:`sort_key` (they are commutative).

The network is *reduced*: no two leaves of the same kind are children of the
same node, since two springs (dampers, inerters) directly in series or directly
in parallel merge into one element.  Every reduced network is enumerated exactly
once by :func:`networks`.

The elements are numbered per kind in the left-to-right order of the network's
expression (:func:`expression`): ``c ∥ (k + (c ∥ (c + b)))`` has the elements
``c1, k1, c2, c3, b1``.  These are the parameter names of the subcircuit
(:func:`subckt`) and of the symbolic admittance (:mod:`isd.search.symbolic`).

Mobility (force–current) analogy: damper c → resistor R = 1/c, spring k →
inductor L = 1/k, inerter b → capacitor C = b.  The admittance T(s) = F/v
[N·s/m] of a damper is c, of a spring k/s, of an inerter b·s; parallel
admittances add, series impedances add.
"""
from __future__ import annotations

import re
from functools import lru_cache
from typing import Iterator, Mapping, Union

import numpy as np

from isd.synthesis.network import Leaf, Parallel, Series, Tree, evaluate_tree, from_tree
from isd.synthesis.network import Network as TreeNetwork

#: The element kinds in canonical order: damper, spring, inerter.
KINDS = ("c", "k", "b")
#: The mechanical kind of each letter (the leaf kinds of :mod:`isd.synthesis.network`).
KIND_NAMES = {"c": "damper", "k": "spring", "b": "inerter"}
#: Default element values: 1000 N·s/m, 10 000 N/m, 100 kg.
DEFAULT_VALUES = {"c": 1000.0, "k": 10000.0, "b": 100.0}
#: The largest element count the enumeration is offered for (63 k networks at 8).
MAX_ELEMENTS = 8
SERIES, PARALLEL = "S", "P"
#: The separators of :func:`expression`.
SYMBOLS = {SERIES: " + ", PARALLEL: " ∥ "}

Network = Union[str, tuple]
_RANK = {k: i for i, k in enumerate(KINDS)}


# --------------------------------------------------------------------------- the tree
def is_leaf(net: Network) -> bool:
    """True for a single element (a kind letter)."""
    return isinstance(net, str)


@lru_cache(maxsize=None)
def size(net: Network) -> int:
    """The number of elements of the network."""
    return 1 if is_leaf(net) else sum(size(ch) for ch in net[1])


@lru_cache(maxsize=None)
def sort_key(net: Network) -> tuple:
    """The canonical order of siblings: leaves first (c, k, b), then sub-networks
    by element count, series before parallel, then by their children's keys."""
    if is_leaf(net):
        return (1, _RANK[net])
    return (size(net), len(KINDS), net[0] == PARALLEL, tuple(sort_key(ch) for ch in net[1]))


def combine(kind: str, parts: list[Network] | tuple[Network, ...]) -> Network:
    """The canonical network of ``parts`` connected in series (``kind='S'``) or in
    parallel (``'P'``): nested nodes of the same type are flattened and the
    children sorted.

    Raises
    ------
    ValueError
        For an unknown connection, fewer than two parts, or two elements of the
        same kind directly in series/parallel (the network is not reduced).
    """
    if kind not in (SERIES, PARALLEL):
        raise ValueError(f"unknown connection {kind!r} (known: 'S', 'P')")
    flat: list[Network] = []
    for p in parts:
        flat.extend(p[1] if not is_leaf(p) and p[0] == kind else [p])
    if len(flat) < 2:
        raise ValueError("a series or parallel connection needs at least two parts")
    leaves = [p for p in flat if is_leaf(p)]
    if len(set(leaves)) != len(leaves):
        raise ValueError(f"two elements of the same kind directly in "
                         f"{'series' if kind == SERIES else 'parallel'}: not reduced")
    return (kind, tuple(sorted(flat, key=sort_key)))


@lru_cache(maxsize=None)
def expression(net: Network) -> str:
    """The readable expression: ``∥`` parallel, ``+`` series, every sub-network of
    a connection in parentheses, e.g. ``c ∥ (k + (c ∥ (c + b)))``."""
    if is_leaf(net):
        return net
    return SYMBOLS[net[0]].join(ch if is_leaf(ch) else f"({expression(ch)})" for ch in net[1])


def leaves(net: Network) -> Iterator[str]:
    """The element kinds in expression order."""
    if is_leaf(net):
        yield net
    else:
        for ch in net[1]:
            yield from leaves(ch)


def element_names(net: Network) -> list[str]:
    """The element (parameter) names in expression order, numbered per kind:
    ``['c1', 'k1', 'c2', 'c3', 'b1']`` for ``c ∥ (k + (c ∥ (c + b)))``."""
    seen = dict.fromkeys(KINDS, 0)
    out = []
    for kind in leaves(net):
        seen[kind] += 1
        out.append(f"{kind}{seen[kind]}")
    return out


def kind_counts(net: Network) -> tuple[int, int, int]:
    """The numbers of dampers, springs and inerters."""
    kinds = list(leaves(net))
    return tuple(kinds.count(k) for k in KINDS)


def parse_expression(text: str) -> Network:
    """The canonical network of an expression such as ``c ∥ (k + (c ∥ b))``.

    Parallel is written ``∥`` or ``||``, series ``+`` or ``-``; element names may
    carry indices (``c11``, ``b1``) which are ignored; within one parenthesis
    level only one connection type may be used.

    Raises
    ------
    ValueError
        On a syntax error or a non-reduced network.
    """
    tokens = re.findall(r"\|\||∥|[+\-()]|[ckb]\d*|\S", text)
    pos = 0

    def term() -> Network:
        nonlocal pos
        if pos >= len(tokens):
            raise ValueError(f"unexpected end of expression {text!r}")
        tok = tokens[pos]
        pos += 1
        if tok == "(":
            net = sequence()
            if pos >= len(tokens) or tokens[pos] != ")":
                raise ValueError(f"missing ')' in {text!r}")
            pos += 1
            return net
        if re.fullmatch(r"[ckb]\d*", tok):
            return tok[0]
        raise ValueError(f"unexpected {tok!r} in {text!r}")

    def sequence() -> Network:
        nonlocal pos
        parts, ops = [term()], set()
        while pos < len(tokens) and tokens[pos] != ")":
            op = tokens[pos]
            if op not in ("||", "∥", "+", "-"):
                raise ValueError(f"expected an operator, got {op!r} in {text!r}")
            ops.add(PARALLEL if op in ("||", "∥") else SERIES)
            pos += 1
            parts.append(term())
        if len(ops) > 1:
            raise ValueError(f"series and parallel mixed without parentheses in {text!r}")
        return parts[0] if len(parts) == 1 else combine(ops.pop(), parts)

    net = sequence()
    if pos != len(tokens):
        raise ValueError(f"unexpected {tokens[pos]!r} in {text!r}")
    return net


# --------------------------------------------------------------------------- enumeration
def _check_count(n: int) -> None:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"the element count must be a positive integer, got {n!r}")


@lru_cache(maxsize=None)
def _rooted(n: int, root: str) -> tuple[Network, ...]:
    """All reduced networks of ``n >= 2`` elements whose root connection is ``root``."""
    other = PARALLEL if root == SERIES else SERIES
    pools = {m: (KINDS if m == 1 else _rooted(m, other)) for m in range(1, n)}
    out: list[Network] = []
    chosen: list[Network] = []

    # children as a multiset: sizes non-increasing; within one size, pool indices
    # non-decreasing (strictly increasing for leaves, which may not repeat)
    def extend(remaining: int, last_size: int, last_index: int) -> None:
        if remaining == 0:
            if len(chosen) >= 2:
                out.append((root, tuple(sorted(chosen, key=sort_key))))
            return
        for m in range(min(remaining, last_size, n - 1), 0, -1):
            pool = pools[m]
            start = 0 if m < last_size else last_index + (1 if m == 1 else 0)
            for i in range(start, len(pool)):
                chosen.append(pool[i])
                extend(remaining - m, m, i)
                chosen.pop()

    extend(n, n, 0)
    out.sort(key=sort_key)
    return tuple(out)


def networks(n: int) -> tuple[Network, ...]:
    """All reduced series–parallel networks of exactly ``n`` elements, each once,
    in canonical order (series-rooted, then parallel-rooted networks, each sorted
    by :func:`sort_key`).

    Parameters
    ----------
    n : int
        The number of elements, >= 1 (the count grows about fivefold per element:
        3, 6, 20, 90, 432, 2202, ...).
    """
    _check_count(n)
    if n == 1:
        return KINDS
    return _rooted(n, SERIES) + _rooted(n, PARALLEL)


def count(n: int) -> int:
    """The number of reduced networks of exactly ``n`` elements (enumerated)."""
    return len(networks(n))


# --------------------------------------------------------------------------- values
def element_values(net: Network, values: Mapping[str, float] | None = None) -> dict[str, float]:
    """The value of every element, by name.

    Parameters
    ----------
    net : Network
    values : mapping, optional
        Values by element name (``'c1'``) or by kind (``'c'``), the name taking
        precedence; others default to :data:`DEFAULT_VALUES` (dampers
        1000 N·s/m, springs 10 000 N/m, inerters 100 kg).

    Raises
    ------
    ValueError
        For a key that is neither an element of the network nor a kind.
    """
    values = dict(values or {})
    names = element_names(net)
    unknown = set(values) - set(names) - set(KINDS)
    if unknown:
        raise ValueError(f"no element {sorted(unknown)[0]!r} in {expression(net)} "
                         f"(elements: {', '.join(names)})")
    return {nm: float(values.get(nm, values.get(nm[0], DEFAULT_VALUES[nm[0]]))) for nm in names}


def to_tree(net: Network, values: Mapping[str, float] | None = None) -> Tree:
    """The network as the project's series–parallel tree (:mod:`isd.synthesis.network`):
    the one conversion from the enumeration's canonical key.

    Leaves are named as :func:`element_names` (``c1, k1, c2, …``) and valued as
    :func:`element_values` [N·s/m, N/m, kg]; children keep the canonical order.

    Raises
    ------
    ValueError
        For a key of ``values`` that is neither an element of the network nor a kind.
    """
    vals = iter(element_values(net, values).items())

    def rec(node: Network) -> Tree:
        if is_leaf(node):
            name, v = next(vals)
            return Leaf(KIND_NAMES[node], v, name)
        parts = tuple(rec(ch) for ch in node[1])
        return Parallel(parts) if node[0] == PARALLEL else Series(parts)

    return rec(net)


def network(net: Network, values: Mapping[str, float] | None = None) -> TreeNetwork:
    """The network between ports ``p`` and ``n`` (:func:`isd.synthesis.network.from_tree`:
    internal nodes ``i1, i2, …``) at element values [N·s/m, N/m, kg] as for
    :func:`element_values`.

    Raises
    ------
    ValueError
        For an unknown key, or a value that is not positive and finite.
    """
    return from_tree(to_tree(net, values))


def admittance(net: Network, s, values: Mapping[str, float] | None = None):
    """The admittance T(s) = F/v [N·s/m] of the network's tree
    (:func:`isd.synthesis.network.evaluate_tree`).

    Parameters
    ----------
    net : Network
    s : complex or array_like
        Laplace variable [rad/s] (``2j*pi*f`` for the frequency response).
    values : mapping, optional
        Element values [N·s/m, N/m, kg] as for :func:`element_values`.

    Returns
    -------
    complex or ndarray
    """
    return evaluate_tree(to_tree(net, values), s)


# --------------------------------------------------------------------------- SPICE
def subckt(net: Network, name: str = "TNET", values: Mapping[str, float] | None = None,
           width: int = 100) -> str:
    """The network as a SPICE subcircuit ``name p n`` (force from p to n is
    T(s)·(v(p) − v(n))), written by :meth:`isd.synthesis.network.Network.subckt`.

    Every element is a subcircuit parameter (``c1``, ``k1``, ``b1``, ...) with a
    default value; dampers are ``R<c> {1/c}``, springs ``L<k> {1/k}``,
    inerters ``C<b> {b}``; internal nodes are ``i1, i2, ...``.

    Parameters
    ----------
    net : Network
    name : str
        The subcircuit name.
    values : mapping, optional
        Default values [N·s/m, N/m, kg] by element name or kind
        (:func:`element_values`).
    width : int
        Lines longer than this are continued with ``+``.

    Returns
    -------
    str
        The ``.subckt`` ... ``.ends`` text, newline-terminated.
    """
    return network(net, values).subckt(
        name, notes=[f"{expression(net)}  (c [N*s/m], k [N/m], b [kg])"], comments=False,
        width=width)
