"""``.ic`` and ``.nodeset`` cards: node voltages for the start of a transient.

``.ic v(node)=value ...`` (ngspice 39 manual, "Initial conditions"): without ``uic`` on
``.tran`` the transient's operating point is computed with each listed node held at its
value; with ``uic`` no operating point is computed and the values, with the elements'
own ``ic=``, are the initial state (:func:`analog.initial.ic_state`).

``.nodeset v(node)=value ...`` only seeds ngspice's Newton iteration for the operating
point.  The circuits here are linear, so the operating point is unique and does not
depend on the seed: the card is checked and kept (:attr:`Netlist.nodeset`) but changes
no answer, as in ngspice.
"""
from __future__ import annotations

from .lexer import Token, card_text


def node_values(tokens: list[Token], scope) -> tuple[tuple[str, float, object], ...]:
    """``v(node)=value`` pairs of a ``.ic``/``.nodeset`` card → (node, value [V], loc).

    Raises :class:`~circuits.cards.CardError` after reporting a located error.
    """
    card = tokens[0].text
    form = f"write {card} v(node)=value ..."
    if len(tokens) < 2:
        scope.fail(tokens[0].loc, f"{card} needs at least one v(node)=value ({form})")
    out: list[tuple[str, float, object]] = []
    i = 1
    while i < len(tokens):
        t = tokens[i]
        if t.lower != "v" or i + 5 >= len(tokens):
            scope.fail(t.loc, f"expected v(node)=value in {card}, got "
                       f"'{card_text(tokens[i:i + 6])}' ({form})")
        if tokens[i + 1].text != "(" or tokens[i + 3].text != ")" or tokens[i + 4].text != "=":
            bad = next(tok for tok, want in zip(tokens[i + 1:i + 5], "(x)=")
                       if want != "x" and tok.text != want)
            scope.fail(bad.loc, f"expected v(node)=value in {card}, got '{bad.text}' ({form}; "
                       "one node per v(), no differences)")
        node_tok = tokens[i + 2]
        if node_tok.kind != "word":
            scope.fail(node_tok.loc, f"expected a node name in {card}, got '{node_tok.text}'")
        node = "0" if node_tok.lower in ("0", "gnd") else node_tok.lower
        if node == "0":
            scope.fail(node_tok.loc, f"{card} v({node_tok.text}): ground is always 0 V; "
                       "name another node")
        value = scope.value(tokens[i + 5], f"{card} value of v({node_tok.text}) [V]")[0]
        if any(n == node for n, _, _ in out):
            scope.sink.warning(node_tok.loc, f"{card}: v({node_tok.text}) given twice; "
                               "the last value wins")
            out = [o for o in out if o[0] != node]
        out.append((node, value, node_tok.loc))
        i += 6
    return tuple(out)


def check_initial(given: dict[str, dict], elements, sink) -> dict[str, tuple]:
    """Every ``.ic``/``.nodeset`` node must be a node of the circuit → card → ((node, V), ...)."""
    nodes = {n for e in elements for n in e.nodes}
    out: dict[str, tuple] = {}
    for card, values in given.items():
        for node, (_, loc) in values.items():
            if node not in nodes:
                near = sorted(n for n in nodes if n != "0")[:8]
                sink.error(loc, f"{card} v({node}): no node '{node}' in the circuit "
                           f"(nodes: {', '.join(near) or 'none'}"
                           f"{', ...' if len(nodes) > 9 else ''})")
        out[card] = tuple((n, v) for n, (v, _) in values.items())
    return out
