"""The accepted waves of every T line, and reading them back delayed (:mod:`analog.tline`).

One buffer holds the whole set of lines: the accepted times ``T`` [s], the waves
``v + Z0·i`` leaving both ports of each line [V] (two columns per line) and whether each
time is a breakpoint (a corner of the waves).  A delayed read for all lines at once is
one ``searchsorted`` and a gather; the buffer drops what no line can read any more (older
than the longest delay), so its memory is bounded by the steps in one delay, not the run.

**Reading between time points** is quadratic, through three accepted points (as ngspice
39's ``traload.c``): the interval holding the time and the neighbour on the side without
a corner.  Its error is at most ``h³/(9√3)·|w'''|`` (``h`` the larger spacing), the same
order as TR-BDF2's own local error (``0.040·h³·x'''``), where a linear read errs by
``h²/8·|w''|``.  On a sine of 100 MHz through a mismatched line, with the same steps
(0.1 to 0.01 ns), the quadratic read is 23× to 230× closer to the closed form
(``tests/test_tline_tran.py``), and the refinement pass the linear read needed is gone.  A stencil never
straddles a corner: where both neighbours are corners the read is linear, which is exact
for the piecewise-linear wave between two corners.
"""
from __future__ import annotations

import numpy as np

#: Error of the quadratic read over h³·|w'''| (max of |x(x² − h²)|/6 on [0, h]).
QUAD_ERR = 1.0 / (9.0 * np.sqrt(3.0))
#: Stencil points kept before the oldest time a line can still read.
_KEEP = 3


class WaveHistory:
    """Accepted waves of ``lines`` lines: ``accept`` records, ``at`` reads back.

    The waves are kept in read order: column ``2j`` is the wave leaving port 2 of line
    ``j`` (which its port 1 reads), column ``2j + 1`` the one leaving port 1.  Each
    accepted interval ``(T[i−1], T[i]]`` stores the coefficients of its read polynomial
    in ``s = q − T[i−1]`` (row ``i``; row 0 is the constant before t = 0), so a read is
    one ``searchsorted``, one gather and a Horner step for all lines together.

    Parameters
    ----------
    w0 : ndarray (2·lines,)
        The waves at and before t = 0 [V], in read order.
    td : ndarray (lines,)
        The lines' delays [s].
    marks : ndarray
        Sorted breakpoints [s]: an accepted time within rounding of one is a corner.
    capacity : int
        Initial buffer length (grows ×2 while the longest delay holds more steps).
    """

    def __init__(self, w0: np.ndarray, td: np.ndarray, marks: np.ndarray, capacity: int = 4096):
        td = np.asarray(td, dtype=float)
        self.longest = float(np.max(td))
        self.td2 = np.repeat(td, 2)
        c = len(self.td2)
        self._flat = np.arange(c)
        self.T = np.zeros(capacity)
        self.S0 = np.zeros(capacity)  # where each row's polynomial has s = 0
        self.W = np.zeros((capacity, c))
        self.P = np.zeros((capacity, c, 3))
        self.corner = np.zeros(capacity, dtype=bool)
        self.W[0] = w0
        self.P[0, :, 0] = w0
        self.corner[0] = True  # t = 0: the start is a corner
        self.n = 1
        self._linear_last = False  # the last row is linear for want of a third point
        self.marks = np.asarray(marks, dtype=float)
        self._mark = 0
        self._eps = 1e-9 * self.longest
        self._lo = np.array(w0, dtype=float)
        self._hi = np.array(w0, dtype=float)
        self._err = np.zeros(c)  # largest estimated read error of folded stencils
        self._done = 0  # stencils (from index 0) folded into _err

    def accept(self, t: float, w: np.ndarray) -> None:
        """Record the waves ``w`` (2·lines,, read order) at the accepted time ``t`` [s]."""
        n = self.n
        T = self.T
        if t <= T[n - 1]:
            return
        if n == len(T):
            self._make_room(t)
            n, T = self.n, self.T
        m, marks = self._mark, self.marks
        while m < len(marks) and marks[m] < t - self._eps:
            m += 1
        self._mark = m
        W, P, corner = self.W, self.P, self.corner
        T[n] = t
        W[n] = w
        corner[n] = m < len(marks) and marks[m] <= t + self._eps
        a, b = T[n - 1], t
        self.S0[n] = a
        d1 = (w - W[n - 1]) / (b - a)
        P[n, :, 0] = W[n - 1]
        if self._linear_last and not corner[n - 1]:
            # the row before waited for its right-hand point: now quadratic
            self._quadratic(n - 1, n)
        if n >= 2 and not corner[n - 1]:
            self._quadratic(n, n - 2, d1)
            self._linear_last = False
        else:
            P[n, :, 1] = d1
            P[n, :, 2] = 0.0
            self._linear_last = True
        self.n = n + 1

    def _quadratic(self, row: int, third: int, d1: np.ndarray | None = None) -> None:
        """Row ``row`` (interval ``(T[row−1], T[row]]``) as the quadratic that also
        passes through point ``third``: Newton form ``w_a + d1·s + dd·s·(s − (b − a))``."""
        T, W = self.T, self.W
        a, b, c = T[row - 1], T[row], T[third]
        if d1 is None:
            d1 = (W[row] - W[row - 1]) / (b - a)
        d2 = (W[third] - W[row]) / (c - b) if third > row else (W[row - 1] - W[third]) / (a - c)
        dd = (d2 - d1) / (c - a) if third > row else (d1 - d2) / (b - c)
        self.P[row, :, 1] = d1 - dd * (b - a)
        self.P[row, :, 2] = dd

    def at(self, tau: float) -> np.ndarray:
        """The delayed waves (2·lines,) the ports read at ``tau`` [s] (in read order):
        each line's at ``tau − TD``; before t = 0 the initial waves."""
        n = self.n
        q = tau - self.td2
        i = self.T[:n].searchsorted(q)  # q in (T[i−1], T[i]]: row i
        s = q - self.S0[i]
        c = self.P.reshape(-1, 3)[i * len(q) + self._flat]
        return c[:, 0] + s * (c[:, 1] + s * c[:, 2])

    def _make_room(self, t: float) -> None:
        """Drop what no line can read any more, or grow the buffer ×2."""
        n = self.n
        drop = int(np.searchsorted(self.T[:n], t - self.longest)) - _KEEP
        names = ("T", "S0", "W", "P", "corner")
        if drop > n // 2:
            self._fold(drop)
            for name in names:
                a = getattr(self, name)
                a[:n - drop] = a[drop:n]
            self._done -= drop
            self.n = n - drop
        else:
            for name in names:
                old = getattr(self, name)
                new = np.zeros((2 * len(old),) + old.shape[1:], dtype=old.dtype)
                new[:n] = old[:n]
                setattr(self, name, new)

    def _fold(self, upto: int) -> None:
        """Fold the read-error estimate of the stencils starting before ``upto`` into
        ``_err`` and the range of the points before ``upto`` into ``_lo``/``_hi``."""
        a, b = self._done, min(upto, self.n - 3)
        if b > a:
            self._err = np.maximum(self._err, self._stencil_err(a, b))
            self._done = b
        W = self.W[:upto]
        np.minimum(self._lo, W.min(axis=0), out=self._lo)
        np.maximum(self._hi, W.max(axis=0), out=self._hi)

    def _stencil_err(self, a: int, b: int) -> np.ndarray:
        """Largest ``QUAD_ERR·h³·|w'''|`` of the four-point stencils starting in [a, b):
        third divided differences (×6 = w'''), except stencils with a corner inside."""
        T, d = self.T[a:b + 3], self.W[a:b + 3]
        for order in (1, 2, 3):
            d = np.diff(d, axis=0) / (T[order:] - T[:-order])[:, None]
        inner = self.corner[a + 1:b + 1] | self.corner[a + 2:b + 2]
        h = np.diff(T)
        h = np.maximum(np.maximum(h[:-2], h[1:-1]), h[2:])
        err = np.where(inner[:, None], 0.0, QUAD_ERR * 6.0 * np.abs(d) * (h ** 3)[:, None])
        return np.max(err, axis=0)

    def read_error_ratio(self, rtol: float, atol: float) -> float:
        """Largest estimated error of the delayed reads over its tolerance, ``rtol`` of each
        wave's range plus ``atol`` (≤ 1: within)."""
        self._fold(self.n)
        scale = rtol * (self._hi - self._lo) + atol
        return float(np.max(self._err / scale))
