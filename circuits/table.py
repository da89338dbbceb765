"""E/G ``TABLE {expr} = (x1, y1) … (xn, yn)`` as ngspice 39 evaluates it.

ngspice 39 does not read the table as a B-source ``pwl()``: ``inpcom.c`` rewrites the
card into a B source ``v = expr`` on an internal node, an XSPICE ``pwl`` code model
reading it (``src/xspice/icm/analog/pwl/cfunc.mod``) with ``input_domain=0.1
fraction=TRUE limit=TRUE``, and a unit-gain E (or G) from the code model's output.  The
code model's function of its input x, checked live against ngspice 39 on dense ``.dc``
sweeps:

* the table gets one more point at each end, a segment's length beyond it
  (``x0 = 2·x1 − x2``, ``x(n+1) = 2·xn − x(n−1)``) with the end values repeated
  (``limit=TRUE``): the output is flat beyond the table's ends;
* each table point ``xi`` (the two end points included: both their neighbours are lines,
  one of them flat) is a corner rounded over ``xi ± h``, ``h = 0.1 · min(xi − x(i−1),
  x(i+1) − xi)`` (``fraction=TRUE``: a fraction of the shorter adjacent segment);
* in the blend the output is the parabola tangent to both segments at ``xi ± h``
  (``cm_smooth_corner`` in ``src/xspice/cm/cmutil.c``): with ``t = x − xi`` and the
  slopes ``sl``, ``su`` below and above the corner,
  ``y = yi + su·t + (su − sl)/(4h)·(t − h)²``, slope ``su + (su − sl)(t − h)/(2h)``;
  at the corner itself it passes ``(su − sl)·h/4`` above the table's point;
* outside the blends the segments' lines, and the output's slope is their slope.

ngspice computes the same parabola as ``a·x² + b·x + c`` in x itself; here it is in t,
the same polynomial without the cancellation of large terms (the two agree to rounding).

The code model also limits its input from one Newton iteration to the next (its
``limit_x_value``: at most 0.3 of the segment the last input was in, and an iteration
that was limited is not converged).  That shapes ngspice's Newton path only: at a
converged point the input moved less than that, so the answer is the function above.
In a transient ngspice's accepted steps differ from those of the same circuit without a
code model (measured: any XSPICE analog instance, even an unconnected ``gain``, takes an
RC circuit from 507 to 685 steps, 12 to 28 rejected), so a TABLE's transient agrees with
ngspice's on its time points, not step by step.
"""
from __future__ import annotations

from typing import Any

__all__ = ["CURVATURE", "DOMAIN", "SLOPE", "TABLE", "table_function"]

#: the function of the TABLE in a behavioural tree, ``#table(expr, x1, y1, …)``, and of
#: its derivatives; '#' cannot be written in an expression, so a B source cannot call
#: them (ngspice 39's B source has no table function)
TABLE, SLOPE, CURVATURE = "#table", "#table_slope", "#table_curvature"

#: inpcom.c's ``input_domain``: the blend's half-width as a fraction of the shorter
#: segment next to the corner
DOMAIN = 0.1


def table_function(x: Any, *pts: Any, order: int = 0) -> Any:
    """The code model's output at ``x`` (``order`` 0), its slope (1) or curvature (2).

    Parameters
    ----------
    x : array_like
        The input, the value of the TABLE's expression.
    *pts : float
        ``x1, y1, x2, y2, …`` the table's points (at least two, x increasing).
    order : {0, 1, 2}
        The derivative returned: value [unit of y], slope [y per x] or curvature
        [y per x²] (the slope's derivative, piecewise constant).

    Returns
    -------
    numpy.ndarray
        Of ``x``'s shape.
    """
    import numpy as np

    xs, ys = np.asarray(pts[0::2], float), np.asarray(pts[1::2], float)
    xe = np.concatenate(([2 * xs[0] - xs[1]], xs, [2 * xs[-1] - xs[-2]]))
    ye = np.concatenate(([ys[0]], ys, [ys[-1]]))
    seg = np.diff(xe)
    slope = np.diff(ye) / seg
    x = np.asarray(x, float)
    # the corner i (1..n, a table point) whose region holds x: between the midpoints of
    # its two segments (below the first midpoint the first corner's lower line, the flat
    # extension; above the last the last corner's upper line)
    mids = (xe[:-1] + xe[1:]) / 2
    i = np.clip(np.searchsorted(mids, x, side="right"), 1, len(xs))
    sl, su = slope[i - 1], slope[i]
    h = DOMAIN * np.minimum(seg[i - 1], seg[i])
    t = x - xe[i]
    below, blend = t < -h, (t >= -h) & (t < h)
    k = (su - sl) / (4 * h)
    if order == 0:
        return np.where(blend, ye[i] + su * t + k * (t - h) ** 2,
                        ye[i] + np.where(below, sl, su) * t)
    if order == 1:
        return np.where(blend, su + 2 * k * (t - h), np.where(below, sl, su))
    return np.where(blend, 2 * k, 0.0)
