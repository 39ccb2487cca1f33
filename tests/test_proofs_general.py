"""The proof steps of Theorems 1 and 2 decided for all N and n (lagproof.proofs.general).

Engine rules of the block algebra, the general verdict of every step against the
symbolic N = 2 instance, the errata residuals in exact normal form, and the numeric
corroboration on a random leader graph with N = 64 agents.  The scope kinds and claims as
the paper's ledger records them: tests/paper/test_proofs_general_paper.py.
"""

import dataclasses

import numpy as np
import pytest
import sympy as sp

from lagproof.proofs import general as G
from lagproof.proofs import theorem1_steps, theorem2_steps
from lagproof.proofs.blockalgebra import (
    Atom,
    Lemma,
    NumericEnv,
    componentwise,
    decide_identity,
    decide_shape_general,
    dims_differ,
    evaluate,
    evaluate_normal_form,
    identity,
    kron_I,
    scalar,
)
from lagproof.proofs.core import FOLLOWS, FOLLOWS_AFTER_CORRECTION

# local atoms for the engine tests (independent of the proofs' namespace)
P = Atom("P", "N", "N", symmetric=True, graph=True)
H = Atom("H", "N", "N", graph=True)
Bg = Atom("B", "N", "N", diagonal=True, graph=True)
K1 = Atom("K1", "nN", "nN", diagonal=True, positive=True)
K2 = Atom("K2", "nN", "nN", diagonal=True, positive=True)
M = Atom("M", "nN", "nN", symmetric=True, inverse="M⁻¹")
Mi = Atom("M⁻¹", "nN", "nN", symmetric=True, inverse="M")
A = Atom("A", "nN", "nN")
S = Atom("S", "nN", "nN", skew=True)
x, y, z = (Atom(v, "nN", "1") for v in ("x", "y", "z"))
Pk, Hk = kron_I(P.expr), kron_I(H.expr)
I_nN = identity("nN")


def eq(a, b) -> bool:
    return decide_identity(a, b).holds


# ---------------------------------------------------------------------------------------
# engine rules
# ---------------------------------------------------------------------------------------


def test_kronecker_rules():
    PH = P.expr * H.expr
    assert eq(kron_I(PH), Pk * Hk)  # (P⊗I)(H⊗I) = (PH)⊗I
    assert eq(kron_I(H.expr).T, kron_I(H.expr.T))  # (H⊗I)ᵀ = Hᵀ⊗I
    assert eq(kron_I(PH).T, Hk.T * Pk)  # P symmetric
    assert eq(kron_I(P.expr + 3 * H.expr), Pk + 3 * Hk)
    assert eq(kron_I(identity("N")), I_nN)
    assert not eq(Pk * Hk, Hk * Pk)  # P and H do not commute
    with pytest.raises(TypeError, match="graph-level"):
        kron_I(K1.expr)


def test_transpose_rules():
    e = K1.expr * Pk * A.expr * M.expr + Hk * S.expr
    assert eq(e.T.T, e)
    assert eq(e.T, M.expr * A.T * Pk * K1.expr - S.expr * Hk.T)
    assert eq(P.expr.T, P.expr) and eq(K1.T, K1.expr) and eq(S.T, -S.expr)
    # a scalar equals its transpose; products of scalars commute
    assert eq(x.T * A.expr * y.expr, y.T * A.T * x.expr)
    assert eq((x.T * y.expr) * (z.T * x.expr), (x.T * z.expr) * (y.T * x.expr))
    assert (z.T * S.expr * z.expr).is_zero()  # zᵀSz = 0, S skew
    assert (x.T * (A.expr - A.T) * x.expr).is_zero()
    assert not (x.T * A.expr * x.expr).is_zero()


def test_diagonal_atoms_commute_only_with_each_other():
    assert eq(K1.expr * K2.expr, K2.expr * K1.expr)
    assert eq(Pk * K2.expr * K1.expr * Hk, Pk * K1.expr * K2.expr * Hk)
    lifted_B = kron_I(Bg.expr)  # B⊗I is diagonal, so it commutes with K1
    assert eq(lifted_B * K1.expr, K1.expr * lifted_B)
    # the known non-identity: K1 does not commute with P⊗I (nor with M or H⊗I)
    comm = K1.expr * Pk - Pk * K1.expr
    assert not comm.is_zero() and len(comm) == 2
    assert not eq(K1.expr * M.expr, M.expr * K1.expr)
    assert not eq(K1.expr * Hk, Hk * K1.expr)
    # ... but does after substituting an agent-uniform scalar gain κI
    kappa = sp.Symbol("kappa", positive=True)
    assert comm.subs({K1: kappa * I_nN}).is_zero()


def test_inverse_pairs_cancel():
    assert eq(M.expr * Mi.expr, I_nN) and eq(Mi.expr * M.expr, I_nN)
    assert eq(K1.expr * M.expr * Mi.expr * K2.expr, K1.expr * K2.expr)
    assert not eq(M.expr * K1.expr * Mi.expr, K1.expr)


def test_shapes_and_validation():
    with pytest.raises(TypeError, match="shape mismatch"):
        _ = x.expr * y.expr
    with pytest.raises(TypeError, match="cannot add"):
        _ = x.expr + K1.expr
    with pytest.raises(ValueError, match="square"):
        Atom("Y", "nN", "dN", symmetric=True)
    with pytest.raises(ValueError, match="must be one of"):
        Atom("Z", "mm", "1")
    with pytest.raises(ValueError, match="both symmetric and skew"):
        Atom("Z", "nN", "nN", symmetric=True, skew=True)
    # scalar multiplication: K3 (ηᵀh) is an nN x nN matrix, never a scalar (N >= 2)
    assert (K1.expr * (x.T * y.expr)).shape == ("nN", "nN")
    assert dims_differ("nN", "1") and dims_differ("n", "nN")
    assert not dims_differ("N", "n")  # N = n = 2 is possible
    d = decide_shape_general(("nN", "nN"), ("1", "1"), "K ηᵀh")
    assert not d.holds and "every N >= 2" in d.method
    with pytest.raises(ValueError, match="agree for some sizes"):
        decide_shape_general(("N", "1"), ("n", "1"), "v")


def test_componentwise_and_lemmas():
    s = sp.Symbol("s", real=True)
    g = componentwise(x.T * K1.expr * y.expr - 2 * x.T * z.expr, {y: s})
    xk, zk = (sp.Symbol(n, real=True) for n in ("x_k", "z_k"))
    k1 = sp.Symbol("K1_kk", positive=True, real=True)
    assert sp.expand(g - (k1 * xk * s - 2 * xk * zk)) == 0
    with pytest.raises(ValueError, match="diagonal"):
        componentwise(x.T * A.expr * y.expr)
    # a residual that is a multiple of a proven lemma is decided with it, not without
    lem = Lemma("x = y", x.T * z.expr, y.T * z.expr, True, "given")
    assert not decide_identity(3 * x.T * z.expr, 3 * y.T * z.expr).holds
    d = decide_identity(3 * x.T * z.expr, 3 * y.T * z.expr, lemmas=(lem,))
    assert d.holds and d.lemmas == ("x = y (×3)",)
    with pytest.raises(ValueError, match="not proved"):
        decide_identity(x.T * z.expr, y.T * z.expr, lemmas=(dataclasses.replace(lem, holds=False),))


def _small_env(seed: int = 1, diagonal_K1: bool = True) -> NumericEnv:
    rng = np.random.default_rng(seed)
    N, n = 5, 2
    m = N * n
    vals = {
        "P": (lambda R: R + R.T)(rng.normal(size=(N, N))),
        "H": rng.normal(size=(N, N)),
        "B": np.diag(rng.uniform(1, 2, N)),
        "K1": np.diag(rng.uniform(1, 2, m)) if diagonal_K1 else rng.normal(size=(m, m)),
        "K2": np.diag(rng.uniform(1, 2, m)),
        "A": rng.normal(size=(m, m)),
        "S": (lambda R: R - R.T)(rng.normal(size=(m, m))),
        "x": rng.normal(size=m),
        "y": rng.normal(size=m),
        "z": rng.normal(size=m),
    }
    Mb = rng.normal(size=(m, m))
    vals["M"] = Mb @ Mb.T + m * np.eye(m)
    vals["M⁻¹"] = np.linalg.inv(vals["M"])
    return NumericEnv(N, n, 1, vals, {})


def test_numeric_evaluator_tests_the_rewriting():
    """The expression as built and its normal form agree numerically -- and disagree when
    an atom is declared diagonal but is not (the numeric check can fail)."""
    e = (
        x.T
        * (K2.expr * Pk * K1.expr * kron_I(Bg.expr) + M.expr * K1.expr * Mi.expr)
        * Hk.T
        * y.expr
        + (z.T * S.expr * z.expr) * (x.T * K1.expr * K2.expr * x.expr)
        + (x.T * A.expr * y.expr)
    ).ddt({x: K1.expr * y.expr, y: Hk * z.expr})
    env = _small_env()
    tree, scale = evaluate(e, env)
    nf, _ = evaluate_normal_form(e, env)
    assert abs(tree - nf) <= 1e-9 * scale
    bad = _small_env(diagonal_K1=False)  # K1 numerically not diagonal: K1K2 != K2K1
    f = x.T * K1.expr * K2.expr * y.expr - x.T * K2.expr * K1.expr * y.expr
    assert f.is_zero()
    tree, scale = evaluate(f, bad)
    assert abs(tree) > 1e-6 * evaluate(x.T * K1.expr * K2.expr * y.expr, bad)[1]


# ---------------------------------------------------------------------------------------
# the proof steps
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def instance_steps():
    return {s.id: s for s in (*theorem1_steps(2, 2), *theorem2_steps(2, 2, 2))}


@pytest.mark.slow
def test_general_verdicts_equal_instance_verdicts(instance_steps):
    from lagproof.proofs.crosscheck import cross_check

    checks = cross_check(2, 2, 2)
    assert {c.id for c in checks} == set(instance_steps)
    bad = [c for c in checks if not c.agree]
    assert not bad, bad
    for c in checks:
        if c.kind == G.GENERAL:
            assert c.general == c.instance, c.id
    # the residuals the instance identified are identified in normal form too
    for g in G.general_steps():
        if instance_steps[g.id].residual_identified:
            assert g.residual_identified, g.id
    # agreement is stated in each scope; a disagreement would be reported, not hidden
    for st in instance_steps.values():
        if G.general_step(st.id).kind == G.GENERAL:
            assert "(agrees with the instance" in st.general_scope["detail"], st.id
    st = instance_steps["thm1-eq6-line1"]
    fake = dataclasses.replace(st, printed=instance_steps["thm1-eq6-line2"].printed)
    assert "DISAGREEMENT" in G.scope_of(fake)["detail"]


def test_errata_residuals_exact():
    s = G.block_symbols()
    xi, K1e = s.xi.expr, s.K1.expr
    # eq. (6): the commuted K1 leaves exactly the commutator term
    st = G.general_step("thm1-eq6-line2")
    comm = xi.T * (s.Pk * K1e - K1e * s.Pk) * s.Hk * xi
    assert decide_identity(st.printed.residual, comm).holds and len(st.printed.residual) == 2
    assert st.verdict == FOLLOWS_AFTER_CORRECTION and st.extra["holds_for_uniform_K1"]
    assert decide_identity(G.general_step("thm1-eq10-line3").printed.residual, comm).holds
    # eq. (21): (c2 − 1) Θ̃ᵀYᵀz, zero at c2 = 1
    tt = s.theta.expr - s.theta_hat.expr
    st = G.general_step("thm2-eq21-line4")
    form = (s.c2 - 1) * tt.T * s.Y.T * s.z.expr
    assert decide_identity(st.printed.residual, form).holds and st.extra["holds_with_c2_equal_1"]
    assert decide_identity(G.general_step("thm2-eq21-identity").printed.residual, -form).holds
    # eq. (19): Q = HP + PHᵀ instead of PH + HᵀP; zero for P = pI
    st = G.general_step("thm2-eq19-line4")
    PH, HP = kron_I(s.P.expr * s.H.expr), kron_I(s.H.expr * s.P.expr)
    assert decide_identity(st.printed.residual, s.c1 * xi.T * (PH - HP) * xi).holds
    assert st.extra["holds_for_P_scalar"]
    # eq. (8), first line: (2/γ) f̃ᵀ d f̂/dt
    st = G.general_step("thm1-eq8-line1")
    ftil = s.fstar.expr - s.fhat.expr
    assert decide_identity(st.printed.residual, 2 / s.gamma * ftil.T * s.dfhat.expr).holds


def test_per_component_steps():
    st = G.general_step("thm1-eq8-inequality")
    assert st.verdict == FOLLOWS_AFTER_CORRECTION
    assert "negative value in one component" in st.printed.method
    assert G.general_step("thm1-eq10-line1").printed.lemmas  # the Hadamard lemma was needed
    assert G.general_step("rem2-smoothness").verdict == "does not follow"
    assert G.general_step("thm2-eq21-line6").verdict == FOLLOWS


@pytest.mark.slow
def test_numeric_corroboration_N64():
    """Every block statement at N = 64 (n = 3, d = 2) on a random leader graph; identities
    within 1e-9 relative to Σ|terms|, printed failures above 1e-6."""
    env = G.numeric_env()
    assert env.N == 64 and env.values["H"].shape == (64, 64)
    res = G.corroborate_numeric()
    bad = [r for r in res if not r.ok]
    assert not bad, bad
    rels = {r.relation for r in res}
    assert rels == {"==", "!=", ">=", "<"}
    failing = {
        g.id
        for g in G.general_steps()
        if g.printed is not None and not g.printed.holds and g.printed.residual is not None
    }
    witnessed = {r.step_id for r in res if r.relation in ("!=", "<")}
    assert failing <= witnessed
    assert max(r.normal_form_gap for r in res) <= G.NUMERIC_RTOL


def test_scalar_helpers():
    assert scalar(2) == 2
    assert (scalar(sp.Symbol("c")) * I_nN).shape == ("nN", "nN")
