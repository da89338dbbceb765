"""The "batched equals netlist" self-check, written once.

The batched evaluator (:class:`isd.design.space.DesignSpace`) and the one-design path
(:func:`isd.seat.models.netlist_metrics`: the design re-parsed from its netlist, reduced
and solved on its own) are independent exact computations of the same metrics, so they
may differ only by rounding.  :func:`batched_vs_netlist` measures the difference;
:func:`require` turns one beyond the tolerance (:data:`isd.defaults.NETLIST_CHECK_RTOL`)
into :class:`isd.errors.CheckError` (exit 3).  The optimiser's specification run, the
network search and the study all call these two functions.
"""
from __future__ import annotations

from typing import Iterable, Mapping

from isd.defaults import NETLIST_CHECK_RTOL
from isd.errors import CheckError

__all__ = ["NETLIST_CHECK_RTOL", "batched_vs_netlist", "require"]


def batched_vs_netlist(batched: Mapping[str, float], netlist: Mapping[str, float],
                       metrics: Iterable[str] | None = None) -> tuple[float, str]:
    """The largest relative difference between two evaluations of one design, and its metric.

    Parameters
    ----------
    batched : mapping of str to float
        Named metrics of the batched evaluation (an optimiser's result).
    netlist : mapping of str to float
        The same design's metrics by the one-design path (the reference: the
        denominator).
    metrics : iterable of str, optional
        Only these metrics (default: every metric both have).

    Returns
    -------
    (float, str)
        ``max |b − n| / |n|`` [-] (``|b|`` where ``n`` is 0) and the metric where it
        occurs; ``(0.0, "")`` when no metric is shared.
    """
    keep = None if metrics is None else set(metrics)
    worst, where = 0.0, ""
    for k, n in netlist.items():
        if k not in batched or (keep is not None and k not in keep):
            continue
        b = batched[k]
        rel = float(abs(b - n) / abs(n) if n else abs(b))
        if not rel <= worst:  # NaN propagates as the worst
            worst, where = rel, k
    return worst, where


def require(name: str, rel: float, tol: float = NETLIST_CHECK_RTOL, detail: str = "") -> None:
    """Raise :class:`CheckError` naming check ``name`` when ``rel`` exceeds ``tol`` (or is NaN).

    Parameters
    ----------
    name : str
        The check's name as reported (e.g. ``batched_vs_netlist_rel``).
    rel : float
        Its relative difference [-] (:func:`batched_vs_netlist`).
    tol : float
        The allowed relative difference [-].
    detail : str
        What differed, appended to the message.
    """
    if not rel <= tol:
        raise CheckError(f"self-check '{name}' failed: {rel:.3g} > {tol:g} (relative difference "
                         "between the batched evaluation and the design re-solved through its "
                         f"netlist){': ' + detail if detail else ''}")
