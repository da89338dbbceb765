"""Batched exact ride-comfort metrics of many designs of any seat netlist.

The netlist is the model: a :class:`DesignSpace` parses it once, takes its
roles from its ``*@`` declarations (:mod:`isd.seat.roles`), lets any global
``.param`` vary (:class:`Variable`), and evaluates N designs at once —
element values vectorised (:mod:`circuits.parametric`), MNA stamped for all
designs (:mod:`analog.batch`), reduced exactly (:mod:`analog.reduction`) and
solved for the stationary variances (:mod:`analog.lyapunov`).  No element or
node name appears in this code.

Metrics (SI units; exact stationary values for white noise through the drive
filter, one-sided PSD convention of :mod:`analog.stochastic`):

* ``rms.<probe>`` — RMS acceleration [m/s²] of each declared velocity probe;
* ``wk.<probe>`` — its ISO 2631-1 Wk-weighted RMS [m/s²] (on request);
* ``sws`` — RMS of ``∫ (v(a) − v(b)) dt`` over the declared nodes [m];
* ``transmissibility`` — ``rms.<seat> / rms.<base>`` (declared probes);
* ``seat_factor`` — ISO 10326-1 SEAT = ``100 · wk.<seat> / wk.<base>`` [%] (needs both Wk).
"""
from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from analog.batch import BatchAssembler
from analog.defaults import COMPLEX_STEP  # relative to each variable's value
from analog.lyapunov import cascade_variances, group_variances, output_systems, weighted_gradient
from analog.reduction import Reducer
from analog.stochastic import ShapingFilter
from circuits import Netlist, Probe
from circuits.parametric import Parametric
from isd.errors import SpecError
from isd.ride.comfort_metrics import derived
from isd.seat.roles import Roles, roles_of


@dataclass(frozen=True)
class Variable:
    """A design variable: a global ``.param`` with its search range.

    Attributes
    ----------
    name : str
        The ``.param`` (lower case).
    low, high : float
        Bounds, in the parameter's SI unit.
    scale : {"log", "linear"}
        How the optimisers move over the range (``log`` needs ``low > 0``).
    """

    name: str
    low: float
    high: float
    scale: str = "log"

    def __post_init__(self):
        if self.scale not in ("log", "linear"):
            raise SpecError(f"variables.{self.name}.scale: 'log' or 'linear', got {self.scale!r}")
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise SpecError(f"variables.{self.name}: need finite low < high, got "
                            f"[{self.low!r}, {self.high!r}]")
        if self.scale == "log" and self.low <= 0:
            raise SpecError(f"variables.{self.name}: a log scale needs low > 0, got {self.low!r}"
                            " (use scale = \"linear\" for a range that includes 0)")

    def decode(self, x: np.ndarray) -> np.ndarray:
        """Unit-interval positions → values."""
        x = np.clip(x, 0.0, 1.0)
        if self.scale == "log":
            return self.low * (self.high / self.low) ** x
        return self.low + (self.high - self.low) * x

    def encode(self, value: np.ndarray) -> np.ndarray:
        """Values → unit-interval positions (clipped to the range)."""
        v = np.clip(np.asarray(value, dtype=float), self.low, self.high)
        if self.scale == "log":
            return np.log(v / self.low) / np.log(self.high / self.low)
        return (v - self.low) / (self.high - self.low)


@dataclass(frozen=True)
class Metrics:
    """Metrics of N designs: name → array (N,), plus which designs are valid.

    The names are :meth:`isd.ride.comfort_metrics.ComfortMetrics.named`'s (``rms.<probe>``,
    ``wk.<probe>``, ``sws``, ``transmissibility``, ``seat_factor``); :meth:`comfort`
    gives the batch as the one comfort result object.
    """

    values: dict[str, np.ndarray]
    valid: np.ndarray
    seat: str | None = None  # the declared transmissibility seat probe

    def comfort(self) -> "ComfortMetrics":  # noqa: F821  (imported in the body: lazily)
        """These metrics as a batched :class:`~isd.ride.comfort_metrics.ComfortMetrics` (NaN
        where a metric was not computed: no declared SWS, transmissibility or Wk)."""
        from isd.ride.comfort_metrics import ComfortMetrics
        n = len(self.valid)
        nan = np.full(n, np.nan)
        v = {k: np.real(x) for k, x in self.values.items()}
        rms = {k[4:]: x for k, x in v.items() if k.startswith("rms.")}
        wk = {k[3:]: x for k, x in v.items() if k.startswith("wk.")}
        return ComfortMetrics(rms, wk, v.get("sws", nan), v.get("transmissibility", nan),
                              v.get("seat_factor", nan), "wk", "stationary",
                              self.seat or next(iter(rms), "seat"))

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def row(self, k: int) -> dict[str, float]:
        """The metrics of design ``k`` as floats."""
        return {name: float(v[k]) for name, v in self.values.items()}

    def to_dict(self) -> dict:
        """``{metric: [value per design], "valid": [bool]}`` (NaN where invalid → null)."""
        def j(v):
            return [None if not np.isfinite(x) else float(x) for x in np.real(v)]
        return {**{n: j(v) for n, v in self.values.items()}, "valid": self.valid.tolist()}

    def to_csv(self, path) -> None:
        """One column per metric plus ``valid``, one row per design."""
        from analog.results import write_csv_atomic
        write_csv_atomic(path, list(self.values) + ["valid"],
                         [np.real(v) for v in self.values.values()] + [self.valid.astype(int)])

    def plot(self, ax=None):
        """Each metric against the design index (matplotlib, lazily)."""
        from isd.plotting import plot_metrics
        return plot_metrics(self, ax=ax)


class DesignSpace:
    """Exact batched evaluation of designs of one seat netlist.

    Parameters
    ----------
    netlist : Netlist
        The seat (or vehicle + seat) circuit, parsed once.
    drive : ShapingFilter
        White noise → the value of the input source (e.g. the road through a
        quarter car, :func:`isd.seat.models.base_filter`, or the road itself).
    variables : sequence of str
        Global ``.param`` names that vary between designs (may be empty).
    roles : Roles, optional
        By default the netlist's own declarations.
    text : str, optional
        The text a netlist parsed by ``parse_string`` came from (re-parsed for
        one-design checks, see :class:`circuits.parametric.Parametric`).
    polynomial : bool
        Evaluate by the port polynomials (:mod:`analog.portpoly`) where the variables
        change one R, L, C one-port; the designs that path does not accept (Routh test
        failed, conditioning estimate above its bound, a drifting integral) and every
        design of any other netlist go through the state-space reduction and Lyapunov
        solves, which is the only path with ``polynomial=False``.
    """

    def __init__(self, netlist: Netlist, drive: ShapingFilter, variables: Sequence[str] = (),
                 roles: Roles | None = None, text: str | None = None, polynomial: bool = True):
        self.netlist = netlist
        self.roles = roles_of(netlist) if roles is None else roles
        self.roles.validate(netlist)
        self.roles.require("input", "probes")
        self.drive = drive
        self.param = Parametric(netlist, list(variables), text=text)
        self.variables = self.param.variables
        self.assembler = BatchAssembler(netlist, self.param.varying)
        self.reducer = Reducer(self.roles.source, drive)
        probes = list(self.roles.probes.values())
        rows = probes + ([f"v({self.roles.sws[0]},{self.roles.sws[1]})"] if self.roles.sws else [])
        self._L = self.assembler.template.output_matrix(
            [Probe.from_text(p) for p in rows])
        self._kinds = ["rate"] * len(probes) + (["integral"] if self.roles.sws else [])
        self.probe_names = tuple(self.roles.probes)
        self._structural: dict = {}  # per-structure decisions of output_systems
        self.polynomial = polynomial
        self._ports: dict = {}       # weighted probes → PortPolynomials or the reason it is not

    @contextmanager
    def own_plans(self):
        """Within the block, each call reduces its designs with plans built on them (no
        plans of earlier calls): the most accurate reduction of a final design, whatever
        was evaluated before (a design that joins another design's plan keeps up to
        ~JOIN_COND·eps of its accuracy)."""
        saved = self.reducer
        self.reducer = Reducer(self.roles.source, self.drive)
        try:
            yield self
        finally:
            self.reducer = saved

    # ------------------------------------------------------------------ systems
    def systems(self, designs: Mapping[str, np.ndarray], weighted: Sequence[str] = ()):
        """Per structure group ``(indices, A, B, C)`` of the output rows
        ``[rates of the probes, sws integral, Wk of the chosen probes]``, the
        number of designs and the finiteness mask (N, rows)."""
        elements = self.param.elements(designs)
        n = _count(designs)
        batch = self.assembler(elements, n)
        bss = self.reducer(batch)
        systems, finite = output_systems(bss, self._L, self._kinds, self._structural)
        if weighted:
            from isd.ride.comfort import append_filter
            rows = [self.probe_names.index(p) for p in weighted]
            systems = [(idx,) + append_filter(A, B, C, rows, "wk") for idx, A, B, C in systems]
            finite = np.concatenate([finite, finite[:, rows]], axis=1)
        return systems, n, finite, bss

    def variances(self, designs: Mapping[str, np.ndarray], weighted: Sequence[str] = ()) -> np.ndarray:
        """Variances (N, rows) of the output rows (see :meth:`systems`); NaN where invalid."""
        port = self.port_polynomials(weighted)
        if port is None:
            return self._lyapunov_variances(designs, weighted)
        n = _count(designs)
        var, ok = port.variances(self._port_values(port, designs), n)
        rest = np.flatnonzero(~ok)
        if len(rest):  # the general path decides what the polynomials do not accept
            sub = {k: (np.broadcast_to(v, (n,))[rest] if np.ndim(v) else v)
                   for k, v in designs.items()}
            var[rest] = self._lyapunov_variances(sub, weighted)
        return var

    def _lyapunov_variances(self, designs, weighted):
        systems, _, finite, bss = self.systems(designs, weighted)
        return group_variances(systems, finite, bss)

    def port_polynomials(self, weighted: Sequence[str] = ()):
        """The :class:`analog.portpoly.PortPolynomials` of these outputs, or None where the
        variables do not change one R, L, C one-port (``port_reason`` says why)."""
        key = tuple(weighted)
        if key not in self._ports:
            self._ports[key] = self._build_port(key) if self.polynomial else "polynomial=False"
        got = self._ports[key]
        return None if isinstance(got, str) else got

    def port_reason(self, weighted: Sequence[str] = ()) -> str | None:
        """Why the port polynomials are not used (None when they are)."""
        self.port_polynomials(weighted)
        got = self._ports[tuple(weighted)]
        return got if isinstance(got, str) else None

    def _build_port(self, weighted: tuple[str, ...]):
        from analog.portpoly import NotOnePort, PortPolynomials
        if not self.param.varying:
            return "no element varies"
        keep = [n for t in self.roles.probes.values() for n in Probe.from_text(t).args]
        keep += list(self.roles.sws or ())
        weights = []
        if weighted:
            from isd.ride.weighting import weighting
            wk = weighting("wk").state_space()  # the filter append_filter puts on the rows
            weights = [(self.probe_names.index(p), wk) for p in weighted]
        try:
            return PortPolynomials(self.netlist, self.param.varying, self.roles.source,
                                   self.drive, self._L, self._kinds, weights, keep)
        except NotOnePort as exc:
            return str(exc)

    def _port_values(self, port, designs) -> dict:
        vals = self.param.values(designs)
        fixed = {e.key: e.value for e in self.netlist.elements if e.key in port.port.keys}
        return {k: vals.get(k, fixed.get(k)) for k in port.port.keys}

    def metrics(self, designs: Mapping[str, np.ndarray], weighted: Sequence[str] = ()) -> Metrics:
        """Metrics of N designs (see the module docstring).

        Parameters
        ----------
        designs : mapping
            Variable → values (N,) (or scalars); variables left out keep their
            netlist values.
        weighted : sequence of str
            Probe names whose Wk-weighted RMS is wanted as well.
        """
        var = self.variances(designs, weighted)
        seat = self.roles.transmissibility[0] if self.roles.transmissibility else None
        return Metrics(self.metrics_from_variances(var, weighted), _valid(var), seat)

    def metrics_from_variances(self, var: np.ndarray, weighted: Sequence[str] = ()) -> dict:
        """The metric values of variance rows (analytic: complex-step safe)."""
        root = np.sqrt(var.astype(complex)) if np.iscomplexobj(var) else np.sqrt(var)
        names = self.probe_names
        out = {f"rms.{p}": root[:, i] for i, p in enumerate(names)}
        k = len(names)
        if self.roles.sws:
            out["sws"] = root[:, k]
            k += 1
        for j, p in enumerate(weighted):
            out[f"wk.{p}"] = root[:, k + j]
        out.update(derived(out, self.roles.transmissibility))
        return out

    # ------------------------------------------------------------------ gradients
    def gradient(self, design: Mapping[str, float], weights_of, weighted: Sequence[str] = ()):
        """Exact gradient of one scalar function of the variances (see :meth:`gradients`)."""
        var, grads = self.gradients(design, [weights_of], weighted)
        return var, grads[0]

    def gradients(self, design: Mapping[str, float], weight_fns: Sequence, weighted: Sequence[str] = ()):
        """Exact gradients of scalar functions of the variances at one design.

        Each ``weights_of(var)`` returns ``∂J/∂var`` (rows as in :meth:`systems`).
        The reduced matrices' derivatives come from complex steps through the
        (analytic) reduction, done once; each gradient then costs one adjoint
        Lyapunov solve (:func:`analog.lyapunov.weighted_gradient`).

        Returns
        -------
        var : ndarray (rows,)
        grads : list of dict of str to float
            ``dJ/d(variable)`` per function [unit of J per unit of the variable].
        """
        names = self.variables
        d = len(names)
        base = {n: float(design[n]) for n in names}
        steps = np.array([COMPLEX_STEP * max(abs(base[n]), 1.0) for n in names])
        pert = {}
        for j, n in enumerate(names):
            col = np.full(d + 1, base[n], dtype=complex)
            col[1 + j] += 1j * steps[j]
            pert[n] = col
        port = self.port_polynomials(weighted)
        if port is not None:  # complex steps through the polynomials and the Routh recursion
            var0, ok0 = port.variances(self._port_values(port, base), 1)
            cvar, ok = port.variances(self._port_values(port, pert), d + 1)
            if ok0[0] and np.all(ok):
                var = var0[0]
                dvar = cvar[1:].imag / steps[:, None]               # (d, rows)
                W = np.array([np.asarray(f(var), dtype=float) for f in weight_fns])
                grads = W @ dvar.T                                  # (f, d)
                return var, [dict(zip(names, g.tolist())) for g in grads]
        systems, _, finite, bss = self.systems(pert, weighted)
        if len(systems) != 1 or len(systems[0][0]) != d + 1 or not np.all(finite):
            raise ArithmeticError("the design has no finite stationary response to "
                                  "differentiate (unstable, or outside one structure)")
        idx, A, B, C = systems[0]
        order = np.argsort(idx)
        A, B, C = A[order], B[order], C[order]
        A0, B0, C0 = A[0].real, B[0].real, C[0].real
        dA = A[1:].imag / steps[:, None, None]
        dB = B[1:].imag / steps[:, None, None]
        dC = C[1:].imag / steps[:, None, None]
        var = cascade_variances(A[:1].real, B[:1].real, C[:1].real, bss.filter_order, bss.psd)[0]
        W = np.array([np.asarray(f(var), dtype=float) for f in weight_fns])
        var, grads = weighted_gradient(A0, B0, C0, dA, dB, dC, W, bss.psd)
        return var, [dict(zip(names, g.tolist())) for g in np.atleast_2d(grads)]


def _count(designs: Mapping[str, np.ndarray]) -> int:
    sizes = [np.size(v) for v in designs.values()]
    return max(sizes + [1])


def _valid(var: np.ndarray) -> np.ndarray:
    v = np.real(var)
    return np.all(np.isfinite(v) & (v > 0), axis=1)
