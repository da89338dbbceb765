"""The public-decks bench refuses a missing record before it runs any deck."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench" / "public_decks.py"


def test_a_missing_update_record_is_refused_before_the_run(tmp_path):
    missing = tmp_path / "no-such-record.md"
    proc = subprocess.run([sys.executable, str(BENCH), "-k", "no deck has this name",
                           "--update", str(missing)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2
    assert f"--update {missing}: no such record" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert not missing.exists()


def _bench():
    """The bench module (bench/ is not a package: its directory on the path)."""
    import importlib

    sys.path.insert(0, str(BENCH.parent))
    try:
        return importlib.import_module("public_decks")
    finally:
        sys.path.remove(str(BENCH.parent))


RC_TRAN = """rc step
V1 in 0 pulse(0 1 0 1n 1n 1 2)
R1 in out 1k
C1 out 0 1n
.tran 10n 5u
.print tran v(out)
.end
"""


def test_a_transients_tight_levels_quarter_tmax_at_tight_options():
    from circuits.units import parse_value

    pd = _bench()
    levels = pd.tight_levels(RC_TRAN)
    assert [label for label, _ in levels] == [f"tmax = span/{n}" for n in pd.TIGHT_STEPS]
    tmaxes = []
    for _, text in levels:
        lines = text.splitlines()
        tran = next(ln for ln in lines if ln.lower().startswith(".tran"))
        tmaxes.append(parse_value(tran.split()[4])[0])
        # the options stand before .end (ngspice reads nothing after it)
        assert lines[lines.index(".end") - 1] == pd.TIGHT_OPTIONS
        assert lines.count(pd.TIGHT_OPTIONS) == 1
    assert abs(tmaxes[0] - 5e-6 / pd.TIGHT_STEPS[0]) <= 1e-12 * 5e-6
    for a, b in zip(tmaxes, tmaxes[1:]):
        assert abs(a / b - 4.0) < 1e-12


def test_a_decks_own_smaller_tmax_and_uic_are_kept():
    pd = _bench()
    text = pd.tight_deck("t\nR1 1 0 1\n.tran 1n 1u 0 1p uic\n.end\n", 20_000)
    assert ".tran 1n 1u 0.0 1e-12 uic" in text


@pytest.mark.parametrize("deck, kept", [
    ("dc\nV1 1 0 1\nR1 1 2 1k\nR2 2 0 1k\n.dc V1 0 1 0.1\n.print dc v(2)\n.end\n",
     ".dc V1 0 1 0.1"),
    # a .tran of a .control block is a script's, not the deck's analysis
    ("c\nR1 1 0 1\n.control\n.tran 1n 1u\n.endc\n.op\n.end\n", ".control\n.tran 1n 1u\n.endc")])
def test_a_newton_decks_tight_levels_lower_reltol_and_keep_the_analysis(deck, kept):
    pd = _bench()
    levels = pd.tight_levels(deck)
    assert [label for label, _ in levels] == ["reltol 1e-7", "reltol 1e-9"]
    assert pd.TIGHT_OPTIONS in levels[0][1] and pd.TIGHTER_OPTIONS in levels[1][1]
    for _, text in levels:
        assert kept in text


def test_the_settled_reference_of_an_rc_step_is_its_closed_form(ngspice, tmp_path):
    """Refined until two runs agree within a tenth of the tolerance, the reference is the
    exact response 1 − exp(−t/RC) of the 1 µs RC to a 1 ns ramp, well within 1e-4."""
    import numpy as np

    pd = _bench()
    src = tmp_path / "rc.cir"
    src.write_text(RC_TRAN)
    plots, how = pd.settled_reference(src, 0.0)
    assert plots is not None, how
    assert how.startswith("settled at tmax = span/")
    tran = next(p for p in plots if p.kind == "tran")
    t, v = tran.vectors["time"].real, tran.vectors["v(out)"].real
    tau, tr = 1e-6, 1e-9
    # the response to a ramp of rise time tr, then held at 1
    ramp = lambda s: np.where(s > 0, s - tau * (1 - np.exp(-np.maximum(s, 0) / tau)), 0.0)
    exact = (ramp(t) - ramp(t - tr)) / tr
    assert np.max(np.abs(v - exact)) < 1e-4


def test_the_record_counts_the_decks_whose_answer_ngspice_repeats(tmp_path):
    pd = _bench()
    rnd = pd.Deck("o/r", "0" * 40, "noise.cir")
    record = tmp_path / "record.md"
    # an older, narrower table: its row is widened, the percentages counted again
    record.write_text("# r\n\n| deck | ngspice ran | ours ran | agree | reason | agree, --method "
                      "ngspice | agree with tight ngspice |\n|---|---|---|---|---|---|---|\n"
                      "| `r:a.cir` | yes | yes | yes | fine | – | – |\n"
                      "| `r:noise.cir` | yes | yes | no | old | – | – |\n")
    out = pd.update_record(record, [pd.Outcome(rnd, True, True, False, "differs", 0.7,
                                               ngspice_repeats=False)])
    assert "| `r:a.cir` | yes | yes | yes | fine | – | – | – |" in out
    assert "| `r:noise.cir` | yes | yes | no | differs | – | – | no |" in out
    assert "agree / ngspice ran: 1/2 = 50.0 %" in out
    assert "agrees with its first): 1/1 = 100.0 %" in out


def _plot(t, y):
    import numpy as np

    from analog.rawfile import Plot
    return Plot("Transient Analysis", "tran", {"time": np.asarray(t, float),
                                               "v(1)": np.asarray(y, float)})


def test_two_runs_sampling_a_corner_at_other_points_differ_only_by_their_sampling():
    """A ramp that ends in a corner (a PULSE's rise), sampled exactly on grids of 10 and
    7 ns: read across each other by the monotone cubic they differ near the corner; time by
    time, less what the linear and cubic readings leave open there, by rounding only.  An
    offset of 2e-3 of the range elsewhere is kept, and so is an edge neither grid
    resolves (both readings agree there, and both miss it)."""
    import numpy as np

    pd = _bench()
    ramp = lambda t: np.clip((t - 0.4e-6) / 0.1e-6, 0.0, 1.0)  # noqa: E731
    ta, tb = np.linspace(0, 1e-6, 101), np.linspace(0.5e-9, 1e-6, 143)  # no common corner
    a, b = _plot(ta, ramp(ta)), _plot(tb, ramp(tb))
    _, _, raw = pd.compare([a], [b], None, 0.0, math.inf)
    _, _, net = pd.compare([a], [b], None, 0.0, math.inf, sampling=True)
    assert raw > 1e-3 and net < 1e-12
    shifted = _plot(tb, ramp(tb) + np.where(tb < 0.3e-6, 2e-3, 0.0))
    _, _, moved = pd.compare([a], [shifted], None, 0.0, math.inf, sampling=True)
    assert abs(moved - 2e-3) < 1e-4
    edge = lambda t: np.tanh((t - 0.5e-6) / 1e-9)  # noqa: E731
    _, _, missed = pd.compare([_plot(ta, edge(ta))], [_plot(tb, edge(tb))], None, 0.0,
                              math.inf, sampling=True)
    assert missed > 0.05


def test_a_tight_rawfile_beyond_the_limit_is_not_read(ngspice, tmp_path, monkeypatch):
    pd = _bench()
    src = tmp_path / "rc.cir"
    src.write_text(RC_TRAN)
    monkeypatch.setattr(pd, "TIGHT_RAW_LIMIT", 1000.0)  # bytes: any run's rawfile exceeds it
    plots, how = pd.settled_reference(src, 0.0)
    assert plots is None
    assert how.startswith("tight ngspice (tmax = span/20000): its rawfile is ")
    assert how.endswith("beyond the bench's 1e-06 GB")
    assert not list(tmp_path.glob("*.raw"))  # nothing left on disk
