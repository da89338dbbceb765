"""Element and directive cards → frozen elements and specs.

Each builder takes a card's tokens and a :class:`Scope` that evaluates values;
problems are reported to the scope's diagnostic sink with the offending token's
location, and the builder returns ``None`` so parsing goes on and every error of
the file is collected.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Callable, Mapping

from . import elements as el
from . import funcs, multiplier, solution_dependent
from .construct import construct, maker
from .errors import CircuitError, DiagnosticSink, SourceLoc
from .expr import (
    ONE_ARGUMENT_WARNING,
    PI_WARNING,
    ExprError,
    evaluate,
    one_argument_calls,
    parse_expr,
    render_expr,
    uses_constant,
)
from .lexer import Token
from .pwl_cards import pwl_option, pwl_points, read_pwl_file
from .sourcewaves import trnoise_refusal
from .units import FLOAT_RANGE, ValueOverflowError, ValueSyntaxError, parse_value


class CardError(CircuitError, ValueError):
    """Internal: abort building one card; the message is already in the sink."""


def expr_loc(tok: Token, offset: int) -> SourceLoc:
    """Location of character ``offset`` of a token's text.

    For ``{expr}``/``'expr'`` tokens the text starts after the brace or quote
    and any blanks the lexer stripped, which are found in the source line.
    """
    if tok.kind != "expr":
        return tok.loc.at_col(tok.loc.col + offset)
    after = tok.loc.text[tok.loc.col:]  # the line after the opening brace or quote
    lead = len(after) - len(after.lstrip())
    return tok.loc.at_col(tok.loc.col + 1 + lead + offset)


@dataclass
class Scope:
    """Evaluates value tokens against parameters; reports into ``sink``."""

    lookup: Callable[[str, int], float]
    sink: DiagnosticSink
    funcs: Mapping = field(default_factory=dict)  # .func definitions (circuits.funcs)

    def value(self, tok: Token, what: str = "value") -> tuple[float, str | None]:
        """A number or ``{expr}`` token → (value, expression text or None).

        The text of an expression that calls a ``.func`` is its expansion."""
        if tok.kind == "expr":
            text = tok.text
            try:
                tree = parse_expr(tok.text)
                if self.funcs and funcs.uses(tree, self.funcs):
                    tree = funcs.expand(tree, self.funcs)
                    text = render_expr(tree, "ngspice")
                value = evaluate(tree, self.lookup)
            except ExprError as exc:
                self.fail(expr_loc(tok, exc.offset), f"in {what}: {exc}")
            if uses_constant(tree, "pi"):
                self.sink.warning(tok.loc, PI_WARNING)
            for f in one_argument_calls(tree):
                self.sink.warning(tok.loc, ONE_ARGUMENT_WARNING.format(f=f))
            return value, text
        if tok.kind != "word":
            self.fail(tok.loc, f"expected a {what}, got '{tok.text}'")
        try:
            v, warning = parse_value(tok.text)
        except ValueOverflowError:
            self.fail(tok.loc, f"'{tok.text}' for the {what} overflows the float range "
                      f"({FLOAT_RANGE})")
        except ValueSyntaxError:
            if _IDENTIFIER.match(tok.text):
                # a bare parameter name (`R1 1 2 rval`, `PULSE(0 vdd ...)`): ngspice 39
                # substitutes it as if written {rval}
                try:
                    return evaluate(parse_expr(tok.text), self.lookup), tok.text
                except ExprError:
                    pass
            hint = f"; to use a parameter write {{{tok.text}}}" if tok.text[0].isalpha() else ""
            self.fail(tok.loc, f"'{tok.text}' is not a number for the {what}{hint}")
        if warning:
            self.sink.warning(tok.loc, warning)
        return v, None

    def fail(self, loc: SourceLoc, message: str) -> None:
        self.sink.error(loc, message)
        raise CardError(message)

    def name(self, tok: Token, what: str) -> str:
        """An element name token (``Vsense``, ``L1``) as written."""
        if tok.kind != "word" or tok.text[0] in ".+-0123456789":
            self.fail(tok.loc, f"expected the name of {what}, got '{tok.text}'")
        return tok.text


_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def is_value_token(tok: Token) -> bool:
    if tok.kind == "expr":
        return True
    if tok.kind != "word":
        return False
    try:
        parse_value(tok.text)
    except ValueSyntaxError:
        return False
    return True


def key_values(tokens: list[Token], scope: Scope, what: str) -> dict[str, tuple[float, str | None, Token]]:
    """Parse ``key=value`` pairs (spaces around ``=`` allowed)."""
    out: dict[str, tuple[float, str | None, Token]] = {}
    i = 0
    while i < len(tokens):
        if i + 2 >= len(tokens) or tokens[i + 1].text != "=" or tokens[i].kind != "word":
            scope.fail(tokens[i].loc, f"expected key=value in {what}, got '{tokens[i].text}'")
        name = tokens[i].lower
        if name in out:
            scope.sink.warning(tokens[i].loc, f"'{name}' given twice in {what}; the last wins")
        v, e = scope.value(tokens[i + 2], f"{what} parameter '{name}'")
        out[name] = (v, e, tokens[i])
        i += 3
    return out


def same(name: str) -> str:
    """The node and element names of the top level: as they are."""
    return name


def node_name(tok: Token, sink: DiagnosticSink) -> str:
    if tok.kind != "word":
        sink.error(tok.loc, f"expected a node name, got '{tok.text}'")
        raise CardError(tok.text)
    return node_word(tok.text)


def node_word(text: str) -> str:
    """A node name as the netlist keeps it: lower case, ``0`` and ``gnd`` the ground."""
    low = text.lower()
    return el.GROUND if low == "0" or low == "gnd" else low


def node_mapper(nodes: Callable[[str], str], sink: DiagnosticSink) -> Callable:
    """Node tokens → the flattened netlist's node names, under the map ``nodes``."""
    if nodes is same:  # the top level: a call less per node
        return lambda ts: tuple([node_name(t, sink) for t in ts])
    return lambda ts: tuple([nodes(node_name(t, sink)) for t in ts])


# --------------------------------------------------------------------------- elements
#: Node fields of each element letter that may be grouped in parentheses.
_NODE_COUNT = {"r": 2, "l": 2, "c": 2, "e": 4, "g": 4, "f": 2, "h": 2, "t": 4}
#: R, L and C cards without instance parameters, the common card: its builder
_PLAIN_RLC = {k: maker(el.KINDS[k], "name", "loc", "scope", "nodes", "value", "expr")
              for k in "rlc"}
#: what a message calls the value of an R, L or C card
_VALUE_WHAT = {"r": "resistor value", "l": "inductor value", "c": "capacitor value"}


def plain_element(words: list[str], loc: SourceLoc, nodes: Callable[[str], str],
                  rename: Callable[[str], str], path: str) -> el.Element | None:
    """The element of an R, L or C card of four words with a literal value
    (``R12 n11 n12 10``: most cards of a large netlist), as :func:`build_element` makes
    it from the card's tokens; None when the card needs that general path (another
    shape or letter, a value that is a parameter name, is zero for an R, or draws a
    warning).

    ``nodes`` and ``rename`` map local node and element names (``same`` at the top level).
    """
    letter = words[0][0].lower()
    if len(words) != 4 or letter not in _PLAIN_RLC:
        return None
    try:
        value, warning = parse_value(words[3])
    except ValueSyntaxError:  # a parameter name, or a value the general path refuses
        return None
    if warning is not None or (value == 0 and letter == "r"):
        return None
    if nodes is same:
        pins = (node_word(words[1]), node_word(words[2]))
    else:
        pins = (nodes(node_word(words[1])), nodes(node_word(words[2])))
    return _PLAIN_RLC[letter](rename(words[0]), loc, path, pins, value, None)


def _ungroup_nodes(tokens: list[Token], count: int) -> list[Token]:
    """``E1 (a 0) (b 0) 10`` → ``E1 a 0 b 0 10``: ngspice's parenthesised node groups."""
    if not count:
        return tokens
    for t in tokens[1:count + 3]:
        if t.kind == "punct" and (t.text == "(" or t.text == ")"):
            break
    else:  # no group (a loop: a generator in any() cost 1 us a card)
        return tokens
    out, i, seen, depth = [tokens[0]], 1, 0, 0
    while i < len(tokens) and seen < count:
        t = tokens[i]
        if t.kind == "punct" and t.text in "()":
            depth += 1 if t.text == "(" else -1
        else:
            out.append(t)
            seen += 1
        i += 1
    while i < len(tokens) and depth > 0 and tokens[i].kind == "punct" and tokens[i].text == ")":
        depth -= 1
        i += 1
    # unbalanced groups are left as written, for the usual "expected a node name" error
    return out + tokens[i:] if depth == 0 else tokens


def build_element(tokens: list[Token], name: str, nodes_of: Callable[[list[Token]], tuple[str, ...]],
                  scope: Scope, loc: SourceLoc, path: str, rename: Callable[[str], str],
                  base_dir: str, mult: float | None = None) -> el.Element | None:
    """Build one R L C V I E F G H K T element; ``rename`` maps local element names.

    ``mult`` is the multiplier of the enclosing top-level ``X`` instance (``None`` at
    top level), which replaces the card's own ``m=`` (:mod:`circuits.multiplier`).
    """
    try:
        tokens, m = multiplier.take(tokens, scope, mult)
    except CardError:
        return None
    return multiplier.apply(_build_element(tokens, name, nodes_of, scope, loc, path, rename,
                                           base_dir), m)


def _build_element(tokens: list[Token], name: str,
                   nodes_of: Callable[[list[Token]], tuple[str, ...]], scope: Scope,
                   loc: SourceLoc, path: str, rename: Callable[[str], str],
                   base_dir: str) -> el.Element | None:
    letter = tokens[0].lower[0]
    cls = el.KINDS.get(letter)
    if letter in "efgh":
        from . import controlled
        outputs = _ungroup_nodes(tokens, 2)
        if controlled.is_linear_form(outputs):  # VALUE={...} or POLY(n)
            try:
                return controlled.build(outputs, name, nodes_of, scope, loc, path, rename,
                                        expr_loc)
            except CardError:
                return None
    tokens = _ungroup_nodes(tokens, _NODE_COUNT.get(letter, 0))
    common = dict(name=name, loc=loc, scope=path)
    try:
        if letter == "b" or (letter == "r" and solution_dependent.wanted(tokens)):
            from . import behavioural  # an R reading v(), i() or time: ngspice's B source
            return (behavioural.build_b if letter == "b" else solution_dependent.build_r)(
                tokens, name, nodes_of, scope, loc, path, rename, expr_loc)
        if letter == "t":
            from . import tline
            return tline.build(tokens, name, nodes_of, scope, loc, path)
        if letter in "rlc":
            if len(tokens) > 5 and tokens[3].lower == letter and tokens[4].text == "=":
                tokens = tokens[:3] + tokens[5:]  # ngspice's keyword form `R1 a b r=1k`
            _need(tokens, 4, scope, "n1 n2 value")
            nodes = nodes_of(tokens[1:3])
            value, expr = scope.value(tokens[3], _VALUE_WHAT[letter])
            if len(tokens) == 4:  # the common card, no instance parameters: nothing to check
                if letter == "r" and value == 0:
                    scope.fail(tokens[3].loc, "zero resistance: use a 0 V source for a short")
                return _PLAIN_RLC[letter](name, loc, path, nodes, value, expr)
            extra = key_values(tokens[4:], scope, tokens[0].text)
            allowed = set(cls.options)  # instance parameters of each kind
            for key, (_, _, tok) in extra.items():
                if key not in allowed:
                    scope.fail(tok.loc, f"unsupported parameter '{key}' for {tokens[0].text}"
                               + (f" (supported: {', '.join(sorted(allowed))})" if allowed else ""))
            if letter == "r" and value == 0:
                scope.fail(tokens[3].loc, "zero resistance: use a 0 V source for a short")
            kw = {k: v for k, (v, _, _) in extra.items()}
            if letter == "r":
                if "noisy" in kw:
                    kw["noisy"] = kw["noisy"] != 0
                for key in ("ac", "m"):
                    if key in kw and kw[key] <= 0:
                        scope.fail(extra[key][2].loc, f"{key} must be > 0, got {kw[key]:g}")
                if (1.0 + kw.get("tc1", 0.0) * kw.get("dtemp", 0.0)
                        + kw.get("tc2", 0.0) * kw.get("dtemp", 0.0) ** 2) <= 0:
                    scope.fail(tokens[3].loc, "tc1/tc2/dtemp make the resistance <= 0")
            return construct(cls, **common, nodes=nodes, value=value, expr=expr, **kw)
        if letter in "vi":
            _need(tokens, 3, scope, "n+ n- [DC v] [AC mag [phase]] [waveform]")
            fields = _source_fields(tokens[3:], scope, base_dir)
            if letter == "i" and ("portnum" in fields or "z0" in fields):
                scope.fail(tokens[0].loc, "portnum/z0 belong to voltage sources (ngspice ports)")
            if "z0" in fields and "portnum" not in fields:
                scope.fail(tokens[0].loc, "z0 needs portnum: only a port has an internal impedance")
            return cls(**common, nodes=nodes_of(tokens[1:3]), **fields)
        if letter in "eg":
            _need(tokens, 6, scope, "n+ n- nc+ nc- gain")
            if len(tokens) > 6:
                scope.fail(tokens[6].loc, f"unexpected '{tokens[6].text}': only the linear form "
                           f"'{tokens[0].text} n+ n- nc+ nc- gain' is supported (or "
                           "VALUE={linear expression}, POLY(n))")
            value, expr = scope.value(tokens[5], "gain")
            return cls(**common, nodes=nodes_of(tokens[1:5]), value=value, expr=expr)
        if letter in "fh":
            _need(tokens, 5, scope, "n+ n- Vcontrol gain")
            if len(tokens) > 5:
                scope.fail(tokens[5].loc, f"unexpected '{tokens[5].text}': only the linear form "
                           f"'{tokens[0].text} n+ n- Vcontrol gain' is supported (or "
                           "POLY(n) Vcontrols... p0 p1..pn)")
            value, expr = scope.value(tokens[4], "gain")
            control = rename(scope.name(tokens[3], "the controlling voltage source"))
            return cls(**common, nodes=nodes_of(tokens[1:3]), control=control,
                       value=value, expr=expr)
        if letter == "k":
            _need(tokens, 4, scope, "L1 L2 k")
            if len(tokens) > 4:
                scope.fail(tokens[4].loc, f"unexpected '{tokens[4].text}' after the coupling "
                           "coefficient")
            l1, l2 = (rename(scope.name(t, "an inductor")) for t in tokens[1:3])
            value, expr = scope.value(tokens[3], "coupling coefficient")
            # ngspice 39 takes any k: a negative one reverses the dot convention, and
            # |k| > 1 (a coupling that stores negative energy) only draws a warning
            if abs(value) > 1:
                scope.sink.warning(tokens[3].loc, f"coupling coefficient {value:g}: |k| > 1 "
                                   "makes the inductance matrix indefinite (not positive "
                                   "definite): the circuit can be unstable")
            return cls(**common, nodes=(), inductors=(l1, l2), value=value, expr=expr)
    except CardError:
        return None
    raise AssertionError(letter)  # pragma: no cover - KINDS and this function agree


def _need(tokens: list[Token], n: int, scope: Scope, syntax: str) -> None:
    if len(tokens) < n:
        last = tokens[-1]
        scope.fail(last.loc.at_col(last.loc.col + len(last.text)),
                   f"too few fields: expected {tokens[0].text} {syntax}")


def _source_fields(tokens: list[Token], scope: Scope, base_dir: str) -> dict:
    out: dict = {}
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        low = tok.lower
        if low in ("dc", "ac") and i + 1 < len(tokens) and tokens[i + 1].text == "=":
            # the keyword form `dc=1 ac=1` of ngspice decks
            tokens = tokens[:i + 1] + tokens[i + 2:]
        if low == "dc" and i + 1 < len(tokens) and tokens[i + 1].lower in el.WAVEFORMS:
            out["dc"] = 0.0  # ngspice 39 reads `DC SIN(...)` as DC 0 (checked live: op 0)
            i += 1
        elif low == "dc":
            if i + 1 >= len(tokens):
                scope.fail(tok.loc, "DC needs a value")
            out["dc"] = scope.value(tokens[i + 1], "DC value")[0]
            i += 2
        elif low == "ac":
            mag, phase = 1.0, 0.0
            i += 1
            if i < len(tokens) and is_value_token(tokens[i]):
                mag = scope.value(tokens[i], "AC magnitude")[0]
                i += 1
                if i < len(tokens) and is_value_token(tokens[i]):
                    phase = scope.value(tokens[i], "AC phase [deg]")[0]
                    i += 1
            out["ac_mag"], out["ac_phase"] = mag, phase
        elif low in el.WAVEFORMS:
            if "waveform" in out:
                scope.fail(tok.loc, "a source takes one transient waveform")
            rest = [t for t in tokens[i + 1:] if t.kind != "punct" or t.text not in "()"]
            if low == "pwl" and rest and rest[0].lower == "file":
                if len(rest) < 3 or rest[1].text != "=":
                    scope.fail(rest[0].loc, "write PWL file=<name>")
                out["waveform"] = read_pwl_file(rest[2], scope, base_dir)
                i = tokens.index(rest[2]) + 1
                if i < len(tokens) and tokens[i].text == ")":
                    i += 1
                continue
            args, i = _group(tokens, i + 1, scope)
            out["waveform"] = _waveform(tok, args, scope)
        elif low in ("portnum", "z0"):
            j = i + 2 if i + 2 < len(tokens) and tokens[i + 1].text == "=" else i + 1
            if j >= len(tokens):
                scope.fail(tok.loc, f"{low} needs a value")
            v = scope.value(tokens[j], "port number" if low == "portnum" else "port impedance z0 [Ohm]")[0]
            if low == "portnum" and (v != int(v) or v < 1):
                scope.fail(tokens[j].loc, f"portnum must be a positive integer, got {v:g}")
            if low == "z0" and v <= 0:
                scope.fail(tokens[j].loc, f"z0 must be > 0 Ohm, got {v:g}")
            out[low] = int(v) if low == "portnum" else v
            i = j + 1
        elif low in ("distof1", "distof2"):
            # inputs of ngspice's .disto analysis; every analysis here is linear
            j = i + 1
            while j < len(tokens) and j < i + 3 and is_value_token(tokens[j]):
                j += 1
            scope.sink.warning(tok.loc, f"{tok.text.upper()} (a .disto input) is ignored")
            i = j
        elif low in ("trrandom", "external"):
            # a random sequence has no ngspice-equal sample path, and EXTERNAL values come
            # from a shared-library host: neither is a waveform of the netlist
            scope.fail(tok.loc, f"{tok.text.upper()} sources are not supported; use TRNOISE "
                       "(white noise) or PWL (a given sequence, also PWL file=<name>)")
        elif low in ("r", "td") and isinstance(out.get("waveform"), el.Pwl):
            out["waveform"], i = pwl_option(tokens, i, out["waveform"], scope)
        elif low in ("pwr", "freq"):
            # ngspice 39 (checked live): on a port these set an RF excitation
            # sqrt(4·pwr·z0)·cos(2π·freq·t) that replaces DC and waveform in the OP and
            # transient; the details (defaults, phase, without portnum) are not settled
            scope.fail(tok.loc, f"{low} (an .sp port's RF power/frequency excitation) is not "
                       "supported; write the excitation as a waveform, "
                       "SIN(0 {sqrt(4*pwr*z0)} freq 0 0 90)")
        elif is_value_token(tok) and "dc" not in out and i == 0:
            out["dc"] = scope.value(tok, "DC value")[0]
            i += 1
        else:
            scope.fail(tok.loc, f"unexpected '{tok.text}' in source (expected DC, AC, "
                       "SIN, EXP, PULSE, PWL, SFFM, AM or TRNOISE)")
    return out


def _group(tokens: list[Token], i: int, scope: Scope) -> tuple[list[Token], int]:
    """Arguments of a waveform: a parenthesised group, or the value tokens that follow."""
    if i < len(tokens) and tokens[i].text == "(":
        j = i + 1
        while j < len(tokens) and tokens[j].text != ")":
            j += 1
        if j == len(tokens):
            scope.fail(tokens[i].loc, f"'(' of {tokens[i - 1].text.upper()} is not closed")
        return [t for t in tokens[i + 1:j] if t.text != ","], j + 1
    j = i
    while j < len(tokens) and (is_value_token(tokens[j]) or tokens[j].text == ","):
        j += 1
    return [t for t in tokens[i:j] if t.text != ","], j


def _waveform(kw: Token, args: list[Token], scope: Scope):
    cls = el.WAVEFORMS[kw.lower]
    if cls is el.Pwl:
        return pwl_points(kw, args, scope)
    if len(args) < cls.required or len(args) > len(cls.fields):
        scope.fail(kw.loc, f"{kw.text.upper()} takes {cls.required} to {len(cls.fields)} values "
                   f"({' '.join(cls.fields)}), got {len(args)}")
    values = [scope.value(a, f"{kw.text.upper()} {name}")[0] for a, name in zip(args, cls.fields)]
    refused = trnoise_refusal(values) if cls is el.TrNoise else None
    if refused:  # the field named, or the keyword when that field is omitted
        scope.fail(args[refused[0]].loc if refused[0] < len(args) else kw.loc, refused[1])
    if cls is el.Pulse and len(values) > 3 and values[3] < 0:
        # ngspice 39 sets a breakpoint at td + tr, behind its time, and aborts the run
        scope.fail(args[3].loc, f"PULSE rise time tr must be >= 0 s, got {values[3]:g} "
                   "(ngspice 39 aborts: 'breakpoint in the past'); 0 means tstep")
    return cls(*values)
