"""Transfer-function polynomials of a state space, and their H2 integral by the Routh table.

Two pieces of arithmetic that :mod:`analog.portpoly` builds a design loop from:

* :func:`transfer_polynomials` — ``c (sI − A)⁻¹ b + Σ d_k s^k = N(s) / χ(s)`` with the
  monic characteristic polynomial ``χ`` and the numerator ``N`` from a controller-Hessenberg
  form, without divisions: ``A`` is balanced (diagonal powers of two), ``b`` is turned to
  ``β e₁`` by one Householder reflection and ``A`` to upper Hessenberg ``H`` by orthogonal
  similarity (``e₁`` fixed), and then, with ``χ_k(s) = det(sI − H[k:, k:])``,

  ``χ_k = (s − h_kk) χ_{k+1} − Σ_{i>k} h_ki (Π_{j=k}^{i−1} h_{j+1,j}) χ_{i+1}``,
  ``N = β Σ_k c̃_k (Π_{j<k} h_{j+1,j}) χ_{k+1} + χ_1 Σ d_k s^k``

  (the first column of ``adj(sI − H)`` is ``(Π_{j<k} h_{j+1,j}) χ_{k+1}``: the minor of an
  upper Hessenberg matrix without row 1 and column k is block triangular).  Every step is
  an orthogonal transformation or a sum of products, so the coefficients' rounding is
  bounded by the same recursion run on ``|H|``, ``|c̃|`` (returned as ``bound``).

* :func:`h2_integral` — ``(1/2π) ∫ |B(jω)/A(jω)|² dω`` of strictly proper rational
  functions by the Åström–Jury recursion on the Routh table, vectorised over any leading
  axes: with ``A_k = a₀ s^k + a₁ s^{k−1} + …`` and ``Ã_k`` its coefficients ``a₁, a₃, …``,
  ``α_k = a₀/a₁``, ``β_k = b₁/a₁``, ``A_{k−1} = A_k − α_k s Ã_k``, ``B_{k−1} = B_k − β_k Ã_k``
  and ``I = Σ_k β_k² / (2 α_k)``.  ``A`` is strictly Hurwitz iff every ``α_k > 0`` (Routh),
  so the stability test comes with the integral.  One complex step through the same
  recursion estimates its relative condition number with respect to the coefficients
  (the conditioning estimate by which a caller decides whether to trust the value).

Coefficient arrays are in ascending powers (``p[..., i]`` multiplies ``s**i``).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla

EPS = np.finfo(float).eps


def transfer_polynomials(A: np.ndarray, b: np.ndarray, c: np.ndarray,
                         d: np.ndarray | None = None):
    """Numerators of ``c_i (sI − A)⁻¹ b + Σ_k d[i, k] s^k`` over the monic ``det(sI − A)``.

    Parameters
    ----------
    A : ndarray (n, n)
        State matrix [1/s].
    b : ndarray (n,)
        One input column.
    c : ndarray (p, n)
        Output rows.
    d : ndarray (p, K), optional
        Feed-through of the input and of its first K − 1 derivatives.

    Returns
    -------
    num : ndarray (p, n + K)
        Numerator coefficients (ascending powers).
    den : ndarray (n + 1,)
        ``det(sI − A)``, monic.
    num_bound, den_bound : ndarray
        The same recursions on absolute values, times the rounding unit and the number of
        operations: an upper bound of each coefficient's rounding error (first order).
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    c = np.atleast_2d(np.asarray(c, dtype=float)).reshape(-1, n)
    p = c.shape[0]
    d = np.zeros((p, 0)) if d is None else np.atleast_2d(np.asarray(d, dtype=float)).reshape(p, -1)
    width = n + d.shape[1]
    if n == 0:
        num = np.zeros((p, width))
        num[:, :d.shape[1]] = d
        return num, np.ones(1), np.abs(num) * EPS, np.zeros(1)
    Ab, T = sla.matrix_balance(A, permute=False, separate=True)
    scale = T[0]
    bb = np.asarray(b, dtype=float).reshape(n) / scale
    cb = c * scale[None, :]
    beta = float(np.linalg.norm(bb))
    Q0 = np.eye(n)
    if beta > 0:
        v = bb.copy()
        sign = 1.0 if v[0] >= 0 else -1.0
        v[0] += sign * beta
        Q0 -= 2.0 * np.outer(v, v) / (v @ v)   # Q0 b = −sign β e1
        beta = -sign * beta
    H, Qh = sla.hessenberg(Q0 @ Ab @ Q0, calc_q=True)
    ct = cb @ Q0 @ Qh
    den, chi = _hessenberg_chi(H)
    # the orthogonal reductions are exact for A + δA, ‖δA‖ ≲ n eps ‖A‖: the magnitudes'
    # recursion runs on |H| + n eps ‖H‖ (on the Hessenberg pattern) and |c̃| + n eps ‖c̃‖
    eta = n * EPS
    Habs = np.triu(np.abs(H) + eta * np.abs(H).max(), -1)
    cabs = np.abs(ct) + eta * np.abs(ct).max(axis=1, keepdims=True)
    den_abs, chi_abs = _hessenberg_chi(Habs, signed=False)
    sub = np.concatenate([[1.0], np.cumprod(np.diag(H, -1))])       # Π_{j<k} h_{j+1,j}
    num = beta * (ct * sub[None, :n]) @ chi[1:]                      # (p, n)
    sub_abs = np.concatenate([[1.0], np.cumprod(np.diag(Habs, -1))])
    num_abs = abs(beta) * (cabs * sub_abs[None, :n]) @ chi_abs[1:]
    out = np.zeros((p, width))
    out_abs = np.zeros((p, width))
    out[:, :n] = num[:, :n]
    out_abs[:, :n] = num_abs[:, :n]
    for k in range(d.shape[1]):                                      # χ₁ · d_k s^k
        out[:, k:k + n + 1] += d[:, k:k + 1] * den[None, :]
        out_abs[:, k:k + n + 1] += np.abs(d[:, k:k + 1]) * den_abs[None, :]
    ops = 4.0 * (n + 2)
    return out, den, ops * EPS * out_abs, ops * EPS * den_abs


def _hessenberg_chi(H: np.ndarray, signed: bool = True):
    """``χ_k(s) = det(sI − H[k:, k:])`` for k = 1 … n + 1 of an upper Hessenberg ``H``
    (rows of the returned (n + 1, n + 1) array, ascending powers); ``χ_1`` first.  With
    ``signed=False`` every subtraction is an addition (the magnitudes' recursion)."""
    n = H.shape[0]
    chi = np.zeros((n + 1, n + 1))
    chi[n, 0] = 1.0
    sgn = 1.0 if signed else -1.0
    for k in range(n - 1, -1, -1):
        nxt = chi[k + 1]
        row = np.zeros(n + 1)
        row[1:] = nxt[:-1]                                  # s χ_{k+1}
        row -= sgn * H[k, k] * nxt
        if k + 1 < n:
            # Σ_{i>k} h_ki Π_{j=k}^{i−1} h_{j+1,j} χ_{i+1}
            prods = np.cumprod(np.diag(H, -1)[k:])          # h_{k+1,k}, h_{k+1,k}h_{k+2,k+1}, …
            w = H[k, k + 1:] * prods[:n - k - 1]
            row -= sgn * (w @ chi[k + 2:])
        chi[k] = row
    return chi[0], chi


def h2_integral(num: np.ndarray, den: np.ndarray, condition: bool = False):
    """``(1/2π) ∫_{−∞}^{∞} |B(jω)/A(jω)|² dω`` of strictly proper B/A, and whether A is Hurwitz.

    Parameters
    ----------
    num : ndarray (..., n)
        B's coefficients, ascending (degree ≤ n − 1).  Complex values (a complex step
        through real coefficients) are carried analytically: the imaginary part of the
        result is then the derivative.
    den : ndarray (..., n + 1)
        A's coefficients, ascending, broadcast against ``num``'s leading axes.
    condition : bool
        Also estimate the relative condition number ``κ = |Σ_i c_i ∂I/∂c_i · r_i| / |I|``
        over every coefficient ``c_i`` of A and B, for a fixed direction of signs
        ``r_i = ±1``, by one complex step through the same recursion (real input only):
        a relative perturbation ε of the coefficients moves I by about ``κ ε``.

    Returns
    -------
    value : ndarray (...)
        The integral (NaN where A is not strictly Hurwitz).
    stable : ndarray of bool (...)
        The Routh test: every ``α_k > 0`` (of the real parts).
    kappa : ndarray (...)
        With ``condition``: the estimate (inf where not stable); else None.
    """
    den = np.asarray(den)
    num = np.asarray(num)
    n = den.shape[-1] - 1
    if num.shape[-1] != n:
        raise ValueError(f"the numerator needs {n} coefficients (degree < {n}), got {num.shape[-1]}")
    if condition:
        if np.iscomplexobj(num) or np.iscomplexobj(den):
            raise ValueError("a condition estimate needs real coefficients")
        h = 1e-30
        signs = np.where(np.arange(2 * n + 1) * 0.618034 % 1.0 < 0.5, 1.0, -1.0)
        value, stable, _ = h2_integral(num * (1 + 1j * h * signs[:n]),
                                       den * (1 + 1j * h * signs[n:]))
        with np.errstate(all="ignore"):
            kappa = np.abs(value.imag) / (h * np.abs(value.real))
        return value.real, stable, np.where(stable, kappa, np.inf)
    shape = np.broadcast_shapes(num.shape[:-1], den.shape[:-1])
    den = den.reshape((1,) * (len(shape) + 1 - den.ndim) + den.shape)
    dshape = den.shape[:-1]
    dtype = np.result_type(num, den, float)
    # coefficient axis first, descending, one zero of padding so that a[j + 2] exists; the
    # denominator's recursion runs once for every numerator that shares it (broadcasting)
    a = np.zeros((n + 2,) + dshape, dtype=dtype)
    a[:n + 1] = np.moveaxis(den[..., ::-1], -1, 0)
    b = np.zeros((n + 1,) + shape, dtype=dtype)
    b[:n] = np.moveaxis(num[..., ::-1], -1, 0)
    flip = np.real(a[0]) < 0                         # the sign of A is immaterial
    a[:, flip] *= -1
    alphas = np.empty((n,) + dshape, dtype=dtype)
    betas = np.empty((n,) + shape, dtype=dtype)
    with np.errstate(all="ignore"):
        for k in range(n):
            # A_{k−1} = [a1, a2 − α a3, a3, a4 − α a5, …], B_{k−1} = [b2, b3 − β a3, b4, …],
            # in place: the even entries from the second on take their update, then shift
            alphas[k] = a[0] / a[1]
            betas[k] = b[0] / a[1]
            alpha, beta = alphas[k], betas[k]
            odd = a[3::2]
            if len(odd):
                a[2:2 + 2 * len(odd):2] -= alpha * odd
            m = min(len(odd), (len(b) - 1) // 2)
            if m:
                b[2:2 + 2 * m:2] -= beta * odd[:m]
            a, b = a[1:], b[1:]
        # the terms β²/(2α) of every step at once, summed in the recursion's order
        terms = betas * betas / (2 * alphas)
        total = np.add.accumulate(terms, axis=0)[-1] if n else np.zeros(shape, dtype=dtype)
    stable = np.broadcast_to(np.real(a[0]) > 0 if n == 0 else
                             np.all(np.real(alphas) > 0, axis=0), shape).copy()
    stable &= np.isfinite(total)
    return np.where(stable, total, np.nan), stable, None
