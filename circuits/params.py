""".param values: definitions with source positions, and lazy cycle-safe evaluation.

A :class:`ParamTable` holds one scope's definitions (the file's, a subcircuit's
declared defaults, a subcircuit body's ``.param`` cards) and falls back to its
parent scope.  Errors go to the diagnostic sink with the line and column of the
offending part of the value.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Callable

from .cards import expr_loc
from .errors import DiagnosticSink, SourceLoc
from .expr import (
    CONSTANTS,
    MIL_IN_EXPRESSION,
    ONE_ARGUMENT_WARNING,
    PI_WARNING,
    ExprError,
    Name,
    Node,
    NotReal,
    evaluate,
    one_argument_calls,
    parse_expr,
    render_expr,
    uses_constant,
    walk,
)
from .funcs import expand, uses
from .lexer import Card, Token
from .units import ValueSyntaxError, parse_value, scale_suffix

_PARAM_NAME = re.compile(r"[a-z_][a-z0-9_.]*")


class Reported(ExprError):
    """An expression failed because of an error that is already in the sink."""


@dataclass(frozen=True)
class ParamDef:
    """The right-hand side of one ``name=value``: its text and where each piece is.

    ``tokens`` are the value's tokens; ``starts[k]`` is the offset in ``text``
    where the text of ``tokens[k]`` begins, so an :class:`ExprError` offset maps
    back to a line and column.
    """

    text: str
    loc: SourceLoc
    tokens: tuple[Token, ...] = ()
    starts: tuple[int, ...] = ()

    def loc_at(self, offset: int) -> SourceLoc:
        """Source location of character ``offset`` of :attr:`text`."""
        if not self.tokens:
            return self.loc
        k = max(i for i, st in enumerate(self.starts) if st <= offset or i == 0)
        tok = self.tokens[k]
        return expr_loc(tok, min(max(0, offset - self.starts[k]), len(tok.text)))


def _param_def(name_tok: Token, rhs: list[Token]) -> ParamDef:
    if len(rhs) == 1:
        return ParamDef(rhs[0].text, name_tok.loc, (rhs[0],), (0,))
    pieces, starts, pos = [], [], 0
    for t in rhs:  # several tokens (spaces in the value): expressions keep their braces
        piece = f"({t.text})" if t.kind == "expr" else t.text
        starts.append(pos + (1 if t.kind == "expr" else 0))
        pieces.append(piece)
        pos += len(piece) + 1
    return ParamDef(" ".join(pieces), name_tok.loc, tuple(rhs), tuple(starts))


class ParamTable:
    """Lazily evaluated parameters of one scope, with cycle detection.

    A parameter is resolved by walking its dependencies in a loop (depth-first,
    with an explicit stack), so a long chain ``p2={p1} p3={p2} ...`` cannot
    exhaust the recursion limit.  Local definitions shadow ``parent``'s.
    """

    def __init__(self, defs: dict[str, ParamDef],
                 parent: Callable[[str, int], float] | None, sink: DiagnosticSink,
                 fixed: dict[str, float] | None = None):
        self.defs = defs
        self.parent = parent
        self.sink = sink
        self.values: dict[str, float] = dict(fixed or {})
        self.failed: set[str] = set()
        #: parameters whose value is not real (name -> why): only an error where used
        self.not_real: dict[str, str] = {}
        self._parsed: dict[str, float | Node | None] = {}
        self.funcs: dict = {}  # .func definitions (circuits.funcs), set by the parser
        self.expanded: dict[str, str] = {}  # name -> its text with .func calls expanded

    def lookup(self, name: str, offset: int = 0) -> float:
        """Value of ``name`` (lower case); :class:`ExprError` if undefined or broken."""
        if name not in self.values and name not in self.failed and name in self.defs:
            self._resolve(name)
        if name in self.values:
            return self.values[name]
        if name in self.not_real:
            raise NotReal(f"parameter '{name}' is not a real number ({self.not_real[name]}); "
                          "ngspice 39 stops here too ('unknown parameter (nan)'): give it a "
                          "real value", offset)
        if name in self.failed:
            raise Reported(f"parameter '{name}' has an error", offset)
        if self.parent is not None:
            return self.parent(name, offset)
        raise ExprError(f"undefined parameter '{name}'", offset)

    def _parse(self, name: str) -> float | Node | None:
        """A plain number, an expression tree, or ``None`` (error reported)."""
        d = self.defs[name]
        strings = [t for t in d.tokens if t.kind == "string"]
        if strings:
            self.sink.error(strings[0].loc, f"parameter '{name}': string values are not "
                            "supported (write a number or an {expression})")
            return None
        if len(d.tokens) == 1 and d.tokens[0].kind == "word":
            if scale_suffix(d.tokens[0].text) == "mil":  # milli in ngspice's .param
                self.sink.error(d.tokens[0].loc, f"parameter '{name}': "
                                + MIL_IN_EXPRESSION.format(text=d.tokens[0].text))
                return None
            try:
                value, warning = parse_value(d.tokens[0].text)
            except ValueSyntaxError:
                pass  # not a number: read it as an expression (.param b=a*2)
            else:
                if warning:
                    self.sink.warning(d.tokens[0].loc, warning)
                return value
        try:
            tree = parse_expr(d.text)
            if self.funcs and uses(tree, self.funcs):
                tree = expand(tree, self.funcs)
                self.expanded[name] = render_expr(tree, "ngspice")
        except ExprError as exc:
            self.sink.error(d.loc_at(exc.offset), f"parameter '{name}': {exc}")
            return None
        if uses_constant(tree, "pi"):
            self.sink.warning(d.loc, PI_WARNING)
        for f in one_argument_calls(tree):
            self.sink.warning(d.loc, f"parameter '{name}': " + ONE_ARGUMENT_WARNING.format(f=f))
        return tree

    def _resolve(self, root: str) -> None:
        path = [root]  # names being resolved; each depends on the next
        while path:
            name = path[-1]
            if name in self.values or name in self.failed:
                path.pop()
                continue
            if name not in self._parsed:
                self._parsed[name] = self._parse(name)
            tree = self._parsed[name]
            if tree is None:
                self.failed.add(name)
                continue
            if not isinstance(tree, float):
                dep = next((n for n in _names_in_order(tree) if n in self.defs
                            and n not in self.values and n not in self.failed), None)
                if dep is not None:
                    if dep in path:
                        cycle = path[path.index(dep):] + [dep]
                        self.sink.error(self.defs[dep].loc, "circular parameter definition: "
                                        + " -> ".join(cycle))
                        self.failed.update(cycle)
                    else:
                        path.append(dep)
                    continue
                try:
                    tree = evaluate(tree, self.lookup)
                except NotReal as exc:
                    # ngspice 39 makes it nan (log10(-1)) or -inf (log10(0)) and stops
                    # only at an element that uses it (checked live)
                    why = str(exc).split("; ngspice", 1)[0]
                    self.not_real[name] = why
                    self.sink.warning(self.defs[name].loc_at(exc.offset),
                                      f"parameter '{name}': {why}: not a real number, as "
                                      "in ngspice 39, which stops only where an element "
                                      "uses it")
                    self.failed.add(name)
                    continue
                except ExprError as exc:
                    if not isinstance(exc, Reported):
                        self.sink.error(self.defs[name].loc_at(exc.offset),
                                        f"parameter '{name}': {exc}")
                    self.failed.add(name)
                    continue
            self.values[name] = tree

    def resolve_all(self) -> None:
        """Resolve every definition, reporting each error once."""
        for name in self.defs:
            try:
                self.lookup(name)
            except ExprError:
                pass


def _names_in_order(tree: Node) -> list[str]:
    """Parameter names of ``tree`` in order of appearance."""
    return list(dict.fromkeys(n.name for n in walk(tree)
                              if isinstance(n, Name) and n.name not in CONSTANTS))


def param_defs(cards: list[Card], sink: DiagnosticSink, start: int = 1,
               what: str = ".param") -> dict[str, ParamDef]:
    """``name = value`` pairs of ``.param`` cards → name → :class:`ParamDef`."""
    defs: dict[str, ParamDef] = {}
    for card in cards:
        toks = list(card.tokens[start:])
        i = 0
        if not toks:
            sink.error(card.loc, f"{what} needs name=value")
        while i < len(toks):
            if i + 2 >= len(toks) or toks[i + 1].text != "=" or toks[i].kind != "word":
                sink.error(toks[i].loc, f"expected name=value in {what}, got '{toks[i].text}'")
                break
            name = toks[i].lower
            j = i + 3
            while j < len(toks) and not (j + 1 < len(toks) and toks[j + 1].text == "="
                                         and toks[j].kind == "word"):
                j += 1
            if name in defs:
                sink.warning(toks[i].loc, f"parameter '{name}' redefined (first at "
                             f"{defs[name].loc.relative_to(toks[i].loc)}); the last definition wins")
            if name in CONSTANTS or _PARAM_NAME.fullmatch(name) is None:
                sink.error(toks[i].loc, f"'{toks[i].text}' cannot be a parameter name "
                           "(letters, digits, '_' and '.', not starting with a digit"
                           + (f"; '{name}' is a built-in constant" if name in CONSTANTS else "")
                           + ")")
            else:
                defs[name] = _param_def(toks[i], toks[i + 2:j])
            i = j
    return defs
