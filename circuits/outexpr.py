"""Output expressions: ``v(a)-v(b)``, ``{v(4)+1.5}``, ``par('vdb(out)*2')`` over the
vectors of an analysis (``.print`` outputs and ``.meas`` quantities).

An expression is parsed once by :func:`circuits.expr.parse_expr`: each vector reference
(``v(n)``, ``v(a,b)``, ``vm vp vr vi vdb(...)``, ``i(Vx)``, ``onoise``/``inoise``) is
first replaced by a placeholder name, so the one expression language of the project
reads it, and the tree is evaluated on arrays by :func:`circuits.expr.evaluate_array`
with the vector functions ``db mag ph real imag`` of ngspice's front end.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from .directives import Probe
from .expr import ExprError, Node, names, parse_expr

#: A vector reference inside an expression (the modifier letters are ngspice's).
_VECTOR = re.compile(r"(?<![A-Za-z0-9_.])([vi](?:db|m|p|r|i)?)\s*\(([^()]*)\)", re.IGNORECASE)
#: Noise spectra by their .print names and ngspice's vector names.
NOISE_VECTORS = {"onoise": "onoise", "inoise": "inoise", "onoise_spectrum": "onoise",
                 "inoise_spectrum": "inoise"}
_PLACEHOLDER = "vec__{}"


@dataclass(frozen=True)
class OutputExpr:
    """A parsed output expression.

    Attributes
    ----------
    text : str
        The expression as written (without braces or ``par('…')``).
    tree : Node
        Its tree, vector references replaced by the names of ``vectors``.
    vectors : tuple of (str, Probe)
        Placeholder name → the vector it stands for (noise spectra as
        ``Probe("noise", ("onoise",))``).
    """

    text: str
    tree: Node
    vectors: tuple[tuple[str, Probe], ...]

    @property
    def single(self) -> Probe | None:
        """The vector when the expression is one vector alone (``vdb(out)``), else None."""
        if len(self.vectors) == 1 and getattr(self.tree, "name", None) == self.vectors[0][0]:
            return self.vectors[0][1]
        return None


def parse_output_expr(text: str, params: frozenset[str] = frozenset()) -> OutputExpr:
    """Parse an output expression; :class:`ExprError` (offset into ``text``) if malformed.

    Parameters
    ----------
    text : str
        ``v(a)-v(b)``, ``vdb(out)+6``, ``2*i(V1)``, ``onoise``...
    params : frozenset of str
        Names that may appear besides vectors (the ``.param`` names, lower case).
    """
    vectors: list[tuple[str, Probe]] = []
    starts: list[tuple[int, int, int, int]] = []  # placeholder start, end; original start, end

    def sub(m: re.Match) -> str:
        head, inner = m.group(1).lower(), m.group(2)
        args = tuple("0" if a.strip().lower() == "gnd" else a.strip().lower()
                     for a in inner.split(","))
        if not all(args) or len(args) > (2 if head[0] == "v" else 1):
            raise ExprError(f"{m.group(0)}: {head}() takes "
                            f"{'one or two nodes' if head[0] == 'v' else 'one element'}",
                            m.start())
        probe = Probe(head[0], args, head[1:])
        for name, p in vectors:
            if p == probe:
                return name
        vectors.append((_PLACEHOLDER.format(len(vectors)), probe))
        return vectors[-1][0]

    out, pos = [], 0
    for m in _VECTOR.finditer(text):
        out.append(text[pos:m.start()])
        name = sub(m)
        at = sum(map(len, out))
        starts.append((at, at + len(name), m.start(), m.end()))
        out.append(name)
        pos = m.end()
    out.append(text[pos:])
    replaced = "".join(out)
    try:
        tree = parse_expr(replaced)
    except ExprError as exc:
        raise ExprError(str(exc), _original_offset(exc.offset, starts)) from None
    for n in sorted(names(tree)):
        if n in NOISE_VECTORS:
            probe = Probe("noise", (NOISE_VECTORS[n],))
            vectors.append((n, probe))
        elif not n.startswith("vec__") and n not in params:
            raise ExprError(f"'{n}' is neither an output (v(node), v(a,b), vdb(node), i(Vx), "
                            "onoise, inoise) nor a .param", text.lower().find(n))
    return OutputExpr(text.strip(), tree, tuple(vectors))


def _original_offset(offset: int, starts: list[tuple[int, int, int, int]]) -> int:
    """An offset into the text with placeholders → the offset into the text as written."""
    shift = 0
    for at, end, orig, orig_end in starts:
        if offset < at:
            break
        if offset < end:
            return orig
        shift = orig_end - end
    return offset + shift


def vector_functions():
    """ngspice's front-end vector functions for output expressions (numpy, lazily)."""
    import numpy as np
    return {"db": (lambda x: 20.0 * np.log10(np.abs(x)), 1), "mag": (np.abs, 1),
            "ph": (np.angle, 1), "real": (np.real, 1), "imag": (np.imag, 1)}


def expression_output(tokens, i: int):
    """An expression output of ``.print`` starting at token ``i``: ``(column, text, end)``
    or None when the output there is a plain vector.

    ``par('…')`` is named ``par`` here (ngspice numbers those ``pa_00``, ``pa_01``... in
    the order of the deck: :func:`name_par_outputs`); ``{…}`` (which ngspice 39 refuses
    in .print) and an unbraced ``v(a)-v(b)`` (ngspice's vector expression) are named by
    their text.
    """
    t = tokens[i]
    if t.kind == "expr":
        return t.text.strip().lower(), t.text, i + 1
    if (t.lower == "par" and i + 3 < len(tokens) + 1 and i + 2 < len(tokens)
            and tokens[i + 1].text == "(" and tokens[i + 2].kind == "expr"):
        end = i + 4 if i + 3 < len(tokens) and tokens[i + 3].text == ")" else i + 3
        return "par", tokens[i + 2].text, end
    j = i + 1  # a bare expression: tokens touching each other, beyond one vector
    while j < len(tokens) and _touching(tokens[j - 1], tokens[j]):
        j += 1
    text = "".join(tok.text for tok in tokens[i:j])
    # an expression has an operator and balanced parentheses; anything else (v(a, b),
    # an unclosed v(a, q(a)) is left to the plain-output parser and its messages
    balanced = text.count("(") == text.count(")")
    if j == i + 1 or _VECTOR.fullmatch(text) or not balanced or not re.search(r"[-+*/^]", text):
        return None
    return text.lower(), text, j


def _touching(a, b) -> bool:
    return (a.loc.line == b.loc.line and a.loc.path == b.loc.path
            and b.loc.col == a.loc.col + len(a.text) and b.kind != "expr")


def name_par_outputs(prints):
    """``par('…')`` columns renamed ``pa_00``, ``pa_01``... in deck order, as ngspice 39
    names the B sources it makes of them (checked live)."""
    import dataclasses
    k = 0
    out = []
    for spec in prints:
        outputs = []
        for p in spec.outputs:
            if p.quantity == "expr" and p.args[0] == "par":
                p = Probe("expr", (f"pa_{k:02d}", p.args[1]))
                k += 1
            outputs.append(p)
        out.append(dataclasses.replace(spec, outputs=tuple(outputs)))
    return tuple(out)
