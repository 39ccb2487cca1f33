"""Tests for lagproof.nominal beyond the simulate command (tests/test_laws.py): what a
continuous-time certificate does not cover, said beside it, with a short sampled run."""

from __future__ import annotations

from pathlib import Path

import pytest

from lagproof.__main__ import main
from lagproof.nominal import CERTIFICATE_SCOPE, sampled_check, short_settings
from lagproof.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
EX1 = ROOT / "scenarios" / "example1.toml"


def test_short_settings_keep_whole_samples_and_two_records():
    st = load_scenario(EX1, require_gains=False).settings
    s = short_settings(st, 2.0)
    assert s.horizon == 2.0 and s.fine_window == 1.0 and s.segment == 2.0
    tiny = short_settings(st, 1e-6)  # at least 2 x record_every samples
    assert tiny.horizon == pytest.approx(2 * st.record_every * st.sample_period)


def test_certify_says_the_certificate_is_for_continuous_time(tmp_path, capsys):
    assert main(["certify", str(EX1), "--out", str(tmp_path / "c.json")]) == 0
    out = capsys.readouterr().out
    assert CERTIFICATE_SCOPE in out
    assert "sampled loop (law (3), ZOH h = 0.001 s, first 2 s): finite" in out


def test_a_sampled_loop_that_blows_up_is_reported_beside_the_proof(tmp_path, capsys):
    bad = tmp_path / "blow.toml"
    bad.write_text(EX1.read_text().replace("settle_q = 0.05", "settle_q = 0.05\nstate_bound = 0.5"))
    chk = sampled_check(bad)
    assert chk.status == "diverged"
    assert "does not cover this sampling period" in chk.message and "agent" in chk.message
    assert main(["certify", str(bad), "--out", str(tmp_path / "c.json")]) == 0  # still proven
    assert "does not cover this sampling period" in capsys.readouterr().out


def test_without_simulation_sections_the_sampled_loop_is_not_checked(tmp_path):
    bare = tmp_path / "bare.toml"
    text = EX1.read_text()
    bare.write_text(text[: text.index("[arms]")])
    chk = sampled_check(bare)
    assert chk.status == "skipped" and "not checked" in chk.message


@pytest.mark.slow
def test_synthesize_says_the_scope_and_runs_the_sampled_loop(tmp_path, capsys):
    code = main(["synthesize", str(EX1), "--family", "scalar", "--out", str(tmp_path / "s.json")])
    assert code == 0
    out = capsys.readouterr().out
    assert CERTIFICATE_SCOPE in out
    assert "sampled loop (synthesised gains, law (3), ZOH h = 0.001 s, first 2 s): finite" in out


def test_no_sampled_check_skips_the_run_but_keeps_the_scope(tmp_path, capsys):
    assert main(["certify", str(EX1), "--out", str(tmp_path / "c.json"), "--no-sampled-check"]) == 0
    out = capsys.readouterr().out
    assert CERTIFICATE_SCOPE in out and "not checked (--no-sampled-check)" in out


def test_run_nominal_takes_the_scenario_itself():
    """The one scenario model runs as it is: run_nominal(Scenario) = run_nominal(its setup)."""
    from dataclasses import replace

    from lagproof.nominal import run_nominal
    from lagproof.scenario import load_scenario

    sc = load_scenario(EX1, require_gains=False)
    sc = replace(sc, settings=replace(sc.settings, horizon=0.2, record_every=10, fine_window=0.1))
    a, b = run_nominal(sc), run_nominal(sc.setup(), sc.name)
    assert a.scenario == b.scenario == sc.name and a.status == b.status
    assert a.metrics == b.metrics
