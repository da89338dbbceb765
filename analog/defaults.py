"""Every numerical default of the ``analog`` layer, in one place.

Tolerances are relative (to a norm, a scale or the largest entry, as each
comment says) and dimensionless; sizes count unknowns, frequencies or samples.
The modules import their names from here, so a value is written once; tests
that change a default patch the module that reads it.
"""
from __future__ import annotations

# --------------------------------------------------------------- modal methods
#: Eigenvector condition number (1-norm) above which a modal method is not trusted:
#: AC falls back to direct solves, the transient to the direct matrix exponential,
#: transfers to ``(sI − A)`` solves, stationary variances to Bartels–Stewart.
#: Rounding in a modal sum grows like cond(V)·eps ≈ 1e8 · 2.2e-16 ≈ 2e-8 relative.
MODAL_COND_LIMIT = 1e8
#: Generalised eigenvalues with |β| ≤ FINITE_TOL·|α| are infinite (|λ| ≥ 1e12 rad/s
#: on the time-scaled pencil).
FINITE_TOL = 1e-12
#: Pointwise relative accuracy the automatic AC method demands of the modal path.
AUTO_RTOL = 1e-6

# --------------------------------------------------------------- singularity and rank
#: A DC matrix whose smallest/largest singular value ratio falls below this is singular.
RCOND_SINGULAR = 1e-13
#: Singular values below RANK_TOL × the largest are zero (after equilibration).
RANK_TOL = 1e-11
#: Structurally zero blocks must be below STRUCTURE_TOL × the block's scale.
STRUCTURE_TOL = 1e-9
#: A retained block with a 1-norm condition number above this is singular.
COND_LIMIT = 1e12
#: A design joins a reduction plan built on another design only below this condition number.
JOIN_COND = 1e6
#: A ``.dc`` sweep point solved by a low-rank update of the nominal factorisation
#: (:mod:`analog.dc_update`) loses 1/ρ of its digits, ρ = σ_min(S)/(1 + ‖M Y_J‖): below
#: this ρ (rounding amplified past eps/ρ ≈ 2e-10) the point gets a fresh factorisation.
DC_UPDATE_MIN_RHO = 1e-6
#: More changed rows and columns than this and each point is a fresh factorisation.  On
#: 4 001 unknowns, 101 TEMP points, one BLAS thread: 16 rows 0.15 s against 1.35 s fresh,
#: 64 rows 0.26 s / 1.17 s, 128 rows 0.81 s / 1.17 s (the s × s SVD per point grows as s³).
DC_UPDATE_MAX_RANK = 64
#: A DC right-hand side with |ℓᵀ b| below RELAX_TOL × ‖b‖ (‖ℓ‖ = 1) does not drive
#: the null direction (the relaxed operating point).
RELAX_TOL = 1e-9
#: Singular values of the balanced state matrix below ZERO_TOL × the largest are modes at s = 0.
ZERO_TOL = 1e-11
#: A mode at s = 0 is undriven when |ℓᵀB| ≤ UNDRIVEN_TOL × |ℓ|ᵀ|B| (rounding of an exact zero).
UNDRIVEN_TOL = 1e-9
#: Eigenvalues with real part above −ZERO_MODE_TOL·‖A‖ are modes at s = 0 (not stable).
ZERO_MODE_TOL = 1e-12
#: Root parts within this many ulps of the state matrices' norm are exact zeros (a
#: root at s = 0 or on the imaginary axis).
ZERO_ROOT_ULPS = 64.0

# --------------------------------------------------------------- stationary response
#: A white-noise feed-through below FEED_TOL × its bound is zero.
FEED_TOL = 1e-9
#: A DC gain below DC_TOL × the transfer's resonant magnitude is zero (structurally).
DC_TOL = 1e-8
#: Relative Lyapunov residual above which a modal solution is replaced (Bartels–Stewart):
#: a backward-stable solve leaves ~n·eps; modal sums that cancel leave far more.
RESIDUAL_TOL = 1e-10

# --------------------------------------------------------------- derivatives
#: Complex step, relative to the value: far below rounding, so the derivative is exact.
COMPLEX_STEP = 1e-30

# --------------------------------------------------------------- waveforms
#: Where a PULSE jumps, a second grid point this fraction of ``tstep`` after the jump
#: carries the value from the right: far above the grid's merge tolerance (1e-9 of a
#: step), and the response of a time constant τ to the jump is then off by at most
#: this fraction of ``tstep/τ`` of the jump.
JUMP_GAP = 1e-7
#: A change over JUMP_GAP larger than this fraction of |v2 − v1| is a jump.
JUMP_SIZE = 1e-3

# --------------------------------------------------------------- SPICE options
#: ngspice's default relative tolerance (``.options reltol``).
RELTOL = 1e-3
#: ngspice's default absolute tolerances of currents [A] and voltages [V] (``abstol``, ``vntol``):
#: the floors of the transient's local-error test.
TRAN_ABSTOL, TRAN_VNTOL = 1e-12, 1e-6
#: The adaptive transient allows each step a local error of TRAN_LTE_FRACTION·reltol of each
#: unknown's range so far (ngspice allows trtol = 7 times reltol of the value).
TRAN_LTE_FRACTION = 0.03
#: ngspice's truncation-error factor (``trtol``) of the nonlinear transient's step control
#: (``cktterr.c``; its charge floor ``chgtol`` is with the Newton defaults below).
TRTOL = 7.0

# --------------------------------------------------------------- sizes (paths and memory)
#: Above this many unknowns the matrices are assembled as scipy.sparse CSR.
SPARSE_THRESHOLD = 400
#: Direct AC solves use a sparse LU per frequency above this many unknowns (a batched
#: dense solve below: 0.1 ms a point at 50 unknowns, 13 ms at 400 against 0.3 ms sparse).
SPARSE_SOLVE_ABOVE = 80
#: AC ``auto`` up to this size always tries the modal path (it costs milliseconds).
MODAL_ALWAYS_BELOW = 64
#: Cost model of AC ``auto`` above that size [s], measured on this project's benchmarks:
#: the dense state-space reduction ≈ MODAL_N3·n³; one sparse LU solve ≈
#: LU_FIXED + LU_PER_NNZ·nnz(L + U).  Deterministic: it depends on the structure only.
MODAL_N3, LU_FIXED, LU_PER_NNZ = 1e-8, 5e-5, 1.5e-7
#: Transient ``method="auto"``: the exact solver's dense state-space reduction (O(n³),
#: ~0.5 s at 400 unknowns) is used while every independent block has at most this many
#: unknowns; larger circuits are integrated by sparse TR-BDF2 (:mod:`analog.integrators`).
TRAN_EXACT_LIMIT = 400
#: Dense SVDs of singular sparse systems up to this size (a relaxed DC state needs one).
RELAX_DENSE_LIMIT = 4000
#: Frequencies solved per batched dense AC call (bounds memory to ~AC_CHUNK·n² complex).
AC_CHUNK = 512
#: Frequencies per block in :meth:`analog.statespace.StateSpace.transfer`.
TRANSFER_CHUNK = 1024
#: Complex numbers held by one block of the transient's scan (~64 MB temporaries each).
SCAN_BLOCK = 4_000_000
#: CSV rows formatted per string operation when every column is numeric.
CSV_CHUNK = 65536
#: Reduction plans a batch Reducer keeps across calls.
MAX_PLANS = 16
#: Sparse solves use LAPACK's banded LU after reverse Cuthill–McKee while the band
#: (sub- plus super-diagonals) is at most this wide: its cost n·kl·(kl + ku) then stays
#: below SuperLU's per-factorisation ordering and symbolic analysis (a 5 002-unknown
#: ladder, band 2: 0.2 ms a frequency against 3.5 ms; a 20×20 grid's band, ≈ 90, is
#: left to SuperLU).
BAND_MAX_WIDTH = 64

# --------------------------------------------------------------- Newton–Raphson (analog.nonlinear)
#: ngspice's conductance [S] holding an ``.ic`` or ``.nodeset`` node whose KCL row has a
#: branch current (CKTload; :mod:`analog.initial`, :class:`analog.nonlinear.system.Hold`).
IC_CONDUCTANCE = 1e10
#: ngspice's iteration limits: ``itl1`` (a DC operating point), ``itl2`` (a ``.dc`` sweep
#: point and each gmin or source step), ``itl4`` (a transient time point).
ITL1, ITL2, ITL4 = 100, 50, 10
#: ngspice's NIiter raises any iteration limit below this to it (niiter.c, since 2007): a
#: transient point or a ``.dc`` point gets 100 iterations, whatever ``itl2``/``itl4`` say.
ITL_FLOOR = 100
#: ngspice's default ``gmin`` [S] (a conductance in parallel with every junction) and
#: ``chgtol`` [C] (the charge floor of the transient's error test).
GMIN, CHGTOL = 1e-12, 1e-14
#: Dynamic gmin stepping (ngspice's cktop.c): the first diagonal conductance [S] is
#: GMIN_START / GMIN_FACTOR, each success divides it by up to GMIN_FACTOR (``gminfactor``).
GMIN_START, GMIN_FACTOR = 1e-2, 10.0
#: Source stepping: the first raise of the source factor (ngspice's ``raise = 0.001``), the
#: largest raise after a failure (0.01) and the smallest step before giving up (1e-7).
SRC_RAISE, SRC_RAISE_AFTER_FAIL, SRC_RAISE_MIN = 1e-3, 1e-2, 1e-7
#: The port-polynomial path (:mod:`analog.portpoly`) accepts a design's variance when its
#: first-order error bound (coefficients and Routh recursion) is below this, relative: a
#: tenth of the 1e-9 agreement with the one-design path that the design loop promises.
PORTPOLY_RTOL = 1e-10
#: The port impedance's numerator and the shorted circuit's characteristic polynomial (one
#: polynomial computed twice) must agree to this on the circuit's frequency scale; their
#: difference is the coefficients' accuracy that the conditioning estimate multiplies.
PORTPOLY_CHECK_RTOL = 1e-11
#: The fixed transfers must reproduce direct MNA solves at test frequencies to this (a check
#: of structure and degree; evaluating a ratio of polynomials near a zero loses digits).
PORTPOLY_SPOT_RTOL = 1e-8
