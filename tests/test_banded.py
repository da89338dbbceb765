"""The banded AC path (analog.banded): reverse Cuthill–McKee, then LAPACK's banded LU.

Checked against dense LU on a non-symmetric circuit (controlled sources, inductors), with
a tolerance from its condition number, and against ngspice 39 live on a narrow circuit
beyond the sparse threshold; a mesh too wide for the band stays with SuperLU.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from grids import rlc_grid

from analog import banded
from analog.ac import ac, solve_ac
from analog.mna import assemble
from analog.ngspice import run
from circuits import Probe, parse_string


def chain(sections: int, cards: str) -> str:
    """An R–L–C chain with a VCVS buffer every 50 sections (non-symmetric MNA rows)."""
    lines = [f"buffered RLC chain of {sections} sections", "V1 n0 0 dc 0 ac 1"]
    for i in range(sections):
        a, b = f"n{i}", f"n{i + 1}"
        if i % 50 == 49:
            lines += [f"E{i} {b} 0 {a} 0 0.9"]
        else:
            lines += [f"R{i} {a} m{i} 10", f"L{i} m{i} {b} 1u", f"C{i} {b} 0 {1 + i % 7}n"]
    return "\n".join(lines + [cards, ".end"]) + "\n"


def test_banded_pencil_equals_dense_lu_to_conditioning():
    system = assemble(parse_string(chain(60, ".ac dec 5 1k 100meg")), sparse=True)
    G, C = sp.csr_matrix(system.G, dtype=complex), sp.csr_matrix(system.C, dtype=complex)
    plan = banded.plan(abs(G) + abs(C))
    assert plan is not None and plan.kl + plan.ku <= 4  # a chain stays a chain
    assert_equals_dense_lu(plan, G, C, system.B @ system.ac_vector())


def assert_equals_dense_lu(plan, G, C, rhs) -> None:
    w = 2 * np.pi * np.logspace(3, 8, 6)
    got, bad = banded.solve_pencil(plan, G, C, w, rhs)
    assert bad == -1
    for k, wk in enumerate(w):
        M = (G + 1j * wk * C).toarray()
        want = np.linalg.solve(M, rhs)
        # backward-stable solves of both: forward error ≤ cond · n · eps (relative)
        bound = np.linalg.cond(M) * M.shape[0] * np.finfo(float).eps
        assert np.linalg.norm(got[k] - want) <= bound * np.linalg.norm(want), k


def test_a_mesh_too_wide_for_the_band_stays_with_superlu():
    deck, _ = rlc_grid(20)
    system = assemble(parse_string(deck))
    assert banded.plan(abs(system.G) + abs(system.C)) is None
    w = np.array([2 * np.pi * 1e9])
    x = solve_ac(system, w / (2 * np.pi), system.B @ np.ones(len(system.inputs)))
    assert np.all(np.isfinite(x))


@pytest.mark.ngspice
def test_banded_ac_agrees_with_ngspice(ngspice):
    n = 300  # ≈ 900 unknowns: beyond the dense paths, on the banded one
    deck = chain(n, f".ac dec 10 1k 100meg\n.print ac v(n{n}) v(n{n // 2}) i(V1)")
    net = parse_string(deck)
    system = assemble(net)
    assert system.is_sparse
    assert banded.plan(abs(system.G) + abs(system.C)) is not None
    ours = ac(system, method="direct", probes=[f"v(n{n})", f"v(n{n // 2})", "i(V1)"])
    ref = run(deck, executable=ngspice).ac
    assert np.allclose(ref.vectors["frequency"].real, ours.freqs, rtol=1e-12)
    for name in (f"v(n{n})", f"v(n{n // 2})", "i(v1)"):
        want = ref.vectors[name]
        got = ours[name if name != "i(v1)" else "i(V1)"]
        # ngspice's LU at its pivot tolerances: agreement to ~1e-9 of each vector's peak
        assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max(), name


def ladder(sections: int, cards: str) -> str:
    """An RC ladder: tridiagonal after reverse Cuthill–McKee (the zgtsv path)."""
    lines = [f"RC ladder of {sections} sections", "V1 n0 0 dc 0 ac 1"]
    for i in range(sections):
        lines += [f"R{i} n{i} n{i + 1} {10 + i % 3}", f"C{i} n{i + 1} 0 {1 + i % 5}n"]
    return "\n".join(lines + [cards, ".end"]) + "\n"


def test_a_ladder_takes_the_tridiagonal_solver_and_equals_dense_lu_to_conditioning():
    system = assemble(parse_string(ladder(120, ".ac dec 5 1k 100meg")), sparse=True)
    G, C = sp.csr_matrix(system.G, dtype=complex), sp.csr_matrix(system.C, dtype=complex)
    plan = banded.plan(abs(G) + abs(C))
    assert plan is not None and plan.kl == plan.ku == 1
    assert_equals_dense_lu(plan, G, C, system.B @ system.ac_vector())


@pytest.mark.parametrize("deck", [ladder(80, ""), chain(60, "")], ids=["tridiagonal", "band"])
def test_only_the_asked_outputs_are_kept_and_they_are_the_full_solutions_rows(deck):
    system = assemble(parse_string(deck), sparse=True)
    G, C = sp.csr_matrix(system.G, dtype=complex), sp.csr_matrix(system.C, dtype=complex)
    plan = banded.plan(abs(G) + abs(C))
    L = system.output_matrix([Probe.from_text(t) for t in ("v(n40)", "v(n40,n20)", "i(V1)")])
    w = 2 * np.pi * np.logspace(3, 8, 7)
    rhs = system.B @ system.ac_vector()
    full, _ = banded.solve_pencil(plan, G, C, w, rhs)
    outs, bad = banded.solve_pencil(plan, G, C, w, rhs, L)
    assert bad == -1 and outs.shape == (len(w), 3)
    # the same solution, read by rows of ±1 entries: at most two roundings of |x|
    ref = full @ L.T
    assert np.all(np.abs(outs - ref) <= 4 * np.finfo(float).eps * (np.abs(full) @ np.abs(L.T)))


def test_a_singular_frequency_of_the_tridiagonal_solver_is_reported():
    # a capacitor-only node: G + jωC is singular at ω = 0 and regular above
    deck = "cap chain\nI1 0 n1 ac 1\n" + "\n".join(
        f"C{i} n{i} n{i + 1} 1n" for i in range(1, 90)) + "\nC0 n90 0 1n\n.end\n"
    system = assemble(parse_string(deck), sparse=True)
    G, C = sp.csr_matrix(system.G, dtype=complex), sp.csr_matrix(system.C, dtype=complex)
    plan = banded.plan(abs(G) + abs(C))
    assert plan is not None and plan.kl == plan.ku == 1
    _, bad = banded.solve_pencil(plan, G, C, np.array([1.0, 0.0, 2.0]), system.B @ np.ones(1))
    assert bad == 1


@pytest.mark.ngspice
def test_tridiagonal_ac_agrees_with_ngspice(ngspice):
    n = 400
    deck = ladder(n, f".ac dec 10 1k 100meg\n.print ac v(n{n}) v(n{n // 2}) i(V1)")
    system = assemble(parse_string(deck))
    assert system.band is not None and system.band.kl == system.band.ku == 1
    ours = ac(system, method="direct", probes=[f"v(n{n})", f"v(n{n // 2})", "i(V1)"])
    ref = run(deck, executable=ngspice).ac
    for name in (f"v(n{n})", f"v(n{n // 2})", "i(v1)"):
        want = ref.vectors[name]
        got = ours[name if name != "i(v1)" else "i(V1)"]
        assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max(), name
