"""PWL sources on a card: the inline table, ``PWL file=`` and the ``r=``/``td=`` options,
checked as ngspice 39 checks them (for :mod:`circuits.cards`).

``scope`` is the card's :class:`circuits.cards.Scope`: its ``value`` reads a number or
``{expr}`` and its ``fail`` reports a located error.
"""
from __future__ import annotations

import os
from dataclasses import replace

from . import elements as el
from .lexer import Token
from .units import ValueSyntaxError, parse_value


def pwl_points(kw: Token, args: list[Token], scope) -> el.Pwl:
    """``PWL(t1 v1 t2 v2 …)``: the pairs, the times increasing."""
    if len(args) < 2 or len(args) % 2:
        scope.fail(kw.loc, f"PWL needs pairs of time value, got {len(args)} number(s)")
    vals = [scope.value(a, "PWL point")[0] for a in args]
    times, values = tuple(vals[0::2]), tuple(vals[1::2])
    _check_times(times, [args[k] for k in range(0, len(args), 2)], scope)
    return el.Pwl(times, values)


def _check_times(times, toks, scope) -> None:
    for k in range(1, len(times)):
        if times[k] <= times[k - 1]:
            scope.fail(toks[k].loc, f"PWL times must increase: {times[k]:g} s after "
                       f"{times[k - 1]:g} s")


def read_pwl_file(name_tok: Token, scope, base_dir: str) -> el.Pwl:
    """``PWL file=name``: two columns, time [s] and value, per line; ``*``/``#`` comments."""
    name = name_tok.text
    path = name if os.path.isabs(name) else os.path.join(base_dir, name)
    from .fileio import read_input

    try:
        lines = read_input(path).split("\n")
    except OSError as exc:
        scope.fail(name_tok.loc, f"cannot read PWL file '{name}': {exc.strerror or exc} ({path})")
    except ValueError as exc:  # an embedded NUL in the name
        scope.fail(name_tok.loc, f"cannot read PWL file {name!r}: {exc}")
    times: list[float] = []
    values: list[float] = []
    for n, line in enumerate(lines, 1):
        body = line.split("#")[0].strip()
        if not body or body.startswith("*"):
            continue
        parts = body.replace(",", " ").split()
        if len(parts) != 2:
            scope.fail(name_tok.loc, f"{path}:{n}: expected 'time value', got {line.strip()!r}")
        try:
            t, v = parse_value(parts[0])[0], parse_value(parts[1])[0]
        except ValueSyntaxError as exc:
            scope.fail(name_tok.loc, f"{path}:{n}: {exc}")
        if times and t <= times[-1]:
            scope.fail(name_tok.loc, f"{path}:{n}: PWL times must increase ({t:g} s after "
                       f"{times[-1]:g} s)")
        times.append(t)
        values.append(v)
    if not times:
        scope.fail(name_tok.loc, f"PWL file '{name}' has no points")
    return el.Pwl(tuple(times), tuple(values), file=os.path.abspath(path))


def pwl_option(tokens: list[Token], i: int, w: el.Pwl, scope) -> tuple[el.Pwl, int]:
    """``r=R`` or ``td=D`` after a PWL table (at ``tokens[i]``): the table with it set,
    checked as ngspice 39 checks it, and the index after the value."""
    tok = tokens[i]
    if i + 2 >= len(tokens) or tokens[i + 1].text != "=":
        scope.fail(tok.loc, f"write PWL(...) {tok.lower}=<value> [s]")
    v = scope.value(tokens[i + 2], f"PWL {tok.lower}= [s]")[0]
    if tok.lower == "td":
        return replace(w, td=v), i + 3
    if v not in w.times[:-1]:
        # ngspice 39 refuses a time off the table; at the last time it loops for ever
        scope.fail(tokens[i + 2].loc, f"PWL r={v:g} s must be one of the table's times "
                   f"before the last ({w.times[-1]:g} s): the repeat starts at a point")
    return replace(w, r=v), i + 3
