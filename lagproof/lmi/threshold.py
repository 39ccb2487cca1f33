"""Theorem 2's gain bound (Sect. 3.2, eq. (21)) and the Lyapunov matrix ``Q`` (eq. (19))."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lagproof.provenance import Correction, record

__all__ = ["LYAPUNOV_FORMS", "ThresholdResult", "lyapunov_matrix", "theorem2_threshold"]

#: The two Lyapunov matrices: ``"PH"`` -> ``PH + HᵀP`` (what eq. (19) uses),
#: ``"HP"`` -> ``HP + PHᵀ`` (what Sect. 2 states).
LYAPUNOV_FORMS = ("PH", "HP")

#: The Lyapunov matrix of eq. (19) instead of Sect. 2's.  Recorded only where the two
#: differ for the P at hand (``PH + HᵀP ≠ HP + PHᵀ``: not for a scalar P or a symmetric H).
LYAPUNOV_PH = Correction(
    "eq19-lyapunov-ph",
    printed="Q = HP + PHᵀ (Sect. 2)",
    used="Q' = PH + HᵀP (the Lyapunov inequality eq. (19) needs, for H rather than Hᵀ)",
    proof="ledger claim thm2-eq19-line4",
)


def record_lyapunov_form(which: str | None, H: Any, P: Any = None) -> None:
    """Record :data:`LYAPUNOV_PH` when ``which`` is ``"PH"`` and the two forms differ.

    Parameters
    ----------
    which : {"PH", "HP"} or None
    H : (N, N) array_like
    P : (N, N) array_like, optional
        The P the form is evaluated at; without it, the forms differ when ``H`` is not
        symmetric (some P tells them apart).
    """
    if which != "PH":
        return
    Hf = np.asarray(H, dtype=float)
    if P is None:
        differ = not np.array_equal(Hf, Hf.T)
    else:
        Pf = np.asarray(P, dtype=float)
        a, b = Pf @ Hf + Hf.T @ Pf, Hf @ Pf + Pf @ Hf.T
        # the same matrix up to rounding (e.g. P = 0.23 I): Sect. 2's form, no correction
        differ = not np.allclose(a, b, rtol=1e-12, atol=1e-14 * max(1.0, float(np.abs(a).max())))
    if differ:
        record(LYAPUNOV_PH)


def joint_margin_form(P: Any, H: Any, which: str = "PH") -> np.ndarray:
    """``PH + HᵀP`` (or ``HP + PHᵀ``) for the joint margin's extra constraint, unrecorded.

    Theorem 1 needs only Φ ≻ 0 and P ≻ 0; the solvers' joint margin also keeps the
    Lyapunov matrix positive (a choice of the normalisation, not a form of the paper's), so
    evaluating it records no correction.  Everything else uses :func:`lyapunov_matrix`.

    Parameters
    ----------
    P, H : (N, N) array_like
    which : {"PH", "HP"}

    Returns
    -------
    ndarray
    """
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    return P @ H + H.T @ P if which == "PH" else H @ P + P @ H.T


def lyapunov_matrix(P: Any, H: Any, which: str = "PH") -> np.ndarray:
    """The Lyapunov matrix ``Q = PH + HᵀP`` of eq. (19) (or ``HP + PHᵀ`` as in Sect. 2).

    Parameters
    ----------
    P : (N, N) array_like
        The symmetric positive-definite matrix ``P`` of the Lyapunov equation.
    H : (N, N) array_like
        The graph matrix ``H = L + B`` (Laplacian plus leader-pinning matrix).
    which : {"PH", "HP"}
        ``"PH"``: ``PH + HᵀP`` (what eq. (19) uses); ``"HP"``: ``HP + PHᵀ`` (what
        Sect. 2 states).  See :data:`LYAPUNOV_FORMS`.

    Returns
    -------
    Q : (N, N) ndarray
        The Lyapunov matrix in the requested form (float).

    Raises
    ------
    ValueError
        ``which`` is not a known form, or ``P`` and ``H`` are not square of the same shape.
    """
    if which not in LYAPUNOV_FORMS:
        raise ValueError(f"which must be one of {LYAPUNOV_FORMS}, got {which!r}")
    P = np.asarray(P, dtype=float)
    H = np.asarray(H, dtype=float)
    if P.shape != H.shape or H.ndim != 2 or H.shape[0] != H.shape[1]:
        raise ValueError(f"P and H must be square of the same shape, got {P.shape}, {H.shape}")
    record_lyapunov_form(which, H, P)
    return P @ H + H.T @ P if which == "PH" else H @ P + P @ H.T


# ------------------------------------------------------------------ Theorem 2
@dataclass(frozen=True)
class ThresholdResult:
    """The Theorem 2 gain bound ``c1 > λ_N(P²) / (ε λ_1(Q))`` (eq. (21)).

    Attributes
    ----------
    lambda_max_P2, lambda_min_Q : float
        ``λ_N(P²)`` and ``λ_1(Q)`` (``Q`` per ``which``, times ``q_factor``).
    threshold : float
        ``λ_N(P²) / (ε λ_1(Q))`` (``inf`` when ``λ_1(Q) <= 0``).
    c1_ok, c2_ok : bool or None
        ``c1 > threshold`` and ``c2 > ε/2`` when c1, c2 were given.
    which, q_factor : str, float
        Lyapunov form and the factor applied to Q (``0.5`` for the "(1/2)Q" reading).
    """

    lambda_max_P2: float
    lambda_min_Q: float
    threshold: float
    c1_ok: bool | None
    c2_ok: bool | None
    which: str
    q_factor: float

    @property
    def message(self) -> str:
        """One-line summary of the Theorem 2 conditions."""
        parts = [f"threshold {self.threshold:.6g} (Q = {self.which}, factor {self.q_factor:g})"]
        if self.c1_ok is not None:
            parts.append("c1 ok" if self.c1_ok else "c1 too small")
        if self.c2_ok is not None:
            parts.append("c2 ok" if self.c2_ok else "c2 too small")
        return ", ".join(parts)


def theorem2_threshold(
    P: Any,
    H: Any,
    epsilon: float,
    which: str = "PH",
    c1: float | None = None,
    c2: float | None = None,
    q_factor: float = 1.0,
) -> ThresholdResult:
    """Evaluate the Theorem 2 conditions ``c1 > λ_N(P²)/(ε λ_1(Q))`` and ``c2 > ε/2`` (eq. (21)).

    Note the bound is homogeneous of degree one in P: ``threshold(sP) = s threshold(P)``,
    so it can be made as small as one likes by scaling P -- see :func:`minimise_threshold`.

    Parameters
    ----------
    P : (N, N) array_like
        Symmetric positive-definite ``P`` of the Lyapunov function (eq. (19)).
    H : (N, N) array_like
        The graph matrix ``H = L + B``.
    epsilon : float
        The positive constant ``ε`` of Theorem 2 (eq. (21)).
    which : {"PH", "HP"}
        Which Lyapunov matrix ``Q`` to use (see :func:`lyapunov_matrix`).
    c1, c2 : float, optional
        Control gains to test against the two conditions; when omitted the corresponding
        ``c1_ok``/``c2_ok`` of the result is ``None``.
    q_factor : float
        Factor applied to ``Q`` (``0.5`` for the "(1/2)Q" reading of the proof).

    Returns
    -------
    ThresholdResult
        ``λ_N(P²)``, ``λ_1(Q)``, the bound ``λ_N(P²)/(ε λ_1(Q))`` (``inf`` when
        ``λ_1(Q) <= 0``) and whether ``c1``/``c2`` satisfy eq. (21).

    Raises
    ------
    ValueError
        ``epsilon`` is not a positive finite number, or ``P`` is not symmetric positive
        definite.
    """
    if not (np.isfinite(epsilon) and epsilon > 0):
        raise ValueError(f"epsilon must be positive, got {epsilon!r}")
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or not np.allclose(P, P.T) or np.linalg.eigvalsh(P).min() <= 0:
        raise ValueError("P must be a symmetric positive-definite matrix")
    Q = q_factor * lyapunov_matrix(P, H, which)
    lmax = float(np.linalg.eigvalsh(P @ P).max())
    lmin = float(np.linalg.eigvalsh((Q + Q.T) / 2).min())
    thr = lmax / (epsilon * lmin) if lmin > 0 else float("inf")
    return ThresholdResult(
        lambda_max_P2=lmax,
        lambda_min_Q=lmin,
        threshold=thr,
        c1_ok=None if c1 is None else bool(c1 > thr),
        c2_ok=None if c2 is None else bool(c2 > epsilon / 2),
        which=which,
        q_factor=q_factor,
    )
