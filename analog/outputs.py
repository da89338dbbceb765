"""Expression outputs of ``.print`` (``v(a)-v(b)``, ``{v(4)+1.5}``, ``par('…')``) computed
from the vectors of a result: what the summary, the CSV and the rawfile show."""
from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from circuits import Probe


def expand(probes) -> list[Probe]:
    """The plain vectors behind ``probes`` (an expression's vectors, without modifiers),
    each once, in order."""
    from circuits.outexpr import parse_output_expr
    out: list[Probe] = []
    for p in probes:
        wanted = ([Probe(q.quantity, q.args) for _, q in
                   parse_output_expr(p.args[1], frozenset(), ).vectors if q.quantity != "noise"]
                  if p.quantity == "expr" else [p])
        out += [q for q in wanted if q not in out]
    return out


def evaluate(probe: Probe, vector: Callable[[Probe], np.ndarray],
             params: Mapping[str, float]) -> np.ndarray:
    """The samples of an expression output (complex in AC) from ``vector(Probe)``."""
    from circuits.expr_array import evaluate_array
    from circuits.outexpr import parse_output_expr, vector_functions
    e = parse_output_expr(probe.args[1], frozenset(params))
    vals = {name: vector(p) for name, p in e.vectors}
    out = evaluate_array(e.tree, lambda n, _: vals[n] if n in vals else params[n],
                         vector_functions())
    return np.broadcast_to(out, np.shape(vector(e.vectors[0][1])) if e.vectors else out.shape)


def add_expressions(values: dict, probes, vector, netlist) -> list[tuple[str, np.ndarray]]:
    """Store each expression output of ``probes`` in ``values`` under its column name."""
    params = {p.name: p.value for p in netlist.params}
    done = []
    for p in probes:
        if p.quantity == "expr":
            values[p.text] = np.array(evaluate(p, vector, params))
            done.append((p.text, values[p.text]))
    return done


def with_vectors(plot, extra: list[tuple[str, np.ndarray]]):
    """A rawfile plot with the expression outputs appended (type ``voltage``)."""
    if not extra:
        return plot
    from .rawfile import Plot
    cplx = plot.complex
    vectors = [(n, plot.type_of(n), v) for n, v in plot.vectors.items()]
    vectors += [(n, "voltage", np.asarray(v, dtype=complex if cplx else float))
                for n, v in extra]
    return Plot.of(plot.name, vectors)
