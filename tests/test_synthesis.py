"""Tests for lagproof.synthesis: gain families, the margin's normalisation, maps, search, CLI."""

from __future__ import annotations

import json
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from lagproof.__main__ import load_scenario, main
from lagproof.certify import ExactProblem, check_certificate
from lagproof.lmi import Gains, maximise_margin, phi, phi_remark1
from lagproof.metrics import closed_loop_metrics
from lagproof.simulate import simulate
from lagproof.synthesis import (
    GainFamily,
    certified_margin,
    compare_closed_loop,
    controller_scale,
    margin,
    margin_map,
    rescale,
    synthesize,
)

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"


@pytest.fixture(scope="module")
def ex1():
    return load_scenario(SCEN / "example1.toml").problem


def test_scalar_family_is_remark1(ex1):
    """Remark 1's printed A, B, D are Φ of Sect. 3.1 with K1 = K2 = k (both forms)."""
    H = ex1.H_float()
    fam = GainFamily("scalar", 4, 2)
    rng = np.random.default_rng(3)
    for _ in range(3):
        k, b = rng.uniform(0.05, 0.5), rng.uniform(0.5, 3)
        X = rng.normal(size=(4, 4))
        P = X @ X.T + np.eye(4)
        g = fam.gains([k, b])
        assert np.all(k == g.K1) and np.all(k == g.K2) and np.all(k == g.K3)
        R = phi_remark1(P, H, k, b, 2)
        for form in ("derived", "printed"):
            assert np.abs(phi(P, H, g, form) - R).max() < 1e-12


def test_time_scaling_symmetry(ex1):
    """(K1, K2, β, P) -> (sK1, sK2, sβ, s²P) maps Φ to SΦS, S = diag(s^1.5 I, s^0.5 I)."""
    H = ex1.H_float()
    rng = np.random.default_rng(4)
    g = Gains(*(rng.uniform(0.05, 2, (4, 2)) for _ in range(3)))
    X = rng.normal(size=(4, 4))
    P = X @ X.T
    s = 2.7
    S = np.diag(np.r_[np.full(8, s**1.5), np.full(8, s**0.5)])
    gs = Gains(s * g.K1, s * g.K2, s * g.beta)
    lhs = phi(s**2 * P, H, gs)
    assert np.abs(lhs - S @ phi(P, H, g) @ S).max() < 1e-10 * np.abs(lhs).max()


def test_controller_scale_and_rescale(ex1):
    g = ex1.gains()
    S = g.K1 + g.K2
    assert controller_scale(g) == pytest.approx(
        float(np.exp(0.5 * (np.log(S).mean() + np.log(g.beta).mean()))), rel=1e-14
    )
    # the K1/K2 split does not change the controller (law (3) sees K1 + K2) nor σ
    split = Gains(0.3 * S, 0.7 * S, g.beta)
    assert controller_scale(split) == pytest.approx(controller_scale(g), rel=1e-14)
    r = rescale(g, 2.0)
    assert controller_scale(r) == pytest.approx(2.0, rel=1e-14)
    assert np.allclose(r.K1 / g.K1, r.beta / g.beta)
    with pytest.raises(ValueError, match="sigma"):
        rescale(g, -1.0)


def test_family_coordinates_keep_scale(ex1):
    g = ex1.gains()
    for kind in ("scalar", "per-joint"):
        fam = GainFamily(kind, 4, 2)
        c = fam.coordinates(g)
        assert controller_scale(fam.gains(c)) == pytest.approx(controller_scale(g), rel=1e-12)
    pj = GainFamily("per-joint", 4, 2)
    assert np.allclose(pj.gains(pj.coordinates(g)).K1, g.K1)
    with pytest.raises(ValueError, match="family"):
        GainFamily("diagonal", 4, 2)
    with pytest.raises(ValueError, match="positive"):
        pj.gains([1, 1, 1, 1, 1, -1])


def test_margin_matches_conic_solver(ex1):
    """The fast structured route agrees with the cvxpy/Clarabel joint-normalised margin."""
    H, g = ex1.H_float(), ex1.gains()
    t, P = margin(H, g, rtol=1e-8)
    ref = maximise_margin(H, g, normalisation="joint", lyapunov="PH")
    assert ref.status == "optimal"
    assert t == pytest.approx(ref.t, rel=1e-5)
    assert P.shape == (4, 4)


def test_certified_margin_is_a_proof(ex1):
    m, out = certified_margin(ex1)
    t, _ = margin(ex1.H_float(), ex1.gains(), rtol=1e-8)
    assert isinstance(m, Fraction) and 0 < m <= t
    assert float(m) > 0.99 * t
    assert check_certificate(out.certificate, expected=ex1).valid


def test_infeasible_gains_have_no_certified_margin(ex1):
    """β - (K1+K2)H not positive: no P exists; the margin is not proven (and t < 0)."""
    bad = ExactProblem(
        ex1.H, [[Fraction(2)] * 2] * 4, [[Fraction(2)] * 2] * 4, [[Fraction(1, 10)] * 2] * 4
    )
    m, out = certified_margin(bad)
    assert m is None
    assert out.status == "infeasible"
    assert margin(bad.H_float(), bad.gains())[0] < 0


def test_margin_map(ex1):
    H = ex1.H_float()
    fam = GainFamily("scalar", 4, 2)
    ks, bs = [0.05, 0.2, 0.4], [0.5, 2.5]
    mp = margin_map(H, fam, ("k", "beta"), ks, bs, reference=ex1.gains(), exact=True)
    assert mp.margins.shape == (2, 3)
    for k_i, k in enumerate(ks):
        for b_i, b in enumerate(bs):
            assert mp.margins[b_i, k_i] == pytest.approx(
                margin(H, fam.gains([k, b]), rtol=1e-4)[0], rel=1e-3, abs=1e-9
            )
    # exact feasibility agrees with the float sign on every point of this grid
    assert all(p.proven == p.feasible for p in mp.points())
    assert 0 < mp.feasible_share < 1  # (k = 0.4, β = 0.5) is infeasible: 0.5 - 0.8 H ⊁ 0
    c = fam.coordinates(ex1.gains())
    assert mp.reference == pytest.approx(tuple(c))
    assert mp.best().margin == mp.margins.max()
    with pytest.raises(ValueError, match="not a coordinate"):
        margin_map(H, fam, ("k", "K1[1]"), ks, bs, reference=ex1.gains())


def test_per_joint_slice(ex1):
    """A 2-D slice of the per-joint family: joint 1's K1 and beta, the others at the paper's."""
    H, g = ex1.H_float(), ex1.gains()
    fam = GainFamily("per-joint", 4, 2)
    mp = margin_map(H, fam, ("K1[1]", "beta[1]"), [0.05, 0.112], [1.0, 2.425], reference=g)
    assert mp.reference == pytest.approx((0.112, 2.425))
    # the grid point at the paper's values is the paper's margin
    assert mp.margins[1, 1] == pytest.approx(margin(H, g, rtol=1e-4)[0], rel=1e-3)
    assert mp.margins[1, 1] == pytest.approx(mp.reference_margin, rel=1e-3)
    assert mp.proven is None and mp.axes == ("K1[1]", "beta[1]")


@pytest.mark.slow
def test_synthesize_per_joint_improves_and_certifies(ex1):
    res = synthesize(ex1, "per-joint", starts=2, max_evals=60)
    assert res.proven and res.reference_certified is not None
    # the reference is a start, the scalar optimum another: the result cannot be worse
    # than either beyond the rounding of the gains to 4 significant digits
    assert float(res.certified) >= 0.99 * float(res.reference_certified)
    assert res.best_margin > res.reference_margin
    g = res.best.gains()
    assert controller_scale(g) == pytest.approx(res.scale, rel=1e-3)
    S, S0 = g.K1 + g.K2, ex1.gains().K1 + ex1.gains().K2
    assert np.all(S <= 4 * S0 * (1 + 1e-3)) and np.all(S >= S0 / 4 * (1 - 1e-3))
    chk = check_certificate(res.certificate, expected=res.best)
    assert chk.valid
    assert res.certified == min(
        res.certificate.margin_lower_bound,
        res.certificate.P_lower_bound,
        res.certificate.Q_lower_bound,
    )
    d = res.to_json()
    assert d["best"]["certified_margin"] == str(res.certified)
    assert d["reference"]["certified_margin"] == str(res.reference_certified)
    # the reference controller with its best K1/K2 split: same K1 + K2 and β
    sp = res.split_problem

    def total(p):
        return [
            [a + b for a, b in zip(r1, r2, strict=True)] for r1, r2 in zip(p.K1, p.K2, strict=True)
        ]

    assert total(sp) == total(ex1)
    assert res.split_certified is not None and res.split_certified > 0
    assert sp.beta == ex1.beta


def test_synthesize_scalar_quick(ex1):
    res = synthesize(ex1, "scalar", starts=1, max_evals=40)
    assert res.proven
    g = res.best.gains()
    assert np.all(g.K1 == g.K2)
    assert controller_scale(g) == pytest.approx(res.scale, rel=1e-3)
    with pytest.raises(ValueError, match="box"):
        synthesize(ex1, "scalar", box=1.0)
    with pytest.raises(ValueError, match="family"):
        synthesize(ex1, "other")


def test_compare_closed_loop_matches_direct_run():
    sc = load_scenario(SCEN / "example1.toml", require_gains=False)
    st = replace(sc.settings, horizon=2.0, fine_window=1.0, record_every=1)
    setup = sc.setup("3", st)
    g = sc.problem.gains()
    out = compare_closed_loop(setup, {"a": g, "b": g})
    assert out["a"] == out["b"]  # independent copies evolve identically
    law = setup.law.build(1)
    from lagproof.models import planar_arm
    from lagproof.scenario.model import ReplicaDisturbance
    from lagproof.simulate import Network

    net = Network(
        planar_arm(2).numeric(list(setup.params)),
        setup.graph,
        ReplicaDisturbance(*setup.disturbance.arrays(4)),
    )
    r = simulate(net, law, setup.leader, setup.initial, 2.0, mode="sampled", fine_window=1.0)
    direct = closed_loop_metrics(
        r.t, r.position_error, r.velocity_error, r.t_fine, r.tau_fine, np.abs(r.tau).max()
    )
    for k, v in direct.__dict__.items():
        assert out["a"].__dict__[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
    with pytest.raises(ValueError, match="candidate"):
        compare_closed_loop(setup, {"x": Gains.shared(3, [1, 1], [1, 1], [1, 1])})


def test_cli_synthesize(tmp_path, capsys, monkeypatch):
    import lagproof.synthesis as syn

    out = tmp_path / "r.json"
    real = syn.synthesize
    monkeypatch.setattr(syn, "synthesize", lambda *a, **k: real(*a, **{**k, "max_evals": 30}))
    rc = main(
        [
            "synthesize",
            str(SCEN / "example1.toml"),
            "--family",
            "scalar",
            "--starts",
            "1",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    text = capsys.readouterr().out
    assert "PROVEN" in text
    d = json.loads(out.read_text())
    assert d["format"] == "lagproof-synthesis-1" and d["family"] == "scalar"
    assert d["certificate"]["format"] == "lagproof-certificate-1"
    assert Fraction(d["best"]["certified_margin"]) > 0
    assert Fraction(d["reference"]["certified_margin"]) > 0
    # the certificate in the result re-verifies against the synthesised problem (its gains
    # are not the scenario's, so only self-consistency can be checked: said explicitly)
    cert = tmp_path / "c.json"
    cert.write_text(json.dumps(d["certificate"]))
    assert main(["certify", "--check", str(cert)]) == 1  # fail closed without --scenario
    assert main(["certify", "--check", str(cert), "--self-consistent-ok"]) == 0


def syn_solves() -> int:
    from lagproof.synthesis import margin_solves

    return margin_solves("per-joint", 4)


def test_cli_synthesize_bad_input(tmp_path, capsys, monkeypatch):
    assert main(["synthesize", str(tmp_path / "missing.toml")]) == 2
    assert "file not found" in capsys.readouterr().err
    assert main(["synthesize", str(SCEN / "example2.toml")]) == 2
    assert "[gains]" in capsys.readouterr().err
    bad = tmp_path / "b.toml"
    bad.write_text((SCEN / "example1.toml").read_text() + "\n[extra]\nx = 1\n")
    assert main(["synthesize", str(bad)]) == 2
    assert "extra" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["synthesize", str(SCEN / "example1.toml"), "--family", "nope"])
    assert e.value.code == 2
    # cost before work: the margin solves of the search are estimated first; a single
    # solve of example 1 is affordable, ~900 of them are not under a 0.01 s bound
    monkeypatch.setenv("LAGPROOF_MAX_SECONDS", "0.01")
    assert main(["synthesize", str(SCEN / "example1.toml")]) == 2
    err = capsys.readouterr().err
    assert f"({syn_solves()} margin solves)" in err and "the synthesis needs up to" in err
    monkeypatch.delenv("LAGPROOF_MAX_SECONDS")
    import lagproof.synthesis as syn

    def boom(*a, **k):
        raise RuntimeError("bug")

    monkeypatch.setattr(syn, "synthesize", boom)
    assert main(["synthesize", str(SCEN / "example1.toml"), "--out", str(tmp_path / "x.json")]) == 3
    assert "internal error" in capsys.readouterr().err


_SYNTH_SCRIPT = """
import json, sys
from lagproof.__main__ import load_scenario
from lagproof.synthesis import synthesize
prob = load_scenario(sys.argv[1]).problem
res = synthesize(prob, "per-joint", starts=2, max_evals=25)
print(json.dumps({"K1": [[str(x) for x in r] for r in res.best.K1],
                  "beta": [[str(x) for x in r] for r in res.best.beta],
                  "certified": str(res.certified), "evaluations": res.evaluations}))
"""


@pytest.mark.slow
def test_synthesis_is_the_same_under_another_blas_kernel():
    """The lattice search takes the same path under another OpenBLAS kernel and thread count:
    same gains, same certified (rational) margin, same number of solves."""
    import os
    import subprocess
    import sys

    def run(extra: dict) -> dict:
        env = {**os.environ, **extra}
        out = subprocess.run(
            [sys.executable, "-c", _SYNTH_SCRIPT, str(SCEN / "example1.toml")],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
            check=True,
        )
        return json.loads(out.stdout.strip().splitlines()[-1])

    a = run({"OPENBLAS_NUM_THREADS": "2"})
    b = run({"OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1"})
    assert a == b


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "--seed must be >= 0"),
        (["--box", "inf"], "--box must be a finite factor > 1"),
        (["--starts", "1000000000"], "use fewer --starts or --family scalar"),
    ],
)
def test_synthesize_bad_options_are_exit_2_before_work(args, message, tmp_path, capsys):
    scenario = SCEN / "example1.toml"
    out = tmp_path / "s.json"
    assert main(["synthesize", str(scenario), "--out", str(out), *args]) == 2
    assert message in capsys.readouterr().err and not out.exists()
