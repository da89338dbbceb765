"""Element values as vectorised functions of chosen global ``.param`` values.

A design loop evaluates thousands of variants of one netlist that differ only
in a few global parameters.  :class:`Parametric` reads the parsed netlist once,
finds which element values depend on the chosen parameters (the *variables*)
and re-evaluates just those expressions for N designs at once with
:func:`~circuits.expr.evaluate_array`, following the scopes of
:mod:`circuits.parser`:

* a global ``.param`` is its definition, evaluated among the globals; a
  variable given in a design replaces its definition, as
  ``parse_file(path, params=...)`` does;
* the parameters an ``X`` card gives are evaluated where the card stands (the
  enclosing subcircuit's body, or the globals);
* a declared default the instance does not give is evaluated among the
  instance's parameters (given or default), then the globals;
* a subcircuit body's ``.param`` sees the body first, then the instance's
  parameters, then the globals; an element, the scope of its instance.

The construction re-parses the netlist once, at a perturbed design, to refuse
variables that change anything but element values and to check that every
re-evaluated value equals the parser's.
"""
from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from . import elements as el
from .errors import Diagnostic, DiagnosticSink, NetlistError, SourceLoc
from .expr import Node, evaluate, names, parse_expr
from .expr_array import evaluate_array
from .netlist import Netlist
from .params import ParamDef, param_defs
from .parser import parse_file, parse_string
from .units import ValueSyntaxError, is_number, parse_value

RTOL = 1e-13  # self-check: a few ulp of the same operations (numpy's tanh is not libm's)
FACTORS = (1.25, 0.8, 1.1, 0.9)  # perturbations tried until the netlist parses
FIELD_NAMES = {"dc": "DC value", "ac_mag": "AC magnitude", "ac_phase": "AC phase",
               "waveform": "transient waveform", "ic": "initial condition (ic=)",
               "control": "controlling source", "inductors": "coupled inductors"}


class ParametricError(NetlistError):
    """The chosen variables cannot be varied as element values only."""

    def __init__(self, message: str, loc: SourceLoc | None = None):
        super().__init__([Diagnostic(loc or SourceLoc(), message)])
        if loc is None:  # no position worth showing: the bare message
            self.args = (message,)


class _Scope:
    """One parameter scope: name → slot index, falling back to ``parent``."""

    def __init__(self, parent: _Scope | None):
        self.slots: dict[str, int] = {}
        self.parent = parent

    def find(self, name: str) -> int | None:
        scope: _Scope | None = self
        while scope is not None:
            if name in scope.slots:
                return scope.slots[name]
            scope = scope.parent
        return None


def _text_tree(text: str) -> Node | None:
    """A definition's text → expression tree, or None for a plain number."""
    return None if is_number(text) else parse_expr(text)


def _body_tree(d: ParamDef) -> tuple[Node | None, float | None]:
    """A body ``.param`` → (tree, None) or (None, number), read as ParamTable does."""
    if len(d.tokens) == 1 and d.tokens[0].kind == "word":
        try:
            return None, parse_value(d.tokens[0].text)[0]
        except ValueSyntaxError:
            pass  # a name or an expression written without braces
    return parse_expr(d.text), None


def _close(a: float, b: float) -> bool:
    return a == b or abs(a - b) <= RTOL * max(abs(a), abs(b))


class Parametric:
    """Element values of one netlist for many designs of chosen global parameters.

    Parameters
    ----------
    netlist : Netlist
        A parsed netlist (from :func:`~circuits.parser.parse_file`, or from
        :func:`~circuits.parser.parse_string` together with ``text``).
    variables : sequence of str
        Names of global ``.param`` definitions that vary between designs
        (case-insensitive).
    text : str, optional
        The netlist text given to ``parse_string``; needed when the netlist
        was not read from a file, since :meth:`netlist_at` and the check
        below re-parse it.

    Attributes
    ----------
    netlist : Netlist
        The netlist given; its elements' values are those of its own design.
    variables : tuple of str
        The variables, lower case, in the order given.
    varying : tuple of str
        Keys (lower-case names) of the elements whose value depends on a
        variable, in netlist order; a coupling ``K`` is listed also when only
        an inductor it couples depends on one.

    Raises
    ------
    ParametricError
        If a variable is not a global ``.param``; if it changes anything but
        element values (a source's DC/AC/waveform, an ``ic=``, an analysis,
        ``.print`` or ``.options`` card), naming the element or card; if a
        re-evaluated value differs from the parser's at the check design.
    NetlistError
        If the file no longer parses.
    """

    def __init__(self, netlist: Netlist, variables: Sequence[str], *, text: str | None = None):
        self.netlist = netlist
        self._text = text
        known = {p.name: p for p in netlist.params}
        self.variables = tuple(dict.fromkeys(v.lower() for v in variables))
        for v in self.variables:
            if v not in known:
                raise ParametricError(f"variable '{v}' is not a global .param of this netlist "
                                      f"(defined: {', '.join(sorted(known)) or 'none'})")
        # an earlier override (params=) shows as repr(value): re-parses must repeat it
        self._overrides = {p.name: p.value for p in netlist.params if p.expr == repr(p.value)}
        self._tree: list[Node | None] = []
        self._const: list[float | None] = []
        self._var: list[str | None] = []
        self._refs: list[dict[str, int]] = []
        self._label: list[str] = []
        self._pending: list[tuple[int, _Scope]] = []
        self._build()
        self._order, self._varies = self._plan()
        self._inductors = {e.key: tuple(self._elem_slot.get(n.lower()) for n in e.inductors)
                           for e in netlist.elements if isinstance(e, el.Mutual)}
        self.varying = tuple(
            e.key for e in netlist.elements
            if self._varies_slot(self._elem_slot.get(e.key))
            or any(self._varies_slot(s) for s in self._inductors.get(e.key, ())))
        if self.variables:
            self._check()

    # ------------------------------------------------------------------ public
    def values(self, designs: Mapping[str, ArrayLike]) -> dict[str, np.ndarray]:
        """Values of the varying elements for N designs.

        Parameters
        ----------
        designs : mapping
            Variable name → values, an array of shape (N,) or a scalar (all
            broadcast together); a variable left out keeps its definition.

        Returns
        -------
        dict
            Element key → float array of shape (N,) (SI units of the element:
            Ohm, H, F, V/V, S, A/A, Ohm; a ``K``'s coupling coefficient), for
            every key of :attr:`varying`.  NaN marks a design the parser would
            refuse for that element: a non-finite value on the way (division
            by zero, ``sqrt`` of a negative number...), a zero resistance, a
            coupling outside (0, 1].  See also :meth:`valid`.
        """
        n, cur = self._run(designs)
        return self._element_values(n, cur)

    def elements(self, designs: Mapping[str, ArrayLike]) -> tuple[el.Element, ...]:
        """``netlist.elements`` with each varying one carrying its (N,) values.

        A varying element is a copy (``dataclasses.replace``) whose ``value``
        is the array of :meth:`values`; a ``K`` also gets ``inductances`` as
        two (N,) arrays when either inductor varies.  The other elements are
        the netlist's own.  The copies hold arrays, so they are neither
        hashable nor comparable with ``==``.
        """
        n, cur = self._run(designs)
        vals = self._element_values(n, cur)
        out = []
        for e in self.netlist.elements:
            if e.key not in vals:
                out.append(e)
            elif isinstance(e, el.Mutual):
                slots = self._inductors[e.key]
                ind = e.inductances
                if any(self._varies_slot(s) for s in slots):
                    ind = tuple(np.array(np.broadcast_to(v if s is None else cur[s], (n,)))
                                for s, v in zip(slots, e.inductances))
                out.append(dataclasses.replace(e, value=vals[e.key], inductances=ind))
            else:
                out.append(dataclasses.replace(e, value=vals[e.key]))
        return tuple(out)

    def valid(self, designs: Mapping[str, ArrayLike]) -> np.ndarray:
        """Bool array (N,): True for the designs the parser accepts.

        Besides the element values of :meth:`values`, every parameter that
        depends on a variable must be finite, used or not (the parser
        evaluates them all).
        """
        n, cur = self._run(designs)
        ok = np.ones(n, dtype=bool)
        for s in self._order:
            ok &= np.isfinite(np.broadcast_to(cur[s], (n,)))
        for v in self._element_values(n, cur).values():
            ok &= np.isfinite(v)
        return ok

    def netlist_at(self, design: Mapping[str, float]) -> Netlist:
        """The netlist at one design, by re-parsing it (the reference path).

        Parameters
        ----------
        design : mapping
            Variable name → value; a variable left out keeps its definition.

        Raises
        ------
        NetlistError
            Whatever the parser reports for this design.
        """
        params = dict(self._overrides)
        for name, value in design.items():
            if name.lower() not in self.variables:
                raise ParametricError(f"'{name}' is not one of the variables "
                                      f"({', '.join(self.variables) or 'none'})")
            params[name.lower()] = float(value)
        if self._text is not None:
            return parse_string(self._text, path=self.netlist.path, params=params)
        if self.netlist.path == "<string>":
            raise ParametricError("this netlist was parsed from a string: pass its text as "
                                  "Parametric(netlist, variables, text=...) to re-parse it")
        return parse_file(self.netlist.path, params=params)

    # ------------------------------------------------------------------ the slot graph
    def _slot(self, label: str, tree: Node | None, const: float | None, scope: _Scope,
              var: str | None = None) -> int:
        """A named value: its tree (names resolved in ``scope``) or constant."""
        self._tree.append(tree)
        self._const.append(const)
        self._var.append(var)
        self._label.append(label)
        self._refs.append({})
        self._pending.append((len(self._tree) - 1, scope))
        return len(self._tree) - 1

    def _build(self) -> None:
        nl = self.netlist
        glob = _Scope(None)
        self._param_slot: dict[tuple[str, str], int] = {}  # (instance or "", name) → slot
        for p in nl.params:
            var = p.name if p.name in self.variables else None
            glob.slots[p.name] = self._slot(f"parameter '{p.name}'", _text_tree(p.expr),
                                            p.value, glob, var)
            self._param_slot[("", p.name)] = glob.slots[p.name]
        bodies: dict[str, _Scope] = {"": glob}
        sub_of = {s.name: s for s in nl.subckts}
        for inst in nl.instances:
            parent = bodies[inst.scope]
            sub = sub_of[inst.subckt]
            value = dict(inst.params)
            own = _Scope(glob)  # defaults see the instance's parameters, then the globals
            for name, text in inst.param_text:  # evaluated where the X card stands
                own.slots[name] = self._slot(f"parameter '{name}' of instance {inst.name}",
                                             _text_tree(text), value[name], parent)
            for name, text in sub.default_text:
                if name not in own.slots:
                    own.slots[name] = self._slot(
                        f"default '{name}' of instance {inst.name}", _text_tree(text),
                        value[name], own)
            for name, _ in sub.default_text:
                self._param_slot[(inst.name, name)] = own.slots[name]
            body = _Scope(own)
            cards = [c for c in sub.body if c.head == ".param"]
            for name, d in param_defs(cards, DiagnosticSink()).items():
                tree, const = _body_tree(d)
                body.slots[name] = self._slot(f".param '{name}' in instance {inst.name}",
                                              tree, const, body)
            bodies[inst.name] = body
        self._elem_slot: dict[str, int] = {}
        for e in nl.elements:
            expr = getattr(e, "expr", None)
            if expr is not None:
                self._elem_slot[e.key] = self._slot(f"element {e.name}", parse_expr(expr),
                                                    e.value, bodies[e.scope])
        for slot, scope in self._pending:
            tree = self._tree[slot]
            for name in names(tree) if tree is not None else ():
                found = scope.find(name)
                if found is None:
                    raise ParametricError(f"{self._label[slot]}: cannot find parameter "
                                          f"'{name}' in its scope")
                self._refs[slot][name] = found

    def _plan(self) -> tuple[tuple[int, ...], list[bool]]:
        """Slots in dependency order (iterative: chains may be long); constants filled in."""
        n = len(self._tree)
        order: list[int] = []
        state = [0] * n  # 0 new, 1 on the stack, 2 done
        for root in range(n):
            if state[root]:
                continue
            state[root] = 1
            stack = [(root, iter(self._refs[root].values()))]
            while stack:
                slot, deps = stack[-1]
                dep = next((d for d in deps if state[d] == 0), None)
                if dep is not None:
                    state[dep] = 1
                    stack.append((dep, iter(self._refs[dep].values())))
                else:
                    stack.pop()
                    state[slot] = 2
                    order.append(slot)
        varies = [False] * n
        for slot in order:
            refs = self._refs[slot]
            varies[slot] = self._var[slot] is not None or any(varies[r] for r in refs.values())
            if self._const[slot] is None:  # a body .param: the parser's own scalar path
                self._const[slot] = evaluate(self._tree[slot],
                                             lambda name, _o, r=refs: self._const[r[name]])
        return tuple(s for s in order if varies[s]), varies

    def _varies_slot(self, slot: int | None) -> bool:
        return slot is not None and self._varies[slot]

    # ------------------------------------------------------------------ evaluation
    def _run(self, designs: Mapping[str, ArrayLike]) -> tuple[int, list]:
        """(N, value of every slot): arrays for the varying ones, floats otherwise."""
        given: dict[str, np.ndarray] = {}
        for name, v in designs.items():
            key = name.lower()
            if key not in self.variables:
                raise ParametricError(f"'{name}' is not one of the variables "
                                      f"({', '.join(self.variables) or 'none'})")
            if key in given:
                raise ParametricError(f"variable '{key}' is given twice")
            # complex values are complex steps (derivatives); keep them analytic
            a = np.asarray(v, dtype=complex if np.iscomplexobj(v) else float)
            if a.ndim > 1:
                raise ParametricError(f"values of '{name}' must be a scalar or of shape (N,), "
                                      f"got shape {a.shape}")
            given[key] = a
        try:
            (n,) = np.broadcast_shapes((1,), *(a.shape for a in given.values()))
        except ValueError:
            shapes = ", ".join(f"{k}: {a.shape}" for k, a in given.items())
            raise ParametricError(f"design arrays of different lengths ({shapes})") from None
        cur: list = list(self._const)
        for slot in self._order:
            var = self._var[slot]
            if var in given:
                cur[slot] = given[var]
            elif self._tree[slot] is not None:
                refs = self._refs[slot]
                cur[slot] = evaluate_array(self._tree[slot],
                                           lambda name, _o, r=refs: cur[r[name]])
        return n, cur

    def _element_values(self, n: int, cur: list) -> dict[str, np.ndarray]:
        out = {}
        for key in self.varying:
            e = self.netlist.element(key)
            slot = self._elem_slot.get(key)
            raw = e.value if slot is None else cur[slot]
            v = np.array(np.broadcast_to(raw, (n,)), dtype=complex if np.iscomplexobj(raw) else float)
            if isinstance(e, el.Resistor):  # the parser refuses R = 0
                v[v == 0] = np.nan
            elif isinstance(e, el.Mutual):
                v[~((v.real > 0) & (v.real <= 1))] = np.nan
            out[key] = v
        return out

    # ------------------------------------------------------------------ the check
    def _perturbed(self, factor: float, only: str | None = None) -> dict[str, float]:
        """Each variable moved by its own factor (so ratios of variables change too)."""
        out = {}
        for i, v in enumerate(self.variables):
            if only is None or v == only:
                x = self.netlist.param(v)
                out[v] = x * (factor + 0.01 * i) if x != 0 else 1e-3 * (i + 1)
        return out

    def _check(self) -> None:
        failure = None
        for factor in FACTORS:
            design = self._perturbed(factor)
            try:
                ref = self.netlist_at(design)
                break
            except ParametricError:
                raise
            except NetlistError as exc:
                failure = failure or exc
        else:
            first = failure.diagnostics[0].message if failure.diagnostics else str(failure)
            raise ParametricError(f"cannot check the variables: the netlist does not parse when "
                                  f"they move to {design} ({first})")
        mine, theirs = self.netlist.elements, ref.elements
        if [(type(e), e.key) for e in mine] != [(type(e), e.key) for e in theirs]:
            raise ParametricError(f"re-parsing {self.netlist.path} gives other elements than "
                                  "the netlist given (has the file changed?)")
        diffs = self._other_uses(ref)
        if diffs:
            self._refuse(diffs, factor)
        n, cur = self._run(design)
        vals = self._element_values(n, cur)
        for e, r in zip(mine, theirs):
            if not hasattr(e, "value"):
                continue
            got = float(vals[e.key][0]) if e.key in vals else e.value
            pairs = [("value", got, r.value)]
            if isinstance(e, el.Mutual):
                pairs += [(f"inductance of {nm}", float(np.ravel(cur[s])[0]) if s is not None
                           else x, y) for nm, s, x, y in zip(e.inductors, self._inductors[e.key],
                                                             e.inductances, r.inductances)]
            for what, a, b in pairs:
                if not _close(a, b):
                    raise ParametricError(
                        f"cannot follow how {e.name} depends on the variables: its {what} "
                        f"re-evaluates to {a!r} but the parser gives {b!r} at {design}", e.loc)
        expected = {("", p.name): p.value for p in ref.params}
        expected.update({(i.name, k): v for i in ref.instances for k, v in i.params})
        for key, slot in self._param_slot.items():
            a = float(np.ravel(cur[slot])[0])
            if key in expected and not _close(a, expected[key]):
                raise ParametricError(f"cannot follow {self._label[slot]}: it re-evaluates to "
                                      f"{a!r} but the parser gives {expected[key]!r} at {design}")

    def _other_uses(self, ref: Netlist) -> list[tuple[str, SourceLoc | None]]:
        """What differs between the netlist and ``ref`` besides element values."""
        out = []
        for e, r in zip(self.netlist.elements, ref.elements):
            for f in dataclasses.fields(e):
                if f.compare and f.name not in ("value", "inductances"):
                    if getattr(e, f.name) != getattr(r, f.name):
                        out.append((f"the {FIELD_NAMES.get(f.name, f.name)} of {e.name}", e.loc))
        nl = self.netlist
        for kind, a, b in (("analysis", nl.analyses, ref.analyses), (".print", nl.prints,
                                                                       ref.prints)):
            for x, y in zip(a, b):
                if x != y:
                    card = f".{x.kind}" if kind == "analysis" else kind
                    out.append((f"the {card} card (line {x.loc.line})", x.loc))
        if nl.options != ref.options:
            out.append(("the .options card", None))
        return out

    def _refuse(self, diffs: list[tuple[str, SourceLoc | None]], factor: float) -> None:
        culprits = []
        for v in self.variables:  # one re-parse per variable, only on this error path
            try:
                alone = self.netlist_at(self._perturbed(factor, only=v))
            except NetlistError:
                continue
            if self._other_uses(alone):
                culprits.append(v)
        suspects = culprits or list(self.variables)
        who = ", ".join(f"'{v}'" for v in suspects)
        who = f"variable {who} changes" if len(suspects) == 1 else f"variables {who} change"
        what = "; ".join(d for d, _ in diffs)
        raise ParametricError(f"{who} {what}: only element values (R L C E F G H K) may vary "
                              "between designs; leave such parameters out of the variables",
                              diffs[0][1])
