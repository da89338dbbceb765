"""Many designs of one netlist at once: batched MNA assembly.

A design loop evaluates thousands of element-value sets of one circuit.  MNA
stamps are affine in the stamp values (1/R, C, L, gains), so elements whose
``value`` fields are numpy arrays of shape (N,) stamp all N designs in one pass
through the public stamping protocol, giving stacked matrices ``G, C`` of shape
(N, n, n).  Elements that do not vary are stamped once.

:mod:`analog.reduction` turns the stack into exact state-space models and
:mod:`analog.lyapunov` gives their stationary variances.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Iterable, Sequence

import numpy as np

from circuits import Netlist, Probe
from circuits.elements import Element, Mutual, Source

from .mna import MnaStamper, MnaSystem, assemble


class _BatchStamper(MnaStamper):
    """Stamps whose values may be arrays of shape (N,) (one entry per design)."""

    def add_g(self, row, col, value) -> None:
        if row is not None and col is not None and np.any(value != 0.0):
            self.g.append((row, col, value))

    def add_c(self, row, col, value) -> None:
        if row is not None and col is not None and np.any(value != 0.0):
            self.c.append((row, col, value))

    def add_b(self, row, source, value) -> None:
        if row is not None and np.any(value != 0.0):
            self.b.append((row, self.source_index[source.lower()], value))

    def add_noise(self, row_p, row_n, psd, element) -> None:
        pass  # thermal noise is not part of the design loop


@dataclass(frozen=True, eq=False)
class BatchSystem:
    """The MNA systems ``G x + C x' = B u`` of N designs of one circuit.

    Attributes
    ----------
    G, C : ndarray (N, n, n)
        Stacked static and dynamic matrices (float, or complex for
        complex-step derivatives).
    B : ndarray (n, m)
        Input matrix (sources do not vary between designs).
    template : MnaSystem
        The nominal one-design system: unknown names, inputs, probes.
    """

    G: np.ndarray
    C: np.ndarray
    B: np.ndarray
    template: MnaSystem

    @property
    def designs(self) -> int:
        return self.G.shape[0]

    @property
    def size(self) -> int:
        return self.G.shape[1]

    def output_matrix(self, probes: Sequence[Probe | str]) -> np.ndarray:
        """Rows ``L`` with ``y = L x`` for ``v(a)``, ``v(a,b)``, ``i(X)`` probes."""
        return self.template.output_matrix([p if isinstance(p, Probe) else Probe.from_text(p)
                                            for p in probes])

    def design(self, k: int) -> MnaSystem:
        """Design ``k`` as an ordinary one-design system."""
        return replace(self.template, G=self.G[k].real.copy(), C=self.C[k].real.copy())


class BatchAssembler:
    """Assembles N designs of one netlist; the constant stamps are made once.

    Parameters
    ----------
    netlist : Netlist
        The parsed circuit; its structure (nodes, branches, sources) is fixed.
    varying : iterable of str
        Keys (lower-case names) of the elements whose values differ between
        designs.  A coupling ``K`` follows its inductors automatically.
    """

    def __init__(self, netlist: Netlist, varying: Iterable[str]):
        self.netlist = netlist
        with_ac = [e.name for e in netlist.elements if getattr(e, "ac", None) is not None]
        if with_ac:
            raise ValueError("resistors with a separate ac= resistance cannot be evaluated in a "
                             f"batch (their AC and DC matrices differ): {', '.join(with_ac)}")
        self.template = assemble(netlist, sparse=False)
        keys = {k.lower() for k in varying}
        for e in netlist.elements:
            if isinstance(e, Mutual) and {i.lower() for i in e.inductors} & keys:
                keys.add(e.key)
        unknown = keys - {e.key for e in netlist.elements}
        if unknown:
            raise KeyError(f"no element(s) {', '.join(sorted(unknown))} in the netlist")
        bad = [e.name for e in netlist.elements if e.key in keys and isinstance(e, Source)]
        if bad:
            raise ValueError(f"independent sources cannot vary between designs: {', '.join(bad)}")
        self.varying = tuple(i for i, e in enumerate(netlist.elements) if e.key in keys)
        st = self._stamper()
        for i, e in enumerate(netlist.elements):
            if i not in self.varying:
                e.stamp(st)
        n = self.template.size
        self._G0, self._C0 = np.zeros((n, n)), np.zeros((n, n))
        for mat, triplets in ((self._G0, st.g), (self._C0, st.c)):
            for r, c, v in triplets:
                mat[r, c] += v

    def _stamper(self) -> _BatchStamper:
        t = self.template  # at the netlist's TEMP/TNOM: every design follows tc1/tc2
        return _BatchStamper(t.nodes, t.branches, t.inputs, temp=t.temp, tnom=t.tnom)

    def __call__(self, elements: Sequence[Element] | None = None, designs: int | None = None
                 ) -> BatchSystem:
        """Stack the designs.

        Parameters
        ----------
        elements : sequence of Element, optional
            The netlist's elements in order, varying ones with ``value`` arrays of
            shape (N,) (e.g. :meth:`circuits.parametric.Parametric.elements`);
            by default the netlist's own (one design).
        designs : int, optional
            N; by default the longest value array.
        """
        elements = tuple(self.netlist.elements if elements is None else elements)
        if len(elements) != len(self.netlist.elements):
            raise ValueError("elements must be the netlist's elements, in order")
        chosen = [elements[i] for i in self.varying]
        if any(a.key != self.netlist.elements[i].key for a, i in zip(chosen, self.varying)):
            raise ValueError("elements must be the netlist's elements, in order")
        if designs is None:
            designs = max([np.size(getattr(e, "value", 0.0)) for e in chosen] + [1])
        st = self._stamper()
        for e in chosen:
            e.stamp(st)
        dtype = np.result_type(float, *[np.asarray(v).dtype for _, _, v in st.g + st.c])
        G = np.empty((designs,) + self._G0.shape, dtype=dtype)
        C = np.empty_like(G)
        G[:] = self._G0
        C[:] = self._C0
        for mat, triplets in ((G, st.g), (C, st.c)):
            for r, c, v in triplets:
                if np.ndim(v) > 1:
                    raise ValueError("element values must be scalars or arrays of shape (N,)")
                mat[:, r, c] += v
        return BatchSystem(G, C, self.template.B, self.template)


def assemble_batch(netlist: Netlist, elements: Sequence[Element] | None = None,
                   designs: int | None = None) -> BatchSystem:
    """One-off :class:`BatchAssembler` call: every element with an array value varies."""
    elements = tuple(netlist.elements if elements is None else elements)
    varying = [e.key for e in elements if np.ndim(getattr(e, "value", 0.0))]
    return BatchAssembler(netlist, varying)(elements, designs)
