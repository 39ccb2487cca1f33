"""Every artefact under figures/ has a comparison rule in paper_repro.tolerances (one table)."""

from __future__ import annotations

from lagproof.tolerance import EXACT, Rule
from paper_repro import FIGURES
from paper_repro.tolerances import IMAGE_SUFFIXES, RULES, column_rule, ledger_rule, rule_for_file


def test_every_committed_artefact_has_a_rule():
    files = [p.name for p in FIGURES.iterdir() if p.is_file() and not p.name.startswith(".")]
    data = [f for f in files if not f.endswith(IMAGE_SUFFIXES)]
    assert data, "figures/ holds no data files"
    assert [f for f in data if rule_for_file(f) is None] == []


def test_every_rule_pattern_matches_something():
    files = [p.name for p in FIGURES.iterdir() if p.is_file()]
    import fnmatch

    assert [p for p in RULES if not fnmatch.filter(files, p)] == []


def test_every_float_rule_says_why():
    rules = [r for v in RULES.values() for r in (v.values() if isinstance(v, dict) else [v])]
    assert all(isinstance(r, Rule) and r.why for r in rules)


def test_column_and_ledger_rules():
    mc = rule_for_file("fig9_robustness_mc.csv")
    assert column_rule(mc, "settling_time").atol == 0.05
    assert column_rule(mc, "residual_q").rtol > 0
    assert column_rule(rule_for_file("fig10_margin_map.csv"), "proven") is EXACT
    assert ledger_rule("/reproduced_value/x/settling_times_worst/q<0.05").atol == 0.05
    assert ledger_rule("/reproduced_value/margin").rtol == 1e-5


def test_the_k3_sweep_has_its_own_switching_rule_and_other_claims_do_not():
    from paper_repro.tolerances import LEDGER_NUMBERS

    assert ledger_rule("readings[3]/value[0]", "ex1-k3-choice").rtol == 0.1
    assert ledger_rule("readings[3]/value[0]", "ex1-eq12-chatters") is LEDGER_NUMBERS


def test_rationals_are_exact_unless_the_inputs_were_perturbed(monkeypatch):
    from lagproof.tolerance import compare_json
    from paper_repro.perturbation import PERTURB_ENV
    from paper_repro.tolerances import PERTURBED_RATIONAL, rational_rule

    a, b = {"v": "5928/390625"}, {"v": "5927999999985921/390625000000000000"}
    monkeypatch.delenv(PERTURB_ENV, raising=False)
    assert rational_rule() is None
    assert len(compare_json(a, b, ledger_rule)) == 1
    monkeypatch.setenv(PERTURB_ENV, "1e-12")
    assert rational_rule() is PERTURBED_RATIONAL
    assert compare_json(a, b, ledger_rule, rational=rational_rule()) == []
    assert len(compare_json(a, {"v": "5929/390625"}, ledger_rule, rational=rational_rule())) == 1
    assert (
        len(compare_json({"v": "text"}, {"v": "txet"}, ledger_rule, rational=PERTURBED_RATIONAL))
        == 1
    )
