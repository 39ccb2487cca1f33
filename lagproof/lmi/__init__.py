"""The Theorem 1 matrix Φ(P), the Theorem 2 threshold, and their LMIs (Sect. 3).

Stacking
--------
The paper stacks ``ξ = q - 1_N ⊗ q_0 = [ξ_1; ...; ξ_N]`` *agent-major*: entry
``a*n + j`` is joint ``j`` of agent ``a`` (0-based).  Then ``H`` acts as ``H ⊗ I_n``,
``P`` as ``P ⊗ I_n`` and the per-agent gains ``K1 = diag(K_11, ..., K_1N)`` are block
diagonal.  The *joint-major* stacking (entry ``j*N + a``) is ``Π ξ`` with the
permutation :func:`stacking_permutation`; there ``H ⊗ I_n`` becomes ``I_n ⊗ H``.

Two constructions of Φ
----------------------
(a) :func:`phi_derived` -- the quadratic form that ``V̇2`` of eqs. (7)-(10) really
    produces under law (3) (closed loop ``ξ̈ = -βη - K3 η∘η∘sgn η + disturbance terms``),
    with ``ζ = [ξ; r]``, ``r = ξ̇ + K1(H⊗I)ξ``, ``η = K2(H⊗I)ξ + r``::

        V̇2 = -ζᵀ M ζ + (K3 and disturbance terms),
        M11 = (P⊗I) K1 (H⊗I) + (H⊗I)ᵀ K2 (K1+K2)(H⊗I) K1 (H⊗I) + (H⊗I)ᵀ K2 β K2 (H⊗I)
        M12 = -(P⊗I) - (H⊗I)ᵀ K2 (K1+K2)(H⊗I) + (H⊗I)ᵀ K2 β
        M21 = (K1+K2)(H⊗I) K1 (H⊗I) + β K2 (H⊗I)
        M22 = β - (K1+K2)(H⊗I)

    and Φ = sym(M) (only the symmetric part of a quadratic form matters).
(b) :func:`phi_printed` -- A, B, D exactly as printed in Sect. 3.1 and
    Φ = [[(A+Aᵀ)/2, B/2], [Bᵀ/2, (D+Dᵀ)/2]].

They differ only in the first term of A: printed ``K1[(PH)⊗I]`` versus derived
``(P⊗I) K1 (H⊗I)`` (eq. (6) silently commutes ``K1`` and ``P⊗I``).  ``B`` and
``D`` agree identically (the gains are diagonal, so ``K2 β = β K2``).  Hence (a) = (b)
whenever ``K1 (P⊗I) = (P⊗I) K1``, in particular whenever all agents share the same
per-joint gain ``K1 = I_N ⊗ diag(k1)`` (for every P), and also for diagonal P.

Block structure
---------------
For *any* diagonal gains every factor above is block diagonal in joint-major order,
so ``Π₂ Φ Π₂ᵀ = blockdiag(Φ^(1), ..., Φ^(n))`` with ``Φ^(j)`` the same formula for
``n = 1`` with the ``N × N`` diagonal gains of joint ``j`` (:func:`phi_blocks`); the
permutation ``Π₂ = blockdiag(Π, Π)`` followed by the regrouping of the ``(ξ, r)``
halves is :func:`phi_block_permutation`.  Φ ≻ 0 iff every 2N × 2N block is.

Riccati candidates
------------------
Each block's ``(r, r)`` part ``sym(β - (K1+K2)H)`` does not involve P, so by a Schur
complement block ``j`` is positive iff that part is and a Riccati inequality
``C + AᵀP + PA - P G P ≻ 0`` holds (:func:`riccati_candidate`).  Its maximal solution,
one CARE per joint, and the best P in the span of those (:func:`subspace_margin`)
are cheap candidates for an exact feasibility certificate
(:func:`lagproof.certify.certify_feasible`) -- no SDP solve.

Modules
-------
:mod:`~lagproof.lmi.gains` (:class:`Gains`, stacking permutations),
:mod:`~lagproof.lmi.phimatrix` (Φ and its joint blocks, :class:`MatrixOps`),
:mod:`~lagproof.lmi.threshold` (Theorem 2, the Lyapunov matrix),
:mod:`~lagproof.lmi.sdp` (cvxpy solves: :func:`maximise_margin`, :func:`minimise_threshold`),
:mod:`~lagproof.lmi.barrier` (lagproof's structured interior-point solver),
:mod:`~lagproof.lmi.riccati` (Riccati candidates), :mod:`~lagproof.lmi.threads`
(:func:`blas_threads`).  Every public name is re-exported here.
"""

from lagproof.lmi.barrier import (
    CENTRAL_SHARE,
    central_margin_point,
    maximise_margin_barrier,
    subspace_margin,
)
from lagproof.lmi.gains import Gains, phi_block_permutation, stacking_permutation
from lagproof.lmi.phimatrix import (
    DERIVED_PHI,
    FORMS,
    NUMPY_OPS,
    MatrixOps,
    phi,
    phi_blocks,
    phi_from_matrices,
    phi_remark1,
    symmetrise,
)
from lagproof.lmi.riccati import riccati_candidate, riccati_candidates
from lagproof.lmi.sdp import (
    NORMALISATIONS,
    LMIResult,
    MarginComparison,
    compare_structured_full,
    maximise_margin,
    minimise_threshold,
)
from lagproof.lmi.threads import blas_threads
from lagproof.lmi.threshold import (
    LYAPUNOV_FORMS,
    LYAPUNOV_PH,
    ThresholdResult,
    lyapunov_matrix,
    theorem2_threshold,
)

__all__ = [
    "CENTRAL_SHARE",
    "DERIVED_PHI",
    "FORMS",
    "LYAPUNOV_FORMS",
    "LYAPUNOV_PH",
    "NORMALISATIONS",
    "NUMPY_OPS",
    "Gains",
    "LMIResult",
    "MarginComparison",
    "MatrixOps",
    "ThresholdResult",
    "blas_threads",
    "central_margin_point",
    "compare_structured_full",
    "lyapunov_matrix",
    "maximise_margin",
    "maximise_margin_barrier",
    "minimise_threshold",
    "phi",
    "phi_block_permutation",
    "phi_blocks",
    "phi_from_matrices",
    "phi_remark1",
    "riccati_candidate",
    "riccati_candidates",
    "stacking_permutation",
    "subspace_margin",
    "symmetrise",
    "theorem2_threshold",
]
