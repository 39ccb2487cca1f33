"""Tests of lagproof.tolerance: comparison rules, CSV/JSON comparers, the certificate grid."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from lagproof.tolerance import EXACT, Rule, compare_csv, compare_json, grid_decimals

FLOATS = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)


def test_rule_validates():
    with pytest.raises(ValueError, match="rtol"):
        Rule("x", rtol=-1)
    with pytest.raises(ValueError, match="atol"):
        Rule("x", atol=math.inf)


@given(FLOATS)
def test_exact_rule_is_equality(x):
    assert EXACT.agree(x, x)
    assert not EXACT.agree(x, x + max(abs(x), 1.0) * 1e-9)


@given(FLOATS, st.floats(min_value=0, max_value=0.99))
def test_rule_bound_is_the_numpy_isclose_model(x, f):
    r = Rule("r", rtol=1e-6, atol=1e-9)
    d = f * r.bound(x)
    assert r.agree(x, x + d) and r.agree(x, x - d)
    assert not r.agree(x, x + 2 * r.bound(x) + 1e-6)


def test_nan_and_inf():
    r = Rule("r", rtol=1.0, atol=1.0)
    assert r.agree(math.nan, math.nan) and not r.agree(math.nan, 0.0)
    assert r.agree(math.inf, math.inf) and not r.agree(math.inf, 1e308)


def test_csv_numbers_by_column_rule_and_text_exactly():
    a = "t,x,s\n0,1.000000,ok\n1,2.0,ok\n"
    b = "t,x,s\n0,1.0000001,ok\n1,2.0,ok\n"
    loose = {"x": Rule("loose", rtol=1e-6)}
    assert compare_csv(a, b, lambda c: loose.get(c, EXACT)) == []
    (m,) = compare_csv(a, b, lambda c: EXACT)
    assert m.location == "line 2, column x" and m.committed == "1.000000"
    assert m.rebuilt == "1.0000001" and m.difference == pytest.approx(1e-7)
    assert "tolerance: exact" in str(m)
    (m,) = compare_csv(a, a.replace("1,2.0,ok", "1,2.0,bad"), lambda c: loose.get(c, EXACT))
    assert m.location == "line 3, column s" and "text" in m.tolerance
    assert compare_csv(a, a + "2,3,ok\n", lambda c: EXACT)[0].location == "rows"


def test_csv_mismatch_list_is_bounded():
    a = "x\n" + "".join(f"{k}\n" for k in range(100))
    b = "x\n" + "".join(f"{k + 1}\n" for k in range(100))
    out = compare_csv(a, b, lambda c: EXACT, limit=5)
    assert len(out) == 6 and "95 more" in out[-1].committed


def test_json_paths_types_and_numbers():
    rule = Rule("r", rtol=1e-3)
    a = {"v": [1.0, {"w": 2.0}], "s": "x", "b": True}
    assert compare_json(a, {"v": [1.0005, {"w": 2.001}], "s": "x", "b": True}, lambda p: rule) == []
    out = compare_json(a, {"v": [1.0, {"w": 2.1}], "s": "y", "b": 1}, lambda p: rule)
    assert {m.location for m in out} == {"/v[1]/w", "/s", "/b"}
    out = compare_json(a, {"v": [1.0], "s": "x", "b": True, "new": 0}, lambda p: rule)
    assert {m.location for m in out} == {"/v", "/new"}


@given(st.floats(min_value=1e-9, max_value=1e3))
def test_grid_decimals_is_the_coarsest_grid_within_the_share(t):
    d = grid_decimals(t)
    assert 10.0**-d <= 1e-2 * t * (1 + 1e-12) or d == 12
    assert d == 1 or 10.0 ** -(d - 1) > 1e-2 * t * (1 - 1e-12)


def test_grid_decimals_validates():
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="margin"):
            grid_decimals(bad)
