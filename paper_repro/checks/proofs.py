"""Ledger entries for every displayed step of the proofs of Theorems 1 and 2 (issue 4).

Each step is decided by :mod:`lagproof.proofs` on concrete symbolic matrices
(N = 2 agents, n = 2 joints, d = 2 parameters); the status is computed from the
step's verdict: "follows" → reproduced, "follows after correction" →
reproduced_with_correction, "follows under unchecked assumptions" (the decidable
parts were proved, the rest is an explicit unchecked hypothesis such as Barbalat's
lemma) → not_checkable (the paper does not establish those hypotheses; the reason lists
them; "partially_reproduced" is kept for quantitative statements), "does not follow" →
refuted.  Three further entries record the numerical corroboration along RK4
trajectories of Examples 1 and 2; their status is reproduced when the printed variant
holds, reproduced_with_correction when only the corrected one does, refuted when neither.
"""

from __future__ import annotations

import numpy as np

from lagproof.lmi import phi_blocks
from lagproof.proofs import (
    FOLLOWS,
    FOLLOWS_AFTER_CORRECTION,
    NOT_FOLLOWS,
    StepCheck,
    gain_conditions,
    theorem1_steps,
    theorem2_steps,
)
from lagproof.proofs.core import FOLLOWS_UNDER_ASSUMPTIONS, NETWORK_SCOPE
from lagproof.provenance import record
from paper_repro.checks._common import sig
from paper_repro.corroboration import (
    BOUND_GAIN_READING,
    corroborate_example1,
    corroborate_example2,
)
from paper_repro.data import EXAMPLE1, EXAMPLE2, H_PRINTED
from paper_repro.examples import GAIN_READING_DEFAULT, K3_DEFAULT, example1_gains, example2_H_P
from paper_repro.ledger import Claim, Reading, verdict

NB1 = "notebooks/03_theorem1_proof.ipynb"
NB2 = "notebooks/04_theorem2_proof.ipynb"
T1 = "tests/test_proofs.py::test_theorem1_step_verdicts"
T2 = "tests/paper/test_proofs_paper.py::test_theorem2_step_verdicts"
T_ERR = "tests/paper/test_proofs_paper.py::test_errata_residuals_identified"

T_NUM1 = "tests/paper/test_corroborate_paper.py::test_example1_v2_corrected_vs_printed_coupling"
T_NUM2 = "tests/paper/test_corroborate_paper.py::test_example2_v4_corrected_vs_printed"
T_GAP = (
    "tests/paper/test_corroborate_paper.py::test_example1_pointwise_bound_corrected_vs_printed_phi"
)

#: Symbolic sizes of the checks (every entry a symbol; larger sizes are slower, not different).
SIZES = {"N": 2, "n": 2, "d": 2}


def _status(step: StepCheck) -> str:
    v = step.verdict
    if v == FOLLOWS:
        return verdict(True)
    if v == FOLLOWS_AFTER_CORRECTION:
        return verdict(True, corrected=True)
    if v == FOLLOWS_UNDER_ASSUMPTIONS:
        # the decidable parts hold, the rest rests on hypotheses the paper never establishes
        return "not_checkable"
    if v == NOT_FOLLOWS:
        return verdict(False)
    raise ValueError(f"step {step.id!r}: unknown verdict {v!r}")


def _status_pc(printed_ok: bool, corrected_ok: bool) -> str:
    """reproduced if the printed variant holds, with_correction if only the corrected one."""
    if printed_ok:
        return verdict(True)
    return verdict(bool(corrected_ok), corrected=True)


def _residual_text(step: StepCheck) -> str:
    if step.printed.holds:
        return "0"
    return step.residual_latex


def _notes(step: StepCheck) -> str:
    parts = [f"Verdict: {step.verdict} (decided by {step.method})."]
    if not step.printed.holds:
        parts.append(f"Residual of the printed line: {_residual_text(step)}.")
    if not step.printed.holds and step.corrected is not None and step.corrected.holds:
        parts.append(f"Correction: {step.correction}.")
    if step.unchecked:
        parts.append(f"Not checked (assumed): {step.unchecked}.")
    if step.notes:
        parts.append(step.notes)
    size = f"N = {SIZES['N']} agents, n = {SIZES['n']} joints" + (
        f", d = {SIZES['d']} parameters" if step.id.startswith("thm2") else ""
    )
    if step.scope == NETWORK_SCOPE:
        parts.append(f"Checked symbolically on the network with {size}.")
    else:
        parts.append(
            f"Decided on: {step.scope}".replace("network", f"the network with {size}", 1) + "."
        )
    return " ".join(parts)


def _step_claim(step: StepCheck, evidence: tuple[str, ...]) -> Claim:
    record(*step.corrections)  # what the step's derivation implements (its provenance)
    return Claim(
        id=step.id,
        paper_ref=step.paper_ref,
        statement=step.statement,
        status=_status(step),
        paper_value=step.paper_line,
        reproduced_value=step.derived_line,
        evidence=evidence,
        notes=_notes(step),
        scope=_scope(step),
        reason=_reason(step),
    )


def _reason(step: StepCheck) -> str:
    """One line: what decided the status (for unchecked hypotheses: what is missing)."""
    if step.verdict == FOLLOWS_UNDER_ASSUMPTIONS:
        text = f"not decidable from the paper: rests on {step.unchecked}"
    elif step.verdict == FOLLOWS_AFTER_CORRECTION:
        text = f"follows after the proven correction: {step.correction}"
    elif step.verdict == NOT_FOLLOWS:
        why = step.correction or step.notes
        text = "does not follow" + (f": {why}" if why else "")
    else:
        text = f"follows as printed ({step.method})"
    return " ".join(text.split())  # whole: the ledger never truncates a reason


def _scope(step: StepCheck) -> dict | None:
    """The step's scope for all N, n (from lagproof.proofs.general.attach_scopes)."""
    return dict(step.general_scope) if step.general_scope is not None else None


def _numeric_scope(example: str, what: str) -> dict:
    """Scope of a trajectory corroboration: numeric, on one example's data (N = 4, n = 2)."""
    return {
        "kind": "numeric",
        "detail": f"RK4 trajectories of {example} (N = 4 agents, n = 2 joints): {what}",
    }


def _gain_claim_extra(step: StepCheck) -> Claim:
    E = EXAMPLE2
    g = gain_conditions(*example2_H_P(), E["epsilon"], E["c1"], E["c2"])
    base = _step_claim(step, (T2, NB2))
    return Claim(
        id=base.id,
        paper_ref=base.paper_ref,
        statement=base.statement,
        status=base.status,
        paper_value={
            "c1 threshold": E["c1_threshold"],
            "c2 threshold": E["c2_threshold"],
            "condition": base.paper_value,
        },
        reproduced_value={
            "c1 threshold (Example 2)": g.c1_threshold,
            "c2 threshold (Example 2)": g.c2_threshold,
            "lambda_1(Q) for Q = HP+PH^T and PH+H^TP": g.lambda1_Q,
            "printed conditions hold (Example 2)": g.printed_conditions_hold,
            "sharp margin lambda_min(2 c1 c2 Q' - P^2)": g.sharp_margin,
            "c1 c2 must exceed": g.product_threshold,
        },
        evidence=base.evidence,
        notes=base.notes,
        scope=base.scope,
    )


def _corroboration_claims() -> list[Claim]:
    c1 = corroborate_example1("compact")
    c1p = corroborate_example1("printed")
    c12 = corroborate_example1("compact", robust="eq12")
    # the pointwise bound of (10) needs gains that differ between agents (with the default
    # per-joint gains the printed and the corrected Φ coincide): see paper_repro.corroboration
    b1 = corroborate_example1("compact", gain_reading=BOUND_GAIN_READING)
    b12 = corroborate_example1("compact", robust="eq12", gain_reading=BOUND_GAIN_READING)
    # law (3) as printed uses the bracket with b_i0 inside the sum; the proof's corrected
    # closed loop uses (H⊗I)ξ (both with the corrected adaptive law d f̂/dt = γW)
    tr1, tr1p, tr12 = c1.trace("V2"), c1p.trace("V2"), c12.trace("V2")

    def reading(name, tr):
        return Reading(
            name,
            {"V0": tr.V0, "V_end": tr.V_end, "max_increase": tr.max_increase, "tol": tr.tol},
            verdict(tr.nonincreasing),
        )

    gap_ok = all(c.gaps[0].holds for c in (b1, b12))
    gap_printed_ok = all(c.gaps[1].holds for c in (b1, b12))
    gap_readings = tuple(
        Reading(
            f"{c.law}; {g.name}", {"min_gap": g.min_gap, "max_gap": g.max_gap}, verdict(g.holds)
        )
        for c in (b1, b12)
        for g in c.gaps
    )
    return [
        Claim(
            id="thm1-eq10-bound-numeric",
            paper_ref="Sect. 3.1, eq. (10) (and (13)); A, B, D before Theorem 1; Example 1",
            statement="Along closed-loop trajectories, dV2/dt ≤ −ζᵀΦζ − ηᵀK3ρ(η) with Φ as "
            "printed (corrected: first term of A (P⊗I)K1(H⊗I)), for laws (3) and (12).",
            status=_status_pc(gap_printed_ok, gap_ok),
            paper_value="dV2/dt ≤ −ζᵀΦζ − K3ηᵀ(η∘η∘sgn η)",
            reproduced_value={
                f"{c.law}: min gap ({g.name})": g.min_gap for c in (b1, b12) for g in c.gaps
            },
            readings=gap_readings,
            evidence=(T_GAP, NB1),
            scope=_numeric_scope("Example 1", "the pointwise bound of (10) along the closed loop"),
            notes=(
                "dV2/dt is evaluated exactly from the closed-loop vector field (RK4 samples, "
                f"every 5th step, T = {b1.t_final:g} s) on Example 1 with the gains read "
                f"{BOUND_GAIN_READING!r} (the printed Kronecker product taken literally in the "
                "agent-major stacking: K1 differs between agents, so it does not commute with "
                "P⊗I). "
                "With the corrected first term of A, (P⊗I)K1(H⊗I), the gap is ≥ 0 everywhere "
                "(it equals Wᵀf* − (M⁻¹η)ᵀf); with the printed K1[(PH)⊗I] the bound is "
                "violated at some states (negative min gap), confirming thm1-eq10-line3 "
                f"numerically. Under the default reading {GAIN_READING_DEFAULT!r} (K1 = I_N ⊗ "
                "k1) both Φ coincide, so it cannot tell them apart."
            ),
        ),
        _lyapunov_numeric_claim(c1, tr1, tr12, tr1p, c1p, reading),
    ]


def _premise_margin() -> float:
    """λ_min(Φ) for the printed P and the default gain reading: Theorem 1's premise there."""
    P = np.asarray(EXAMPLE1["P"], dtype=float)
    gains = example1_gains(GAIN_READING_DEFAULT)
    return min(float(np.linalg.eigvalsh(B).min()) for B in phi_blocks(P, H_PRINTED, gains))


def _lyapunov_numeric_claim(c1, tr1, tr12, tr1p, c1p, reading) -> Claim:
    """Theorem 1's implication Φ ≻ 0 ⇒ V̇2 ≤ 0, observed along Example 1's closed loop."""
    lam = _premise_margin()
    premise = lam > 0
    computed = _status_pc(tr1p.nonincreasing, tr1.nonincreasing and tr12.nonincreasing)
    return Claim(
        id="thm1-lyapunov-numeric",
        paper_ref="Sect. 3.1, Theorem 1, eqs. (7)-(10); Example 1",
        statement="V2 of (7) is non-increasing along the closed loop of law (3) on Example "
        "1 (with d f̂/dt = γW); as printed (b_i0 inside the sum of the coupling) or, "
        "corrected, with the compact coupling (H⊗I)ξ for law (3) and law (12).",
        # Theorem 1 is an implication: a trajectory tests it only where its premise
        # holds; with the printed P and these gains Φ is indefinite
        status=computed if premise else "not_checkable",
        reason=(
            ""
            if premise
            else f"the premise fails on this instance: with the printed P and the gains "
            f"the trajectory uses, lambda_min(Phi) = {sig(lam)} < 0, so V2 decreasing "
            "here cannot test 'Phi > 0 implies dV2/dt <= 0'"
        ),
        paper_value="V2 non-increasing (V̇2 ≤ −ζᵀΦζ ≤ 0)",
        reproduced_value={
            "max one-step increase (corrected law)": tr1.max_increase,
            "tolerance": tr1.tol,
            "max one-step increase (corrected law (12))": tr12.max_increase,
            "max one-step increase (printed coupling)": tr1p.max_increase,
            "final |q_i - q0| (corrected)": list(c1.final_errors),
            "final |q_i - q0| (printed coupling)": list(c1p.final_errors),
        },
        readings=(
            reading("corrected law (3)", tr1),
            reading("corrected law (12)", tr12),
            reading("printed coupling", tr1p),
        ),
        evidence=(T_NUM1, NB1),
        scope=_numeric_scope("Example 1", "V2 non-increasing"),
        notes=(
            f"Fixed-step RK4, T = {c1.t_final:g} s, h = {c1.h:g} s, Example 1 data (K1, K2, β "
            f"read {GAIN_READING_DEFAULT!r} and K3 = {K3_DEFAULT:g} I as in the simulations, "
            "paper_repro.examples; K3 is not given by the paper). Tolerance on one-step "
            "increases = 10 × (step-halving error of V2)/steps. With the printed coupling "
            "(b_i0 inside the sum) the proof's V2 increases and agent 1 (pinned, no "
            "neighbours) loses the leader. Status: reproduced if V2 is non-increasing for "
            "the printed coupling, reproduced_with_correction if only for the compact "
            "coupling (laws (3) and (12)), refuted if for neither; not_checkable when "
            "Theorem 1's premise Phi > 0 fails for the printed P and these gains "
            f"(lambda_min(Phi) = {sig(lam)}; status had it held: {computed})."
        ),
    )


def _lyapunov_numeric_example2() -> list[Claim]:
    c2 = corroborate_example2()
    trc, trp = c2.trace("V4 corrected"), c2.trace("V4 printed")

    def reading(name, tr):
        return Reading(
            name,
            {"V0": tr.V0, "V_end": tr.V_end, "max_increase": tr.max_increase, "tol": tr.tol},
            verdict(tr.nonincreasing),
        )

    return [
        Claim(
            id="thm2-lyapunov-numeric",
            paper_ref="Sect. 3.2, Theorem 2, eqs. (20)-(21); Example 2",
            statement="V4 of (20) is non-increasing along the closed loop of law (14)+(15) on "
            "Example 2.",
            status=_status_pc(trp.nonincreasing, trc.nonincreasing),
            paper_value="V4 = V3 + (c2/2) zᵀMz + (1/2) Θ̃ᵀΞΘ̃ non-increasing",
            reproduced_value={
                "max one-step increase, corrected V4 (c2-weighted Θ̃ term)": trc.max_increase,
                "tolerance (corrected)": trc.tol,
                "max one-step increase, printed V4": trp.max_increase,
                "printed V4 at 0 and T": [trp.V0, trp.V_end],
            },
            readings=(
                reading("corrected V4", trc),
                reading(f"printed V4 (c2 = {EXAMPLE2['c2']:g})", trp),
            ),
            evidence=(T_NUM2, NB2),
            scope=_numeric_scope("Example 2", "V4 non-increasing"),
            notes=(
                f"Fixed-step RK4, T = {c2.t_final:g} s, h = {c2.h:g} s, Example 2 data. The "
                "corrected V4 (parameter term weighted by c2, law (15) unchanged) decreases at "
                "every step; the printed V4 increases because dV4/dt contains (1 − c2)zᵀYΘ̃."
            ),
        ),
    ]


def claims() -> list[Claim]:
    """One claim per checked proof step, plus the numerical Lyapunov corroborations."""
    out = []
    for step in theorem1_steps(SIZES["N"], SIZES["n"]):
        out.append(_step_claim(step, (T1, NB1) + ((T_ERR,) if step.residual_identified else ())))
    for step in theorem2_steps(SIZES["N"], SIZES["n"], SIZES["d"], example=example2_H_P()):
        if step.id == "thm2-gain-conditions":
            out.append(_gain_claim_extra(step))
            continue
        out.append(_step_claim(step, (T2, NB2) + ((T_ERR,) if step.residual_identified else ())))
    out.extend(_corroboration_claims())
    out.extend(_lyapunov_numeric_example2())
    return out
