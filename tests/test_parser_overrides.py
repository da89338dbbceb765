"""Parameter overrides at parse time, and the ngspice-compatibility warning for `pi`."""
from __future__ import annotations

from pathlib import Path

import pytest

from circuits import NetlistError, parse_file, parse_string

ROOT = Path(__file__).resolve().parents[1]


def test_override_replaces_param_and_its_dependants():
    net = parse_file(ROOT / "netlists" / "seat_passive.net", params={"k1": 20e3, "C1": 900})
    assert net.param("k1") == 20e3 and net.param("c1") == 900
    assert net.element("Lk1").value == 1 / 20e3
    assert net.element("Rc1").value == 1 / 900
    # untouched parameters keep the file's values
    assert net.param("m1") == 22


def test_override_of_unknown_or_bad_value_is_an_error():
    with pytest.raises(NetlistError, match="override 'kk' is not a .param"):
        parse_file(ROOT / "netlists" / "seat_passive.net", params={"kk": 1.0})
    with pytest.raises(NetlistError, match="must be a finite number"):
        parse_string("t\n.param r=1\nR1 a 0 {r}\nV1 a 0 1\n", params={"r": float("nan")})


def test_pi_is_evaluated_but_flagged_for_ngspice():
    net = parse_string("t\n.param w={2*pi}\nR1 a 0 {pi}\nV1 a 0 1\n")
    # 2·pi is exact (a power of two times math.pi): the double nearest 2π, to the last bit
    assert net.param("w") == pytest.approx(6.283185307179586, rel=1e-15)
    lines = sorted(d.loc.line for d in net.warnings if "'pi'" in d.message)
    assert lines == [2, 3]
    assert not parse_string("t\n.param w=6.283\nR1 a 0 {w}\nV1 a 0 1\n").warnings
