"""``.subckt`` … ``.ends``: a deck's cards split into the top level and its subcircuit
definitions (ports, declared parameter defaults, nesting), for :mod:`circuits.parser`."""
from __future__ import annotations

from . import elements as el
from .cards import CardError, node_name
from .errors import DiagnosticSink
from .lexer import Card, Token
from .netlist import SubcktDef
from .params import ParamDef, param_defs


def split_subckts(cards: tuple[Card, ...], sink: DiagnosticSink) -> tuple[list[Card], dict[str, SubcktDef]]:
    """Top-level cards and the subcircuit definitions.  A ``.subckt`` nested in another
    is local to it, as in ngspice: it is stored under its qualified name
    ``parent/name`` and instances inside the parent find it first (see
    :meth:`circuits.parser._Builder._resolve`), so two parents may each define their own ``sub``."""
    top: list[Card] = []
    subckts: dict[str, SubcktDef] = {}
    stack: list[tuple[Card, list[Card]]] = []
    for card in cards:
        head = card.head
        if head == ".subckt":
            stack.append((card, []))
        elif head == ".ends":
            if not stack:
                sink.error(card.loc, ".ends without .subckt")
                continue
            scope = "/".join(subckt_name(c).lower() for c, _ in stack[:-1])
            _define(*stack.pop(), subckts, sink, scope)
        elif stack:
            stack[-1][1].append(card)
        else:
            top.append(card)
    for head_card, _ in stack:
        sink.error(head_card.loc, f".subckt '{subckt_name(head_card)}' is not closed by .ends")
    return top, subckts


def subckt_name(head: Card) -> str:
    return head.tokens[1].text if len(head.tokens) > 1 else ""


def _header(head: Card) -> tuple[list[Token], list[Token]]:
    """A ``.subckt name ports... [params:] k=v...`` card → (port tokens, k=v tokens)."""
    rest = [t for t in head.tokens[2:] if t.lower != "params:"]
    k = next((i for i in range(len(rest) - 1) if rest[i + 1].text == "="), len(rest))
    return rest[:k], rest[k:]


def default_defs(head: Card, sink: DiagnosticSink) -> dict[str, ParamDef]:
    """Declared parameter defaults of a ``.subckt`` card."""
    _, kv = _header(head)
    if not kv:
        return {}
    return param_defs([Card((head.tokens[0], *kv))], sink, what=f".subckt {subckt_name(head)}")


def _define(head: Card, body: list[Card], subckts: dict[str, SubcktDef], sink: DiagnosticSink,
            scope: str = "") -> None:
    toks = list(head.tokens)
    if len(toks) < 2 or toks[1].kind != "word":
        sink.error(head.loc, ".subckt needs a name and its ports")
        return
    name = f"{scope}/{toks[1].lower}" if scope else toks[1].lower
    port_toks, _ = _header(head)
    ports = []
    for t in port_toks:
        try:
            ports.append(node_name(t, sink))
        except CardError:
            return
        if ports[-1] in ports[:-1]:
            sink.warning(t.loc, f".subckt {name}: port '{t.text}' is listed twice: as in "
                         "ngspice 39 it is the node of its first listing, and the node an "
                         "instance gives the second is not connected (give each its own name)")
    if el.GROUND in ports:
        # ngspice 39 (checked live): 'gnd' and '0' are the global ground everywhere, a
        # port so named too, and the node an instance connects there is left unconnected
        t = port_toks[ports.index(el.GROUND)]
        sink.warning(t.loc, f".subckt {name}: port '{t.text}' is ground inside the "
                     "subcircuit (as ngspice 39); the node an instance connects to it is not "
                     "connected to the subcircuit - rename the port to pass a node in")
    defaults: list[tuple[str, Card]] = []
    text: list[tuple[str, str]] = []
    for pname, d in default_defs(head, sink).items():
        defaults.append((pname, head))
        text.append((pname, d.text))
    if name in subckts:  # as ngspice 39: "redefinition of .subckt ..., ignored"
        sink.warning(head.loc, f"subcircuit '{name}' redefined (first at "
                     f"{subckts[name].loc.relative_to(head.loc)}); the first definition is used, as in ngspice")
        return
    subckts[name] = SubcktDef(name, tuple(ports), tuple(defaults), tuple(body), head.loc,
                              tuple(text))
