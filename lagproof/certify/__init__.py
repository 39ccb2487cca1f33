"""Exact certificates and refutations for Theorem 1's LMI (Sect. 3.1) and the Lyapunov conditions.

A floating-point solver status never proves anything.  Here a candidate ``P`` is
rounded to rationals, ``Φ(P)`` is rebuilt in exact rational arithmetic
(python-flint ``fmpq_mat``) from rational gains and ``H``, and positive definiteness is
*proven* in one of two ways:

``"ldl"``
    Fraction-free LU (Bareiss, ``fmpz_mat.fflu``) of the integer-scaled matrix gives
    the leading principal minors exactly; the LDLᵀ pivots are their ratios, and
    all pivots positive ⇔ positive definite (Sylvester).  Exact but O(n³) big-integer
    operations, so used for blocks up to :data:`LDL_MAX_SIZE`.
``"residual"``
    For ``M - sI`` with a rational shift ``s``, a floating-point Cholesky factor ``L``
    is rounded to dyadic rationals and the residual ``E = M - sI - LLᵀ`` is computed
    exactly (integer matrix product).  Since ``LLᵀ ⪰ 0``,
    ``λ_min(M) ≥ s - ||E||_2 ≥ s - ||E||_F``, and ``||E||_F`` is bounded above by an
    exact integer square root.  This proves a margin lower bound in O(n³) *machine*
    operations.

Proving ``Φ - tI ≻ 0`` for a rational ``t ≥ 0`` (``"ldl"``) proves ``Φ ≻ 0`` with
margin ``λ_min(Φ) > t``; the ``"residual"`` route proves ``λ_min(Φ) ≥ t`` with ``t > 0``,
and certificates state the relation their route proves.  When a given ``P`` fails,
:func:`refute` returns a rational vector ``ζ`` with ``ζᵀ Φ ζ < 0`` (or ``= 0``, which
still disproves ``Φ ≻ 0``), checked exactly.

:func:`certify_feasible` is the fast end-to-end route to a certificate of
*feasibility* (no margin optimisation): per-joint Riccati candidates for P
(:func:`lagproof.lmi.riccati_candidates`), then a phase-I barrier; the exact
certificate decides.

With diagonal gains Φ is permutation-similar to ``n`` blocks of size ``2N``
(:func:`lagproof.lmi.phi_blocks`), so certificates are computed blockwise;
:func:`check_certificate` re-verifies independently from the full Kronecker-built Φ.

Modules
-------
:mod:`~lagproof.certify.exact` (exact data and Φ, rational/flint helpers),
:mod:`~lagproof.certify.pd` (positive-definiteness proofs and refutations),
:mod:`~lagproof.certify.certificate` (:func:`certify`, :class:`Certificate`, storage and the
independent re-check), :mod:`~lagproof.certify.feasible` (:func:`certify_feasible`).  Every
public name is re-exported here.
"""

from lagproof.certify.certificate import (
    CERTIFICATE_ROUTES,
    Certificate,
    CertificateAbout,
    CertificateCheck,
    CertificationResult,
    certify,
    check_certificate,
    load_certificate,
    problem_differences,
    save_certificate,
    split_joint_blocks,
)
from lagproof.certify.exact import (
    FLINT_OPS,
    P_DECIMALS,
    ExactProblem,
    Rational,
    RMatrix,
    exact_lyapunov,
    exact_phi_blocks,
    exact_phi_full,
    fmpq_diag,
    fmpq_matrix,
    fmpq_to_float,
    kron_eye,
    rational_matrix,
    rationalise,
    to_fraction,
)
from lagproof.certify.feasible import (
    BARRIER_MAX_N,
    FEASIBILITY_ROUTES,
    FeasibilityAttempt,
    FeasibilityResult,
    certify_feasible,
)
from lagproof.certify.pd import (
    LDL_MAX_SIZE,
    PDProof,
    Refutation,
    lift_refutation,
    prove_pd,
    quadratic_form,
    refute,
)

__all__ = [
    "BARRIER_MAX_N",
    "CERTIFICATE_ROUTES",
    "FEASIBILITY_ROUTES",
    "FLINT_OPS",
    "LDL_MAX_SIZE",
    "P_DECIMALS",
    "Certificate",
    "CertificateAbout",
    "CertificateCheck",
    "CertificationResult",
    "ExactProblem",
    "FeasibilityAttempt",
    "FeasibilityResult",
    "PDProof",
    "RMatrix",
    "Rational",
    "Refutation",
    "certify",
    "certify_feasible",
    "check_certificate",
    "exact_lyapunov",
    "exact_phi_blocks",
    "exact_phi_full",
    "fmpq_diag",
    "fmpq_matrix",
    "fmpq_to_float",
    "kron_eye",
    "lift_refutation",
    "load_certificate",
    "problem_differences",
    "prove_pd",
    "quadratic_form",
    "rational_matrix",
    "rationalise",
    "refute",
    "save_certificate",
    "split_joint_blocks",
    "to_fraction",
]
