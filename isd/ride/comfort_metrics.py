"""The comfort-metrics result (RMS per body part, weighted RMS, SWS, T and SEAT) and the
metrics derived from RMS values, each written once.

One result object for every way the project computes comfort: the exact stationary
response (:func:`isd.ride.comfort.stationary_metrics`, :func:`isd.seat.models.seat_response`) and
sampled signals (:func:`isd.ride.comfort.time_metrics`).  Accelerations in m/s², displacements
in m.

The derived metrics — transmissibility :func:`transmissibility_ratio`, ISO 10326-1 SEAT
:func:`seat_percent`, both on a named-metrics mapping by :func:`derived`, and the study's
Formula 9 :func:`formula9` (a :func:`weighted_sum` of ratios to a reference) — are what the
time-domain, stationary, one-design and batched paths all call, so they cannot disagree.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping, Sequence

import numpy as np

#: Formula 9's metrics in the optimiser's names: seat RMS BA [m/s²], SWS [m], T [-].
FORMULA9_METRICS = ("rms.seat", "sws", "transmissibility")
#: Formula 9's default weights (w1, w2, w3): equal.
FORMULA9_WEIGHTS = (1 / 3, 1 / 3, 1 / 3)


def transmissibility_ratio(seat_rms, base_rms):
    """The study's transmissibility ``T = RMS(a_seat)/RMS(a_base)`` [-] (unweighted RMS values
    [m/s²]; floats or arrays, complex-step safe)."""
    return seat_rms / base_rms


def seat_percent(seat_weighted_rms, base_weighted_rms):
    """ISO 10326-1 SEAT ``= 100 · RMS_W(seat)/RMS_W(base)`` [%] of frequency-weighted RMS
    values [m/s²] (floats or arrays, complex-step safe)."""
    return 100.0 * seat_weighted_rms / base_weighted_rms


def derived(named: Mapping[str, object], pair: Sequence[str] | None,
            weighting: str = "wk") -> dict[str, object]:
    """``transmissibility`` and (when both weighted RMS are present) ``seat_factor`` of a
    named-metrics mapping (``rms.<part>``, ``<weighting>.<part>``; see
    :meth:`ComfortMetrics.named`) for the declared (seat, base) ``pair``; ``{}`` without one.
    """
    if not pair:
        return {}
    seat, base = pair
    out = {"transmissibility": transmissibility_ratio(named[f"rms.{seat}"], named[f"rms.{base}"])}
    ws, wb = f"{weighting}.{seat}", f"{weighting}.{base}"
    if ws in named and wb in named:
        out["seat_factor"] = seat_percent(named[ws], named[wb])
    return out


def weighted_sum(terms: Sequence[tuple[str, float]], metrics: Mapping[str, object],
                 reference: Mapping[str, float] | None = None):
    """``Σ w·m/m_ref`` over ``terms`` (metric, weight), or ``Σ w·m`` without a reference
    (dimensionless with one; floats or arrays, complex-step safe)."""
    J = 0.0
    for name, w in terms:
        J = J + w * (metrics[name] / reference[name] if reference is not None else metrics[name])
    return J


def formula9_terms(weights: Sequence[float] = FORMULA9_WEIGHTS) -> tuple[tuple[str, float], ...]:
    """Formula 9's objective terms ``((rms.seat, w1), (sws, w2), (transmissibility, w3))``."""
    if len(weights) != len(FORMULA9_METRICS):
        raise ValueError(f"Formula 9 has {len(FORMULA9_METRICS)} weights, got {len(weights)}")
    return tuple(zip(FORMULA9_METRICS, (float(w) for w in weights)))


def formula9(metrics: Mapping[str, object], reference: Mapping[str, float],
             weights: Sequence[float] = FORMULA9_WEIGHTS):
    """The study's Formula 9 ``J = w1·BA/BAp + w2·SWS/SWSp + w3·T/Tp`` [-] against the
    passive ``reference`` (named metrics)."""
    return weighted_sum(formula9_terms(weights), metrics, reference)


def _frozen(d: Mapping[str, object]) -> Mapping[str, object]:
    return MappingProxyType(dict(d))


@dataclass(frozen=True, eq=False)
class ComfortMetrics:
    """Comfort metrics of one design (floats) or of a batch (arrays of the batch shape).

    Attributes
    ----------
    rms : Mapping[str, float]
        Unweighted RMS acceleration [m/s²] per body part, and of the base.
    weighted_rms : Mapping[str, float]
        RMS of the weighted acceleration [m/s²], same keys.  ISO 2631-1 applies
        Wk at the seat surface; the other parts are weighted for comparison.
    sws : float
        Suspension working space, RMS seat-to-base displacement [m] (nan if
        not computed).
    transmissibility : float
        ``RMS(seat)/RMS(base)`` [-], unweighted (the study's T).
    seat_factor : float
        ISO 10326-1 SEAT ``RMS_W(seat)/RMS_W(base) × 100`` [%], weighted.
    weighting : str
        Weighting used (``"wk"``).
    method : str
        ``"stationary"`` (exact) or ``"time"`` (a realisation).
    seat : str
        Key of the seat surface in ``rms`` (the numerator of T and SEAT).
    """

    rms: Mapping[str, object]
    weighted_rms: Mapping[str, object]
    sws: object
    transmissibility: object
    seat_factor: object
    weighting: str = "wk"
    method: str = "stationary"
    seat: str = "seat"

    def __post_init__(self) -> None:
        object.__setattr__(self, "rms", _frozen(self.rms))
        object.__setattr__(self, "weighted_rms", _frozen(self.weighted_rms))

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """``()`` for one design, else the batch shape."""
        return np.shape(self.transmissibility)

    def design(self, k: int | tuple[int, ...]) -> "ComfortMetrics":
        """The metrics of design ``k`` of a batch."""
        pick = (lambda v: float(np.asarray(v)[k]))
        return ComfortMetrics({n: pick(v) for n, v in self.rms.items()},
                              {n: pick(v) for n, v in self.weighted_rms.items()},
                              pick(self.sws), pick(self.transmissibility),
                              pick(self.seat_factor), self.weighting, self.method, self.seat)

    def _rows(self) -> list[tuple[str, str, float]]:
        w = self.weighting.capitalize()
        out = [(f"RMS acceleration, {n}", "m/s²", float(v)) for n, v in self.rms.items()]
        out += [(f"{w}-weighted RMS, {n}", "m/s²", float(v)) for n, v in self.weighted_rms.items()]
        out += [("SWS (RMS seat-to-base displacement)", "m", float(self.sws)),
                ("T = RMS(seat)/RMS(base), unweighted", "-", float(self.transmissibility)),
                (f"SEAT (ISO 10326-1, {w}-weighted)", "%", float(self.seat_factor))]
        return out

    def named(self) -> dict[str, object]:
        """The metrics in the optimiser's names: ``rms.<part>``, ``<weighting>.<part>``,
        ``sws``, ``transmissibility``, ``seat_factor`` (floats, or arrays of a batch)."""
        out = {f"rms.{n}": v for n, v in self.rms.items()}
        out.update({f"{self.weighting}.{n}": v for n, v in self.weighted_rms.items()})
        out.update(sws=self.sws, transmissibility=self.transmissibility, seat_factor=self.seat_factor)
        return out

    def to_dict(self) -> dict:
        """JSON-ready: ``{"rms": {part: m/s²}, "sws": m, "transmissibility": -,
        "<weighting>_rms": {part: m/s²}, "seat_factor_percent": %}`` (the study's
        ``summary.json`` entries; lists for a batch)."""
        def j(v):
            return np.asarray(v, dtype=float).tolist()
        return {"rms": {n: j(v) for n, v in self.rms.items()}, "sws": j(self.sws),
                "transmissibility": j(self.transmissibility),
                f"{self.weighting}_rms": {n: j(v) for n, v in self.weighted_rms.items()},
                "seat_factor_percent": j(self.seat_factor)}

    def to_csv(self, path) -> None:
        """One column per metric (:meth:`named`), one row per design."""
        from analog.results import write_csv_atomic
        named = self.named()
        write_csv_atomic(path, list(named), [np.atleast_1d(np.asarray(v, dtype=float))
                                            for v in named.values()])

    def plot(self, ax=None):
        """RMS accelerations per part [m/s²], plain and weighted (matplotlib, lazily)."""
        from isd.plotting import plot_comfort
        return plot_comfort(self, ax=ax)

    def to_markdown(self, *others: "ComfortMetrics", labels: Sequence[str] | None = None) -> str:
        """Markdown table of these metrics (and of ``others``, one column each).

        Raises
        ------
        ValueError
            For batched metrics (select one with :meth:`design`) or mismatched labels.
        """
        cols = (self,) + others
        if any(c.batch_shape for c in cols):
            raise ValueError("to_markdown() needs single-design metrics: use .design(k)")
        labels = list(labels) if labels is not None else (
            ["value"] if not others else [f"design {i + 1}" for i in range(len(cols))])
        if len(labels) != len(cols):
            raise ValueError(f"{len(labels)} labels for {len(cols)} columns")
        rows = [c._rows() for c in cols]
        if any([r[:2] for r in rc] != [r[:2] for r in rows[0]] for rc in rows):
            raise ValueError("metrics with different body parts or weightings cannot share a table")
        lines = ["| quantity | unit | " + " | ".join(labels) + " |",
                 "|---|---|" + "---|" * len(cols)]
        for i, (name, unit, _) in enumerate(rows[0]):
            lines.append(f"| {name} | {unit} | " + " | ".join(f"{rc[i][2]:.4g}" for rc in rows) + " |")
        return "\n".join(lines)
