"""SPICE values: one table of inputs and their SI values, and the format round trip.

The oracle for every row is Python's own (correctly rounded) reading of the
decimal literal written in the table, e.g. ``66.7u`` must equal ``66.7e-6``;
ngspice 39 reads the same element values (the ``ngspice`` test).
"""
import math
import re
import subprocess

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rounding import EPS, NGSPICE_PRINT

from circuits.units import (
    ValueOverflowError,
    ValueSyntaxError,
    format_value,
    is_number,
    parse_value,
)

VALUES = [
    # every suffix, lower case
    ("1f", 1e-15), ("1p", 1e-12), ("1n", 1e-9), ("1u", 1e-6), ("1m", 1e-3), ("1k", 1e3),
    ("1meg", 1e6), ("1g", 1e9), ("1t", 1e12), ("1mil", 25.4e-6),
    # upper and mixed case (M alone is tested with its warning below)
    ("1F", 1e-15), ("1P", 1e-12), ("1N", 1e-9), ("1U", 1e-6), ("1K", 1e3), ("1MEG", 1e6),
    ("1Meg", 1e6), ("1mEg", 1e6), ("1G", 1e9), ("1T", 1e12), ("1MIL", 25.4e-6),
    ("1Mil", 25.4e-6),
    # units after the suffix (or alone) are ignored
    ("10uF", 10e-6), ("2.5kOhm", 2.5e3), ("1Hz", 1.0), ("3V", 3.0), ("1A", 1.0),
    ("4.7nH", 4.7e-9), ("1megohm", 1e6), ("1kHz", 1e3), ("5mA", 5e-3), ("2mils", 50.8e-6),
    ("15kN", 15e3), ("100s", 100.0), ("1x", 1.0),
    # the SPICE traps: F is femto, "meter" starts with m (milli), "mega" with meg
    ("1e-3F", 1e-18), ("1meter", 1e-3), ("1mega", 1e6), ("3ms", 3e-3),
    # mantissas: integers, decimals, leading/trailing point, signs
    ("0", 0.0), ("42", 42.0), ("3.14", 3.14), (".5", 0.5), ("5.", 5.0), ("-.5u", -0.5e-6),
    ("+2", 2.0), ("-2", -2.0), ("-1k", -1e3), ("+1.5meg", 1.5e6), ("66.7u", 66.7e-6),
    ("0.1", 0.1), ("007", 7.0),
    # exponents, with and without a suffix after them
    ("1e3", 1e3), ("1E3", 1e3), ("1e+3", 1e3), ("1e-3", 1e-3), ("2.5e-2", 2.5e-2),
    ("1e-3k", 1.0), ("1e3k", 1e6), ("1.e3", 1e3), (".5e1", 5.0), ("1e-3u", 1e-9),
    ("-2e2mil", -2e2 * 25.4e-6), ("1e308", 1e308),
    # scale shifts are exact: one rounding, to the double nearest the decimal
    ("0.3u", 0.3e-6), ("3.3333333333333333333333p", 3.3333333333333333333333e-12),
    ("1.7976931348623157e305k", 1.7976931348623157e308), ("1e-330meg", 1e-324),
    ("5e-324", 5e-324),
]


@pytest.mark.parametrize("text, expected", VALUES, ids=[t for t, _ in VALUES])
def test_parse_value_table(text, expected):
    value, warning = parse_value(text)
    assert value == expected
    assert math.copysign(1, value) == math.copysign(1, expected)
    assert warning is None
    assert is_number(text)


def test_mil_is_exact_decimal_product():
    """1mil = 25.4e-6 m; the product is formed in decimal, then rounded once."""
    assert parse_value("3mil")[0] == 76.2e-6
    assert parse_value("0.1mil")[0] == 2.54e-6


@pytest.mark.parametrize("text, expected", [
    ("1M", 1e-3), ("2.5M", 2.5e-3), ("1MOhm", 1e-3), ("-3M", -3e-3), ("1e3M", 1.0),
    ("10MV", 10e-3),
])
def test_upper_case_m_is_milli_with_warning(text, expected):
    value, warning = parse_value(text)
    assert value == expected
    assert warning is not None
    assert "milli" in warning and "meg" in warning and text in warning


@pytest.mark.parametrize("text", ["1m", "1meg", "1Meg", "1MEG", "1mil", "1MIL", "1mA"])
def test_no_warning_for_milli_written_lower_case_or_meg(text):
    assert parse_value(text)[1] is None


def test_warning_suggests_the_mega_spelling():
    _, warning = parse_value("4.7M")
    assert "'4.7meg'" in warning


BAD = [
    "", " ", "k", "meg", "abc", "e3", ".", "-", "+", "+-1", "--1", "1.2.3", "1e3e3", "1k2",
    "1 k", " 1", "1 ", "1,5", "1e999", "1e308k", "1e9999999999999999999meg", "-1e400",
    "1e99999999999999999999mil", "1e999999999k", "1e999999mil", "nan", "inf", "-inf", "0x10", "1_000", "1u-3", "1k.5",
    "1µ", "1µF", "\u0661", "1\u212a", "1$", "{1}", "1(", "1/2",
]


@pytest.mark.parametrize("text", BAD, ids=[repr(t) for t in BAD])
def test_bad_values_raise(text):
    with pytest.raises(ValueSyntaxError):
        parse_value(text)
    assert not is_number(text)


def test_value_syntax_error_is_a_value_error():
    assert issubclass(ValueSyntaxError, ValueError)


def test_huge_negative_exponent_underflows_to_zero():
    """As float() does: a tiny but well-formed number is zero, not an error."""
    assert parse_value("1e-9999999999999999999k")[0] == 0.0
    assert parse_value("1e-400")[0] == 0.0


@pytest.mark.parametrize("value, text", [
    (15e3, "15k"), (66.7e-6, "66.7u"), (1.3e6, "1.3meg"), (1e-3, "1m"), (100.0, "100"),
    (2.2e-12, "2.2p"), (4.7e-9, "4.7n"), (1e-15, "1f"), (3e9, "3g"), (1e12, "1t"),
    (-0.5, "-500m"), (999.0, "999"), (1000.0, "1k"),
])
def test_format_value_uses_engineering_suffixes(value, text):
    assert format_value(value) == text


@settings(max_examples=400)
@given(x=st.floats(allow_nan=False, allow_infinity=False))
def test_format_parse_round_trip_is_identity(x):
    text = format_value(x)
    value, warning = parse_value(text)
    assert value == x
    assert math.copysign(1, value) == math.copysign(1, x)  # -0.0 stays -0.0
    assert warning is None  # never emits a bare upper-case M


@settings(max_examples=200)
@given(x=st.floats(min_value=1e-15, max_value=9.99e14) | st.floats(min_value=-9.99e14,
                                                                  max_value=-1e-15))
def test_round_trip_in_engineering_range_has_suffix_or_plain_digits(x):
    text = format_value(x)
    assert "e" not in text.replace("meg", "")
    assert parse_value(text)[0] == x


# ngspice's own number reader overflows near the largest double and flushes
# denormals; everything else in the table must read the same in both programs.
_NGSPICE_RANGE = [(t, v) for t, v in VALUES if t not in ("1.7976931348623157e305k", "5e-324")]


@pytest.mark.ngspice
def test_element_values_match_ngspice(ngspice, tmp_path):
    lines = ["values"] + [f"V{k} n{k} 0 {t}" for k, (t, _) in enumerate(_NGSPICE_RANGE)]
    lines += ["R0 n0 0 1", ".control", "set numdgt=15", "op",
              "print " + " ".join(f"v(n{k})" for k in range(len(_NGSPICE_RANGE))), ".endc",
              ".end"]
    cir = tmp_path / "values.cir"
    cir.write_text("\n".join(lines) + "\n")
    out = subprocess.run([ngspice, "-b", str(cir)], capture_output=True, text=True,
                         timeout=60).stdout
    got = {int(k): float(v) for k, v in re.findall(r"v\(n(\d+)\) = (\S+)", out)}
    assert len(got) == len(_NGSPICE_RANGE), out
    # ngspice prints 16 digits of a value it accumulates digit by digit (exact up to 2^53,
    # then one rounding per digit, ≤ 7 for the longest mantissa here, and its power of 10)
    tol = NGSPICE_PRINT + 8 * EPS
    for k, (text, expected) in enumerate(_NGSPICE_RANGE):
        assert parse_value(text)[0] == pytest.approx(got[k], rel=tol, abs=1e-300), text
        assert expected == pytest.approx(got[k], rel=tol, abs=1e-300), text


@pytest.mark.parametrize("text", ["1e400", "-1e400", "1e308k", "1e999999mil", "1e9999999999t"])
def test_a_number_beyond_the_float_range_overflows(text):
    with pytest.raises(ValueOverflowError, match="overflows the float range"):
        parse_value(text)


@pytest.mark.parametrize("text", ["inf", "nan", "zz", "1e-400x!"])
def test_what_is_not_a_number_is_no_overflow(text):
    with pytest.raises(ValueSyntaxError) as info:
        parse_value(text)
    assert not isinstance(info.value, ValueOverflowError)
