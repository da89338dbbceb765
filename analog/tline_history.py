"""The accepted waves of every T line, and reading them back delayed (:mod:`analog.tline`).

One buffer holds the whole set of lines: the accepted times ``T`` [s], the waves
``v + Z0·i`` leaving both ports of each line [V] (two columns per line) and whether each
time is a breakpoint (a corner of the waves).  A delayed read for all lines at once is
one ``searchsorted`` and a gather; the buffer drops what no line can read any more (older
than the longest delay), so its memory is bounded by the steps in one delay, not the run.

**Reading between time points** is quadratic, through three accepted points (as ngspice
39's ``traload.c``): the interval holding the time and its right-hand neighbour, else
(at a corner, or before that point exists) its left-hand one.  The error is at most
``h³/(9√3)·|w'''|`` (``h`` the larger spacing), the same order as TR-BDF2's own local
error (``0.040·h³·x'''``), where a linear read errs by ``h²/8·|w''|``.  On a 100 MHz
sine through a mismatched line, with the same steps (0.1 to 0.01 ns), it is 28× to
230× closer to the closed form than a linear read (``tests/test_tline_tran.py``).
The side matters: a quadratic read is no convex combination, and with the left-hand
neighbour first a grid-scale oscillation grew in a cascade of ten lines with a
capacitor at each junction (which reflects high frequencies almost losslessly): 2.3×
the steps of a linear read; with the right-hand one first the steps are those of the
linear read.  A stencil never straddles a corner: where both neighbours are corners
the read is linear, which is exact for the piecewise-linear wave between two corners.

**Its error is controlled per step**: :meth:`WaveHistory.read_ratio` estimates it for a
candidate step from the four newest points, and the integrator refuses a step whose
reads would err beyond the tolerance (``adaptive_trbdf2(check=…)``), as it refuses one
whose local error does.  This replaced re-running the whole transient on a grid halved
everywhere, which cost two or three runs where one stretch of the waves was sharp.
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
    rtol, atol : float
        The read error allowed: ``rtol`` of each wave's range so far plus ``atol`` [V]
        (:meth:`read_ratio`).
    capacity : int
        Initial buffer length (grows ×2 while the longest delay holds more steps).
    """

    def __init__(self, w0: np.ndarray, td: np.ndarray, marks: np.ndarray, rtol: float = 1e-3,
                 atol: float = 1e-6, capacity: int = 4096):
        td = np.asarray(td, dtype=float)
        self.longest, self.shortest = float(np.max(td)), float(np.min(td))
        self.td2 = np.repeat(td, 2)
        c = len(self.td2)
        self._flat = np.arange(c)
        self._alloc(capacity, c)
        self.W[0] = w0
        self.P[0, :, 0] = w0
        self.corner[0] = True  # t = 0: the start is a corner
        self.n = 1
        self._ready = 1  # rows below hold their read polynomial (the rest: _settle)
        self._t_ready = 0.0  # T[_ready − 1]
        self.marks = np.asarray(marks, dtype=float).tolist()
        self._mark = 0
        self._eps = 1e-9 * self.longest
        self.rtol, self.atol = rtol, atol
        self._lo = np.array(w0, dtype=float)
        self._hi = np.array(w0, dtype=float)
        # divided differences of the newest points: first of the last interval, second of
        # the last three (None: not yet defined), and the candidate's, kept for accept
        self._d1: np.ndarray | None = None
        self._d2: np.ndarray | None = None
        self._cand: tuple | None = None
        self._tried = (-1.0, np.inf)  # (start of the step, its last refused ratio)

    def _alloc(self, capacity: int, c: int) -> None:
        self.T = np.zeros(capacity)
        self.S0 = np.zeros(capacity)  # where each row's polynomial has s = 0
        self.W = np.zeros((capacity, c))
        self._Pf = np.zeros((capacity * c, 3))  # flat: one gather reads every line
        self.P = self._Pf.reshape(capacity, c, 3)
        self.corner = np.zeros(capacity, dtype=bool)

    def accept(self, t: float, w: np.ndarray) -> None:
        """Record the waves ``w`` (2·lines,, read order) at the accepted time ``t`` [s]."""
        n = self.n
        if t <= self.T[n - 1]:
            return
        if n == len(self.T):
            self._make_room(t)
            n = self.n
        # a corner: the accepted time is a breakpoint, within rounding
        m, marks = self._mark, self.marks
        while m < len(marks) and marks[m] < t - self._eps:
            m += 1
        self._mark = m
        cand = self._cand
        if cand is not None and cand[0] == t:
            d1, d2 = cand[1], cand[2]
        else:
            d1, d2 = self._differences(t, w)
        self._d1, self._d2 = d1, d2
        self._cand = None
        np.minimum(self._lo, w, out=self._lo)
        np.maximum(self._hi, w, out=self._hi)
        self.T[n] = t
        self.W[n] = w
        self.corner[n] = m < len(marks) and marks[m] <= t + self._eps
        self.n = n + 1

    def _differences(self, t: float, w: np.ndarray) -> tuple:
        """First and second divided differences ending at a new point ``(t, w)``."""
        n = self.n
        d1 = (w - self.W[n - 1]) / (t - self.T[n - 1])
        d2 = None if self._d1 is None else (d1 - self._d1) / (t - self.T[n - 2])
        return d1, d2

    def read_ratio(self, t: float, w: np.ndarray) -> float:
        """The largest estimated read error of a candidate point ``(t, w)`` over its
        tolerance (> 1: refuse the step).

        The error of reading between the four newest points is ``QUAD_ERR·h³·|w'''|``
        (``h`` their largest spacing; ``w''' = 6×`` the third divided difference), except
        where one of the two inner points is a corner (no smooth stretch to read).  A
        step refused before whose ratio did not fall 4× by the halving (a smooth wave's
        falls 8×) holds a jump or a kink between breakpoints, which shorter steps do not
        resolve: it is accepted."""
        n = self.n
        d1, d2 = self._differences(t, w)
        self._cand = (t, d1, d2)
        if d2 is None or self._d2 is None or n < 3 or self.corner[n - 1] or self.corner[n - 2]:
            return 0.0
        T = self.T
        d3 = (d2 - self._d2) / (t - T[n - 3])
        h = max(t - T[n - 1], T[n - 1] - T[n - 2], T[n - 2] - T[n - 3])
        scale = self.rtol * (np.maximum(self._hi, w) - np.minimum(self._lo, w)) + self.atol
        ratio = float((np.abs(d3) / scale).max()) * (6.0 * QUAD_ERR * h ** 3)
        start, before = self._tried
        if ratio > 1.0:
            if start == T[n - 1] and ratio > before / 4.0:
                return 0.0
            self._tried = (float(T[n - 1]), ratio)
        return ratio

    def _settle(self) -> None:
        """The read polynomials of the rows accepted since the last read, in one go.

        Row ``r`` takes its third point right (``r + 1``) unless ``T[r]`` is a corner,
        else left (``r − 2``) unless ``T[r−1]`` is one; neither: linear.  The last row,
        read before its right-hand point exists, is settled again at the next read."""
        n = self.n
        rows = np.arange(self._ready, n)
        if not len(rows):
            return
        T, W, corner = self.T, self.W, self.corner
        ta, tb = T[rows - 1], T[rows]
        wa, wb = W[rows - 1], W[rows]
        d1 = (wb - wa) / (tb - ta)[:, None]
        right = (rows + 1 < n) & ~corner[rows]
        left = ~right & (rows >= 2) & ~corner[rows - 1]
        j = np.where(right, np.minimum(rows + 1, n - 1), rows - 2)
        tc = np.where(left | right, T[j], tb + 1.0)  # (no third point: any other time)
        # second divided difference f[a, b, c] = (f[a, c] − f[a, b]) / (c − b)
        dd = ((W[j] - wa) / (tc - ta)[:, None] - d1) / (tc - tb)[:, None]
        dd[~(left | right)] = 0.0
        P = self.P
        P[rows, :, 0] = wa
        P[rows, :, 1] = d1 - dd * (tb - ta)[:, None]
        P[rows, :, 2] = dd
        self.S0[rows] = ta
        self._ready = n if corner[n - 1] else n - 1
        self._t_ready = float(T[self._ready - 1])

    def at(self, tau: float) -> np.ndarray:
        """The delayed waves (2·lines,) the ports read at ``tau`` [s] (in read order):
        each line's at ``tau − TD``; before t = 0 the initial waves."""
        if tau - self.shortest > self._t_ready:
            self._settle()
        q = tau - self.td2
        i = self.T[:self.n].searchsorted(q)  # q in (T[i−1], T[i]]: row i
        s = q - self.S0[i]
        c = self._Pf[i * len(q) + self._flat]
        return c[:, 0] + s * (c[:, 1] + s * c[:, 2])

    def _make_room(self, t: float) -> None:
        """Drop what no line can read any more, or grow the buffer ×2."""
        n = self.n
        drop = int(np.searchsorted(self.T[:n], t - self.longest)) - _KEEP
        if drop > n // 2:
            for a in (self.T, self.S0, self.W, self.P, self.corner):
                a[:n - drop] = a[drop:n]
            self._ready = max(self._ready - drop, 1)
            self.n = n - drop
        else:
            old = (self.T, self.S0, self.W, self.P, self.corner)
            self._alloc(2 * len(self.T), self.W.shape[1])
            for a, b in zip((self.T, self.S0, self.W, self.P, self.corner), old):
                a[:n] = b[:n]
