"""Theorem 1's data and Φ(P) in exact rational arithmetic (python-flint ``fmpq_mat``).

Conversion of numbers to exact rationals (:func:`to_fraction`, :func:`rationalise`), small
``fmpq_mat`` helpers (:func:`fmpq_matrix`, :func:`fmpq_diag`, :func:`kron_eye`,
:func:`fmpq_to_float`), the exact problem (:class:`ExactProblem`) and the exact Φ
(joint blocks or full Kronecker-built) and Lyapunov matrix.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np
from flint import fmpq, fmpq_mat

from lagproof.lmi import FORMS, LYAPUNOV_FORMS, Gains, MatrixOps, phi_from_matrices
from lagproof.lmi.phimatrix import DERIVED_PHI
from lagproof.numbers import parse_exact
from lagproof.provenance import record

__all__ = [
    "FLINT_OPS",
    "P_DECIMALS",
    "ExactProblem",
    "RMatrix",
    "Rational",
    "exact_lyapunov",
    "exact_phi_blocks",
    "exact_phi_full",
    "fmpq_diag",
    "fmpq_matrix",
    "fmpq_to_float",
    "h_structure_errors",
    "kron_eye",
    "rational_matrix",
    "rationalise",
    "to_fraction",
]

#: Default number of decimals P is rounded to before certification.
P_DECIMALS = 8
Rational = Fraction
RMatrix = tuple[tuple[Fraction, ...], ...]


def to_fraction(x: Any) -> Fraction:
    """Exact rational from an int, Fraction, Decimal, fmpq, string or float.

    Conversion rule (never lossy for exact inputs, never maps a nonzero value to 0):

    * ``int``, ``Fraction``, ``fmpq``: exactly.
    * ``decimal.Decimal`` (how scenario TOML files are read, ``parse_float=Decimal``) and
      strings such as ``"0.112"``, ``"1e-13"``, ``"14/125"``: exactly, every digit kept,
      within the limits of :func:`lagproof.numbers.parse_exact` (digits, exponent).
    * ``float`` (Python callers): exactly the shortest decimal that round-trips,
      ``Fraction(repr(x))`` -- what was typed (``0.112`` gives ``14/125``,
      ``0.123456789012345`` every digit, ``1e-13`` gives ``1/10**13``).  There is no
      denominator bound, so nothing is snapped (a nonzero float is never read as 0) and
      ``float(to_fraction(x)) == x`` always.  A float *product* is read as the float it
      is: ``0.08 * 1.4`` is ``0.11199999999999999``, not ``14/125``; pass exact inputs
      (``Fraction``, ``Decimal``, strings) to keep exact data exact.

    Parameters
    ----------
    x : int, Fraction, Decimal, fmpq, str or float
        The number to convert (numpy integers and floats are accepted too).

    Returns
    -------
    Fraction
        The exact rational value of ``x`` under the rule above.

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
        # bounded like strings: Decimal("1e-999999999") would build 10**999999999
        return parse_exact(str(x), "value")
    if isinstance(x, str):
        # bounded (lagproof.numbers limits): "1e-999999999" is refused, not built
        return parse_exact(x.strip(), "value")
    if not isinstance(x, float | np.floating):
        raise ValueError(f"not a number: {x!r} ({type(x).__name__})")
    xf = float(x)
    if not math.isfinite(xf):
        raise ValueError(f"non-finite value {x!r}")
    return Fraction(repr(xf))


def h_structure_errors(H: Sequence[Sequence[Fraction]], name: str = "H") -> list[str]:
    """Why an exact ``H`` is not ``L + B`` of a graph with a spanning tree (``[]``: it is).

    Decided on the rationals themselves (no tolerance): ``h_ij ≤ 0`` for ``i ≠ j``
    (``a_ij = -h_ij``), row sums ``b_i0 = Σ_j h_ij ≥ 0`` (Sect. 2: ``H = L + B``), and the
    leader reaches every follower along arrows with ``a_ij > 0`` / ``b_i0 > 0``
    (breadth-first search on the exact nonzero pattern; Assumption of Theorem 1).

    Parameters
    ----------
    H : N × N rationals
    name : str
        Used in the messages.

    Returns
    -------
    list of str
        At most a few messages, each naming an entry and its exact value.
    """
    N = len(H)
    errs: list[str] = []
    for i in range(N):
        for j in range(N):
            if i != j and H[i][j] > 0:
                errs.append(
                    f"{name}[{i}][{j}] = {H[i][j]} > 0: off-diagonal entries of H = L + B are "
                    "-a_ij <= 0"
                )
                break
        if len(errs) >= 3:
            return errs
    b = [sum(r, Fraction(0)) for r in H]
    for i, bi in enumerate(b):
        if bi < 0:
            errs.append(
                f"{name} row {i} sums to {bi} < 0: the row sums of H = L + B are the pinning "
                "weights b_i0 >= 0"
            )
            if len(errs) >= 3:
                return errs
    if errs:
        return errs
    reached = [bi > 0 for bi in b]
    todo = [i for i in range(N) if reached[i]]
    receivers = [[i for i in range(N) if i != j and H[i][j] < 0] for j in range(N)]
    while todo:
        j = todo.pop()
        for i in receivers[j]:
            if not reached[i]:
                reached[i] = True
                todo.append(i)
    missing = [i + 1 for i in range(N) if not reached[i]]
    if missing:
        who = ", ".join(map(str, missing[:10])) + (
            f", ... ({len(missing)} in all)" if len(missing) > 10 else ""
        )
        errs.append(
            f"{name}: the leader cannot reach agent(s) {who} (no spanning tree; Theorem 1 "
            "assumes one)"
        )
    return errs


def rational_matrix(name: str, M: Any, shape: tuple[int, int] | None = None) -> RMatrix:
    """Validate a rectangular matrix of numbers and convert it with :func:`to_fraction`.

    Parameters
    ----------
    name : str
        Used in error messages (``"K1"``, ``"problem.H"``, ...).
    M : matrix-like
        Nested lists/tuples of numbers, or anything with ``tolist()`` (ndarray).
    shape : (int, int), optional
        Required shape.

    Returns
    -------
    tuple of tuple of Fraction
        The exact entries, row by row.

    Raises
    ------
    ValueError
        Not a non-empty rectangular matrix of numbers, or the wrong shape (``name`` and
        the offending row are given).
    """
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
    """Round a float matrix to ``decimals`` decimal places and symmetrise exactly.

    This is how a numerically found ``P`` (Theorem 1's ``P ≻ 0`` with ``Φ(P) ≻ 0``) is
    turned into an exact candidate before certification: every entry is rounded to the
    nearest multiple of ``10**-decimals`` and the result is replaced by ``(R + Rᵀ) / 2``
    in rationals, so it is exactly symmetric.

    Parameters
    ----------
    P : square matrix-like of float
        The matrix to round (``N × N``).
    decimals : int, default :data:`P_DECIMALS`
        Number of decimal places kept.

    Returns
    -------
    tuple of tuple of Fraction
        The rounded, exactly symmetric matrix, row by row (an :data:`RMatrix`).

    Raises
    ------
    ValueError
        If ``P`` is not a square two-dimensional matrix.
    """
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise ValueError(f"P must be square, got shape {P.shape}")
    scale = 10**decimals
    R = [[Fraction(round(float(x) * scale), scale) for x in row] for row in P]
    n = len(R)
    return tuple(tuple((R[i][j] + R[j][i]) / 2 for j in range(n)) for i in range(n))


def fmpq_matrix(R: Sequence[Sequence[Fraction]]) -> fmpq_mat:
    """An exact ``fmpq_mat`` from rows of Fractions (e.g. an :data:`RMatrix`).

    Parameters
    ----------
    R : sequence of sequences of Fraction
        Rectangular, at least one entry.

    Returns
    -------
    fmpq_mat
    """
    return fmpq_mat([[fmpq(x.numerator, x.denominator) for x in row] for row in R])


def fmpq_diag(v: Sequence[Fraction]) -> fmpq_mat:
    """The exact diagonal matrix ``diag(v)``.

    Parameters
    ----------
    v : sequence of Fraction

    Returns
    -------
    fmpq_mat
        ``len(v) × len(v)``.
    """
    M = fmpq_mat(len(v), len(v))  # zeros; only the diagonal is set
    for i, x in enumerate(v):
        M[i, i] = fmpq(x.numerator, x.denominator)
    return M


def kron_eye(R: RMatrix, n: int) -> fmpq_mat:
    """The exact Kronecker product ``R ⊗ I_n`` (agent-major stacking of ``R``).

    Parameters
    ----------
    R : N × M rationals
    n : int
        Size of the identity.

    Returns
    -------
    fmpq_mat
        ``nN × nM``.
    """
    M = fmpq_mat(len(R) * n, len(R[0]) * n)  # zeros; entry (a n + j, b n + j) = R[a][b]
    for a, row in enumerate(R):
        for b, x in enumerate(row):
            if x:
                q = fmpq(x.numerator, x.denominator)
                for j in range(n):
                    M[a * n + j, b * n + j] = q
    return M


def fmpq_to_float(M: fmpq_mat) -> np.ndarray:
    """A float array of an exact matrix (each entry correctly rounded from one common denominator).

    Parameters
    ----------
    M : fmpq_mat

    Returns
    -------
    ndarray of float
        Same shape as ``M``.
    """
    Z, d = M.numer_denom()
    d = int(d)
    return np.array([[int(x) / d for x in row] for row in Z.tolist()], dtype=float)


def _block(a: fmpq_mat, b: fmpq_mat, c: fmpq_mat, d: fmpq_mat) -> fmpq_mat:
    top = [ra + rb for ra, rb in zip(a.tolist(), b.tolist(), strict=True)]
    bot = [rc + rd for rc, rd in zip(c.tolist(), d.tolist(), strict=True)]
    return fmpq_mat(top + bot)


#: :class:`lagproof.lmi.MatrixOps` for exact ``fmpq_mat`` matrices.
FLINT_OPS = MatrixOps(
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
        H = rational_matrix("H", self.H)
        N = len(H)
        if len(H[0]) != N:
            raise ValueError(f"H must be square, got {N} x {len(H[0])}")
        object.__setattr__(self, "H", H)
        K1 = rational_matrix("K1", self.K1)
        if len(K1) != N:
            raise ValueError(f"K1 must have N = {N} rows (one per agent), got {len(K1)}")
        shape = (N, len(K1[0]))
        for name in ("K1", "K2", "beta"):
            M = rational_matrix(name, getattr(self, name), shape)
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
            rational_matrix("H", H),
            rational_matrix("K1", gains.K1),
            rational_matrix("K2", gains.K2),
            rational_matrix("beta", gains.beta),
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

    def rational_P(self, P: Any) -> RMatrix:
        """``P`` as exact rationals (:func:`rational_matrix`), ``N × N`` and exactly symmetric.

        Parameters
        ----------
        P : N × N matrix-like
            Floats are read as typed (:func:`to_fraction`); round first with
            :func:`rationalise` if needed.

        Returns
        -------
        tuple of tuple of Fraction

        Raises
        ------
        ValueError
            Wrong shape, not numbers, or not exactly symmetric.
        """
        R = rational_matrix("P", P, (self.N, self.N))
        if any(R[i][j] != R[j][i] for i in range(self.N) for j in range(i)):
            raise ValueError("P must be exactly symmetric")
        return R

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
        mats = {k: rational_matrix(f"problem.{k}", d[k]) for k in ("H", "K1", "K2", "beta")}
        return cls(**mats, form=d["form"], lyapunov=d.get("lyapunov"))


def exact_phi_blocks(problem: ExactProblem, P: Any) -> list[fmpq_mat]:
    """The ``n`` exact ``2N × 2N`` blocks of Φ(P) (joint-major; :func:`lagproof.lmi.phi_blocks`).

    With diagonal gains, Theorem 1's ``Φ`` (the matrix of ``-ζᵀΦζ`` in eq. (10))
    decouples into one ``2N × 2N`` block per joint ``j``, built from ``P``, ``H`` and
    the ``j``-th columns of ``K1``, ``K2``, ``beta``; ``Φ ≻ 0`` holds exactly when
    every block is positive definite.

    Parameters
    ----------
    problem : ExactProblem
        Theorem 1 data (``H``, gains, Φ form) in exact rationals.
    P : N × N matrix-like
        The Lyapunov weight; converted by :meth:`ExactProblem.rational_P` (must be
        exactly symmetric).

    Returns
    -------
    list of fmpq_mat
        ``problem.n`` exact ``2N × 2N`` matrices, block ``j`` for joint ``j`` (0-based).
    """
    R = problem.rational_P(P)
    Pm, Hm = fmpq_matrix(R), fmpq_matrix(problem.H)
    if problem.form == "derived" and any(
        len({r[j] for r in problem.K1}) > 1 for j in range(problem.n)
    ):
        record(DERIVED_PHI)  # differs from the printed Φ (lagproof.lmi.record_phi_form)
    out = []
    for j in range(problem.n):
        k1, k2, b = ([r[j] for r in M] for M in (problem.K1, problem.K2, problem.beta))
        out.append(
            phi_from_matrices(
                Pm,
                Hm,
                fmpq_diag(k1),
                fmpq_diag(k2),
                fmpq_diag(b),
                form=problem.form,
                PHn=Pm * Hm,
                ops=FLINT_OPS,
            )
        )
    return out


def exact_phi_full(problem: ExactProblem, P: Any) -> fmpq_mat:
    """The exact full ``2nN × 2nN`` Φ(P) built with Kronecker products (agent-major).

    Theorem 1's ``Φ`` (the matrix of ``-ζᵀΦζ`` in eq. (10)) assembled directly from
    ``P ⊗ I_n``, ``H ⊗ I_n`` and the diagonal gains, as a cross-check of the joint
    blocks of :func:`exact_phi_blocks`.

    Parameters
    ----------
    problem : ExactProblem
        Theorem 1 data (``H``, gains, Φ form) in exact rationals.
    P : N × N matrix-like
        The Lyapunov weight; converted by :meth:`ExactProblem.rational_P` (must be
        exactly symmetric).

    Returns
    -------
    fmpq_mat
        The exact ``2nN × 2nN`` matrix Φ(P), acting on agent-major ``ζ = [ξ; r]``.
    """
    R = problem.rational_P(P)
    n = problem.n
    Pn, Hn = kron_eye(R, n), kron_eye(problem.H, n)
    PH = fmpq_matrix(R) * fmpq_matrix(problem.H)
    PH_R = tuple(tuple(to_fraction(x) for x in r) for r in PH.tolist())
    flat = lambda M: [x for r in M for x in r]  # noqa: E731  (agent-major diagonal)
    return phi_from_matrices(
        Pn,
        Hn,
        fmpq_diag(flat(problem.K1)),
        fmpq_diag(flat(problem.K2)),
        fmpq_diag(flat(problem.beta)),
        form=problem.form,
        PHn=kron_eye(PH_R, n),
        ops=FLINT_OPS,
    )


def exact_lyapunov(problem: ExactProblem, P: Any) -> fmpq_mat:
    """Exact ``PH + HᵀP`` or ``HP + PHᵀ`` (``problem.lyapunov``).

    The paper's Example 1 also requires ``Q > 0`` for the Lyapunov matrix built from
    ``P`` and ``H``; ``problem.lyapunov`` selects which product form is used.

    Parameters
    ----------
    problem : ExactProblem
        Theorem 1 data in exact rationals; ``problem.lyapunov`` is ``"PH"`` (the
        default, also used when it is None) or ``"HP"``.
    P : N × N matrix-like
        The Lyapunov weight; converted by :meth:`ExactProblem.rational_P` (must be
        exactly symmetric).

    Returns
    -------
    fmpq_mat
        The exact symmetric ``N × N`` matrix ``PH + HᵀP`` (or ``HP + PHᵀ`` for
        ``"HP"``).
    """
    R = problem.rational_P(P)
    Pm, Hm = fmpq_matrix(R), fmpq_matrix(problem.H)
    if problem.lyapunov == "HP":
        return Hm * Pm + Pm * Hm.transpose()
    # the certificate's Q block is the joint margin's extra constraint (Theorem 1 needs Φ and
    # P only): no provenance recorded here (lagproof.lmi.threshold.lyapunov_matrix does)
    return Pm * Hm + Hm.transpose() * Pm
