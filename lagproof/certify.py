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
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from flint import fmpq, fmpq_mat, fmpz_mat

from lagproof._atomic import atomic_write_text
from lagproof.lmi import (
    FORMS,
    LYAPUNOV_FORMS,
    Gains,
    _Ops,
    blas_threads,
    maximise_margin_barrier,
    phi_from_matrices,
    riccati_candidates,
)

__all__ = [
    "BARRIER_MAX_N",
    "FEASIBILITY_ROUTES",
    "LDL_MAX_SIZE",
    "Certificate",
    "CertificateCheck",
    "CertificationResult",
    "ExactProblem",
    "FeasibilityAttempt",
    "FeasibilityResult",
    "PDProof",
    "Refutation",
    "certify",
    "certify_feasible",
    "check_certificate",
    "exact_lyapunov",
    "exact_phi_blocks",
    "exact_phi_full",
    "load_certificate",
    "problem_differences",
    "prove_pd",
    "rationalise",
    "refute",
    "save_certificate",
    "to_fraction",
]

#: Largest matrix size for which the exact LDLᵀ (Bareiss) route is used by default;
#: measured ~1 s at 128 and ~28 s at 256 on the 2-core machine, so larger blocks use
#: the residual route.
LDL_MAX_SIZE = 160
#: Default number of decimals P is rounded to before certification.
P_DECIMALS = 8
Rational = Fraction
#: Human-readable Lyapunov matrices (for certificate claims).
_LYAP_TEXT = {"PH": "PH + H^T P", "HP": "HP + PH^T"}
RMatrix = tuple[tuple[Fraction, ...], ...]


def to_fraction(x: Any) -> Fraction:
    """Exact rational from an int, Fraction, Decimal, fmpq, string or float.

    Conversion rule (never lossy for exact inputs, never maps a nonzero value to 0):

    * ``int``, ``Fraction``, ``fmpq``: exactly.
    * ``decimal.Decimal`` (how scenario TOML files are read, ``parse_float=Decimal``) and
      strings such as ``"0.112"``, ``"1e-13"``, ``"14/125"``: exactly, every digit kept.
    * ``float`` (Python callers): exactly the shortest decimal that round-trips,
      ``Fraction(repr(x))`` -- what was typed (``0.112`` gives ``14/125``,
      ``0.123456789012345`` every digit, ``1e-13`` gives ``1/10**13``).  There is no
      denominator bound, so nothing is snapped (a nonzero float is never read as 0) and
      ``float(to_fraction(x)) == x`` always.  A float *product* is read as the float it
      is: ``0.08 * 1.4`` is ``0.11199999999999999``, not ``14/125``; pass exact inputs
      (``Fraction``, ``Decimal``, strings) to keep exact data exact.

    Raises
    ------
    ValueError
        For booleans, non-finite values and anything that is not a number.
    """
    if isinstance(x, Fraction):
        return x
    if isinstance(x, bool) or x is None:
        raise ValueError(f"not a number: {x!r}")
    if isinstance(x, int | np.integer):
        return Fraction(int(x))
    if isinstance(x, fmpq):
        return Fraction(int(x.p), int(x.q))
    if isinstance(x, Decimal):
        if not x.is_finite():
            raise ValueError(f"non-finite value {x!r}")
        return Fraction(x)
    if isinstance(x, str):
        try:
            return Fraction(x.strip())
        except (ValueError, ZeroDivisionError) as exc:
            raise ValueError(f"not a number: {x!r}") from exc
    if not isinstance(x, float | np.floating):
        raise ValueError(f"not a number: {x!r} ({type(x).__name__})")
    xf = float(x)
    if not math.isfinite(xf):
        raise ValueError(f"non-finite value {x!r}")
    return Fraction(repr(xf))


def _rmatrix(name: str, M: Any, shape: tuple[int, int] | None = None) -> RMatrix:
    """Validate a rectangular matrix of numbers and convert it with :func:`to_fraction`."""
    if hasattr(M, "tolist"):
        M = M.tolist()
    if (
        not isinstance(M, list | tuple)
        or not M
        or not all(isinstance(r, list | tuple) and r for r in M)
    ):
        raise ValueError(f"{name} must be a non-empty matrix (list of rows), got {M!r}")
    rows = [list(r) for r in M]
    if any(len(r) != len(rows[0]) for r in rows):
        raise ValueError(f"{name} must be a non-empty rectangular matrix")
    if shape is not None and (len(rows), len(rows[0])) != shape:
        raise ValueError(f"{name} has shape {(len(rows), len(rows[0]))}, expected {shape}")
    out = []
    for i, r in enumerate(rows):
        try:
            out.append(tuple(to_fraction(x) for x in r))
        except ValueError as exc:
            raise ValueError(f"{name}[{i}]: {exc}") from exc
    return tuple(out)


def rationalise(P: Any, decimals: int = P_DECIMALS) -> RMatrix:
    """Round a float matrix to ``decimals`` decimal places and symmetrise exactly."""
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise ValueError(f"P must be square, got shape {P.shape}")
    scale = 10**decimals
    R = [[Fraction(round(float(x) * scale), scale) for x in row] for row in P]
    n = len(R)
    return tuple(tuple((R[i][j] + R[j][i]) / 2 for j in range(n)) for i in range(n))


def _fmpq_mat(R: Sequence[Sequence[Fraction]]) -> fmpq_mat:
    return fmpq_mat([[fmpq(x.numerator, x.denominator) for x in row] for row in R])


def _diag(v: Sequence[Fraction]) -> fmpq_mat:
    n = len(v)
    return _fmpq_mat([[v[i] if i == j else Fraction(0) for j in range(n)] for i in range(n)])


def _kron_eye(R: RMatrix, n: int) -> fmpq_mat:
    N = len(R)
    z = Fraction(0)
    rows = [
        [R[a][b] if j == k else z for b in range(N) for k in range(n)]
        for a in range(N)
        for j in range(n)
    ]
    return _fmpq_mat(rows)


def _block(a: fmpq_mat, b: fmpq_mat, c: fmpq_mat, d: fmpq_mat) -> fmpq_mat:
    top = [ra + rb for ra, rb in zip(a.tolist(), b.tolist(), strict=True)]
    bot = [rc + rd for rc, rd in zip(c.tolist(), d.tolist(), strict=True)]
    return fmpq_mat(top + bot)


FLINT_OPS = _Ops(
    mm=lambda a, b: a * b,
    T=lambda a: a.transpose(),
    scale=lambda c, X: X * (c if isinstance(c, fmpq) else fmpq(c)),
    block=_block,
    half=fmpq(1, 2),
)


@dataclass(frozen=True)
class ExactProblem:
    """Theorem 1 data in exact rationals: ``H``, diagonal gains ``(N, n)``, Φ form, Lyapunov form.

    Parameters
    ----------
    H : N × N rationals
    K1, K2, beta : N × n rationals (positive)
    form : {"derived", "printed"}
    lyapunov : {"PH", "HP"} or None
        Which Lyapunov matrix must also be positive definite.
    """

    H: RMatrix
    K1: RMatrix
    K2: RMatrix
    beta: RMatrix
    form: str = "derived"
    lyapunov: str | None = "PH"

    def __post_init__(self) -> None:
        H = _rmatrix("H", self.H)
        N = len(H)
        if len(H[0]) != N:
            raise ValueError(f"H must be square, got {N} x {len(H[0])}")
        object.__setattr__(self, "H", H)
        K1 = _rmatrix("K1", self.K1)
        if len(K1) != N:
            raise ValueError(f"K1 must have N = {N} rows (one per agent), got {len(K1)}")
        shape = (N, len(K1[0]))
        for name in ("K1", "K2", "beta"):
            M = _rmatrix(name, getattr(self, name), shape)
            if any(x <= 0 for r in M for x in r):
                raise ValueError(f"{name} must be positive definite (all diagonal entries > 0)")
            object.__setattr__(self, name, M)
        if self.form not in FORMS:
            raise ValueError(f"form must be one of {FORMS}, got {self.form!r}")
        if self.lyapunov is not None and self.lyapunov not in LYAPUNOV_FORMS:
            raise ValueError(f"lyapunov must be None or one of {LYAPUNOV_FORMS}")

    @property
    def N(self) -> int:
        return len(self.H)

    @property
    def n(self) -> int:
        return len(self.K1[0])

    @classmethod
    def from_floats(
        cls, H: Any, gains: Gains, form: str = "derived", lyapunov: str | None = "PH"
    ) -> ExactProblem:
        """Rationalise float data with :func:`to_fraction` (each rational converts back to
        exactly the given float; see there for the rule)."""
        return cls(
            _rmatrix("H", H),
            _rmatrix("K1", gains.K1),
            _rmatrix("K2", gains.K2),
            _rmatrix("beta", gains.beta),
            form,
            lyapunov,
        )

    def gains(self) -> Gains:
        """The gains as floats."""
        f = np.vectorize(float)
        return Gains(
            f(np.array(self.K1, dtype=object)),
            f(np.array(self.K2, dtype=object)),
            f(np.array(self.beta, dtype=object)),
        )

    def H_float(self) -> np.ndarray:
        return np.array([[float(x) for x in r] for r in self.H])

    def to_json(self) -> dict:
        s = lambda M: [[str(x) for x in r] for r in M]  # noqa: E731
        return {
            "H": s(self.H),
            "K1": s(self.K1),
            "K2": s(self.K2),
            "beta": s(self.beta),
            "form": self.form,
            "lyapunov": self.lyapunov,
        }

    @classmethod
    def from_json(cls, d: dict) -> ExactProblem:
        """Inverse of :meth:`to_json`; errors name the offending key (``problem.K1[0]``)."""
        if not isinstance(d, dict):
            raise ValueError(f"problem must be an object, got {d!r}")
        for key in ("H", "K1", "K2", "beta", "form"):
            if key not in d:
                raise ValueError(f"problem: missing key {key!r}")
        for key in ("form", "lyapunov"):
            if key in d and d[key] is not None and not isinstance(d[key], str):
                raise ValueError(f"problem.{key} must be a string, got {d[key]!r}")
        mats = {k: _rmatrix(f"problem.{k}", d[k]) for k in ("H", "K1", "K2", "beta")}
        return cls(**mats, form=d["form"], lyapunov=d.get("lyapunov"))


def _check_P(problem: ExactProblem, P: Any) -> RMatrix:
    R = _rmatrix("P", P, (problem.N, problem.N))
    if any(R[i][j] != R[j][i] for i in range(problem.N) for j in range(i)):
        raise ValueError("P must be exactly symmetric")
    return R


def exact_phi_blocks(problem: ExactProblem, P: Any) -> list[fmpq_mat]:
    """The ``n`` exact ``2N × 2N`` blocks of Φ(P) (joint-major; :func:`lagproof.lmi.phi_blocks`)."""
    R = _check_P(problem, P)
    Pm, Hm = _fmpq_mat(R), _fmpq_mat(problem.H)
    out = []
    for j in range(problem.n):
        k1, k2, b = ([r[j] for r in M] for M in (problem.K1, problem.K2, problem.beta))
        out.append(
            phi_from_matrices(
                Pm,
                Hm,
                _diag(k1),
                _diag(k2),
                _diag(b),
                form=problem.form,
                PHn=Pm * Hm,
                ops=FLINT_OPS,
            )
        )
    return out


def exact_phi_full(problem: ExactProblem, P: Any) -> fmpq_mat:
    """The exact full ``2nN × 2nN`` Φ(P) built with Kronecker products (agent-major)."""
    R = _check_P(problem, P)
    n = problem.n
    Pn, Hn = _kron_eye(R, n), _kron_eye(problem.H, n)
    PH = _fmpq_mat(R) * _fmpq_mat(problem.H)
    PH_R = tuple(tuple(to_fraction(x) for x in r) for r in PH.tolist())
    flat = lambda M: [x for r in M for x in r]  # noqa: E731  (agent-major diagonal)
    return phi_from_matrices(
        Pn,
        Hn,
        _diag(flat(problem.K1)),
        _diag(flat(problem.K2)),
        _diag(flat(problem.beta)),
        form=problem.form,
        PHn=_kron_eye(PH_R, n),
        ops=FLINT_OPS,
    )


def exact_lyapunov(problem: ExactProblem, P: Any) -> fmpq_mat:
    """Exact ``PH + HᵀP`` or ``HP + PHᵀ`` (``problem.lyapunov``)."""
    R = _check_P(problem, P)
    Pm, Hm = _fmpq_mat(R), _fmpq_mat(problem.H)
    if problem.lyapunov == "HP":
        return Hm * Pm + Pm * Hm.transpose()
    return Pm * Hm + Hm.transpose() * Pm


# ------------------------------------------------------------- PD decisions
@dataclass(frozen=True)
class PDProof:
    """Outcome of an exact positive-definiteness decision for ``M - shift·I``.

    Attributes
    ----------
    proven : bool
        ``M - shift·I ≻ 0`` was proven (so ``λ_min(M) > shift``).
    method : str
        ``"ldl"`` or ``"residual"``.
    shift : Fraction
        The shift.
    smallest_pivot : Fraction or None
        Smallest LDLᵀ pivot of ``M - shift·I`` (``"ldl"`` only).
    lower_bound : Fraction or None
        A proven lower bound on ``λ_min(M)`` (``shift`` for ``"ldl"``; ``shift - ||E||_F``
        bound for ``"residual"``).
    first_bad : int or None
        Index of the first non-positive pivot (``"ldl"``, not proven).
    seconds : float
    """

    proven: bool
    method: str
    shift: Fraction
    smallest_pivot: Fraction | None
    lower_bound: Fraction | None
    first_bad: int | None
    seconds: float


def _shifted_integer(M: fmpq_mat, shift: Fraction) -> tuple[fmpz_mat, int]:
    """Integer matrix Z and positive denominator d with ``Z / d = M - shift I``."""
    n = M.nrows()
    S = (
        M
        - fmpq_mat(
            [
                [fmpq(shift.numerator, shift.denominator) if i == j else 0 for j in range(n)]
                for i in range(n)
            ]
        )
        if shift
        else M
    )
    Z, d = S.numer_denom()
    return Z, int(d)


def _prove_ldl(M: fmpq_mat, shift: Fraction) -> PDProof:
    t0 = time.perf_counter()
    Z, d = _shifted_integer(M, shift)
    n = Z.nrows()
    perm, _, _, U = Z.fflu()
    minors = [int(U[k, k]) for k in range(n)]
    # fflu exchanges rows only when a leading minor vanishes; minors before the first
    # exchange are the true leading principal minors
    swap = next((k for k in range(n) if int(perm[k, k]) != 1), n)
    identity = swap == n
    first_bad = next((k for k in range(swap) if minors[k] <= 0), None)
    if first_bad is None and not identity:
        first_bad = swap
    proven = identity and first_bad is None
    smallest = None
    if identity:
        prev = 1
        piv = []
        for m in minors:
            piv.append(Fraction(m, prev * d) if prev != 0 else Fraction(0))
            prev = m if m != 0 else 1
        smallest = min(piv)
    return PDProof(
        proven,
        "ldl",
        shift,
        smallest,
        shift if proven else None,
        first_bad,
        time.perf_counter() - t0,
    )


def _to_float_array(M: fmpq_mat) -> np.ndarray:
    Z, d = M.numer_denom()
    d = int(d)
    return np.array([[int(x) / d for x in row] for row in Z.tolist()], dtype=float)


def _prove_residual(M: fmpq_mat, shift: Fraction) -> PDProof:
    t0 = time.perf_counter()
    n = M.nrows()
    Mf = _to_float_array(M)
    try:
        L = np.linalg.cholesky(Mf - float(shift) * np.eye(n))
    except np.linalg.LinAlgError:
        return PDProof(False, "residual", shift, None, None, None, time.perf_counter() - t0)
    e = 50 - math.ceil(math.log2(max(np.abs(L).max(), 1e-300)))
    Lz = fmpz_mat([[int(v) for v in row] for row in np.rint(np.ldexp(L, e)).astype(object)])
    Z, d = M.numer_denom()
    d = int(d)
    sn, sd = shift.numerator, shift.denominator
    two = 1 << (2 * e) if e >= 0 else None
    if two is None:  # huge entries: scale L down instead (never hit for sane data)
        return PDProof(False, "residual", shift, None, None, None, time.perf_counter() - t0)
    # C E = sd 2^{2e} Z - d sn 2^{2e} I - d sd Lz Lzᵀ   with   C = d sd 2^{2e}
    CE = Z * (sd * two) - (Lz * Lz.transpose()) * (d * sd)
    ssq = 0
    for i, x in enumerate(CE.entries()):
        xi = int(x)
        if i % (n + 1) == 0:
            xi -= d * sn * two
        ssq += xi * xi
    C = d * sd * two
    ub = Fraction(math.isqrt(ssq) + 1, C)  # ≥ ||E||_F
    lower = shift - ub
    return PDProof(lower > 0, "residual", shift, None, lower, None, time.perf_counter() - t0)


def prove_pd(M: fmpq_mat, shift: Fraction = Fraction(0), method: str = "auto") -> PDProof:
    """Prove ``M - shift·I ≻ 0`` exactly (``M`` symmetric rational).

    ``method``: ``"ldl"`` (exact pivots), ``"residual"`` (float Cholesky + exact residual
    bound), or ``"auto"`` (ldl up to :data:`LDL_MAX_SIZE`, else residual).
    For ``"residual"`` the shift must be positive (the bound is ``shift - ||E||_F``).
    """
    if method not in ("auto", "ldl", "residual"):
        raise ValueError(f"method must be 'auto', 'ldl' or 'residual', got {method!r}")
    if M.nrows() != M.ncols() or M.transpose() != M:
        raise ValueError("M must be a square symmetric matrix")
    shift = to_fraction(shift)
    if method == "auto":
        method = "ldl" if M.nrows() <= LDL_MAX_SIZE else "residual"
    if method == "ldl":
        return _prove_ldl(M, shift)
    if shift <= 0:
        raise ValueError("shift must be positive for the residual method")
    return _prove_residual(M, shift)


@dataclass(frozen=True)
class Refutation:
    """An exact witness that a symmetric matrix is not positive definite.

    Attributes
    ----------
    zeta : tuple of Fraction
        The vector ``ζ`` (for Φ: agent-major ``[ξ; r]``).
    value : Fraction
        ``ζᵀ M ζ`` computed exactly (``≤ 0``).
    which : str
        Which matrix was refuted (``"Phi"``, ``"P"``, ``"Q"``).
    """

    zeta: tuple[Fraction, ...]
    value: Fraction
    which: str


def _quad(M: fmpq_mat, z: Sequence[Fraction]) -> Fraction:
    v = fmpq_mat([[fmpq(x.numerator, x.denominator)] for x in z])
    return to_fraction((v.transpose() * M * v)[0, 0])


def refute(M: fmpq_mat, which: str = "Phi") -> Refutation | None:
    """A rational ``ζ`` with ``ζᵀ M ζ ≤ 0`` (preferably ``< 0``), or None if M ≻ 0.

    First tries the float eigenvector of the smallest eigenvalue rounded to 6 decimals
    (short, readable); otherwise uses the LDLᵀ pivots: with leading block
    ``M_{k-1} ≻ 0`` and pivot ``p_k ≤ 0``, ``ζ = [-M_{k-1}⁻¹ c; 1; 0]`` gives
    ``ζᵀMζ = p_k`` exactly.
    """
    Mf = _to_float_array(M)
    w, V = np.linalg.eigh(Mf)
    if w[0] < 0:
        z = [Fraction(round(float(x) * 10**6), 10**6) for x in V[:, 0]]
        val = _quad(M, z)
        if val < 0:
            return Refutation(tuple(z), val, which)
    proof = _prove_ldl(M, Fraction(0))
    if proof.proven:
        return None
    n = M.nrows()
    k = proof.first_bad if proof.first_bad is not None else 0
    rows = M.tolist()
    if k == 0:
        z = [Fraction(1)] + [Fraction(0)] * (n - 1)
    else:
        Mk = fmpq_mat([r[:k] for r in rows[:k]])
        c = fmpq_mat([[rows[i][k]] for i in range(k)])
        y = Mk.solve(c)
        z = [-to_fraction(y[i, 0]) for i in range(k)] + [Fraction(1)] + [Fraction(0)] * (n - k - 1)
    return Refutation(tuple(z), _quad(M, z), which)


# -------------------------------------------------------------- certificates
@dataclass(frozen=True)
class Certificate:
    """An exact proof that ``Φ(P) ≻ 0``, ``P ≻ 0`` (and the Lyapunov matrix ``≻ 0``).

    Attributes
    ----------
    problem : ExactProblem
        The exact data (H, gains, form, Lyapunov form).
    P : N × N rationals
    margin_lower_bound : Fraction
        Proven ``λ_min(Φ(P)) > margin_lower_bound ≥ 0`` (minimum over the n blocks).
    smallest_pivot : Fraction or None
        Smallest LDLᵀ pivot of ``Φ^(j)(P) - margin·I`` over the joint blocks (``"ldl"``
        route); :func:`check_certificate` recomputes it exactly and requires equality.
    P_lower_bound, Q_lower_bound : Fraction
        Proven lower bounds on ``λ_min(P)`` and ``λ_min(Q)`` (``Q_lower_bound`` is 0
        and unused when ``problem.lyapunov`` is None).
    method : str
        How Φ was proven (``"ldl"`` or ``"residual"``).
    seconds : float
        Time spent on the exact proof (volatile; not serialised for comparison).
    """

    problem: ExactProblem
    P: RMatrix
    margin_lower_bound: Fraction
    smallest_pivot: Fraction | None
    P_lower_bound: Fraction
    Q_lower_bound: Fraction
    method: str
    seconds: float = field(default=0.0, compare=False)

    @property
    def claim(self) -> str:
        """What the certificate proves, with the relation each route actually proves.

        The LDLᵀ route proves ``M - b·I ≻ 0``, i.e. ``λ_min(M) > b``; the residual route
        proves ``λ_min(M) ≥ b`` (``b = s - ||E||_F`` bound), so it is stated with ``>=``.
        P and Q use the LDLᵀ route up to :data:`LDL_MAX_SIZE`.
        """
        rel = ">" if self.method == "ldl" else ">="
        rel_pq = ">" if self.problem.N <= LDL_MAX_SIZE or self.method == "ldl" else ">="
        q = (
            f"lambda_min(Q) {rel_pq} Q_lower_bound, Q = {_LYAP_TEXT[self.problem.lyapunov]}"
            if self.problem.lyapunov is not None
            else "Q not required"
        )
        return (
            f"lambda_min(Phi(P)) {rel} margin_lower_bound >= 0, "
            f"lambda_min(P) {rel_pq} P_lower_bound > 0, {q} (exact)"
        )

    def to_json(self) -> dict:
        return {
            "format": "lagproof-certificate-1",
            "claim": self.claim,
            "problem": self.problem.to_json(),
            "P": [[str(x) for x in r] for r in self.P],
            "margin_lower_bound": str(self.margin_lower_bound),
            "smallest_pivot": None if self.smallest_pivot is None else str(self.smallest_pivot),
            "P_lower_bound": str(self.P_lower_bound),
            "Q_lower_bound": str(self.Q_lower_bound),
            "method": self.method,
        }

    @classmethod
    def from_json(cls, d: dict) -> Certificate:
        """Inverse of :meth:`to_json`; every value is type-checked, errors name the key.

        Numbers must be exact strings (``"p/q"``) or integers, as written by
        :meth:`to_json`; floats are rejected so that a stored claim is never rounded.
        """
        if not isinstance(d, dict):
            raise ValueError("certificate must be a JSON object")
        for key in (
            "problem",
            "P",
            "margin_lower_bound",
            "P_lower_bound",
            "Q_lower_bound",
            "method",
        ):
            if key not in d:
                raise ValueError(f"certificate: missing key {key!r}")

        def number(key: str, optional: bool = False) -> Fraction | None:
            v = d.get(key)
            if v is None and optional:
                return None
            if isinstance(v, bool) or not isinstance(v, str | int):
                raise ValueError(f"certificate: {key} must be an exact rational string, got {v!r}")
            try:
                return to_fraction(v)
            except ValueError as exc:
                raise ValueError(f"certificate: {key}: {exc}") from exc

        if d["method"] not in ("ldl", "residual"):
            raise ValueError(
                f"certificate: method must be 'ldl' or 'residual', got {d['method']!r}"
            )
        P = d["P"]
        if isinstance(P, list) and any(
            isinstance(x, float) for r in P if isinstance(r, list) for x in r
        ):
            raise ValueError("certificate: P entries must be exact rational strings")
        return cls(
            problem=ExactProblem.from_json(d["problem"]),
            P=_rmatrix("certificate: P", P),
            margin_lower_bound=number("margin_lower_bound"),
            smallest_pivot=number("smallest_pivot", optional=True),
            P_lower_bound=number("P_lower_bound"),
            Q_lower_bound=number("Q_lower_bound"),
            method=d["method"],
        )


@dataclass(frozen=True)
class CertificationResult:
    """Result of :func:`certify`: a certificate, or refutations, and a message."""

    proven: bool
    certificate: Certificate | None
    refutations: tuple[Refutation, ...]
    lambda_min_phi_float: float
    message: str


def _round_down(x: float, digits: int = 6) -> Fraction:
    """A short rational ``≤ x`` (``digits`` significant decimals)."""
    if x <= 0:
        return Fraction(0)
    e = math.floor(math.log10(x)) - digits + 1
    return Fraction(math.floor(x / 10.0**e)) * Fraction(10) ** e


def _prove_with_margin(
    blocks: Sequence[fmpq_mat], lam: float, method: str
) -> tuple[PDProof | None, list[PDProof]]:
    """Try margins ``≈ 0.999 λ``, ``λ/2``, ``λ/100`` (and 0 for ldl); first that proves all."""
    candidates = [_round_down(lam * f) for f in (0.999, 0.5, 0.01)] if lam > 0 else []
    size = blocks[0].nrows()
    use = method if method != "auto" else ("ldl" if size <= LDL_MAX_SIZE else "residual")
    if use == "ldl":
        candidates.append(Fraction(0))
    proofs: list[PDProof] = []
    for t in candidates:
        if use == "residual" and t <= 0:
            continue
        proofs = [prove_pd(B, t, use) for B in blocks]
        if all(p.proven for p in proofs):
            return min(proofs, key=lambda p: p.lower_bound), proofs
    return None, proofs


def _prove_or_refute(M: fmpq_mat, which: str, method: str, refs: list) -> PDProof | None:
    """Prove ``M ≻ 0`` with a margin near its float λ_min, or append a refutation to ``refs``."""
    lam = float(np.linalg.eigvalsh(_to_float_array(M)).min())
    proof, _ = _prove_with_margin([M], lam, method)
    if proof is None:
        r = refute(M, which)
        if r is not None:
            refs.append(r)
    return proof


def certify(
    problem: ExactProblem, P: Any, method: str = "auto", decimals: int | None = None
) -> CertificationResult:
    """Prove Theorem 1's conditions for a given P in exact arithmetic, or refute them.

    Parameters
    ----------
    problem : ExactProblem
    P : N × N matrix (floats are rounded to ``decimals`` places if given, else read
        as typed decimals; rationals are used as they are)
    method : {"auto", "ldl", "residual"}

    Returns
    -------
    CertificationResult
        ``proven`` with a :class:`Certificate`, or refutations of every failing matrix.
    """
    t0 = time.perf_counter()
    R = rationalise(P, decimals) if decimals is not None else _check_P(problem, P)
    blocks = exact_phi_blocks(problem, R)
    lam = min(float(np.linalg.eigvalsh(_to_float_array(B)).min()) for B in blocks)
    refs: list[Refutation] = []
    N_method = "ldl" if problem.N <= LDL_MAX_SIZE else method
    pp = _prove_or_refute(_fmpq_mat(R), "P", N_method, refs)
    qp = None
    if problem.lyapunov is not None:
        qp = _prove_or_refute(exact_lyapunov(problem, R), "Q", N_method, refs)
    best, proofs = _prove_with_margin(blocks, lam, method)
    if best is None:
        for j, B in enumerate(blocks):
            r = refute(B, "Phi")
            if r is not None:
                refs.append(_lift(r, j, problem.N, problem.n))
                break
    ok = best is not None and pp is not None and (problem.lyapunov is None or qp is not None)
    if not ok:
        failed = [r.which for r in refs] or ["(undecided)"]
        return CertificationResult(
            False, None, tuple(refs), lam, f"not proven: {', '.join(failed)} not positive definite"
        )
    pivots = [p.smallest_pivot for p in proofs if p.smallest_pivot is not None]
    cert = Certificate(
        problem=problem,
        P=R,
        margin_lower_bound=best.lower_bound,
        smallest_pivot=min(pivots) if pivots else None,
        P_lower_bound=pp.lower_bound,
        Q_lower_bound=qp.lower_bound if qp is not None else Fraction(0),
        method=best.method,
        seconds=time.perf_counter() - t0,
    )
    rel = ">" if best.method == "ldl" else ">="
    return CertificationResult(
        True, cert, (), lam, f"proven: lambda_min(Phi) {rel} {float(best.lower_bound):.6g}"
    )


def _lift(r: Refutation, j: int, N: int, n: int) -> Refutation:
    """Lift a block-j refutation vector to the full agent-major ζ = [ξ; r]."""
    full = [Fraction(0)] * (2 * N * n)
    for k, x in enumerate(r.zeta):
        half, a = divmod(k, N)
        full[half * N * n + a * n + j] = x
    return Refutation(tuple(full), r.value, f"Phi (joint {j + 1} block)")


@dataclass(frozen=True)
class CertificateCheck:
    """Result of :func:`check_certificate`: each exact inequality and an overall verdict.

    Attributes
    ----------
    valid : bool
        Every claimed inequality was re-proven (and, if given, the problem matches).
    phi_ok, P_ok : bool
    Q_ok : bool or None
        ``None`` when the certificate's problem requires no Lyapunov condition
        (reported as "Q not required", never as a pass).
    pivot_ok : bool or None
        The claimed ``smallest_pivot`` equals the exactly recomputed one (``None`` when
        no pivot is claimed).
    problem_ok : bool or None
        The certificate's problem equals the expected one (``None``: not compared).
    method : str
    message : str
    """

    valid: bool
    phi_ok: bool
    P_ok: bool
    Q_ok: bool | None
    method: str
    message: str
    pivot_ok: bool | None = None
    problem_ok: bool | None = None


def problem_differences(stored: ExactProblem, expected: ExactProblem) -> list[str]:
    """Fields in which two exact problems differ (``[]``: identical, exactly)."""
    diffs = [
        name
        for name, a, b in (
            ("N", stored.N, expected.N),
            ("n", stored.n, expected.n),
            ("H", stored.H, expected.H),
            ("K1", stored.K1, expected.K1),
            ("K2", stored.K2, expected.K2),
            ("beta", stored.beta, expected.beta),
            ("form", stored.form, expected.form),
            ("lyapunov", stored.lyapunov, expected.lyapunov),
        )
        if a != b
    ]
    return diffs


def _smallest_block_pivot(problem: ExactProblem, P: RMatrix, margin: Fraction) -> Fraction | None:
    """Smallest LDLᵀ pivot of ``Φ^(j)(P) - margin·I`` over the joint blocks (as certify)."""
    pivots = [_prove_ldl(B, margin).smallest_pivot for B in exact_phi_blocks(problem, P)]
    return None if any(p is None for p in pivots) else min(pivots)


def check_certificate(
    cert: Certificate, method: str = "auto", expected: ExactProblem | None = None
) -> CertificateCheck:
    """Re-verify a certificate from its exact data, independently of :func:`certify`.

    Φ is rebuilt *in full* with Kronecker products (not from the joint blocks), and
    ``Φ - margin·I``, ``P - P_margin·I`` and ``Q - Q_margin·I`` are proven positive
    definite exactly (no solver involved).  A claimed ``smallest_pivot`` is recomputed
    exactly from the joint blocks and must be equal.  With ``expected`` the stored
    problem must equal it exactly (H, gains, N, n, Φ form and Lyapunov condition), so a
    self-consistent certificate of some *other* problem fails.
    """
    prob = cert.problem
    problem_ok = None
    diffs: list[str] = []
    if expected is not None:
        diffs = problem_differences(prob, expected)
        problem_ok = not diffs
    if cert.margin_lower_bound < 0 or cert.P_lower_bound <= 0:
        return CertificateCheck(
            False,
            False,
            False,
            False,
            method,
            "INVALID: certificate claims a non-positive margin",
            None,
            problem_ok,
        )
    F = exact_phi_full(prob, cert.P)
    use = method
    if method == "auto":
        use = "ldl" if F.nrows() <= LDL_MAX_SIZE else "residual"
    if use == "residual" and cert.margin_lower_bound == 0:
        use = "ldl"
    phi_ok = _holds(F, cert.margin_lower_bound, use)
    P_ok = _holds(_fmpq_mat(cert.P), cert.P_lower_bound, "ldl")
    Q_ok = None
    if prob.lyapunov is not None:
        Q_ok = cert.Q_lower_bound > 0 and _holds(
            exact_lyapunov(prob, cert.P), cert.Q_lower_bound, "ldl"
        )
    pivot_ok = None
    if cert.smallest_pivot is not None:
        pivot_ok = _smallest_block_pivot(prob, cert.P, cert.margin_lower_bound) == (
            cert.smallest_pivot
        )
    checks = (
        ("problem differs from the scenario: " + ", ".join(diffs), problem_ok),
        ("Phi", phi_ok),
        ("P", P_ok),
        ("Q", Q_ok),
        ("smallest_pivot", pivot_ok),
    )
    failed = [name for name, ok in checks if ok is False]
    valid = not failed
    msg = "valid" if valid else "INVALID: " + "; ".join(failed)
    return CertificateCheck(valid, phi_ok, P_ok, Q_ok, use, msg, pivot_ok, problem_ok)


def _holds(M: fmpq_mat, t: Fraction, method: str) -> bool:
    """``M - tI ≻ 0`` proven (residual: prove at a slightly smaller shift is not allowed)."""
    if method == "ldl":
        return _prove_ldl(M, t).proven
    # residual: λ_min(M) ≥ s - ||E||_F must exceed t; use s slightly below λ_min
    lam = float(np.linalg.eigvalsh(_to_float_array(M)).min())
    s = max(_round_down(lam * 0.9999), t)
    p = _prove_residual(M, s) if s > 0 else None
    return bool(p is not None and p.lower_bound is not None and p.lower_bound >= t)


def save_certificate(cert: Certificate, path: Path | str) -> Path:
    """Write a certificate as JSON (rationals as exact strings ``"p/q"``) atomically."""
    return atomic_write_text(path, json.dumps(cert.to_json(), indent=1) + "\n")


def load_certificate(path: Path | str) -> Certificate:
    """Read a certificate written by :func:`save_certificate`."""
    try:
        d = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON ({exc})") from exc
    if not isinstance(d, dict) or d.get("format") != "lagproof-certificate-1":
        raise ValueError(f"{path}: not a lagproof certificate (format key)")
    return Certificate.from_json(d)


# ------------------------------------------------------ fast feasibility route
#: Routes of :func:`certify_feasible`, tried in this order.
FEASIBILITY_ROUTES = ("riccati", "barrier")
#: Largest N for which :func:`certify_feasible` runs the barrier fallback by default
#: (one Newton step factors an N(N+1)/2 dense system: measured ~0.3 s at N = 64 and
#: ~20 s with 8 GB resident at N = 128, where phase-I needs ~30 steps).
BARRIER_MAX_N = 64


@dataclass(frozen=True)
class FeasibilityAttempt:
    """One candidate P tried by :func:`certify_feasible`.

    Attributes
    ----------
    route : str
        ``"riccati(joint j, delta=...)"``, ``"barrier(stop)"`` or ``"barrier(optimal)"``.
    float_margin : float
        Float ``min(λ_min Φ, λ_min P, λ_min Q)`` at the candidate (before rounding).
    proven : bool
        The exact certificate succeeded for this candidate.
    solve_seconds, certify_seconds : float
        Wall time to produce the candidate and to attempt its certificate (volatile).
    message : str
        The certifier's message (or why it was not attempted).
    """

    route: str
    float_margin: float
    proven: bool
    solve_seconds: float
    certify_seconds: float
    message: str


@dataclass(frozen=True, eq=False)
class FeasibilityResult:
    """Outcome of :func:`certify_feasible`; only ``status == "proven"`` is a proof of feasibility.

    Attributes
    ----------
    status : {"proven", "infeasible", "unknown"}
        ``"proven"``: ``certificate`` proves Φ(P) ≻ 0, P ≻ 0 (and Q ≻ 0) exactly.
        ``"infeasible"``: an exact refutation valid for *every* P (Φ's P-independent
        ``(r, r)`` block is not positive definite).  ``"unknown"``: neither; see
        ``solver_margin`` for float evidence.
    certificate : Certificate or None
    P : (N, N) ndarray or None
        The float P that was certified (or the last candidate tried).
    route : str or None
        The route whose candidate was certified.
    attempts : tuple of FeasibilityAttempt
    refutations : tuple of Refutation
        For ``"infeasible"``: the P-independent witness; for ``"unknown"``: exact
        refutations of the last candidate P only.
    solver_margin : float or None
        Float maximum margin from the barrier solve when it ran to optimality (``<= 0``
        is float evidence of infeasibility, not a proof).
    seconds : dict
        ``{"candidates", "barrier", "certify", "check", "total"}`` wall times (volatile).
    checked : bool or None
        Result of :func:`check_certificate` when ``recheck=True``.
    """

    status: str
    certificate: Certificate | None
    P: np.ndarray | None
    route: str | None
    attempts: tuple[FeasibilityAttempt, ...]
    refutations: tuple[Refutation, ...]
    solver_margin: float | None
    seconds: dict
    checked: bool | None = None

    @property
    def proven(self) -> bool:
        """An exact certificate of feasibility was found."""
        return self.status == "proven"

    @property
    def message(self) -> str:
        """One-line verdict."""
        if self.status == "proven":
            c = self.certificate
            return f"proven via {self.route}: lambda_min(Phi) > {float(c.margin_lower_bound):.6g}"
        if self.status == "infeasible":
            return "infeasible for every P (exact): " + ", ".join(r.which for r in self.refutations)
        ev = (
            ""
            if self.solver_margin is None
            else f"; float max margin t = {self.solver_margin:.6g}"
            + (" <= 0 (float evidence of infeasibility)" if self.solver_margin <= 0 else "")
        )
        return f"unknown: no candidate P could be certified ({len(self.attempts)} tried){ev}"


def _rounding_slack(H: np.ndarray, gains: Gains, decimals: int) -> float:
    """Upper bound on how much rounding P to ``decimals`` places can move any λ_min.

    ``|ΔP_ij| ≤ 10^-d / 2`` so ``||ΔP||₂ ≤ N 10^-d / 2``; Φ^(j) moves by at most
    ``||ΔP||₂ (||K_j H||₂ + 1)`` and ``Q`` by ``2 ||ΔP||₂ ||H||₂``.
    """
    N = gains.N
    nH = float(np.linalg.norm(H, 2))
    nKH = max(float(np.linalg.norm(np.diag(gains.K1[:, j]) @ H, 2)) for j in range(gains.n))
    return N * 10.0**-decimals / 2 * (1 + max(nKH + 1, 2 * nH))


def _p_independent_refutation(problem: ExactProblem) -> Refutation | None:
    """A ζ = [0; v] with vᵀ F22 v ≤ 0 for a joint block, refuting Φ(P) ≻ 0 for every P.

    Φ^(j)(P)'s ``(r, r)`` block ``sym(β - (K1+K2)H)`` does not involve P, so if it is not
    positive definite no P exists; the lifted ζ has a zero ξ-part.
    """
    N = problem.N
    zero = tuple(tuple(Fraction(0) for _ in range(N)) for _ in range(N))
    for j, B in enumerate(exact_phi_blocks(problem, zero)):
        rows = B.tolist()
        F22 = fmpq_mat([r[N:] for r in rows[N:]])
        r = refute(F22, "F22")
        if r is not None:
            z = (Fraction(0),) * N + r.zeta
            lifted = _lift(Refutation(z, _quad(B, z), "Phi"), j, N, problem.n)
            return Refutation(lifted.zeta, lifted.value, f"{lifted.which}, for every P")
    return None


def certify_feasible(
    problem: ExactProblem,
    routes: Sequence[str] = FEASIBILITY_ROUTES,
    decimals: int = P_DECIMALS,
    barrier_max_N: int = BARRIER_MAX_N,
    recheck: bool = False,
    threads: int = 1,
) -> FeasibilityResult:
    """Exact certificate of *feasibility* of Theorem 1's LMI, fast (no margin optimisation).

    Feasibility, not the best margin: any P that the exact certifier accepts decides the
    question, so cheap candidates are tried first and the certificate -- never a float
    status -- decides.

    1. ``"riccati"``: the per-joint Riccati candidates of
       :func:`lagproof.lmi.riccati_candidates` (a few CAREs, no SDP), best float margin
       first; each with a positive float margin is rounded to ``decimals`` places and
       passed to :func:`certify`.
    2. ``"barrier"`` (``N <= barrier_max_N``): :func:`lagproof.lmi.maximise_margin_barrier`
       in phase-I mode, stopped as soon as ``t`` exceeds the rounding slack
       (:func:`_rounding_slack`), warm-started from the best Riccati candidate; if that P
       fails, the barrier is run to the optimum and its P certified.

    When nothing is proven, an exact P-independent refutation is sought (the ``(r, r)``
    block of Φ does not depend on P); otherwise the status is ``"unknown"``.

    Parameters
    ----------
    problem : ExactProblem
    routes : sequence of {"riccati", "barrier"}
    decimals : int
        Rounding of P before the exact proof.
    barrier_max_N : int
        Skip the barrier route above this N.
    recheck : bool
        Also re-verify the certificate with :func:`check_certificate` (timed).
    threads : int
        OpenBLAS threads during the whole route (:func:`lagproof.lmi.blas_threads`; on the
        shared 2-core machine one thread was ~10x faster for the N = 64 CAREs).

    Returns
    -------
    FeasibilityResult
    """
    bad = [r for r in routes if r not in FEASIBILITY_ROUTES]
    if bad or not routes:
        raise ValueError(f"routes must be a non-empty subset of {FEASIBILITY_ROUTES}, got {routes}")
    if isinstance(decimals, bool) or not isinstance(decimals, int) or not 1 <= decimals <= 30:
        raise ValueError(f"decimals must be an integer in 1..30, got {decimals!r}")
    with blas_threads(threads):
        t_all = time.perf_counter()
        H, gains = problem.H_float(), problem.gains()
        form, lyap = problem.form, problem.lyapunov
        secs = {"candidates": 0.0, "barrier": 0.0, "certify": 0.0, "check": 0.0}
        attempts: list[FeasibilityAttempt] = []
        last: tuple[np.ndarray, CertificationResult] | None = None

        def attempt(route: str, P: np.ndarray, margin: float, solve_s: float, d: int) -> bool:
            nonlocal last
            t0 = time.perf_counter()
            out = certify(problem, P, decimals=d)
            dt = time.perf_counter() - t0
            secs["certify"] += dt
            attempts.append(FeasibilityAttempt(route, margin, out.proven, solve_s, dt, out.message))
            last = (P, out)
            return out.proven

        def done(route: str) -> FeasibilityResult:
            P, out = last
            checked = None
            if recheck:
                t0 = time.perf_counter()
                checked = check_certificate(out.certificate).valid
                secs["check"] = time.perf_counter() - t0
            secs["total"] = time.perf_counter() - t_all
            if checked is False:  # never happens unless certify and the re-check disagree
                return FeasibilityResult(
                    "unknown", None, P, None, tuple(attempts), (), None, secs, checked
                )
            return FeasibilityResult(
                "proven", out.certificate, P, route, tuple(attempts), (), None, secs, checked
            )

        def fine_enough(margin: float) -> int | None:
            """Decimals (``>= decimals``) at which rounding cannot destroy a float margin."""
            ok = (d for d in range(decimals, 16) if _rounding_slack(H, gains, d) <= margin / 2)
            return next(ok, None)

        slack = _rounding_slack(H, gains, decimals)
        warm = None
        if "riccati" in routes:
            t0 = time.perf_counter()
            for label, P, margin in riccati_candidates(H, gains, form, lyap):
                secs["candidates"] += time.perf_counter() - t0
                if warm is None or margin > warm[1]:
                    warm = (P, margin)
                d = fine_enough(margin)
                if d is not None and attempt(label, P, margin, secs["candidates"], d):
                    return done(label)
                t0 = time.perf_counter()
            secs["candidates"] += time.perf_counter() - t0
            warm = None if warm is None else warm[0]
        solver_margin = None
        if "barrier" in routes and barrier_max_N >= problem.N:
            t0 = time.perf_counter()
            res = maximise_margin_barrier(H, gains, form, lyap, P0=warm, stop_at=2 * slack)
            secs["barrier"] += time.perf_counter() - t0
            if res.status == "stopped" and attempt(
                "barrier(stop)", res.P, res.t, res.seconds, decimals
            ):
                return done("barrier(stop)")
            if res.status == "stopped":  # rounding was not enough: go to the optimum
                t0 = time.perf_counter()
                res = maximise_margin_barrier(H, gains, form, lyap, P0=res.P)
                secs["barrier"] += time.perf_counter() - t0
            solver_margin = res.t
            d = None if res.t is None else fine_enough(res.t)
            if d is not None and attempt("barrier(optimal)", res.P, res.t, res.seconds, d):
                return done("barrier(optimal)")
            if last is None or (res.t is not None and res.t <= 0):
                # nothing certifiable: record the exact refutations of the solver's best P
                attempt("barrier(optimal)", res.P, res.t, res.seconds, decimals)
        refs: tuple[Refutation, ...] = ()
        status = "unknown"
        every = _p_independent_refutation(problem)
        if every is not None:
            status, refs = "infeasible", (every,)
        elif last is not None:
            refs = last[1].refutations
        secs["total"] = time.perf_counter() - t_all
        return FeasibilityResult(
            status,
            None,
            None if last is None else last[0],
            None,
            tuple(attempts),
            refs,
            solver_margin,
            secs,
        )
