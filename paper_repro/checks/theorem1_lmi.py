"""Ledger checks for Theorem 1's LMI (Sect. 3.1, Remark 1) and Example 1's Φ (Sect. 4).

Φ printed versus Φ derived from V̇2 (eq. (10)), Remark 1's scalar-gain Φ, λ_min(Φ) at
the printed P under every reading of the printed gains
(:data:`paper_repro.examples.GAIN_READINGS`), the printed P's Lyapunov forms and the
best certified margin.  Every status below is computed: exact certificates/refutations
from :mod:`lagproof.certify`, float comparisons with tolerances derived from the
number of printed digits.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from flint import fmpq, fmpq_mat

# private helpers of lagproof.certify (exact rational matrices); imported once here
from lagproof.certify import (
    ExactProblem,
    certify,
    exact_lyapunov,
    exact_phi_blocks,
    exact_phi_full,
    fmpq_diag,
    fmpq_matrix,
    fmpq_to_float,
    kron_eye,
    prove_pd,
    refute,
    to_fraction,
)
from lagproof.lmi import Gains, lyapunov_matrix, maximise_margin, phi, phi_remark1
from lagproof.lmi.threshold import joint_margin_form
from lagproof.provenance import isolated, memo
from paper_repro.checks._common import NB_LMI, sig
from paper_repro.data import EXAMPLE1, H_PRINTED
from paper_repro.examples import GAIN_READING_DEFAULT, GAIN_READINGS, example1_gains
from paper_repro.ledger import Claim, Reading, verdict

__all__ = [
    "SYMMETRISATIONS",
    "VDOT_RTOL",
    "FormComparison",
    "VdotCheck",
    "claims",
    "commuting_counterexample",
    "exact_form_comparison",
    "example1_form_comparisons",
    "example1_margins",
    "example1_readings",
    "example1_unit_normalisation",
    "reading_tolerance",
    "vdot2_closed_loop",
    "vdot2_quadratic_form_check",
]

T_FORMS = "tests/test_lmi.py::test_printed_equals_derived_iff_symmetric_part_zero"
T_FORMS_EXACT = (
    "tests/paper/test_lmi_paper.py::test_printed_vs_derived_exact_and_commuting_not_necessary"
)
T_VDOT = "tests/paper/test_lmi_paper.py::test_derived_phi_is_the_vdot2_quadratic_form"
T_SYMPY = "tests/test_lmi.py::test_derived_phi_exact_identity_sympy"
T_REM1 = "tests/test_lmi.py::test_remark1_is_printed_form_with_scalar_gains"
T_READ = "tests/paper/test_certify_paper.py::test_example1_readings_statuses"
T_MARGIN = "tests/paper/test_certify_paper.py::test_example1_best_margin_certified"
T_PRINTED_P = "tests/paper/test_certify_paper.py::test_example1_printed_P_refuted_per_joint"


def reading_tolerance(gains: Gains, H: np.ndarray, b_factor: float = 0.5) -> float:
    """How far λ_min(Φ) may move because P is printed to 4 decimals, plus display rounding.

    ``|ΔP_ij| ≤ 5e-5`` gives ``||ΔP||_2 ≤ N 5e-5``; P enters Φ through
    ``sym(K1 (P⊗I)(H⊗I))`` (either order) and ``b_factor (P⊗I)`` off the diagonal, so
    ``|Δλ_min| ≤ ||ΔP||_2 (||K1||_2 ||H||_2 + b_factor)`` (Weyl).  The printed 0.0061
    itself carries ``±5e-5``.
    """
    N = gains.N
    dP = N * 5e-5
    return 5e-5 + dP * (gains.K1.max() * np.linalg.norm(H, 2) + b_factor)


# ----------------------------------------------- Φ printed vs derived (Sect. 3.1)
#: Relative tolerance for ``V̇2(ζ) = -ζᵀΦζ`` at random ζ: both sides are sums of O(10²)
#: float products of O(1) entries, so agreement to ~1e-14 is expected; 1e-9 leaves room
#: for larger N, n while a wrong form misses by O(1e-3) relative or more.  (The exact
#: identity is checked symbolically in tests/test_lmi.py.)
VDOT_RTOL = 1e-9


def vdot2_closed_loop(P, H, gains: Gains, xi: np.ndarray, r: np.ndarray) -> float:
    """V̇2 of eq. (10) evaluated directly from the closed-loop error dynamics of law (3).

    With ``K3 = 0`` and no disturbance, ``V2 = ½ξᵀ(P⊗I)ξ + ½ηᵀη`` and ``r = ξ̇ +
    K1(H⊗I)ξ``, ``η = K2(H⊗I)ξ + r``, ``ξ̈ = -βη`` (law (3)); so
    ``V̇2 = ξᵀ(P⊗I)ξ̇ + ηᵀη̇`` with ``η̇ = (K1 + K2)(H⊗I)ξ̇ + ξ̈``.  No Kronecker
    commutation is used, so this is an independent route to Φ.

    Parameters
    ----------
    P : (N, N) array
    H : (N, N) array
    gains : Gains
    xi, r : (N n,) arrays
        ζ = [ξ; r], agent-major.
    """
    n = gains.n
    Hn, Pn = np.kron(H, np.eye(n)), np.kron(P, np.eye(n))
    K1, K2, b = gains.matrix("K1"), gains.matrix("K2"), gains.matrix("beta")
    dxi = r - K1 @ Hn @ xi
    eta = K2 @ Hn @ xi + r
    ddxi = -b @ eta
    deta = (K1 + K2) @ Hn @ dxi + ddxi
    return float(xi @ Pn @ dxi + eta @ deta)


@dataclass(frozen=True)
class VdotCheck:
    """Whether ``V̇2(ζ) = -ζᵀΦζ`` at seeded random ζ (eq. (10)).

    Attributes
    ----------
    form : str
        The Φ compared (``"derived"`` or ``"printed"``).
    samples : int
    max_rel_err : float
        ``max |V̇2 + ζᵀΦζ| / max(1, |V̇2|, |ζᵀΦζ|)`` over the samples.
    holds : bool
        ``max_rel_err <= VDOT_RTOL``.
    """

    form: str
    samples: int
    max_rel_err: float
    holds: bool


def vdot2_quadratic_form_check(
    P, H, gains: Gains, form: str = "derived", seed: int = 0, samples: int = 8
) -> VdotCheck:
    """Compare :func:`vdot2_closed_loop` with ``-ζᵀΦζ`` at ``samples`` seeded random ζ."""
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    H = np.asarray(H, dtype=float)
    F = phi(P, H, gains, form)
    m = gains.N * gains.n
    rng = np.random.default_rng(seed)
    err = 0.0
    for _ in range(samples):
        z = rng.standard_normal(2 * m)
        lhs = vdot2_closed_loop(P, H, gains, z[:m], z[m:])
        rhs = -float(z @ F @ z)
        err = max(err, abs(lhs - rhs) / max(1.0, abs(lhs), abs(rhs)))
    return VdotCheck(form, samples, err, err <= VDOT_RTOL)


@dataclass(frozen=True)
class FormComparison:
    """Printed versus derived Φ of Sect. 3.1 for one (P, H, gains), decided exactly.

    Attributes
    ----------
    label : str
    shared_per_joint : bool
        All agents share each joint's gains.
    K1_joint1 : tuple of float
        Joint-1 entry of K1 per agent.
    max_abs_diff : Fraction
        Exact ``max |Φ_printed - Φ_derived|``.
    sym_part_fro : float
        Frobenius norm of ``S = sym((K1(P⊗I) - (P⊗I)K1)(H⊗I))`` (exact sum of squares,
        then one square root).
    commutator_max : Fraction
        Exact ``max |K1(P⊗I) - (P⊗I)K1|``.
    diff_is_sym_part : bool
        ``Φ_printed - Φ_derived == [[S, 0], [0, 0]]`` exactly (so the forms agree iff
        ``S = 0``; commuting is sufficient, not necessary).
    """

    label: str
    shared_per_joint: bool
    K1_joint1: tuple[float, ...]
    max_abs_diff: Fraction
    sym_part_fro: float
    commutator_max: Fraction
    diff_is_sym_part: bool


def _frac_entries(M: fmpq_mat) -> list[Fraction]:
    return [Fraction(int(x.p), int(x.q)) for row in M.tolist() for x in row]


def exact_form_comparison(P, H, gains: Gains, label: str = "") -> FormComparison:
    """Decide exactly where Φ_printed and Φ_derived (Sect. 3.1, eq. (10)) differ.

    The two differ only in A's first term, ``K1((PH)⊗I) = K1(P⊗I)(H⊗I)`` printed versus
    ``(P⊗I)K1(H⊗I)`` from V̇1 (eq. (6)); after symmetrisation the difference is
    ``S = sym((K1(P⊗I) - (P⊗I)K1)(H⊗I))`` in the (ξ, ξ) block.
    """
    pp = ExactProblem.from_floats(H, gains, "printed", lyapunov=None)
    pd = ExactProblem.from_floats(H, gains, "derived", lyapunov=None)
    R = tuple(tuple(to_fraction(x) for x in row) for row in np.asarray(P).tolist())
    D = exact_phi_full(pp, R) - exact_phi_full(pd, R)
    n, m = pp.n, pp.N * pp.n
    K1 = fmpq_diag([x for row in pp.K1 for x in row])
    Pn, Hn = kron_eye(R, n), kron_eye(pp.H, n)
    C = K1 * Pn - Pn * K1
    X = C * Hn
    S = (X + X.transpose()) * fmpq(1, 2)
    Z = fmpq_mat(m, m)
    expected = fmpq_mat(
        [list(a) + list(b) for a, b in zip(S.tolist(), Z.tolist(), strict=True)]
        + [[fmpq(0)] * (2 * m) for _ in range(m)]
    )
    s_entries = _frac_entries(S)
    return FormComparison(
        label=label,
        shared_per_joint=bool(gains.shared_per_joint),
        K1_joint1=tuple(float(x) for x in gains.K1[:, 0]),
        max_abs_diff=max(abs(x) for x in _frac_entries(D)),
        sym_part_fro=math.sqrt(float(sum(x * x for x in s_entries))),
        commutator_max=max(abs(x) for x in _frac_entries(C)),
        diff_is_sym_part=bool(expected == D),
    )


@memo
def example1_form_comparisons() -> tuple[FormComparison, ...]:
    """:func:`exact_form_comparison` at Example 1's printed P and H for every gain reading."""
    return tuple(
        exact_form_comparison(EXAMPLE1["P"], H_PRINTED, example1_gains(k), k) for k in GAIN_READINGS
    )


@memo
def commuting_counterexample() -> FormComparison:
    """``H = I``, per-agent K1, non-diagonal P: K1 does not commute with P⊗I, yet Φs agree.

    With ``H = I`` the difference ``K1(P⊗I) - (P⊗I)K1`` is antisymmetric (K1 diagonal,
    P symmetric), so its symmetric part vanishes: commuting is not necessary.
    """
    N, n = 3, 2
    gains = Gains(
        np.array([[1.0, 0.5], [2.0, 0.25], [3.0, 1.5]]),
        np.full((N, n), 0.5),
        np.full((N, n), 2.0),
    )
    P = np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 1.0], [0.0, 1.0, 2.0]])
    return exact_form_comparison(P, np.eye(N), gains, "H = I, per-agent K1, tridiagonal P")


SYMMETRISATIONS = ("as-printed", "B-not-halved", "unsymmetrised-eig")


def _variant_exact(problem: ExactProblem, P, variant: str):
    """Exact Φ for a symmetric variant (off-diagonal blocks doubled for B-not-halved)."""
    F = exact_phi_full(problem, P)
    if variant == "as-printed":
        return F
    rows = F.tolist()
    m = len(rows) // 2
    return fmpq_mat(
        [
            [x * 2 if (i < m) != (j < m) else x for j, x in enumerate(row)]
            for i, row in enumerate(rows)
        ]
    )


def _unsym_phi(P, H, gains: Gains, form: str) -> np.ndarray:
    """[[A, B/2], [Bᵀ/2, D]] without symmetrising A and D (a plausible MATLAB slip)."""
    N, n = gains.N, gains.n
    In = np.eye(n)
    F = phi(P, H, gains, form)  # its off-diagonal blocks are B/2 and B^T/2
    Hn, Pn = np.kron(H, In), np.kron(P, In)
    K1, K2, b = gains.matrix("K1"), gains.matrix("K2"), gains.matrix("beta")
    S = K1 + K2
    first = Pn @ K1 @ Hn if form == "derived" else K1 @ np.kron(P @ H, In)
    A = first + Hn.T @ K2 @ S @ Hn @ K1 @ Hn + Hn.T @ K2 @ b @ K2 @ Hn
    D = b - S @ Hn
    m = N * n
    return np.block([[A, F[:m, m:]], [F[m:, :m], D]])


@memo
def example1_readings() -> tuple[Reading, ...]:
    """λ_min(Φ) at the printed P under every reading, each certified or refuted exactly."""
    P_exact = [[to_fraction(x) for x in row] for row in EXAMPLE1["P"]]
    P = EXAMPLE1["P"]
    target = EXAMPLE1["lambda_min_Phi"]
    out = []
    for gain_reading in GAIN_READINGS:
        gains = example1_gains(gain_reading)
        for hname, H in (("H", H_PRINTED), ("H^T", H_PRINTED.T)):
            for form in ("printed", "derived"):
                prob = ExactProblem.from_floats(H, gains, form, lyapunov=None)
                for sym in SYMMETRISATIONS:
                    name = f"{gain_reading} | {hname} | Phi {form} | {sym}"
                    if sym == "unsymmetrised-eig":
                        lam = float(np.linalg.eigvals(_unsym_phi(P, H, gains, form)).real.min())
                        tol = reading_tolerance(gains, H)
                        match = abs(lam - target) <= tol
                        value = {"lambda_min": sig(lam), "printed_P": "n/a (not symmetric)"}
                        out.append(
                            Reading(
                                name,
                                value,
                                verdict(match, partial=False) if match else "not_reproduced",
                            )
                        )
                        continue
                    M = _variant_exact(prob, P_exact, sym)
                    proof = prove_pd(M, 0, "ldl")
                    if proof.proven:
                        lam_f = _lam_exact_float(M)
                        fate = "certified"
                    else:
                        ref = refute(M)
                        lam_f = _lam_exact_float(M)
                        fate = f"refuted (zeta^T Phi zeta = {sig(float(ref.value), 4)})"
                    tol = reading_tolerance(gains, H, 1.0 if sym == "B-not-halved" else 0.5)
                    match = abs(lam_f - target) <= tol
                    if not proof.proven:
                        status = "refuted"
                    elif match:
                        status = "reproduced"
                    else:
                        status = "partially_reproduced"
                    out.append(Reading(name, {"lambda_min": sig(lam_f), "printed_P": fate}, status))
    # one joint at a time (n = 1 with that joint's gains): Φ's diagonal blocks
    gains = example1_gains("per-joint")
    prob = ExactProblem.from_floats(H_PRINTED, gains, "derived", lyapunov=None)
    for j, M in enumerate(exact_phi_blocks(prob, P_exact)):
        lam_f = _lam_exact_float(M)
        ok = prove_pd(M, 0, "ldl").proven
        fate = (
            "certified" if ok else f"refuted (zeta^T Phi zeta = {sig(float(refute(M).value), 4)})"
        )
        match = abs(lam_f - target) <= reading_tolerance(gains, H_PRINTED)
        status = "refuted" if not ok else ("reproduced" if match else "partially_reproduced")
        out.append(
            Reading(
                f"per-joint | H | joint {j + 1} block only (n = 1)",
                {"lambda_min": sig(lam_f), "printed_P": fate},
                status,
            )
        )
    return tuple(out)


def _lam_exact_float(M) -> float:
    return float(np.linalg.eigvalsh(fmpq_to_float(M)).min())


def example1_margins() -> dict[str, dict]:
    """Best margin per gain reading (joint normalisation, with PH + HᵀP ≻ 0), certified exactly."""
    return {g: _margin_of(g) for g in GAIN_READINGS}


@memo
def _margin_of(gain_reading: str) -> dict:
    """:func:`example1_margins` for one gain reading (charged with what that reading used)."""
    out = {}
    for reading in (gain_reading,):
        gains = example1_gains(reading)
        res = maximise_margin(H_PRINTED, gains, form="derived", lyapunov="PH")
        prob = ExactProblem.from_floats(H_PRINTED, gains, "derived", "PH")
        cert = certify(prob, res.P, decimals=8)
        c = cert.certificate if cert.proven else None
        Pr = None if c is None else np.array([[float(x) for x in r] for r in c.P])
        out[reading] = {
            "t_solver": res.t,
            "solver": res.solver,
            "fallback": res.fallback,
            "proven": cert.proven,
            "margin_lower_bound": None if c is None else float(c.margin_lower_bound),
            "P_lower_bound": None if c is None else float(c.P_lower_bound),
            "Q_lower_bound": None if c is None else float(c.Q_lower_bound),
            # float spectra at the certified (rounded, rational) P: what the bounds bound
            "lambda_min_phi": None
            if Pr is None
            else float(np.linalg.eigvalsh(phi(Pr, H_PRINTED, gains, "derived")).min()),
            "lambda_min_P": None if Pr is None else float(np.linalg.eigvalsh(Pr).min()),
            # the joint margin's extra constraint (Theorem 1 needs Φ and P only)
            "lambda_min_Q": None
            if Pr is None
            else float(np.linalg.eigvalsh(joint_margin_form(Pr, H_PRINTED, "PH")).min()),
        }
    return out[gain_reading]


@memo
def example1_unit_normalisation() -> dict:
    """Margin LMI with ``P ⪰ I`` (per-joint gains): float solver evidence that it fails."""
    res = maximise_margin(
        H_PRINTED, example1_gains("per-joint"), form="derived", lyapunov="PH", normalisation="unit"
    )
    return {"status": res.status, "feasible": res.feasible, "t": res.t, "solver": res.solver}


# ----------------------------------------------------------------- claims
@memo
def _phi_forms() -> dict:
    """Printed vs derived Φ at Example 1's P for every gain reading (exact and at random ζ)."""
    P = EXAMPLE1["P"]
    comps = {c.label: c for c in example1_form_comparisons()}
    cex = commuting_counterexample()
    # which Φ is V̇2's quadratic form (eq. (10)), from the closed-loop dynamics of law (3)
    vdot = {
        (k, form): vdot2_quadratic_form_check(P, H_PRINTED, example1_gains(k), form)
        for k in GAIN_READINGS
        for form in ("derived", "printed")
    }
    return {"comps": comps, "cex": cex, "vdot": vdot}


def _claim_thm1_phi_printed_vs_derived() -> Claim:
    f = _phi_forms()
    comps, cex, vdot = f["comps"], f["cex"], f["vdot"]
    # Φ_printed - Φ_derived is exactly [[S, 0], [0, 0]] in every case, so "Φs agree" is
    # decided by S = 0; the counterexample shows S = 0 without K1 commuting with P⊗I
    diff_is_S = all(c.diff_is_sym_part for c in (*comps.values(), cex))
    cex_shows = cex.commutator_max > 0 and cex.max_abs_diff == 0
    agree_shared = comps["per-joint"].max_abs_diff == 0
    differ_literal = comps["per-agent-pairs"].max_abs_diff > 0
    derived_is_vdot = all(v.holds for (_, f), v in vdot.items() if f == "derived")
    printed_fails = [k for (k, f), v in vdot.items() if f == "printed" and not v.holds]
    comm = ", ".join(
        f"{c.label}: ||S||_F = {sig(c.sym_part_fro, 4)}, max|Δ| = {sig(float(c.max_abs_diff), 4)}"
        for c in comps.values()
    )
    return Claim(
        id="thm1-phi-printed-vs-derived",
        paper_ref="Sect. 3.1 (A, B, D, Φ), eqs. (6), (10)",
        statement=(
            "The printed A, B, D give the quadratic form of V̇2 in eq. (10): "
            "V̇2 = -zeta^T Φ zeta - K3 eta^T(eta∘eta∘sgn eta)."
        ),
        status=verdict(
            derived_is_vdot and diff_is_S and cex_shows and agree_shared and differ_literal,
            corrected=True,
        ),
        paper_value="A = K1[(PH)⊗I_n] + ...",
        reproduced_value={
            "V̇2 = -ζᵀΦ_derived ζ at 8 seeded ζ, every gain reading": derived_is_vdot,
            "gain readings where V̇2 != -ζᵀΦ_printed ζ": printed_fails,
            "exact max|Φ_printed - Φ_derived| per gain reading": {
                c.label: str(c.max_abs_diff) for c in comps.values()
            },
            "||S||_F per gain reading": {c.label: sig(c.sym_part_fro, 6) for c in comps.values()},
            "Φ_printed - Φ_derived = [[S, 0], [0, 0]] exactly": diff_is_S,
            "counterexample (H = I): max|[K1, P⊗I]|, max|Δ|": [
                str(cex.commutator_max),
                str(cex.max_abs_diff),
            ],
        },
        evidence=(T_FORMS, T_FORMS_EXACT, T_VDOT, T_SYMPY, NB_LMI),
        reason="only A's first term is misprinted: V̇1 of eq. (6) gives (P⊗I)K1(H⊗I), not "
        "K1((PH)⊗I); the two agree iff K1 commutes with P⊗I (e.g. gains shared per joint)",
        notes=(
            "V̇2 evaluated from the closed-loop error dynamics of law (3) (K3 = 0, f = 0) "
            "at 8 seeded random ζ agrees with -ζᵀΦζ for the derived Φ under every gain reading "
            f"(relative tolerance {VDOT_RTOL:g}: {derived_is_vdot}); the printed Φ misses "
            f"it for {printed_fails or 'no gain reading'}. Only A's first term differs: V̇1 "
            "(eq. (6)) gives (P⊗I)K1(H⊗I), printed K1((PH)⊗I). Correction (proven): the "
            "first term of A is (P⊗I)K1(H⊗I). Exactly, "
            "Φ_printed - Φ_derived = [[S, 0], [0, 0]] with S = sym((K1(P⊗I) - (P⊗I)K1)"
            f"(H⊗I)) ({diff_is_S}), so the forms agree iff S = 0. Commuting K1 with P⊗I "
            "(shared per-joint gains, or diagonal P) is sufficient, not necessary: for "
            f"{cex.label} the commutator has max entry {cex.commutator_max} but "
            f"max|Δ| = {cex.max_abs_diff}. Example 1 at the printed P: {comm}. B and D "
            "are exactly right. With any diagonal gains Φ splits by a permutation into n "
            "blocks of size 2N sharing P."
        ),
    )


def _claim_remark1_scalar_phi() -> Claim:
    P = EXAMPLE1["P"]
    k, b = 0.3, 2.0
    rem = float(
        np.abs(
            phi_remark1(P, H_PRINTED, k, b, 2)
            - phi(P, H_PRINTED, Gains.shared(4, [k, k], [k, k], [b, b]), "printed")
        ).max()
    )
    return Claim(
        id="remark1-scalar-phi",
        paper_ref="Remark 1 (scalar gains K1 = K2 = K3 = k, scalar β)",
        statement="Remark 1's A, B, D are Sect. 3.1's with scalar gains.",
        status=verdict(rem < 1e-12),
        paper_value="A = k(PH)⊗I + 2k^3(H^T H^2)⊗I + k^2 β (H^T H)⊗I, ...",
        reproduced_value={"max|Φ_remark1 - Φ_sect3.1| < 1e-12": rem < 1e-12},
        evidence=(T_REM1,),
        notes=(
            "Float comparison at Example 1's P with k = 0.3, β = 2 (round-off only). "
            "Scalar gains commute with everything, so Remark 1 is also the derived Φ."
        ),
    )


def _claim_ex1_lambda_min_phi() -> Claim:
    target = EXAMPLE1["lambda_min_Phi"]
    readings = example1_readings()
    stated = next(r for r in readings if r.name == "per-agent-pairs | H | Phi printed | as-printed")
    intended = next(r for r in readings if r.name == "per-joint | H | Phi derived | as-printed")
    repro = [r.name for r in readings if r.status == "reproduced"]
    joint1 = next(r for r in readings if r.name.startswith("per-joint | H | joint 1 block"))
    joint2 = next(r for r in readings if r.name.startswith("per-joint | H | joint 2 block"))
    tol_joint = reading_tolerance(example1_gains("per-joint"), H_PRINTED)
    j1_dist = abs(joint1.value["lambda_min"] - target)
    nearest = min(readings, key=lambda r: abs(r.value["lambda_min"] - target))
    return Claim(
        id="ex1-lambda-min-phi",
        paper_ref="Sect. 4, Example 1 (λ1(Φ) = 0.0061 with the printed gains and P)",
        statement=(
            "With the printed gains and P, the smallest eigenvalue of Φ is 0.0061 > 0, so "
            "Theorem 1 applies."
        ),
        # the printed value under the paper's stated conventions: reproduced when within the
        # rounding tolerance; otherwise not reproduced (another reading gives 0.0061, so the
        # difference is not a proof that the printed value is false)
        status="reproduced" if stated.status == "reproduced" else "not_reproduced",
        reason=f"λ_min = {stated.value['lambda_min']} under the stated conventions, "
        f"{intended.value['lambda_min']} with per-joint gains; 0.0061 only under "
        f"{', '.join(repro) or 'no reading'}",
        paper_value=target,
        reproduced_value={
            "stated conventions (agent-major, printed Φ)": stated.value,
            "per-joint gains (derived = printed Φ)": intended.value,
            "readings reproducing 0.0061": repro,
        },
        readings=readings,
        evidence=(T_READ, T_PRINTED_P, NB_LMI),
        notes=(
            "Under the paper's stated conventions (ξ agent-major, K1 = 0.08(diag(1.4,0.76)"
            "⊗I4) taken literally, printed Φ) λ_min = "
            f"{stated.value['lambda_min']} ({stated.value['printed_P']}). With per-joint "
            "gains shared by all agents (the physically natural reading, where printed and "
            f"derived Φ coincide) λ_min = {intended.value['lambda_min']}: the printed P "
            f"is {intended.value['printed_P']}. Reading(s) within the rounding tolerance "
            f"of 0.0061: {repro or 'none'}; nearest: {nearest.name} = "
            f"{nearest.value['lambda_min']}. Tolerance = 5e-5 + N·5e-5·(||K1|| ||H|| + "
            f"1/2) = {sig(tol_joint, 3)} (per-joint) "
            "from the 4-digit P. With per-joint gains, the joint-1 block alone gives "
            f"{joint1.value['lambda_min']} ({joint1.value['printed_P']}; "
            f"|λ - 0.0061| = {sig(j1_dist, 3)} "
            f"{'<=' if j1_dist <= tol_joint else '>'} tolerance "
            f"{sig(tol_joint, 3)}) while the joint-2 block gives "
            f"{joint2.value['lambda_min']} ({joint2.value['printed_P']}); the full Φ is "
            "decided by the worse block."
        ),
    )


def _claim_ex1_printed_p_lyapunov() -> Claim:
    P = EXAMPLE1["P"]
    # P, HP + PH^T, PH + H^T P for the printed P (exact)
    prob = ExactProblem.from_floats(H_PRINTED, example1_gains(), "derived", "PH")
    Pex = [[to_fraction(x) for x in row] for row in P]
    p_ok = prove_pd(fmpq_matrix(Pex), 0, "ldl").proven
    qs = {}
    for which in ("HP", "PH"):
        pr = ExactProblem(prob.H, prob.K1, prob.K2, prob.beta, "derived", which)
        # the sentence's Q is Sect. 2's HP + PHᵀ; the other form is reported, not used
        with isolated() if which == "PH" else contextlib.nullcontext():
            qs[which] = (
                prove_pd(exact_lyapunov(pr, Pex), 0, "ldl").proven,
                sig(float(np.linalg.eigvalsh(lyapunov_matrix(P, H_PRINTED, which)).min())),
            )
    lyap_text = "; ".join(
        f"{name} ≻ 0 {'proven' if ok else 'NOT proven'}"
        for name, ok in (("P", p_ok), ("HP + PH^T", qs["HP"][0]), ("PH + H^T P", qs["PH"][0]))
    )
    return Claim(
        id="ex1-printed-p-lyapunov",
        paper_ref="Sect. 4, Example 1 ('Φ > 0 and Q > 0'), Sect. 2",
        statement="The printed P is positive definite and Q = HP + PHᵀ > 0 (Sect. 2's form; "
        "the proofs' PH + HᵀP reported beside it).",
        status=verdict(p_ok and qs["HP"][0]),
        paper_value="P > 0, Q > 0",
        reproduced_value={
            "lambda_min(P)": sig(float(np.linalg.eigvalsh(P).min())),
            "lambda_min(HP+PH^T)": qs["HP"][1],
            "lambda_min(PH+H^T P)": qs["PH"][1],
        },
        evidence=(T_PRINTED_P, NB_LMI),
        notes=f"Exact LDL^T pivots of the printed decimals: {lyap_text}.",
    )


def _claim_ex1_phi_feasible_best_margin() -> Claim:
    # decided on the default reading (printed Φ = derived Φ there); the other readings are
    # reported beside it and charged to nobody (their derived Φ is a correction)
    default = _margin_of(GAIN_READING_DEFAULT)
    with isolated():
        margins = example1_margins()
    solvers = sorted(
        {v["solver"] + (f" ({v['fallback']})" if v["fallback"] else "") for v in margins.values()}
    )
    unit = example1_unit_normalisation()
    unit_text = (
        f"with P ⪰ I instead, the solver ({unit['solver']}, status {unit['status']}) reports "
        f"max t = {sig(unit['t'], 3) if unit['t'] is not None else None}, i.e. "
        + ("feasible" if unit["feasible"] else "no P ⪰ I with Φ(P) ≻ 0")
        + " (float solver evidence only, not an exact infeasibility proof)"
    )
    return Claim(
        id="ex1-phi-feasible-best-margin",
        paper_ref="Sect. 4, Example 1 ('there exists feasible solution P ... Φ > 0')",
        statement="With the printed gains, Theorem 1's LMI Φ(P) > 0 with P > 0 is feasible "
        f"(decided under the default reading {GAIN_READING_DEFAULT!r}; the other readings "
        "reported).",
        status=verdict(default["proven"]),
        paper_value="feasible",
        reproduced_value={
            k: {
                "margin_lower_bound": None
                if v["margin_lower_bound"] is None
                else sig(v["margin_lower_bound"], 4),
                "certified": v["proven"],
            }
            for k, v in margins.items()
        },
        evidence=(T_MARGIN, NB_LMI),
        notes=(
            "Maximum of t with Φ(P) ⪰ tI, P ⪰ tI, PH + H^T P ⪰ tI (derived Φ; solver: "
            f"{', '.join(solvers)}), the returned P rounded to 8 decimals and certified "
            "exactly (LDL^T pivots of Φ - t I); certified under "
            f"{[k for k, v in margins.items() if v['proven']]}, not under "
            f"{[k for k, v in margins.items() if not v['proven']] or 'none'}. "
            "Normalisation 'joint': Φ is affine but not homogeneous in P (the ½η^Tη part "
            f"of V2 has a fixed weight), so no scale of P is imposed; {unit_text}. "
            "Margins rounded to 4 significant digits (solver accuracy)."
        ),
    )


#: One function per claim, in ledger order.
CLAIMS = (
    _claim_thm1_phi_printed_vs_derived,
    _claim_remark1_scalar_phi,
    _claim_ex1_lambda_min_phi,
    _claim_ex1_printed_p_lyapunov,
    _claim_ex1_phi_feasible_best_margin,
)


def claims() -> list[Claim]:
    """Theorem 1's Φ (Sect. 3.1, Remark 1) and Example 1's LMI, with computed statuses."""
    return [make() for make in CLAIMS]
