"""``python -m circuits immittance``: lcapy's exact Y(s), Z(s) against analog's and closed forms.

Numeric oracle: :func:`analog.immittance.admittance` (roots of two eigenvalue
problems and one gain; see tests/test_immittance.py for its accuracy), both
normalised to a monic denominator, ≤ 1e-9 relative per coefficient.  lcapy
solves with the netlist's values as exact rationals and the result is rounded
once, so the difference is analog's own error (1e-15 to 1e-12 here).  Symbolic
oracle: closed forms; the printed polynomials are read back with sympy and the
difference must simplify to 0.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy
from numpy.polynomial import Polynomial

from analog.immittance import admittance, impedance
from circuits import parse_file, parse_string
from circuits.cli import main
from circuits.immittance import MAX_ELEMENTS, MAX_SYMBOLIC_ELEMENTS, PortError, port_immittance

ROOT = Path(__file__).resolve().parents[1]

#: The T(s) network of netlists/seat_isd_network.net (Formula 13, Table 3 values) on its
#: own, between base and ground: c11 ∥ [k11 in series with (c33 ∥ (c22 in series with b1))].
TNET = """T network of the ISD seat
.param c11=633.29 c22=45.09 c33=1.1 k11=16291 b1=439
Rc11 base 0 {1/c11}
Lk11 base n1 {1/k11}
Rc33 n1 0 {1/c33}
Rc22 n1 n2 {1/c22}
Cb1 n2 0 {b1}
.end
"""
#: An RLC ladder with values over three decades, driven at p.
LADDER = """RLC ladder
R1 p a 47
L1 a b 2.2m
C1 b 0 1.5u
R2 b c 330
L2 c d 15m
C2 d 0 220n
R3 d 0 1.2k
L3 d e 4.7m
C3 e 0 68n
.end
"""


def _write(tmp_path, text: str, name: str = "in.net") -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["immittance", *args])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _sections(out: str) -> dict[str, tuple[str, str]]:
    """``{"Y": (N text, D text), "Z": (...)}`` from the printed result."""
    found: dict[str, tuple[str, str]] = {}
    for which in ("Y", "Z"):
        m = re.search(rf"^{which}\(s\) = .*\n  N\(s\) = (.*)\n  D\(s\) = (.*)$", out, re.M)
        if m:
            found[which] = (m.group(1), m.group(2))
    return found


def _coeffs(text: str) -> np.ndarray:
    """Coefficients, highest power first, of a printed numeric polynomial (read exactly:
    each term is one float times a power of s)."""
    p = eval(text, {"__builtins__": {}}, {"s": Polynomial([0.0, 1.0])})
    p = p if isinstance(p, Polynomial) else Polynomial([float(p)])
    return p.coef[::-1]


def _rel(a, b) -> float:
    """Largest per-coefficient relative difference (an exact zero must be matched exactly)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a, b)
    scale = np.abs(b)
    if np.any((scale == 0) & (a != 0)):
        return np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        return float(np.nan_to_num(np.abs(a - b) / scale).max())


def _monic(num, den):
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    return num / den[0], den / den[0]


# --------------------------------------------------------------------------- numeric
@pytest.mark.parametrize("text, p, n", [(TNET, "base", "0"), (LADDER, "p", "0"),
                                        (LADDER, "b", "d")])
def test_numeric_coefficients_equal_analogs(tmp_path, capsys, text, p, n):
    code, out, err = _run(capsys, _write(tmp_path, text), "--port", p, n)
    assert code == 0, err
    got = _sections(out)
    net = parse_string(text)
    for which, oracle in (("Y", admittance), ("Z", impedance)):
        want_num, want_den = _monic(*oracle(net, p, n))
        num, den = (_coeffs(t) for t in got[which])
        assert den[0] == 1.0  # monic as printed
        assert _rel(num, want_num) <= 1e-9 and _rel(den, want_den) <= 1e-9, (which, num, den)


@pytest.mark.slow
def test_seat_network_port_and_units_are_reported(capsys):
    """The bundled seat netlist, base–seat: the source Vbase is zeroed (base grounded)."""
    path = str(ROOT / "netlists" / "seat_isd_network.net")
    code, out, _ = _run(capsys, path, "--port", "base", "seat")
    assert code == 0
    assert "port: base - seat" in out
    assert "independent sources set to zero: Vbase" in out
    assert "[S; in the mobility analogy Y = F/v, N·s/m" in out and "[Ω;" in out
    num, den = (_coeffs(t) for t in _sections(out)["Y"])
    want_num, want_den = _monic(*admittance(parse_file(path), "base", "seat"))
    assert _rel(num, want_num) <= 1e-9 and _rel(den, want_den) <= 1e-9


@pytest.mark.slow
def test_runs_as_a_module(tmp_path):
    path = _write(tmp_path, TNET)
    proc = subprocess.run([sys.executable, "-m", "circuits", "immittance", path,
                           "--port", "base", "0"], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("T network of the ISD seat\n")
    num, den = (_coeffs(t) for t in _sections(proc.stdout)["Y"])
    want_num, want_den = _monic(*admittance(parse_string(TNET), "base"))
    assert _rel(num, want_num) <= 1e-9 and _rel(den, want_den) <= 1e-9


# --------------------------------------------------------------------------- symbolic
def _read(text: str, names: str) -> sympy.Expr:
    syms = {x: sympy.Symbol(x) for x in ["s", *names.split()]}
    return sympy.sympify(text, locals=syms)


def _assert_closed_form(out: str, names: str, y: sympy.Expr) -> None:
    got = _sections(out)
    num, den = (_read(t, names) for t in got["Y"])
    assert sympy.simplify(num / den - y) == 0, (num, den)
    znum, zden = (_read(t, names) for t in got["Z"])
    assert sympy.simplify(znum / zden - 1 / y) == 0, (znum, zden)


def test_symbolic_series_rc_in_element_names(tmp_path, capsys):
    code, out, err = _run(capsys, _write(tmp_path, "RC\nR1 p a 1k\nC1 a 0 1u\n.end\n"),
                          "--port", "p", "0", "--symbolic")
    assert code == 0, err
    s, R1, C1 = sympy.symbols("s R1 C1")
    _assert_closed_form(out, "R1 C1", 1 / (R1 + 1 / (s * C1)))
    assert "  R1 = 1000.0   (value of R1)" in out and "  C1 = 1e-06   (value of C1)" in out


def test_symbolic_parallel_rl_in_element_names(tmp_path, capsys):
    code, out, err = _run(capsys, _write(tmp_path, "RL\nR1 p 0 2\nL1 p 0 3m\n.end\n"),
                          "--port", "p", "0", "--symbolic")
    assert code == 0, err
    s, R1, L1 = sympy.symbols("s R1 L1")
    _assert_closed_form(out, "R1 L1", 1 / R1 + 1 / (s * L1))


def test_symbolic_values_keep_their_parameters(tmp_path, capsys):
    """A mechanical parallel damper–spring, ``{1/c1}`` and ``{1/k}``: Y = c1 + k/s; ``k``
    is an lcapy name (the discrete-time index), so it is written ``p_k``."""
    text = "damper | spring\n.param c1=1.5k k=20k\nRc p 0 {1/c1}\nLk p 0 {1/k}\n.end\n"
    code, out, err = _run(capsys, _write(tmp_path, text), "--port", "p", "0", "--symbolic")
    assert code == 0, err
    s, c1, k = sympy.symbols("s c1 p_k")
    _assert_closed_form(out, "c1 p_k", c1 + k / s)
    assert "  c1 = 1500.0   (.param c1)" in out and "  p_k = 20000.0   (.param k)" in out


def test_symbolic_t_network_is_the_mechanical_admittance(tmp_path, capsys):
    code, out, err = _run(capsys, _write(tmp_path, TNET), "--port", "base", "0", "--symbolic")
    assert code == 0, err
    s, c11, c22, c33, k11, b1 = sympy.symbols("s c11 c22 c33 k11 b1")
    branch = 1 / (s / k11 + 1 / (c33 + 1 / (1 / c22 + 1 / (b1 * s))))
    _assert_closed_form(out, "c11 c22 c33 k11 b1", c11 + branch)
    # the listed values put back give the numeric result
    values = dict(re.findall(r"^  (\w+) = (\S+)   \(\.param", out, re.M))
    assert set(values) == {"c11", "c22", "c33", "k11", "b1"}
    num, den = (_read(t, " ".join(values)) for t in _sections(out)["Y"])
    subs = {sympy.Symbol(k): sympy.Float(v, 30) for k, v in values.items()}
    at = 2.7  # s
    want_num, want_den = admittance(parse_string(TNET), "base")
    want = np.polyval(want_num, at) / np.polyval(want_den, at)
    got = float((num / den).subs(subs).subs(sympy.Symbol("s"), at))
    assert abs(got - want) <= 1e-12 * abs(want)


def test_library_call_gives_monic_floats():
    r = port_immittance(parse_string(TNET), "BASE", "gnd")
    assert (r.p, r.n, r.symbolic, r.sources) == ("base", "0", False, ())
    assert all(isinstance(c, float) for c in r.num + r.den) and r.den[0] == 1.0
    znum, zden = r.impedance()
    assert zden[0] == 1.0 and len(znum) == len(r.den)


# --------------------------------------------------------------------------- edge cases
def test_open_port_prints_zero_and_exits_0(tmp_path, capsys):
    # the only path from p is through a current source, opened when set to zero
    code, out, err = _run(capsys, _write(tmp_path, "open\nR1 p a 1\nI1 a 0 dc 1m\n.end\n"),
                          "--port", "p", "0")
    assert code == 0, err
    assert "Y(s) = 0 " in out and "Z(s) = infinite" in out
    assert "independent sources set to zero: I1" in out


def test_floating_two_terminal_network(tmp_path, capsys):
    """A network touching ground nowhere is measured between its two terminals."""
    text = "two-terminal\nR1 p q 2\nC1 p q 5\n.end\n"
    code, out, err = _run(capsys, _write(tmp_path, text), "--port", "p", "q")
    assert code == 0, err
    num, den = (_coeffs(t) for t in _sections(out)["Y"])
    assert _rel(num, [5.0, 0.5]) <= 1e-15 and _rel(den, [1.0]) == 0


@pytest.mark.parametrize("body, port, message", [
    ("R1 p 0 1\n", ("x", "0"), "unknown node 'x'"),
    ("R1 p 0 1\n", ("p", "P"), "the port nodes are the same node 'p'"),
    ("R1 p 0 1\n", ("0", "gnd"), "the port nodes are the same node '0'"),
    ("R1 p 0 1\nV1 p 0 dc 5\n", ("p", "0"), "short-circuited (Y infinite)"),
    ("R1 p a 1\nV1 a 0 dc 5\nV2 a p ac 1\n", ("p", "0"), "short-circuited (Y infinite)"),
    ("R1 p 0 1\nR2 a b 2\nC1 a b 3\n", ("p", "0"), "have no connection to ground"),
])
def test_port_errors_exit_2(tmp_path, capsys, body, port, message):
    code, out, err = _run(capsys, _write(tmp_path, "bench\n" + body + ".end\n"), "--port", *port)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and message in err and "Traceback" not in err


def test_missing_file_and_bad_netlist_exit_2(tmp_path, capsys):
    code, _, err = _run(capsys, str(tmp_path / "nope.net"), "--port", "a", "0")
    assert code == 2 and "error:" in err
    bad = _write(tmp_path, "bad\nR1 p 0 {1/\n.end\n")
    code, _, err = _run(capsys, bad, "--port", "p", "0")
    assert code == 2 and f"{bad}:2:" in err and "error:" in err
    assert main(["immittance", bad]) == 2  # --port is required
    assert main(["immittance", bad, "--port", "p"]) == 2  # two nodes
    capsys.readouterr()


def test_node_inside_a_two_port_is_solved_as_its_elements(capsys):
    """The transformer's internal node x1.x sits on its zeroed sense source (Vsense x n1 0,
    n1 = 0 here): that port is short-circuited, as its elements say."""
    path = str(ROOT / "netlists" / "transformer_match.net")
    code, _, err = _run(capsys, path, "--port", "x1.x", "0")
    assert code == 2 and "the port x1.x-0 is short-circuited" in err


def test_two_port_sense_sources_are_not_listed(capsys):
    path = str(ROOT / "netlists" / "transformer_match.net")
    code, out, err = _run(capsys, path, "--port", "pri", "0", "--symbolic")
    assert code == 0, err
    assert "independent sources set to zero: V1\n" in out
    s, n, rsrc, rload = sympy.symbols("s p_n rsrc rload")
    _assert_closed_form(out, "p_n rsrc rload", 1 / rsrc + n**2 / rload)  # load seen as rload/n²


@pytest.mark.parametrize("symbolic", [False, True])
def test_too_large_a_circuit_is_refused(tmp_path, capsys, symbolic):
    limit = MAX_SYMBOLIC_ELEMENTS if symbolic else MAX_ELEMENTS
    body = "".join(f"R{i} p 0 {i + 1}\n" for i in range(limit + 1))
    path = _write(tmp_path, "big\n" + body + ".end\n")
    code, out, err = _run(capsys, path, "--port", "p", "0", *(["--symbolic"] if symbolic else []))
    assert code == 2 and out == ""
    assert f"{limit + 1} components" in err and "analog.immittance.admittance" in err
    with pytest.raises(PortError):
        port_immittance(parse_file(path), "p", "0", symbolic=symbolic)


def test_output_file_and_refusals(tmp_path, capsys):
    src = _write(tmp_path, TNET)
    out_path = str(tmp_path / "y.txt")
    code, out, err = _run(capsys, src, "--port", "base", "0", "-o", out_path)
    assert code == 0 and out == "" and f"wrote {out_path}" in err
    assert "Y(s) = N(s)/D(s)" in Path(out_path).read_text()
    code, _, err = _run(capsys, src, "--port", "base", "0", "-o", out_path)
    assert code == 2 and "already exists" in err
    assert _run(capsys, src, "--port", "base", "0", "-o", out_path, "--force")[0] == 0
    code, _, err = _run(capsys, src, "--port", "base", "0", "-o", src, "--force")
    assert code == 2 and "input file" in err
    assert Path(src).read_text() == TNET


def test_help_documents_the_subcommand(capsys):
    assert main(["immittance", "--help"]) == 0
    out = capsys.readouterr().out
    for word in ("--port P N", "--symbolic", "--output", "set to zero", "N·s/m",
                 str(MAX_ELEMENTS), "analog.immittance.admittance", "Exit codes"):
        assert word in out
    assert main(["--help"]) == 0
    assert "immittance" in capsys.readouterr().out


def test_circuits_layer_stays_light():
    """Importing the command line loads neither analog nor lcapy nor sympy."""
    code = ("import sys, circuits.cli, circuits.immittance; "
            "bad = [m for m in ('analog', 'isd', 'lcapy', 'sympy') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, timeout=60)


def test_readme_examples_run_on_the_shipped_netlists_and_print_what_they_show(capsys,
                                                                             monkeypatch):
    """Each of the README's ``$ python -m circuits immittance …`` blocks: its command runs
    from the checkout on a shipped file, and every line it shows (``…`` elides) is printed."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```text\n\$ (python -m circuits immittance [^\n#]*?)\s*(#[^\n]*)?\n"
                        r"(.*?)```", text, re.S)
    assert len(blocks) >= 2, "README has no immittance example, or none of --only"
    assert any("--only" in command for command, _, _ in blocks)
    for command, _, body in blocks:
        command, shown = command.split(), body.splitlines()
        assert (ROOT / command[4]).is_file(), command[4]
        monkeypatch.chdir(ROOT)  # the command as a user types it in the checkout
        code, out, err = _run(capsys, *command[4:])
        assert code == 0, err
        printed = out.splitlines()
        shown = [line for line in shown if line.strip() != "…"]
        assert len(shown) >= 4 and all(line in printed for line in shown), (shown, printed)
