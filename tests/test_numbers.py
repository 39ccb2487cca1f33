"""Bounded exact number parsing (lagproof.numbers): exact values, limits named, no hang."""

from __future__ import annotations

import time
from fractions import Fraction

import pytest

from lagproof.certify import to_fraction
from lagproof.numbers import (
    MAX_DIGITS,
    MAX_EXPONENT,
    MAX_INPUT_BYTES,
    MAX_RATIONAL_DIGITS,
    JsonFloat,
    NumberLimitError,
    TomlFloat,
    load_json,
    load_toml,
    parse_exact,
)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("0.1176", Fraction(1176, 10000)),
        ("1e-13", Fraction(1, 10**13)),
        ("-2.5E+2", Fraction(-250)),
        ("1_000.5e1_0", Fraction(10005 * 10**9)),
        ("-14/125", Fraction(-14, 125)),
        ("7", Fraction(7)),
        (f"1e-{MAX_EXPONENT}", Fraction(1, 10**MAX_EXPONENT)),
        ("9" * MAX_DIGITS, Fraction(int("9" * MAX_DIGITS))),
    ],
)
def test_exact_values(text, value):
    assert parse_exact(text, "k") == value
    assert parse_exact(TomlFloat(text), "k") == value


@pytest.mark.parametrize(
    ("text", "limit"),
    [
        ("1e-999999999", "exponent beyond"),
        (f"1e{MAX_EXPONENT + 1}", "exponent beyond"),
        ("1" * (MAX_DIGITS + 1), f"limit {MAX_DIGITS}"),
        ("0." + "0" * MAX_DIGITS + "1", f"limit {MAX_DIGITS}"),
        ("1/" + "3" * (MAX_RATIONAL_DIGITS + 1), f"limit {MAX_RATIONAL_DIGITS}"),
        ("1/0", "zero denominator"),
        ("inf", "not a finite number"),
        ("nan", "not a finite number"),
        (" 1", "not a finite number"),
        ("1e99999", "exponent beyond"),
    ],
)
def test_limits_are_fast_and_named(text, limit):
    t0 = time.process_time()
    with pytest.raises(NumberLimitError, match=r"my\.key") as exc:
        parse_exact(text, "my.key")
    assert limit in str(exc.value)
    assert time.process_time() - t0 < 0.05


def test_json_float_refused_where_exact_required():
    with pytest.raises(NumberLimitError, match="exact rationals are required"):
        parse_exact(JsonFloat("0.5"), "margin", allow_float=False)
    assert parse_exact(JsonFloat("0.5"), "margin") == Fraction(1, 2)


@pytest.mark.parametrize("bad", [True, None, [1], {"a": 1}, 1.5])
def test_non_numbers_named(bad):
    with pytest.raises(ValueError, match="k:"):
        parse_exact(bad, "k")


def test_to_fraction_strings_and_decimals_bounded():
    from decimal import Decimal

    t0 = time.process_time()
    for x in ("1e-999999999", Decimal("1e-999999999")):
        with pytest.raises(ValueError, match="exponent"):
            to_fraction(x)
    assert time.process_time() - t0 < 0.05
    assert to_fraction(" 14/125 ") == Fraction(14, 125)


def test_load_toml_keeps_floats_and_bounds_ints():
    data = load_toml("x = 1e-999999999\ny = 2", "s.toml")
    assert isinstance(data["x"], TomlFloat) and data["y"] == 2
    for text, msg in [
        ("x = " + "1" * 5000, "more than"),
        ("x = 0x" + "f" * 5000, "more than"),
        ("x = " + "[" * 100 + "]" * 100, "nested deeper"),
        ("x = ", "invalid TOML"),
    ]:
        with pytest.raises(NumberLimitError, match=msg):
            load_toml(text, "s.toml")
    with pytest.raises(NumberLimitError, match="larger than the limit"):
        load_toml(b" " * (MAX_INPUT_BYTES + 1), "s.toml")
    with pytest.raises(NumberLimitError, match="UTF-8"):
        load_toml(b"\xff", "s.toml")


def test_load_json_limits():
    assert isinstance(load_json('{"a": 0.5}', "c")["a"], JsonFloat)
    for text, msg in [
        ('{"a": NaN}', "not a finite number"),
        ('{"a": 1, "a": 2}', "duplicate key"),
        ('{"a": ' + "1" * 5000 + "}", "integer of"),
        ("[" * 100000 + "]" * 100000, "nested deeper"),
        ("{", "not valid JSON"),
    ]:
        with pytest.raises(NumberLimitError, match=msg):
            load_json(text, "c")
