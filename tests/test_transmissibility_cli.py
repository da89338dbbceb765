"""``python -m isd.transmissibility``: bounded sweeps and clean errors (exit codes 2 and 4)."""
from __future__ import annotations

import pytest

from isd.transmissibility import MAX_POINTS, main


@pytest.mark.parametrize("args, words", [
    (["--fmax", "inf"], "finite"), (["--fmax", "1e300"], "<= 1e+06 Hz"),
    (["--fmin", "nan"], "finite"), (["--fmin", "5", "--fmax", "2"], "--fmin < --fmax"),
    (["--points", str(10 * MAX_POINTS)], f"<= {MAX_POINTS}"), (["--points", "1"], "2 <="),
])
def test_unbounded_or_invalid_sweeps_are_refused(tmp_path, capsys, args, words):
    assert main(["-o", str(tmp_path / "o"), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and words in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_an_unwritable_output_is_exit_4(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert main(["-o", str(blocker / "sub"), "--points", "20"]) == 4
    err = capsys.readouterr().err
    assert err.startswith("error: cannot create the directory") and str(blocker / "sub") in err
    assert blocker.read_text() == "not a directory"
