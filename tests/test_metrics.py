"""Tests of lagproof.metrics (on the paper's Example 2 run: tests/paper/test_metrics_paper.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagproof.metrics import (
    chattering_index,
    residual_error,
    settling_time,
)

DT = 1e-3


@settings(max_examples=25, deadline=None)
@given(st.floats(0.2, 3.0), st.floats(0.01, 0.5))
def test_settling_time_of_exponential(rate, thr):
    t = np.arange(0, 20, DT)
    err = np.exp(-rate * t)[:, None] * np.array([1.0, -2.0])
    s = settling_time(t, err, thr)
    expected = np.log(np.array([1.0, 2.0]) / thr) / rate
    expected = np.where(expected <= t[-1], np.maximum(expected, 0), np.inf)
    np.testing.assert_allclose(s.times, expected, atol=2 * DT)


def test_settling_time_edge_cases():
    t = np.arange(0, 1, DT)
    s = settling_time(t, np.ones((t.size, 2)), 0.5)
    assert not s.all_settled and np.isinf(s.worst)
    s = settling_time(t, np.zeros(t.size), 0.5)
    assert s.all_settled and s.worst == 0.0
    with pytest.raises(ValueError, match="threshold"):
        settling_time(t, np.zeros(t.size), -1.0)
    with pytest.raises(ValueError, match="samples"):
        settling_time(t, np.zeros(3), 0.1)


def test_residual_error_window():
    t = np.linspace(0, 10, 1001)
    err = np.where(t < 9.0, 1.0, 0.1 * np.sin(50 * t))[:, None]
    r = residual_error(t, err, 0.1)
    assert r.window[0] == pytest.approx(9.0)
    assert r.worst == pytest.approx(0.1, rel=1e-3)
    assert r.rms[0] == pytest.approx(0.1 / np.sqrt(2), rel=0.05)
    with pytest.raises(ValueError, match="fraction"):
        residual_error(t, err, 0.0)


def test_chattering_index_square_wave_vs_sine():
    t = np.arange(0, 4, DT)
    A, f = 2.0, 0.5
    smooth = A * np.sin(2 * np.pi * f * t)
    square = np.sign(np.sin(2 * np.pi * 50 * t + 0.1))
    c = chattering_index(t, np.column_stack([smooth, square]), f_cut=5.0)
    # TV of A sin(2π f t) per second is 4 A f; a ±1 square wave at 50 Hz: 2 · 2 · 50
    assert c.total_variation_per_s[0] == pytest.approx(4 * A * f, rel=1e-3)
    assert c.total_variation_per_s[1] == pytest.approx(200.0, rel=0.01)
    assert c.hf_energy_share[0] < 1e-3
    assert c.hf_energy_share[1] > 0.99


def test_chattering_index_rejects_bad_input():
    t = np.arange(0, 1, DT)
    with pytest.raises(ValueError, match="uniformly"):
        chattering_index(np.sort(np.random.default_rng(0).uniform(size=50)), np.zeros(50))
    with pytest.raises(ValueError, match="Nyquist"):
        chattering_index(t, np.zeros(t.size), f_cut=600.0)
    with pytest.raises(ValueError, match="non-finite"):
        chattering_index(t, np.full(t.size, np.nan))
