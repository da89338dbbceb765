"""Synthesis accepts real data: exact JSON numbers, tolerance mode, near-cancelling
factors, the strict self-check, ``--form bott-duffin`` and the certificate's words.

Oracles: networks of positive springs, dampers and inerters are PR by construction
(their exact admittance is computed from the tree and, independently, by nodal
analysis); distances are recomputed here from their definitions with Python's
``fractions``; frequency responses are compared in mpmath at 40 digits.
"""
import json
from decimal import Decimal, localcontext
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy as sp
from oracles import nodal_admittance

from isd.synthesis import Leaf, Parallel, Series, from_tree, round_trip_residual, synthesise
from isd.synthesis.cli import main
from isd.synthesis.positive_real import certify
from isd.synthesis.pr_distance import nearest_pr
from isd.synthesis.synthesise import residual_limit
from isd.synthesis.tjson import load_tjson

KINDS = ("spring", "damper", "inerter")


def random_tree(rng, leaves, digits=None):
    """A random series–parallel tree; values log-uniform in [0.1, 10], as exact decimals
    of ``digits`` significant digits (or the exact binary value of a double)."""
    if leaves == 1:
        v = 10 ** rng.uniform(-1, 1)
        return Leaf(KINDS[rng.integers(3)], Fraction(f"{v:.{digits}g}") if digits else Fraction(v))
    k = int(rng.integers(1, leaves))
    group = (Series, Parallel)[rng.integers(2)]
    return group((random_tree(rng, k, digits), random_tree(rng, leaves - k, digits)))


def exact_admittance(tree):
    n, d = from_tree(tree).admittance_poly()
    fr = lambda p: [Fraction(int(c.p), int(c.q)) for c in p.all_coeffs()]  # noqa: E731
    return fr(n), fr(d)


def decimal_text(x: Fraction) -> str:
    """The exact decimal text of a Fraction whose denominator is 2^a·5^b."""
    den = x.denominator
    k = 0
    while den % 10 == 0 or den % 2 == 0 or den % 5 == 0:
        den //= 2 if den % 2 == 0 else 5
        k += 1
    assert den == 1, "not a finite decimal"
    with localcontext() as ctx:
        ctx.prec = 10_000
        text = format(Decimal(x.numerator) / Decimal(x.denominator), "f")
    assert Fraction(text) == x
    return text


def write_spec(tmp_path, num_text, den_text, name="T"):
    p = tmp_path / f"{name}.json"
    p.write_text('{"name": "%s", "numerator": [%s], "denominator": [%s], "km": 4055}'
                 % (name, ", ".join(num_text), ", ".join(den_text)))
    return p


def refused_as_floats(path) -> bool:
    """The former reading: JSON numbers as doubles, certified exactly on those."""
    data = json.loads(path.read_text())
    return not certify([float(c) for c in data["numerator"]],
                       [float(c) for c in data["denominator"]]).positive_real


def my_distance(n, d, n2, d2):
    """Coefficient distance as isd.synthesis.pr_distance defines it, written out again."""
    worst = 0
    for p, q in ((n, n2), (d, d2)):
        q = [Fraction(0)] * (len(p) - len(q)) + list(q) if len(q) < len(p) else list(q)
        p = [Fraction(0)] * (len(q) - len(p)) + list(p)
        size = max(abs(c) for c in p)
        worst = max([worst] + [abs(b - a) / (abs(a) if a else size) for a, b in zip(p, q)])
    return float(worst)


def mp_response_gap(n, d, n2, d2, omegas):
    with mpmath.workdps(40):
        def T(p, q, w):
            s = mpmath.mpc(0, w)
            return mpmath.polyval([mpmath.mpf(c.numerator) / c.denominator for c in p], s) / \
                mpmath.polyval([mpmath.mpf(c.numerator) / c.denominator for c in q], s)
        return max(float(abs(T(n2, d2, w) - T(n, d, w)) / abs(T(n, d, w))) for w in omegas)


# --------------------------------------------------------------------------- item 1: measure
#: Rounded as typed → tolerance used: 20 half-units of the last digit typed (the exact
#: network is within 1 half-unit per coefficient; the repair family is not optimal)
ROUNDINGS = {"double": (lambda c: repr(float(c)), 1e-12),
             "10 digits": (lambda c: f"{float(c):.10g}", 1e-8),
             "6 digits": (lambda c: f"{float(c):.6g}", 1e-4)}


def _rates(tmp_path, rng, count, digits, roundings):
    """Per rounding: [refused before (doubles), refused after (exact), refused in
    tolerance mode]; every accepted repair is checked against its definition."""
    rows = {k: [0, 0, 0] for k in roundings}
    for i in range(count):
        n, d = exact_admittance(random_tree(rng, int(rng.integers(2, 8)), digits))
        assert certify(n, d).positive_real            # the construction's guarantee
        for key, (text, tol) in roundings.items():
            path = write_spec(tmp_path, list(map(text, n)), list(map(text, d)), f"n{i}")
            spec = load_tjson(str(path), 1.0)
            rows[key][0] += refused_as_floats(path)
            if certify(spec.numerator, spec.denominator).positive_real:
                continue
            rows[key][1] += 1
            rep, best = nearest_pr(spec.numerator, spec.denominator, tol)
            rows[key][2] += rep is None
            if rep is not None:
                assert rep.certificate.positive_real and rep.coefficient_change <= tol
                assert rep.coefficient_change == pytest.approx(
                    my_distance(spec.numerator, spec.denominator, rep.numerator,
                                rep.denominator), rel=1e-12, abs=0)
    return rows


def _show(title, rows, count, roundings):
    print(f"\n{title}: refusal rate of {count} PR networks, before (JSON read as doubles) / "
          "after (exact) / after with --tolerance")
    for key, (b, a, t) in rows.items():
        print(f"  {key:14s} {b / count:6.1%}  {a / count:6.1%}  {t / count:6.1%}   "
              f"(tolerance {roundings[key][1]:g})")


@pytest.mark.slow
def test_exactly_typed_network_data_is_never_refused(tmp_path, capsys):
    """Element values of 3 significant digits: the admittance's coefficients are finite
    decimals, typed exactly.  Read as doubles (the former reading) some are refused;
    read exactly, none is."""
    rng = np.random.default_rng(20261222)
    count = 60
    exact = {"exact decimal": (decimal_text, 1e-12)}
    rows = _rates(tmp_path, rng, count, 3, exact)
    with capsys.disabled():
        _show("3-digit elements", rows, count, exact)
    before, after, _ = rows["exact decimal"]
    assert after == 0 and before > 0


@pytest.mark.slow
@pytest.mark.parametrize("rounding", list(ROUNDINGS))
def test_rounded_network_data_and_tolerance_mode(tmp_path, capsys, rounding):
    """Element values as doubles; the coefficients typed as doubles or rounded to 10 or
    6 significant digits.  Tolerance mode must refuse fewer than the exact test, and
    every repair it makes is PR and within its tolerance (checked above).

    One rounding per test: the same 60 networks (the seed draws only the trees), so the
    three experiments, each mostly ``nearest_pr`` on the refused ones, run in parallel."""
    rng = np.random.default_rng(5)
    count = 60
    chosen = {rounding: ROUNDINGS[rounding]}
    rows = _rates(tmp_path, rng, count, None, chosen)
    with capsys.disabled():
        _show("double-valued elements", rows, count, chosen)
    before, after, tol_refused = rows[rounding]
    assert after > 0                  # rounding does break boundary cases
    assert 2 * tol_refused < after    # and the tolerance mode recovers most of them


# --------------------------------------------------------------------------- CLI helpers
def run(tmp_path, spec: dict | str, *extra, name="T"):
    p = tmp_path / f"{name}.json"
    p.write_text(spec if isinstance(spec, str) else json.dumps(spec))
    out = tmp_path / f"out_{name}"
    return main([str(p), "-o", str(out), *extra]), out


def near_cancel_texts(delta: str, swap: bool = False):
    """n = (s+1)(s+1+δ)(s+3), d = (s+1+2δ)(s+2)(s+4) (or zero and pole swapped) as exact
    decimal texts."""
    s = sp.Symbol("s")
    D = sp.Rational(delta)
    a, b = (2 * D, D) if swap else (D, 2 * D)
    n = sp.Poly(sp.expand((s + 1) * (s + 1 + a) * (s + 3)), s).all_coeffs()
    d = sp.Poly(sp.expand((s + 1 + b) * (s + 2) * (s + 4)), s).all_coeffs()
    txt = lambda c: decimal_text(Fraction(int(c.p), int(c.q)))  # noqa: E731
    return [txt(c) for c in n], [txt(c) for c in d]


# --------------------------------------------------------------------------- item 3
@pytest.mark.slow
@pytest.mark.parametrize("delta", ["1e-9", "1e-6"])
@pytest.mark.parametrize("swap", [False, True])
def test_near_cancelling_factors_are_never_malformed_input(tmp_path, capsys, delta, swap):
    n, d = near_cancel_texts(delta, swap)
    text = '{"name": "nc", "numerator": [%s], "denominator": [%s], "km": 4055}' % (
        ", ".join(n), ", ".join(d))
    rc, out = run(tmp_path, text, name="nc")
    cap = capsys.readouterr()
    assert rc in (0, 3) and "Traceback" not in cap.err and "key '" not in cap.err
    if rc == 0:
        data = json.loads((out / "synthesis.json").read_text())
        assert all(e["value"] > 0 for e in data["elements"])
        # exact input, exact engine: the network is T itself, the pair included
        assert data["residual"]["symbolic"] == 0.0
    else:
        assert cap.err.startswith("error:")
    # tolerance mode: the pair is within 1e-5 of common, cancelled, and said so
    rc, out = run(tmp_path, text, "--tolerance", "1e-5", "--force", name="nc")
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "near-common pole–zero factor" in cap.out and "cancelled" in cap.out
    tm = json.loads((out / "synthesis.json").read_text())["tolerance_mode"]
    nr = [Fraction(x) for x in tm["numerator_exact"]]
    dr = [Fraction(x) for x in tm["denominator_exact"]]
    given = [Fraction(x) for x in n], [Fraction(x) for x in d]
    assert tm["relative_coefficient_change"] == pytest.approx(my_distance(*given, nr, dr),
                                                               rel=1e-12)
    # the cancelled pair was δ apart: the coefficients move by O(δ)
    assert tm["relative_coefficient_change"] <= 10 * float(delta)
    grid = np.logspace(-3, 3, 61)
    assert tm["max_relative_response_change"] >= mp_response_gap(*given, nr, dr, grid) * (1 - 1e-9)
    assert sp.Poly([sp.Rational(c) for c in nr], sp.Symbol("s")).degree() == 3  # not reduced
    assert certify(nr, dr).reduced_numerator.__len__() == 3                       # but cancels


# --------------------------------------------------------------------------- item 2
FLOAT_BOUNDARY = {"name": "fb",     # b1 — (k1 ∥ c1 ∥ k2) in doubles: Re T < 0 near ω = 1e-8
                  "numerator": [0.20187705240871012, 12.286608338763356, 0.0, 0.0],
                  "denominator": [1.5017108261994752, 0.13443137579264838, 8.181740535132363, 0.0],
                  "km": 4055}


@pytest.mark.slow
def test_tolerance_mode_cli_reports_how_far_it_moved(tmp_path, capsys):
    rc, out = run(tmp_path, FLOAT_BOUNDARY, name="fb")
    err = capsys.readouterr().err
    assert rc == 3 and err.startswith("error:") and "Re T(jω) ≥ 0" in err and "witness: ω =" in err
    assert not out.exists() or not list(out.iterdir())
    rc, out = run(tmp_path, FLOAT_BOUNDARY, "--tolerance", "1e-9", name="fb")
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "tolerance mode:" in cap.out and "relative coefficient change" in cap.out
    data = json.loads((out / "synthesis.json").read_text())
    tm = data["tolerance_mode"]
    given = ([Fraction(str(c)) for c in FLOAT_BOUNDARY["numerator"]],
             [Fraction(str(c)) for c in FLOAT_BOUNDARY["denominator"]])
    nr = [Fraction(x) for x in tm["numerator_exact"]]
    dr = [Fraction(x) for x in tm["denominator_exact"]]
    assert certify(nr, dr).positive_real and tm["changed"]
    assert tm["relative_coefficient_change"] == pytest.approx(my_distance(*given, nr, dr), rel=1e-12)
    assert 0 < tm["relative_coefficient_change"] <= 1e-9
    lo, hi = tm["omega_range_rad_s"]
    grid = np.logspace(np.log10(lo), np.log10(hi), 50)
    assert tm["max_relative_response_change"] >= mp_response_gap(*given, nr, dr, grid) * (1 - 1e-9)
    report = (out / "report.md").read_text()
    assert "## Tolerance mode" in report and "relative coefficient change" in report
    # the network realises the repaired function: the strict symbolic check against it
    assert data["residual"]["symbolic"] <= data["residual"]["symbolic_limit"]
    # a tolerance too small to reach a PR function: still refused, with the distance
    far = {"numerator": [1, 0.1, 1], "denominator": [1, 1, 4], "km": 1}  # min Re T ≈ −0.2
    rc, _ = run(tmp_path, far, "--tolerance", "1e-3", name="far")
    err = capsys.readouterr().err
    assert rc == 3 and "no PR function within relative coefficient change 0.001" in err
    assert "nearest PR candidate found is" in err and "Re T(jω) ≥ 0" in err


def test_tolerance_must_be_a_fraction(tmp_path, capsys):
    for bad in ("0", "1.5", "x", "nan"):
        with pytest.raises(SystemExit) as exc:
            main([str(tmp_path / "x.json"), "--tolerance", bad])
        assert exc.value.code == 2
    assert "--tolerance" in capsys.readouterr().err


# --------------------------------------------------------------------------- item 1 (CLI)
def test_json_numbers_are_read_exactly(tmp_path):
    p = tmp_path / "e.json"
    p.write_text('{"numerator": [0.1, 3], "denominator": [1, 0.3], "km": 1}')
    spec = load_tjson(str(p))
    assert spec.numerator == (Fraction(1, 10), Fraction(3)) and spec.denominator[1] == Fraction(3, 10)
    assert isinstance(spec.b0, float) and spec.km == 1.0


# --------------------------------------------------------------------------- item 4
def test_absurd_b0_is_a_clear_error(tmp_path, capsys):
    spec = {"name": "big", "numerator": [1.28e7, 4.86e9, 4.66e8],
            "denominator": [2.03e4, 7.15e6, 7.35e5], "b0": 1e300, "km": 4055}
    rc, out = run(tmp_path, spec, name="big")
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error:") and "key 'b0'" in err and "too large" in err
    assert not out.exists()


def test_a_failed_self_check_exits_3_and_writes_nothing(tmp_path, capsys, monkeypatch):
    """The bench is given a value off by 1e-9 relative: far above its derived rounding
    tolerance (~1e-15 relative here), so the self-check must fail and name itself."""
    import isd.synthesis.outputs as outputs

    real = outputs.mechanical_netlist

    def off(net, title="x"):
        from circuits.writer import number_text

        text = real(net, title)
        e = net.elements[0]
        card = f".param {e.name}={number_text(e.value)} "   # circuits' exact spelling
        assert text.count(card) == 1
        return text.replace(card, f".param {e.name}={number_text(e.value * (1 + 1e-9))} ")

    monkeypatch.setattr(outputs, "mechanical_netlist", off)
    spec = {"name": "sc", "numerator": [1, 3, 1], "denominator": [1, 1, 1], "km": 4055}
    rc, out = run(tmp_path, spec, name="sc")
    err = capsys.readouterr().err
    assert rc == 3 and err.startswith("error:")
    assert "round-trip self-check failed" in err and "mechanical bench" in err
    assert not out.exists() or not list(out.iterdir())


def test_the_self_check_passes_with_room_on_the_study(tmp_path):
    from pathlib import Path

    study = Path(__file__).resolve().parents[1] / "netlists" / "study_T.json"
    out = tmp_path / "st"
    assert main([str(study), "-o", str(out)]) == 0
    r = json.loads((out / "synthesis.json").read_text())["residual"]
    assert r["symbolic"] == 0.0          # exact decimals, exact five-A1 values
    assert r["mna_mechanical_over_tolerance"] <= 1 and r["mna_mechatronic_over_tolerance"] <= 1


def test_strict_residual_limit_is_n_eps():
    from isd.synthesis.synthesise import residual_limit

    net = from_tree(Parallel((Leaf("damper", 1.0), Leaf("spring", 2.0), Leaf("inerter", 3.0))))
    assert residual_limit(net) == pytest.approx(3 * np.finfo(float).eps, rel=0.02)
    # c = 1/10 — k = 7/10 exactly: T = ck/(c s + k); the doubles 0.1 and 0.7 (each
    # within eps/2) are inside the bound, a value 10 ulps off is not
    tree = Series((Leaf("damper", 0.1), Leaf("spring", 0.7)))
    num = [Fraction(1, 10) * Fraction(7, 10)]
    den = [Fraction(1, 10), Fraction(7, 10)]
    assert round_trip_residual(from_tree(tree), num, den) <= residual_limit(from_tree(tree))
    far = Series((Leaf("damper", 0.1 * (1 + 10 * 2.0 ** -52)), Leaf("spring", 0.7)))
    assert round_trip_residual(from_tree(far), num, den) > residual_limit(from_tree(far))


# --------------------------------------------------------------------------- item 5
@pytest.mark.slow
def test_form_bott_duffin(tmp_path, capsys):
    num, den = (1, 1, 1), (1, 1, 4)          # PR, not regular (study's test case)
    r = synthesise(num, den, form="bott-duffin")
    assert r.bott_duffin_cycles == 1 and "Bott–Duffin" in r.realisation
    assert r.residual <= residual_limit(r.network)
    nn, dd = nodal_admittance(r.network)     # independent of the tree
    s = sp.Symbol("s")
    T = (s ** 2 + s + 1) / (s ** 2 + s + 4)
    w = 1j * np.logspace(-2, 2, 41)
    f = sp.lambdify(s, nn.as_expr() / dd.as_expr() - T, "numpy")
    assert np.max(np.abs(f(w))) <= 1e-14
    reg = synthesise((1, 3, 1), (1, 1, 1), form="bott-duffin")   # regular: no cycle
    assert reg.bott_duffin_cycles == 0 and "no Bott–Duffin cycle needed" in reg.realisation
    rc, _ = run(tmp_path, {"numerator": [1, 0, 1], "denominator": [1, 0], "km": 1},
                "--form", "bott-duffin", name="lossless")
    err = capsys.readouterr().err
    assert rc == 3 and err.startswith("error:") and "lossless" in err and "foster" in err
    rc, out = run(tmp_path, {"numerator": [1, 1, 1], "denominator": [1, 1, 4], "km": 1},
                  "--form", "bott-duffin", name="bd")
    assert rc == 0
    assert json.loads((out / "synthesis.json").read_text())["bott_duffin_cycles"] == 1


def test_help_shows_schema_and_forms(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    from isd.synthesis import FORMS
    for key in ("name", "numerator", "denominator", "b0", "km", "units"):
        assert f"\n    {key} " in text, key
    for unit in ("N*s/m", "kg", "H*N/m"):
        assert unit in text
    for form in ("auto", "five-A1", "first-order", "extraction", "bott-duffin", "foster1",
                 "foster2", "cauer1", "cauer2"):
        assert form in text and form in FORMS
    assert "--tolerance" in text and "Exit codes" in text


# --------------------------------------------------------------------------- item 6
BARE = __import__("re").compile(r"(?<![A-Za-z])(nan|inf)(?![A-Za-z])", __import__("re").I)


@pytest.mark.parametrize("num, den", [
    ((1, 0, 0), (1,)), ((1, 0, 2, 0, 1), (1, 1)), ((-1,), (1,)), ((1,), (1, -1)),
    ((1, 1), (1, 0, 1)), ((1, 2, 3), (1, 0, 0)), ((1, 0, 1), (1, 1)), ((-1, 0), (1,)),
    ((1e300, 1), (1, 1e-300)), ((1, 0.1, 1), (1, 1, 4)),
])
def test_certificates_print_no_nan_or_inf(num, den):
    c = certify(num, den)
    text = c.to_text() + json.dumps(c.to_dict(), ensure_ascii=False)
    assert not BARE.search(text), text
    from isd.synthesis.cli import _witness
    assert not BARE.search(_witness(c) or "")


@pytest.mark.ngspice
def test_ngspice_runs_the_exact_near_cancelling_network(tmp_path, ngspice):
    """ngspice 39's AC of the emitted deck against T(jω) evaluated at 40 digits from the
    exact coefficients (the near-cancelling pair kept): the deck realises T."""
    from analog.ngspice import run as run_ngspice

    n, d = near_cancel_texts("1e-3")   # a pair whose effect on T (~1e-3) the check resolves
    text = '{"name": "ncs", "numerator": [%s], "denominator": [%s], "km": 4055}' % (
        ", ".join(n), ", ".join(d))
    rc, out = run(tmp_path, text, name="ncs")
    assert rc == 0
    plot = run_ngspice(out / "mechanical.cir", executable=ngspice).ac
    f = np.asarray(plot["frequency"])
    with mpmath.workdps(40):
        nn = [mpmath.mpf(Fraction(c).numerator) / Fraction(c).denominator for c in n]
        dd = [mpmath.mpf(Fraction(c).numerator) / Fraction(c).denominator for c in d]
        T = np.array([complex(mpmath.polyval(nn, mpmath.mpc(0, 2 * mpmath.pi * x))
                              / mpmath.polyval(dd, mpmath.mpc(0, 2 * mpmath.pi * x))) for x in f])
    # the same criterion as the study's decks (tests/test_synth_cli.py): ngspice's printed
    # 16 digits and its own LU, far inside 1e-6
    assert np.max(np.abs(plot["i(vseat)"] - T)) <= 1e-6 * np.max(np.abs(T))
    # ... and it resolves the pair: T with the pair cancelled, (s+1)(s+3)/((s+2)(s+4)),
    # is more than 1e-5 away on the same grid
    s = 2j * np.pi * f
    cancelled = (s + 1) * (s + 3) / ((s + 2) * (s + 4))
    assert np.max(np.abs(cancelled - T)) > 1e-5 * np.max(np.abs(T))


@pytest.mark.slow
def test_an_admittance_whose_circuit_values_overflow_is_exit_3_without_traceback(tmp_path):
    """T(s) ≈ 1e-308 N·s/m: the mechatronic mapping R = Km/c overflows; refused cleanly and
    nothing is written."""
    import subprocess
    import sys
    spec = tmp_path / "t.json"
    spec.write_text('{"numerator": [1, 2], "denominator": [1e308, 1e308]}')
    r = subprocess.run([sys.executable, "-m", "isd.synth", str(spec), "-o", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 3 and "Traceback" not in r.stderr
    assert r.stderr.startswith("error:") and "R1 = km/c1 = inf overflows the float range" in r.stderr
    assert not any((tmp_path / "o").glob("*.net"))


@pytest.mark.slow
def test_foster_on_a_repeated_pole_is_refused_with_the_reason(tmp_path):
    """(s+1)²/(s²+3s+3) as foster1 expands 1/T with a double pole at s = −1: not a Foster
    function, refused (exit 3) with the reason, not a ZeroDivisionError."""
    import subprocess
    import sys
    spec = tmp_path / "t.json"
    spec.write_text('{"numerator": [1, 2, 1], "denominator": [1, 3, 3]}')
    r = subprocess.run([sys.executable, "-m", "isd.synth", str(spec), "-o", str(tmp_path / "o"),
                        "--form", "foster1"], capture_output=True, text=True)
    assert r.returncode == 3 and "repeated pole" in r.stderr and "Traceback" not in r.stderr
    ok = subprocess.run([sys.executable, "-m", "isd.synth", str(spec), "-o", str(tmp_path / "a")],
                        capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr  # the same T by the default form
