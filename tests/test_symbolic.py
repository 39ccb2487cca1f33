"""Tests of the exact trigonometric zero test."""

import pytest
import sympy as sp

from lagproof.symbolic import compare_matrices, trig_canonical, trig_is_zero

a, b, x = sp.symbols("a b x", real=True)


def test_identities_are_recognised():
    assert trig_is_zero(sp.sin(a) ** 2 + sp.cos(a) ** 2 - 1, [a])
    assert trig_is_zero(sp.cos(a + b) - sp.cos(a) * sp.cos(b) + sp.sin(a) * sp.sin(b), [a, b])
    assert trig_is_zero(x * sp.sin(2 * a) - 2 * x * sp.sin(a) * sp.cos(a), [a])


def test_non_identities_are_rejected():
    assert not trig_is_zero(sp.sin(a) ** 2 - 1, [a])
    assert not trig_is_zero(sp.cos(a + b) - sp.cos(a) * sp.cos(b), [a, b])
    assert not trig_is_zero(x * sp.cos(a) - sp.cos(a), [a])


def test_canonical_form_is_unique():
    e1 = sp.cos(a) ** 4
    e2 = (1 - sp.sin(a) ** 2) ** 2
    assert sp.expand(trig_canonical(e1, [a]) - trig_canonical(e2, [a])) == 0


def test_foreign_angles_are_an_error():
    with pytest.raises(ValueError, match="not in the angles"):
        trig_canonical(sp.sin(x), [a])


def test_compare_matrices_reports_residuals_and_shapes():
    res = compare_matrices(
        sp.Matrix([[sp.cos(a) ** 2, 1]]), sp.Matrix([[1 - sp.sin(a) ** 2, x]]), [a]
    )
    assert [c.equal for c in res] == [True, False]
    assert res[1].residual == 1 - x
    with pytest.raises(ValueError, match="shapes differ"):
        compare_matrices(sp.Matrix([1]), sp.Matrix([1, 2]), [a])
