"""Exact certificates of Theorem 1's conditions for a given P: prove, store, re-check."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
from flint import fmpq, fmpq_mat, fmpz_mat

from lagproof._atomic import atomic_write_text
from lagproof.certify.exact import (
    ExactProblem,
    RMatrix,
    exact_lyapunov,
    exact_phi_blocks,
    fmpq_matrix,
    fmpq_to_float,
    h_structure_errors,
    rational_matrix,
    rationalise,
)
from lagproof.certify.pd import (
    LDL_MAX_SIZE,
    PDProof,
    Refutation,
    lift_refutation,
    prove_pd,
    refute,
)
from lagproof.numbers import JsonFloat, load_json, parse_exact, read_input, short

__all__ = [
    "CERTIFICATE_ROUTES",
    "Certificate",
    "CertificateAbout",
    "CertificateCheck",
    "CertificationResult",
    "certify",
    "check_certificate",
    "load_certificate",
    "problem_differences",
    "save_certificate",
    "split_joint_blocks",
]

#: Human-readable Lyapunov matrices (for certificate claims).
_LYAP_TEXT = {"PH": "PH + H^T P", "HP": "HP + PH^T"}

#: How ``python -m lagproof certify`` found the certified P (:attr:`CertificateAbout.route`).
CERTIFICATE_ROUTES = ("margin", "margin-sdp", "feasibility", "given-P")
_ABOUT_KEYS = ("scenario", "scenario_file", "route", "lagproof_version", "written")
#: Longest text of a descriptive field (characters).
_ABOUT_MAX_CHARS = 4096


def _control_free(text: str) -> str:
    """``text`` with every control or format character (newline, bidi override) escaped."""
    import unicodedata

    return "".join(
        c if unicodedata.category(c)[0] != "C" else c.encode("unicode_escape").decode("ascii")
        for c in text
    )


@dataclass(frozen=True)
class CertificateAbout:
    """Where a certificate came from: descriptive, never part of what it proves.

    ``python -m lagproof certify`` records these beside the proof (key ``about`` of the
    stored certificate).  :func:`check_certificate` verifies the proof from the exact data
    alone; these fields are checked for form (strings without control characters, a known
    route, an ISO 8601 time with its time zone) but not for truth, so editing them can
    never make a wrong proof pass (``Certificate`` equality ignores them), and
    ``certify --check`` prints them as a record, not a verdict.

    Attributes
    ----------
    scenario : str
        The scenario's name.
    scenario_file : str
        The scenario file as given on the command line.
    route : str
        How P was found: one of :data:`CERTIFICATE_ROUTES` (``"margin"``: maximised
        margin, structured barrier; ``"margin-sdp"``: maximised margin, cvxpy;
        ``"feasibility"``: the fast route, any certified P; ``"given-P"``: the
        scenario's ``[lmi].P``).
    lagproof_version : str
        The lagproof that wrote the certificate.
    written : str
        When, ISO 8601 in UTC (``2026-01-31T12:00:00+00:00``).
    """

    scenario: str
    scenario_file: str
    route: str
    lagproof_version: str
    written: str

    def __post_init__(self) -> None:
        from datetime import datetime

        for k in _ABOUT_KEYS:
            v = getattr(self, k)
            if not isinstance(v, str):
                raise ValueError(f"certificate: about.{k} must be a string, got {short(v)}")
            if len(v) > _ABOUT_MAX_CHARS:
                raise ValueError(
                    f"certificate: about.{k} has {len(v)} characters (at most {_ABOUT_MAX_CHARS})"
                )
            if _control_free(v) != v:
                raise ValueError(
                    f"certificate: about.{k} holds control characters ({short(v)}); "
                    "descriptive fields are plain text"
                )
        if self.route not in CERTIFICATE_ROUTES:
            raise ValueError(
                f"certificate: about.route must be one of {', '.join(CERTIFICATE_ROUTES)}, "
                f"got {short(self.route)}"
            )
        try:
            t = datetime.fromisoformat(self.written)
        except ValueError:
            t = None
        if t is None or t.tzinfo is None:
            raise ValueError(
                f"certificate: about.written must be an ISO 8601 time with its time zone "
                f"(2026-01-31T12:00:00+00:00), got {short(self.written)}"
            )

    @classmethod
    def now(cls, scenario: str, scenario_file: str, route: str) -> CertificateAbout:
        """A record written now by this lagproof (control characters in names escaped).

        Parameters
        ----------
        scenario : str
            The scenario's name.
        scenario_file : str
            The scenario file as given.
        route : str
            One of :data:`CERTIFICATE_ROUTES`.

        Returns
        -------
        CertificateAbout
        """
        from datetime import UTC, datetime

        from lagproof import __version__

        cut = lambda x: _control_free(str(x))[:_ABOUT_MAX_CHARS]  # noqa: E731
        return cls(
            scenario=cut(scenario),
            scenario_file=cut(scenario_file),
            route=route,
            lagproof_version=__version__,
            written=datetime.now(UTC).isoformat(timespec="seconds"),
        )

    def to_json(self) -> dict:
        """The ``about`` object of a stored certificate.

        Returns
        -------
        dict
            The five fields, as strings.
        """
        return {k: getattr(self, k) for k in _ABOUT_KEYS}

    @classmethod
    def from_json(cls, d: Any) -> CertificateAbout:
        """Inverse of :meth:`to_json`: exactly the five keys, each checked for form.

        Parameters
        ----------
        d : Any
            The stored ``about`` value.

        Returns
        -------
        CertificateAbout

        Raises
        ------
        ValueError
            Not an object, an unknown or missing key, or a field of the wrong form (the
            message names the key).
        """
        if not isinstance(d, dict):
            raise ValueError(f"certificate: about must be a JSON object, got {short(d)}")
        unknown = set(d) - set(_ABOUT_KEYS)
        if unknown:
            raise ValueError(
                f"certificate: unknown key(s) {', '.join(sorted(map(short, unknown)))} in "
                f"about; allowed: {list(_ABOUT_KEYS)}"
            )
        missing = [k for k in _ABOUT_KEYS if k not in d]
        if missing:
            raise ValueError(f"certificate: about: missing key(s) {', '.join(missing)}")
        return cls(**{k: d[k] for k in _ABOUT_KEYS})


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
    stated_claim : str or None
        The ``claim`` text as read from a stored certificate (:meth:`from_json`);
        :func:`check_certificate` requires it to equal :attr:`claim` exactly.
    about : CertificateAbout or None
        Where the certificate came from (scenario, route, version, time), as recorded by
        ``python -m lagproof certify``; descriptive only: not compared, not proven, and
        None for a certificate written without it (by the library, or before lagproof
        recorded it).
    """

    problem: ExactProblem
    P: RMatrix
    margin_lower_bound: Fraction
    smallest_pivot: Fraction | None
    P_lower_bound: Fraction
    Q_lower_bound: Fraction
    method: str
    seconds: float = field(default=0.0, compare=False)
    stated_claim: str | None = field(default=None, compare=False)
    about: CertificateAbout | None = field(default=None, compare=False)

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
        """JSON-ready dictionary: rationals as exact strings, ``about`` when recorded.

        Returns
        -------
        dict
        """
        about = {} if self.about is None else {"about": self.about.to_json()}
        return {
            "format": FORMAT,
            "claim": self.claim,
            "problem": self.problem.to_json(),
            "P": [[str(x) for x in r] for r in self.P],
            "margin_lower_bound": str(self.margin_lower_bound),
            "smallest_pivot": None if self.smallest_pivot is None else str(self.smallest_pivot),
            "P_lower_bound": str(self.P_lower_bound),
            "Q_lower_bound": str(self.Q_lower_bound),
            "method": self.method,
            **about,
        }

    @classmethod
    def from_json(cls, d: dict) -> Certificate:
        """Inverse of :meth:`to_json`; every value is type-checked, errors name the key.

        Numbers must be exact strings (``"p/q"``) or integers, as written by
        :meth:`to_json`, within :mod:`lagproof.numbers`' limits; JSON floats are rejected
        so that a stored claim is never rounded.  Unknown keys (top level or in
        ``problem``) are rejected; ``claim`` is required and kept in
        :attr:`stated_claim` for :func:`check_certificate` to compare.  ``about`` is
        optional (:class:`CertificateAbout`, checked for form only).
        """
        if not isinstance(d, dict):
            raise ValueError("certificate must be a JSON object")
        unknown = set(d) - _CERT_KEYS
        if unknown:
            raise ValueError(
                f"certificate: unknown key(s) {', '.join(sorted(map(short, unknown)))}; allowed: "
                f"{sorted(_CERT_KEYS)} (a certificate may not carry unverified fields)"
            )
        for key in sorted(_CERT_KEYS - {"smallest_pivot", "about"}):
            if key not in d:
                raise ValueError(f"certificate: missing key {key!r}")
        if d["format"] != FORMAT:
            raise ValueError(f"certificate: format must be {FORMAT!r}, got {short(d['format'])}")
        if not isinstance(d["claim"], str):
            raise ValueError(f"certificate: claim must be a string, got {short(d['claim'])}")

        def number(key: str, optional: bool = False) -> Fraction | None:
            v = d.get(key)
            if v is None and optional:
                return None
            if isinstance(v, bool) or not isinstance(v, str | int | JsonFloat):
                raise ValueError(
                    f"certificate: {key} must be an exact rational string, got {short(v)}"
                )
            return parse_exact(v, f"certificate: {key}", allow_float=False)

        if d["method"] not in ("ldl", "residual"):
            raise ValueError(
                f"certificate: method must be 'ldl' or 'residual', got {short(d['method'])}"
            )
        problem = d["problem"]
        if isinstance(problem, dict):
            unknown = set(problem) - _PROBLEM_KEYS
            if unknown:
                raise ValueError(
                    "certificate: unknown key(s) "
                    f"{', '.join(sorted(map(short, unknown)))} in problem; "
                    f"allowed: {sorted(_PROBLEM_KEYS)}"
                )
            if "lyapunov" not in problem:
                raise ValueError(
                    "certificate: problem: missing key 'lyapunov' (null when none is required)"
                )
            problem = {
                k: (exact_matrix(f"problem.{k}", v) if k in ("H", "K1", "K2", "beta") else v)
                for k, v in problem.items()
            }
        return cls(
            problem=ExactProblem.from_json(problem),
            P=rational_matrix("certificate: P", exact_matrix("certificate: P", d["P"])),
            margin_lower_bound=number("margin_lower_bound"),
            smallest_pivot=number("smallest_pivot", optional=True),
            P_lower_bound=number("P_lower_bound"),
            Q_lower_bound=number("Q_lower_bound"),
            method=d["method"],
            stated_claim=d["claim"],
            about=None if d.get("about") is None else CertificateAbout.from_json(d["about"]),
        )


#: Format tag of stored certificates.
FORMAT = "lagproof-certificate-1"
_CERT_KEYS = {
    "format",
    "claim",
    "problem",
    "P",
    "margin_lower_bound",
    "smallest_pivot",
    "P_lower_bound",
    "Q_lower_bound",
    "method",
    "about",
}
_PROBLEM_KEYS = {"H", "K1", "K2", "beta", "form", "lyapunov"}


def exact_matrix(name: str, M: Any) -> Any:
    """Entries of a stored matrix parsed exactly and boundedly (floats refused), shape kept.

    Parameters
    ----------
    name : str
        For messages (``"problem.H"``).
    M : any
        The JSON value; a non-list is returned unchanged so that
        :func:`~lagproof.certify.exact.rational_matrix` reports the shape error.

    Returns
    -------
    list of list of Fraction, or ``M`` unchanged when it is not a list of lists
    """
    if not isinstance(M, list) or not all(isinstance(r, list) for r in M):
        return M
    out = []
    for i, r in enumerate(M):
        row = []
        for j, x in enumerate(r):
            if isinstance(x, JsonFloat):
                label = name.split(": ")[-1]
                raise ValueError(
                    f"{name}[{i}][{j}]: {label} entries must be exact rational strings (got "
                    f'the float {short(x)}); write "p/q"'
                )
            if isinstance(x, str | int) and not isinstance(x, bool):
                row.append(parse_exact(x, f"{name}[{i}][{j}]", allow_float=False))
            else:
                row.append(x)  # rational_matrix names the type error
        out.append(row)
    return out


@dataclass(frozen=True)
class CertificationResult:
    """Result of :func:`certify`: a certificate, or refutations, and a message.

    Attributes
    ----------
    proven : bool
        Theorem 1's ``Φ(P) ≻ 0`` and ``P ≻ 0`` (and the Lyapunov matrix ``Q ≻ 0`` when
        ``problem.lyapunov`` is set) were all proven exactly.
    certificate : Certificate or None
        The exact proof when ``proven``, else None.
    refutations : tuple of Refutation
        Exact witnesses ``ζᵀ M ζ ≤ 0`` for each matrix that failed (empty when proven).
    lambda_min_phi_float : float
        Smallest float eigenvalue over the joint blocks of Φ(P) (informative only, not
        part of the proof).
    message : str
        One-line verdict (``"proven: lambda_min(Phi) > ..."`` or ``"not proven: ..."``).
    """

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
    lam = float(np.linalg.eigvalsh(fmpq_to_float(M)).min())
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
        Theorem 1 data (``H``, gains, Φ form, Lyapunov form) in exact rationals.
    P : N × N matrix-like
        The candidate Lyapunov weight.  Floats are rounded to ``decimals`` places if
        given (:func:`~lagproof.certify.exact.rationalise`), else read as typed decimals;
        rationals are used as they are.  Must be exactly symmetric.
    method : {"auto", "ldl", "residual"}, default "auto"
        Proof route for the Φ blocks (:func:`~lagproof.certify.pd.prove_pd`).
    decimals : int or None, default None
        Round ``P`` to this many decimal places and symmetrise before proving; None uses
        ``P`` exactly as given.

    Returns
    -------
    CertificationResult
        ``proven`` with a :class:`Certificate`, or refutations of every failing matrix.
    """
    t0 = time.perf_counter()
    R = rationalise(P, decimals) if decimals is not None else problem.rational_P(P)
    blocks = exact_phi_blocks(problem, R)
    lam = min(float(np.linalg.eigvalsh(fmpq_to_float(B)).min()) for B in blocks)
    refs: list[Refutation] = []
    N_method = "ldl" if problem.N <= LDL_MAX_SIZE else method
    pp = _prove_or_refute(fmpq_matrix(R), "P", N_method, refs)
    qp = None
    if problem.lyapunov is not None:
        qp = _prove_or_refute(exact_lyapunov(problem, R), "Q", N_method, refs)
    best, proofs = _prove_with_margin(blocks, lam, method)
    if best is None:
        for j, B in enumerate(blocks):
            r = refute(B, "Phi")
            if r is not None:
                refs.append(lift_refutation(r, j, problem.N, problem.n))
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
    screened : bool
        Rejected by a cheap comparison (problem, P, claim text, H structure, signs)
        before any exact verification; ``phi_ok``/``P_ok`` are then ``False`` unchecked.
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
    screened: bool = False


def problem_differences(stored: ExactProblem, expected: ExactProblem) -> list[str]:
    """Fields in which two exact problems differ (``[]``: identical, exactly).

    Parameters
    ----------
    stored : ExactProblem
        The problem read from a certificate.
    expected : ExactProblem
        The problem it should certify (e.g. built from a scenario).

    Returns
    -------
    list of str
        Names of the differing fields among ``N``, ``n``, ``H``, ``K1``, ``K2``,
        ``beta``, ``form``, ``lyapunov``, in that order (compared exactly).
    """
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
    pivots = [prove_pd(B, margin, "ldl").smallest_pivot for B in exact_phi_blocks(problem, P)]
    return None if any(p is None for p in pivots) else min(pivots)


def split_joint_blocks(F: fmpq_mat, N: int, n: int) -> list[fmpq_mat] | None:
    """The diagonal blocks of ``Σ F Σᵀ`` (:func:`lagproof.lmi.phi_block_permutation`), or None.

    None unless ``Σ F Σᵀ`` is *exactly* block diagonal, i.e. every entry of ``F`` that
    couples two different joints is zero (agent-major index ``h N n + a n + j`` has joint
    ``j = index mod n``).  Then ``F ≻ tI`` iff every block is.

    Parameters
    ----------
    F : fmpq_mat
        ``2nN × 2nN``, e.g. :func:`lagproof.certify.exact_phi_full` (ζ = [ξ; r] agent-major).
    N, n : int
        Agents and joints.

    Returns
    -------
    list of fmpq_mat or None
        ``n`` blocks of size ``2N``; block ``j`` lists ``ξ`` then ``r`` of agents
        ``0..N-1``, joint ``j`` -- the order of :func:`lagproof.certify.exact_phi_blocks`.
    """
    Z, d = F.numer_denom()
    rows = Z.tolist()
    for r, row in enumerate(rows):
        if any(any(row[k::n]) for k in range(n) if k != r % n):
            return None
    scale = fmpq(1, int(d))
    out = []
    for j in range(n):
        idx = [h * N * n + a * n + j for h in (0, 1) for a in range(N)]
        out.append(fmpq_mat(fmpz_mat([[rows[r][c] for c in idx] for r in idx])) * scale)
    return out


def check_certificate(
    cert: Certificate,
    method: str = "auto",
    expected: ExactProblem | None = None,
    expected_P: RMatrix | None = None,
) -> CertificateCheck:
    """Re-verify everything a certificate claims, from its exact data (no solver).

    Cheap comparisons first, so a certificate of another problem fails fast: the
    problem against ``expected`` (H, gains, N, n, Φ form, Lyapunov condition), ``P``
    against ``expected_P`` (a scenario's ``[lmi].P``), the stored claim text against the
    claim the data supports (:attr:`Certificate.claim`), the exact structure
    ``H = L + B`` with a spanning tree (:func:`~lagproof.certify.exact.h_structure_errors`)
    and the signs of the bounds.  Then, on the same structured exact route as
    :func:`certify` (the ``n`` joint blocks of size ``2N``, to which Φ is
    permutation-similar, so ``λ_min(Φ)`` is their minimum): ``Φ^(j) - margin·I ≻ 0``
    (LDLᵀ pivots, which also give the claimed ``smallest_pivot`` in the same pass, or
    the residual bound), ``P - P_margin·I ≻ 0`` and ``Q - Q_margin·I ≻ 0``.

    Parameters
    ----------
    cert : Certificate
    method : {"auto", "ldl", "residual"}
        ``"auto"``: the certificate's own method (as :func:`certify` chose it).
    expected : ExactProblem, optional
        The problem the certificate must be about.
    expected_P : N × N rationals, optional
        The P the certificate must use.

    Returns
    -------
    CertificateCheck
    """
    if method not in ("auto", "ldl", "residual"):
        raise ValueError(f"method must be 'auto', 'ldl' or 'residual', got {method!r}")
    prob = cert.problem

    def fail(msg: str, problem_ok: bool | None) -> CertificateCheck:
        return CertificateCheck(
            False, False, False, None, method, "INVALID: " + msg, None, problem_ok, True
        )

    problem_ok = None
    if expected is not None:
        diffs = problem_differences(prob, expected)
        if diffs:  # fail fast: nothing expensive for a certificate of another problem
            return fail("problem differs from the scenario: " + ", ".join(diffs), False)
        problem_ok = True
    if expected_P is not None and tuple(map(tuple, expected_P)) != cert.P:
        return fail("P differs from the scenario's [lmi].P", problem_ok)
    if cert.stated_claim is not None and cert.stated_claim != cert.claim:
        return fail(
            f"claim text {short(cert.stated_claim, 200)} is not what this certificate proves "
            f"({cert.claim!r})",
            problem_ok,
        )
    errs = h_structure_errors(prob.H, "problem.H")
    if errs:
        return fail("; ".join(errs), problem_ok)
    if cert.margin_lower_bound < 0 or cert.P_lower_bound <= 0:
        return fail("certificate claims a non-positive margin", problem_ok)
    if prob.lyapunov is not None and cert.Q_lower_bound <= 0:
        return fail("certificate claims a non-positive Q margin", problem_ok)
    if cert.method == "residual" and cert.margin_lower_bound == 0:
        return fail(
            "the residual route proves lambda_min >= margin, so margin 0 proves nothing", problem_ok
        )
    if cert.method == "residual" and cert.smallest_pivot is not None:
        return fail("smallest_pivot is claimed, but only the ldl route has pivots", problem_ok)
    if cert.method == "ldl" and cert.smallest_pivot is None:
        # certify always states the ldl route's smallest pivot: a certificate without it was
        # edited (accepting it would accept a certificate that differs from any certify wrote)
        return fail("the ldl route states its smallest pivot; this one has none", problem_ok)
    use = cert.method if method == "auto" else method
    strict = cert.method == "ldl"  # the claim's relation: ">" (ldl) or ">=" (residual)
    blocks = exact_phi_blocks(prob, cert.P)
    pivot_ok = None
    if use == "ldl":
        proofs = [prove_pd(B, cert.margin_lower_bound, "ldl") for B in blocks]
        phi_ok = all(p.proven for p in proofs)
        if cert.smallest_pivot is not None:
            pivot_ok = phi_ok and min(p.smallest_pivot for p in proofs) == cert.smallest_pivot
    else:
        phi_ok = all(_holds(B, cert.margin_lower_bound, "residual", strict) for B in blocks)
        if cert.smallest_pivot is not None:
            pivot_ok = _smallest_block_pivot(prob, cert.P, cert.margin_lower_bound) == (
                cert.smallest_pivot
            )
    # as certify chooses for P and Q (and as the claim states: ">" exactly when ldl)
    pq = "ldl" if prob.N <= LDL_MAX_SIZE or cert.method == "ldl" else "residual"
    pq_strict = pq == "ldl"
    P_ok = _holds(fmpq_matrix(cert.P), cert.P_lower_bound, pq, pq_strict)
    Q_ok = None
    if prob.lyapunov is not None:
        Q_ok = _holds(exact_lyapunov(prob, cert.P), cert.Q_lower_bound, pq, pq_strict)
    checks = (("Phi", phi_ok), ("P", P_ok), ("Q", Q_ok), ("smallest_pivot", pivot_ok))
    failed = [name for name, ok in checks if ok is False]
    valid = not failed
    msg = "valid" if valid else "INVALID: " + "; ".join(failed)
    return CertificateCheck(valid, phi_ok, P_ok, Q_ok, use, msg, pivot_ok, problem_ok)


def _holds(M: fmpq_mat, t: Fraction, method: str, strict: bool = True) -> bool:
    """``λ_min(M) > t`` proven (``≥ t`` when not ``strict``; residual route needs ``t > 0``)."""
    if method == "ldl":
        return prove_pd(M, t, "ldl").proven
    # residual: λ_min(M) ≥ s - ||E||_F must reach t; use s slightly below λ_min
    lam = float(np.linalg.eigvalsh(fmpq_to_float(M)).min())
    if not math.isfinite(lam):
        return False
    s = max(_round_down(lam * 0.9999), t)
    p = prove_pd(M, s, "residual") if s > 0 else None
    if p is None or p.lower_bound is None or not p.proven:
        return False
    return bool(p.lower_bound > t if strict else p.lower_bound >= t)


def save_certificate(cert: Certificate, path: Path | str) -> Path:
    """Write a certificate as JSON (rationals as exact strings ``"p/q"``) atomically.

    Parameters
    ----------
    cert : Certificate
        The certificate to store (:meth:`Certificate.to_json`).
    path : path-like
        Target file; written to a temporary file first, then renamed.

    Returns
    -------
    Path
        The path written.
    """
    return atomic_write_text(path, json.dumps(cert.to_json(), indent=1) + "\n")


def load_certificate(path: Path | str) -> Certificate:
    """Read a certificate written by :func:`save_certificate` (bounded, strict parsing).

    Parameters
    ----------
    path : path-like
        At most :data:`lagproof.numbers.MAX_INPUT_BYTES` bytes of UTF-8 JSON.

    Returns
    -------
    Certificate

    Raises
    ------
    ValueError
        Unreadable, too large, not JSON, not a certificate, or any field invalid (the
        message names the key).
    OSError
        The file cannot be read.
    """
    d = load_json(read_input(path, str(path)), str(path))
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ValueError(f"{path}: not a lagproof certificate (format key)")
    try:
        return Certificate.from_json(d)
    except RecursionError as exc:  # pragma: no cover - depth is bounded by load_json
        raise ValueError(f"{path}: nested too deeply") from exc
