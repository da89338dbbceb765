"""Generated test circuits shared by the tests and ``bench/`` (which puts ``tests/`` on its path)."""
from __future__ import annotations


def rlc_grid(n: int, options: str = "", tmax: str = "") -> tuple[str, list[str]]:
    """An n×n on-chip supply grid: R–L branches between neighbours, a decap with ESR at
    every node, four package pads (R–L) to a 1 V supply, two current-pulse loads."""
    lines = [f"{n}x{n} RLC power grid with decaps", "Vdd vdd 0 1"]
    for k, (i, j) in enumerate([(0, 0), (0, n - 1), (n - 1, 0), (n - 1, n - 1)]):
        lines += [f"Rp{k} vdd p{k} 0.02", f"Lp{k} p{k} g{i}_{j} 200p"]
    for i in range(n):
        for j in range(n):
            lines += [f"Rc{i}_{j} g{i}_{j} c{i}_{j} 0.05", f"Cd{i}_{j} c{i}_{j} 0 20p"]
            for di, dj, tag in ((0, 1, "h"), (1, 0, "v")):
                if i + di < n and j + dj < n:
                    lines += [f"R{tag}{i}_{j} g{i}_{j} m{tag}{i}_{j} 0.1",
                              f"L{tag}{i}_{j} m{tag}{i}_{j} g{i + di}_{j + dj} 10p"]
    c = n // 2
    probes = [f"v(g{c}_{c})", f"v(g1_{n - 2})", f"v(g{c}_0)", "i(Lp0)"]
    lines += [f"Iload g{c}_{c} 0 pulse(0 0.5 100p 20p 20p 300p 1n)",
              f"Iload2 g1_{n - 2} 0 pulse(0 0.3 250p 10p 10p 200p 700p)",
              options, f".tran 10p 4n {'0 ' + tmax if tmax else ''}",
              ".print tran " + " ".join(probes), ".end"]
    return "\n".join(lines) + "\n", probes
