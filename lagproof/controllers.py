"""The paper's distributed tracking laws, one class per law: eqs. (3), (11), (12) and (14)+(15).

Every law is evaluated for all ``N`` agents at once (arrays of shape ``(N, n)``)
and returns the torques ``τ`` together with the time derivative of its own
estimator state (``f̂`` for eqs. (3), (11), (12); ``Θ̂`` for eq. (15)).

Readings adopted (documented in the ledger):

* **Coupling term of eq. (3).** The law is printed with ``b_i0`` *inside* the sum
  over ``j``: ``Σ_j a_ij[(q_i − q_j) + b_i0 (q_i − q_0)]``.  The proof (compact
  form, ``(H ⊗ I_n) ξ``) uses ``Σ_j a_ij (q_i − q_j) + b_i0 (q_i − q_0)``.  The
  default ``coupling="compact"`` is the proof's reading (the one Theorem 1 is
  about); ``coupling="printed"`` implements the printed text, in which the
  leader term is multiplied by the in-degree ``Σ_j a_ij`` of agent ``i`` (so a
  pinned agent without neighbours never sees ``q_0``).
* **Adaptive law (9).** Printed ``f̂ = γ W``; the proof needs the update
  ``d f̂/dt = γ W`` with ``W = (M⁻¹η) ∘ sgn(M⁻¹η) = |M⁻¹η|`` (elementwise).
* **Eq. (3) is not smooth.** Besides the smooth ``η ∘ η ∘ sgn(η)`` term it keeps
  ``f̂ ∘ sgn(M⁻¹η)``, a discontinuous term, so it is flagged ``discontinuous``
  and simulated in sampled-data mode like eq. (12).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
import scipy.sparse

from lagproof._checks import real_array, real_scalar
from lagproof.graphs import LeaderGraph
from lagproof.leaders import LeaderSignals
from lagproof.provenance import Correction

__all__ = [
    "COMPACT_COUPLING",
    "EQ11_OWN_INERTIA",
    "EQ12_GRAVITY",
    "RATE_ADAPTATION",
    "ControlLaw",
    "Eq3FamilyLaw",
    "Eq3Gains",
    "Eq3Law",
    "Eq11Law",
    "Eq12Law",
    "Eq14Gains",
    "Eq14Law",
    "GraphArrays",
    "InformationUse",
    "PlantTerms",
    "coupling_forms_differ",
    "law_corrections",
    "solve_batched",
]


#: Eq. (3)'s coupling in the proof's compact form (the printed sum puts ``b_i0`` inside
#: the sum over ``j``).  Used only where the two differ: some pinned agent whose in-degree
#: is not 1 (:func:`law_corrections`).
COMPACT_COUPLING = Correction(
    "eq3-compact-coupling",
    printed="Σ_j a_ij[(q_i − q_j) + b_i0 (q_i − q_0)] (b_i0 inside the sum over j)",
    used="Σ_j a_ij (q_i − q_j) + b_i0 (q_i − q_0), the compact form (H ⊗ I_n) ξ of the proof",
    proof="ledger claim thm1-law3-compact",
)
#: Eq. (9) as an update law (printed as an assignment).
RATE_ADAPTATION = Correction(
    "eq9-rate-adaptation",
    printed="f̂ = γ W (an algebraic assignment)",
    used="d f̂/dt = γ W (an update law, f̂(0) the initial data)",
    proof="ledger claim thm1-eq9-law",
)
#: Law (12)'s gravity term.
EQ12_GRAVITY = Correction(
    "eq12-gravity-vector",
    printed="g in law (12)",
    used="G, the stacked gravity vector (as in law (3))",
    proof="ledger claim rem2-law12",
)
#: Law (11)'s sign term, agent by agent.
EQ11_OWN_INERTIA = Correction(
    "eq11-agent-inertia",
    printed="sgn(M⁻¹η) in law (11)",
    used="sgn(M_i⁻¹η_i), agent i's own inertia",
    proof="ledger claim rem1-law11",
)


def coupling_forms_differ(adjacency: np.ndarray, pinning: np.ndarray) -> bool:
    """Whether eq. (3)'s printed and compact couplings differ on this graph.

    The printed sum multiplies ``b_i0 (q_i − q_0)`` by the in-degree ``Σ_j a_ij``: the two
    agree exactly when every pinned agent has in-degree 1.

    Parameters
    ----------
    adjacency : (N, N) array_like
        ``a_ij``.
    pinning : (N,) array_like
        ``b_i0``.

    Returns
    -------
    bool
    """
    deg = np.asarray(adjacency, dtype=float).sum(axis=1)
    pinned = np.asarray(pinning, dtype=float) != 0
    return bool(np.any(deg[pinned] != 1.0))


def law_corrections(
    equation: str, coupling: str, adaptation: str, adjacency: np.ndarray, pinning: np.ndarray
) -> tuple[Correction, ...]:
    """The corrections of the printed law a run with this configuration uses.

    Parameters
    ----------
    equation : {"(3)", "(11)", "(12)", "(14)+(15)"} or the bare number
    coupling : {"compact", "printed"}
    adaptation : {"rate", "printed"}
    adjacency, pinning : array_like
        The graph (a correction is used only where it changes the law on it).

    Returns
    -------
    tuple of Correction
    """
    eq = str(equation).strip("()").split(")")[0]
    if eq.startswith("14"):
        return ()
    out: list[Correction] = []
    if coupling == "compact" and coupling_forms_differ(adjacency, pinning):
        out.append(COMPACT_COUPLING)
    if adaptation == "rate":
        out.append(RATE_ADAPTATION)
    if eq == "12":
        out.append(EQ12_GRAVITY)
    if eq == "11":
        out.append(EQ11_OWN_INERTIA)
    return tuple(out)


@dataclass(frozen=True, eq=False)
class PlantTerms:
    """The plant terms of the Lagrange dynamics (eq. (1)) at the current state.

    Attributes
    ----------
    M : (N, n, n) ndarray
        Inertia matrices ``M_i(q_i)``.
    Cdq : (N, n) ndarray
        Coriolis/centripetal terms ``C_i(q_i, q̇_i) q̇_i``.
    G : (N, n) ndarray
        Gravity vectors ``G_i(q_i)``.
    """

    M: np.ndarray
    Cdq: np.ndarray
    G: np.ndarray


class RegressorPlant(Protocol):
    """What eq. (14) needs from the plant model: the regressor of Property 3."""

    def Y(self, q: np.ndarray, dq: np.ndarray, xi: np.ndarray, dxi: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class GraphArrays:
    """A :class:`~lagproof.graphs.LeaderGraph` prepared for evaluating the laws at every step.

    Validation and ``H = L + B`` come from :class:`lagproof.graphs.LeaderGraph`
    (one definition of the Laplacian in the library); this class only caches
    ``H`` (as a CSR operator for large sparse graphs) and the in-degrees, which
    the laws use at every sample / right-hand-side call.  Graphs without a
    spanning tree are accepted here (``require_spanning_tree=False``): they are
    needed to simulate the printed reading of eq. (3), in which an isolated
    pinned agent loses the leader (:meth:`printed_eq3_graph`).

    Parameters
    ----------
    adjacency : ndarray (N, N)
        ``a_ij > 0`` when agent ``i`` receives from ``j``; nonnegative, zero diagonal.
    pinning : ndarray (N,)
        Nonnegative ``b_i0``.
    """

    adjacency: np.ndarray
    pinning: np.ndarray

    def __post_init__(self) -> None:
        lg = LeaderGraph(self.adjacency, self.pinning, require_spanning_tree=False)
        H, L = lg.H, lg.laplacian
        deg = np.diag(L).copy()  # l_ii = Σ_j a_ij
        for arr in (H, L, deg):
            arr.setflags(write=False)
        object.__setattr__(self, "adjacency", lg.adjacency)
        object.__setattr__(self, "pinning", lg.pinning)
        object.__setattr__(self, "leader_graph", lg)
        # cached: the laws evaluate the coupling at every sample / RHS call; large sparse
        # graphs use a CSR operator (a dense N x N product would dominate the RHS)
        object.__setattr__(self, "_H", H)
        sparse_op = H.shape[0] >= 64 and np.count_nonzero(H) < 0.1 * H.size
        object.__setattr__(self, "_Hop", scipy.sparse.csr_matrix(H) if sparse_op else H)
        object.__setattr__(self, "_deg", deg)
        object.__setattr__(self, "_L", L)

    @classmethod
    def from_leader_graph(cls, graph: LeaderGraph) -> GraphArrays:
        """From a :class:`~lagproof.graphs.LeaderGraph` (its arrays are reused)."""
        if not isinstance(graph, LeaderGraph):
            raise ValueError(f"graph must be a LeaderGraph, got {type(graph).__name__}")
        return cls(graph.adjacency, graph.pinning)

    @classmethod
    def from_H(cls, H: np.ndarray) -> GraphArrays:
        """From ``H = L + B`` via :meth:`lagproof.graphs.LeaderGraph.from_H`."""
        return cls.from_leader_graph(LeaderGraph.from_H(H))

    @property
    def N(self) -> int:
        """Number of followers."""
        return int(self.pinning.shape[0])

    @property
    def in_degree(self) -> np.ndarray:
        """``Σ_j a_ij`` for each agent."""
        return self._deg

    @property
    def H(self) -> np.ndarray:
        """``H = L + B`` (Sect. 2)."""
        return self._H

    def consensus_error(self, q: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """``e_i = Σ_j a_ij (q_i − q_j) + b_i0 (q_i − q0)``, i.e. ``(H ⊗ I_n) ξ`` (N, n)."""
        return self._Hop @ q - self.pinning[:, None] * q0

    def printed_eq3_graph(self) -> GraphArrays:
        """The graph whose :meth:`consensus_error` equals :meth:`printed_eq3_error`.

        The printed sum ``Σ_j a_ij [(q_i − q_j) + b_i0 (q_i − q0)]`` is the compact
        form with pinning ``b_i0 Σ_j a_ij`` instead of ``b_i0``.
        """
        return GraphArrays(self.adjacency, self.pinning * self._deg)

    def printed_eq3_error(self, q: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """Eq. (3) as printed: ``Σ_j a_ij [(q_i − q_j) + b_i0 (q_i − q0)]`` (N, n)."""
        deg = self._deg
        lap = self._L
        return lap @ q + (self.pinning * deg)[:, None] * (q - q0)


@dataclass(frozen=True)
class InformationUse:
    """Which signals a law uses at follower ``i``.

    Attributes
    ----------
    neighbour_positions, neighbour_velocities, own_velocity : bool
    leader_position : str
        ``"pinned followers only"`` (``b_i0 > 0``) for every law of the paper.
    leader_velocity, leader_acceleration : bool
        Used by every follower.
    model : str
        What must be known of the follower's own dynamics.
    note : str
    """

    neighbour_positions: bool
    neighbour_velocities: bool
    own_velocity: bool
    leader_position: str
    leader_velocity: bool
    leader_acceleration: bool
    model: str
    note: str = ""

    @classmethod
    def paper_pattern(cls, *, neighbour_velocities: bool, model: str, note: str) -> InformationUse:
        """The pattern shared by every law of the paper: neighbours' positions, own
        velocity, ``q0`` at pinned followers, ``q̇0`` and ``q̈0`` everywhere."""
        return cls(
            neighbour_positions=True,
            neighbour_velocities=neighbour_velocities,
            own_velocity=True,
            leader_position="pinned followers only",
            leader_velocity=True,
            leader_acceleration=True,
            model=model,
            note=note,
        )


def _positive(name: str, value: object) -> np.ndarray:
    arr = real_array(name, value)
    if arr.ndim > 2:
        raise ValueError(
            f"{name} must be a scalar, (n,) or (N, n) array of diagonals, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(
            f"{name} must be positive definite (positive finite diagonal), got {arr.tolist()}"
        )
    arr.setflags(write=False)
    return arr


def _check_diag(name: str, arr: np.ndarray, N: int, n: int) -> None:
    try:
        np.broadcast_to(arr, (N, n))
    except ValueError:
        raise ValueError(
            f"{name} has shape {arr.shape}; expected scalar, ({n},) or ({N}, {n})"
        ) from None


def solve_batched(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``M⁻¹ b`` for a stack of square matrices (e.g. ``M_i⁻¹ η_i`` of eq. (3) for all agents).

    For ``2 × 2`` matrices the closed form (Cramer's rule) is used: at the sizes of
    the closed-loop right-hand side (a few agents, called ~10⁵ times per run) it
    is several times faster than LAPACK's batched solve; larger matrices go through
    :func:`numpy.linalg.solve`.  No pivoting or conditioning check: ``M`` is meant
    to be an inertia matrix (symmetric positive definite, Property 1).

    Parameters
    ----------
    M : ndarray (..., n, n)
        Stacked matrices.
    b : ndarray (..., n)
        Right-hand sides, broadcast against ``M``'s leading axes.

    Returns
    -------
    ndarray (..., n)
        ``x`` with ``M x = b`` for every stacked matrix.
    """
    if M.shape[-1] == 2:
        a, c, d = M[..., 0, 0], M[..., 0, 1], M[..., 1, 1]
        e = M[..., 1, 0]
        b0, b1 = b[..., 0], b[..., 1]
        det = a * d - c * e
        shape = b.shape if b.shape == M.shape[:-1] else np.broadcast_shapes(b.shape, M.shape[:-1])
        out = np.empty(shape)
        out[..., 0] = (d * b0 - c * b1) / det
        out[..., 1] = (a * b1 - e * b0) / det
        return out
    return np.linalg.solve(M, b[..., None])[..., 0]


def _matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.einsum("kij,kj->ki", M, v)


class ControlLaw(ABC):
    """A distributed tracking law evaluated for all agents at once.

    Attributes
    ----------
    equation : str
        The paper's equation number(s).
    discontinuous : bool
        Whether ``τ`` contains ``sgn`` terms (then it is simulated in sampled-data mode).
    estimate_name : str
        Name of the per-agent estimator state.
    """

    equation: str = ""
    discontinuous: bool = False
    estimate_name: str = ""

    @abstractmethod
    def n_estimates(self, n: int, d: int) -> int:
        """Length of the per-agent estimator state for ``n`` joints and ``d`` parameters."""

    @abstractmethod
    def check(self, N: int, n: int, d: int) -> None:
        """Raise ``ValueError`` if the gains do not fit ``N`` agents with ``n`` joints."""

    @property
    @abstractmethod
    def information_claimed(self) -> InformationUse:
        """The signals the paper says the law uses."""

    @property
    @abstractmethod
    def information_needed(self) -> InformationUse:
        """The signals the formula really needs (read off the implementation)."""

    def corrections(self, graph: GraphArrays) -> tuple[Correction, ...]:
        """The corrections of the printed law this law uses on ``graph`` (none by default)."""
        return ()

    @abstractmethod
    def evaluate(
        self,
        t: float,
        q: np.ndarray,
        dq: np.ndarray,
        est: np.ndarray,
        leader: LeaderSignals,
        graph: GraphArrays,
        terms: PlantTerms,
        plant: RegressorPlant,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Torques ``τ`` (N, n) and estimator derivative (N, p) at time ``t``."""


@dataclass(frozen=True, eq=False)
class Eq3Gains:
    """Gains of eqs. (3) and (12): positive diagonal ``K1, K2, K3, β`` and scalar ``γ > 0``.

    Each matrix gain is given by its diagonal: a scalar, ``(n,)`` (per joint,
    shared by all agents) or ``(N, n)`` (per agent and joint).

    Parameters
    ----------
    K1, K2, K3, beta : array_like
    gamma : float
        Adaptation gain of eq. (9) (read as ``d f̂/dt = γ W``).
    coupling : {"compact", "printed"}
        Reading of the coupling term (module docstring).
    adaptation : {"rate", "printed"}
        ``"rate"``: eq. (9) as the update law ``d f̂/dt = γ W`` the proof needs;
        ``"printed"``: literally ``f̂ = γ W`` (an algebraic assignment; the estimator
        state is then unused and ``f̂ ∘ sgn(M⁻¹η) = γ M⁻¹η`` is smooth).
    """

    K1: np.ndarray
    K2: np.ndarray
    K3: np.ndarray
    beta: np.ndarray
    gamma: float
    coupling: Literal["compact", "printed"] = "compact"
    adaptation: Literal["rate", "printed"] = "rate"

    def __post_init__(self) -> None:
        for name in ("K1", "K2", "K3", "beta"):
            object.__setattr__(self, name, _positive(name, getattr(self, name)))
        object.__setattr__(self, "gamma", real_scalar("gamma", self.gamma, positive=True))
        if self.coupling not in ("compact", "printed"):
            raise ValueError(f"coupling must be 'compact' or 'printed', got {self.coupling!r}")
        if self.adaptation not in ("rate", "printed"):
            raise ValueError(f"adaptation must be 'rate' or 'printed', got {self.adaptation!r}")

    def check(self, N: int, n: int) -> None:
        """Raise ``ValueError`` unless every gain broadcasts to ``(N, n)``."""
        for name in ("K1", "K2", "K3", "beta"):
            _check_diag(name, getattr(self, name), N, n)


class _DisturbanceLaw(ControlLaw):
    """Shared machinery of eqs. (3), (11), (12): they differ only in the robust term."""

    estimate_name = "fhat"
    #: Whether the robust K3 term itself is discontinuous (eq. (12)).
    _sgn_robust = False

    def __init__(self, gains: Eq3Gains):
        if not isinstance(gains, Eq3Gains):
            raise ValueError(f"gains must be Eq3Gains, got {type(gains).__name__}")
        self.gains = gains

    @property
    def discontinuous(self) -> bool:  # type: ignore[override]
        """``f̂ ∘ sgn(M⁻¹η)`` is discontinuous unless eq. (9) is read literally (``f̂ = γW``)."""
        return self._sgn_robust or self.gains.adaptation == "rate"

    def n_estimates(self, n: int, d: int) -> int:
        return n

    def check(self, N: int, n: int, d: int) -> None:
        self.gains.check(N, n)

    def corrections(self, graph: GraphArrays) -> tuple[Correction, ...]:
        """See :func:`law_corrections` (the gains' coupling and adaptation readings)."""
        return law_corrections(
            self.equation,
            self.gains.coupling,
            self.gains.adaptation,
            graph.adjacency,
            graph.pinning,
        )

    @abstractmethod
    def _robust(self, eta: np.ndarray) -> np.ndarray:
        """The term multiplied by ``M K3``: ``η∘η∘sgn(η)`` (eq. (3)) or ``sgn(η)`` (eq. (12))."""

    #: What the paper says the law uses (class-level: the law registry declares it).
    INFORMATION_CLAIMED = InformationUse.paper_pattern(
        neighbour_velocities=False,
        model="not stated (adaptive only in the disturbance bound f*)",
        note="Sect. 1/Remark 3: 'only positions measurement of the neighbors'.",
    )
    #: What the formula really needs (read off :meth:`evaluate`).
    INFORMATION_NEEDED = InformationUse.paper_pattern(
        neighbour_velocities=False,
        model="exact M_i, C_i, G_i (cancelled in τ_i and used in M_i⁻¹η_i)",
        note="Position-only claim holds: η_i uses neighbours' positions and own velocity; "
        "but the law needs the exact model of the follower, unlike eq. (14).",
    )

    @property
    def information_claimed(self) -> InformationUse:
        return self.INFORMATION_CLAIMED

    @property
    def information_needed(self) -> InformationUse:
        return self.INFORMATION_NEEDED

    #: Which robust term the compiled kernel evaluates (lagproof.kernels._eq3_family); only
    #: used when the class that sets it also defines ``_robust`` (a subclass that overrides
    #: ``_robust`` alone runs the numpy path).
    _kernel_mode: int | None = None

    def _fused(self, e, dq, est, leader, terms) -> tuple[np.ndarray, np.ndarray] | None:
        """τ and dest from the compiled kernel, or None when it does not apply (numpy path)."""
        mode = self._kernel_mode
        if mode is None:
            return None
        mro = type(self).__mro__
        owner_mode = next(c for c in mro if "_kernel_mode" in c.__dict__)
        owner_robust = next(c for c in mro if "_robust" in c.__dict__)
        if owner_mode is not owner_robust:
            return None
        from lagproof.kernels import as_kernel_array as arr
        from lagproof.kernels import law_kernel, run_rows

        kern = law_kernel("eq3_family")
        N, n = dq.shape
        dq0, ddq0 = arr(leader.dq0), arr(leader.ddq0)
        if kern is None or dq0.shape != (n,) or ddq0.shape != (n,) or terms.M.shape != (N, n, n):
            return None
        cached = self.__dict__.get("_kernel_gains")
        if cached is None or cached[0] != (N, n):
            g = self.gains
            b = lambda a: arr(np.broadcast_to(a, (N, n)))  # noqa: E731
            power = getattr(self, "power", np.zeros(()))
            pw = arr(np.broadcast_to(np.reshape(power, (-1,)), (N,)))
            cached = ((N, n), b(g.K1 + g.K2), b(g.beta), b(g.K3), pw)
            self.__dict__["_kernel_gains"] = cached
        _, K12, beta, K3, pw = cached
        T = np.concatenate([terms.M.reshape(N, n * n), terms.Cdq, terms.G], axis=1)
        tau, dest = np.empty((N, n)), np.empty((N, n))
        g = self.gains
        E, DQ, EST = arr(e), arr(dq), arr(est)
        mode, gamma, rate = int(mode), float(g.gamma), g.adaptation == "rate"

        def call(fn, lo, hi):  # agents are independent: a split by rows is bit-identical
            r = slice(lo, hi)
            fn(
                E[r], DQ[r], EST[r], dq0, ddq0, K12[r], beta[r], K3[r], pw[r], mode, gamma,
                rate, T[r], tau[r], dest[r],
            )  # fmt: skip

        run_rows(kern, N, call)
        return tau, dest

    def evaluate(self, t, q, dq, est, leader, graph, terms, plant):
        """Eq. (3)/(12): ``τ = C q̇ + G + M q̈0 − M β η − M K3 ρ(η) − f̂ ∘ sgn(M⁻¹η)``.

        ``η_i = (K1i + K2i) e_i + (q̇_i − q̇0)`` with ``e`` the coupling term and
        ``d f̂/dt = γ |M⁻¹η|`` (eq. (9) read as an update law).
        """
        g = self.gains
        if g.coupling == "compact":
            e = graph.consensus_error(q, leader.q0)
        else:
            e = graph.printed_eq3_error(q, leader.q0)
        fused = self._fused(e, dq, est, leader, terms)
        if fused is not None:
            return fused
        eta = (g.K1 + g.K2) * e + (dq - leader.dq0)
        minv_eta = solve_batched(terms.M, eta)
        inner = leader.ddq0 - g.beta * eta - g.K3 * self._robust(eta)
        if g.adaptation == "rate":
            fhat, dest = est, g.gamma * np.abs(minv_eta)
        else:  # printed (9): f̂ = γ W is an assignment, the estimator state stays put
            fhat, dest = g.gamma * np.abs(minv_eta), np.zeros_like(est)
        tau = terms.Cdq + terms.G + _matvec(terms.M, inner) - fhat * np.sign(minv_eta)
        return tau, dest


class Eq3FamilyLaw(_DisturbanceLaw):
    """Eqs. (3)/(12) with robust term ``M K3 |η|^p ∘ sgn(η)`` (elementwise).

    ``p = 2`` is eq. (3) (``η ∘ η ∘ sgn η``), ``p = 0`` is eq. (12) (``sgn η``).
    ``p`` may be given per agent, shape ``(N,)``, so that runs of both laws can be
    stacked into one network (:meth:`lagproof.simulate.Network.stack`).

    Parameters
    ----------
    gains : Eq3Gains
    power : float or array (N,)
        Nonnegative exponents.
    """

    equation = "(3)/(12)"

    def __init__(self, gains: Eq3Gains, power: float | np.ndarray):
        super().__init__(gains)
        p = real_array("power", power)
        if p.ndim > 1 or not np.all(np.isfinite(p)) or np.any(p < 0):
            raise ValueError(f"power must be a nonnegative scalar or (N,) array, got {power!r}")
        self.power = p if p.ndim == 0 else p[:, None]

    def check(self, N: int, n: int, d: int) -> None:
        super().check(N, n, d)
        if self.power.ndim and self.power.shape[0] != N:
            raise ValueError(f"power has {self.power.shape[0]} entries, expected N = {N}")

    @property
    def _sgn_robust(self) -> bool:  # type: ignore[override]
        return bool(np.any(self.power == 0))

    def corrections(self, graph: GraphArrays) -> tuple[Correction, ...]:
        """Those of eq. (3), and eq. (12)'s gravity term if some agent runs ``p = 0``."""
        law = "(12)" if self._sgn_robust else "(3)"
        return law_corrections(
            law, self.gains.coupling, self.gains.adaptation, graph.adjacency, graph.pinning
        )

    def _robust(self, eta: np.ndarray) -> np.ndarray:
        return np.abs(eta) ** self.power * np.sign(eta)

    _kernel_mode = 2


class Eq3Law(_DisturbanceLaw):
    """Eq. (3): robust term ``M K3 (η ∘ η ∘ sgn η)``, Theorem 1.

    Parameters
    ----------
    gains : Eq3Gains
    """

    equation = "(3)"

    def _robust(self, eta: np.ndarray) -> np.ndarray:
        return eta * np.abs(eta)

    _kernel_mode = 0


class Eq12Law(_DisturbanceLaw):
    """Eq. (12) (Remark 2): robust term ``M K3 sgn(η)``, the chattering variant.

    Parameters
    ----------
    gains : Eq3Gains
    """

    equation = "(12)"
    _sgn_robust = True

    def _robust(self, eta: np.ndarray) -> np.ndarray:
        return np.sign(eta)

    _kernel_mode = 1


class Eq11Law(Eq3Law):
    """Eq. (11): eq. (3) with scalar ``K1 = K2 = K3 = k`` and scalar ``β``.

    ``τ_i = C_i q̇_i + G_i + M_i q̈0 − M_i β{2k e_i + (q̇_i − q̇0)}
    − M_i k[η_i∘η_i∘sgn η_i] − f̂_i∘sgn(M_i⁻¹η_i)`` with ``η_i = 2k e_i + (q̇_i − q̇0)``.

    Parameters
    ----------
    k, beta, gamma : float
        Positive finite scalars (eq. (11) is stated for scalar gains; an array
        raises ``ValueError`` naming the argument).
    """

    equation = "(11)"

    def __init__(self, k: float, beta: float, gamma: float):
        for name, v in (("k", k), ("beta", beta), ("gamma", gamma)):
            if np.ndim(v) != 0:
                raise ValueError(f"{name} must be a scalar for eq. (11), got shape {np.shape(v)}")
            if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
                raise ValueError(f"{name} must be a real scalar for eq. (11), got {v!r}")
        super().__init__(Eq3Gains(K1=k, K2=k, K3=k, beta=beta, gamma=float(gamma)))
        self.k, self.beta, self.gamma = float(k), float(beta), float(gamma)


@dataclass(frozen=True, eq=False)
class Eq14Gains:
    """Gains of eqs. (14)-(15): ``c1 > 0`` and ``Γ_i`` symmetric positive definite.

    Parameters
    ----------
    c1 : float
        Feedback gain of the virtual control ``v*``.
    Gamma : float or array (d, d) or (N, d, d)
        Adaptation gain; a scalar means ``Γ_i = Gamma · I_d``.
    c2 : float, optional
        Only appears in the proof (eq. (20)), not in the law; kept for the record.
    """

    c1: float
    Gamma: np.ndarray
    c2: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "c1", real_scalar("c1", self.c1, positive=True))
        if self.c2 is not None:
            object.__setattr__(self, "c2", real_scalar("c2", self.c2, positive=True))
        G = real_array("Gamma", self.Gamma)
        if G.ndim == 0:
            if not (np.isfinite(G) and G > 0):
                raise ValueError(f"Gamma must be positive, got {G}")
        elif G.ndim in (2, 3) and G.shape[-1] == G.shape[-2]:
            if not np.all(np.isfinite(G)) or not np.allclose(G, np.swapaxes(G, -1, -2)):
                raise ValueError("Gamma must be finite and symmetric")
            if np.any(np.linalg.eigvalsh(G) <= 0):
                raise ValueError("Gamma must be positive definite")
        else:
            raise ValueError(f"Gamma must be a scalar, (d, d) or (N, d, d), got shape {G.shape}")
        G.setflags(write=False)
        object.__setattr__(self, "Gamma", G)


class Eq14Law(ControlLaw):
    """Eq. (14) with adaptation (15): ``τ_i = Y_i(q_i, q̇_i, v*_i, v̇*_i) Θ̂_i − z_i``.

    ``v*_i = q̇0 − c1 e_i``, ``z_i = q̇_i − v*_i``, ``dΘ̂_i/dt = −Γ_i Y_iᵀ z_i``.
    ``v̇*_i = q̈0 − c1 ė_i`` with ``ė_i = Σ_j a_ij (q̇_i − q̇_j) + b_i0 (q̇_i − q̇0)``:
    the regressor needs the *neighbours' velocities* (see :attr:`information_needed`).

    Parameters
    ----------
    gains : Eq14Gains
    """

    equation = "(14)+(15)"
    discontinuous = False
    estimate_name = "theta_hat"

    def __init__(self, gains: Eq14Gains):
        if not isinstance(gains, Eq14Gains):
            raise ValueError(f"gains must be Eq14Gains, got {type(gains).__name__}")
        self.gains = gains

    def n_estimates(self, n: int, d: int) -> int:
        return d

    def check(self, N: int, n: int, d: int) -> None:
        G = self.gains.Gamma
        if G.ndim == 2 and G.shape != (d, d):
            raise ValueError(f"Gamma has shape {G.shape}, expected ({d}, {d})")
        if G.ndim == 3 and G.shape != (N, d, d):
            raise ValueError(f"Gamma has shape {G.shape}, expected ({N}, {d}, {d})")

    #: What the paper says the law uses (class-level: the law registry declares it).
    INFORMATION_CLAIMED = InformationUse.paper_pattern(
        neighbour_velocities=False,
        model="regressor Y_i only (Θ_i adapted)",
        note="Sect. 3.2 stresses only that a subset of followers knows q0.",
    )
    #: What the formula really needs (read off :meth:`evaluate`).
    INFORMATION_NEEDED = InformationUse.paper_pattern(
        neighbour_velocities=True,
        model="regressor Y_i only (Θ_i adapted)",
        note="v̇*_i = q̈0 − c1 ė_i contains Σ_j a_ij (q̇_i − q̇_j): neighbours' velocities.",
    )

    @property
    def information_claimed(self) -> InformationUse:
        return self.INFORMATION_CLAIMED

    @property
    def information_needed(self) -> InformationUse:
        return self.INFORMATION_NEEDED

    def evaluate(self, t, q, dq, est, leader, graph, terms, plant):
        """Eqs. (14)-(15) for all agents; returns ``τ`` (N, n) and ``dΘ̂/dt`` (N, d)."""
        c1 = self.gains.c1
        e = graph.consensus_error(q, leader.q0)
        de = graph.consensus_error(dq, leader.dq0)
        vstar = leader.dq0 - c1 * e
        dvstar = leader.ddq0 - c1 * de
        z = dq - vstar
        Y = plant.Y(q, dq, vstar, dvstar)  # (N, n, d)
        tau = np.einsum("kij,kj->ki", Y, est) - z
        ytz = np.einsum("kij,ki->kj", Y, z)
        G = self.gains.Gamma
        dest = -G * ytz if G.ndim == 0 else -np.einsum("...ab,...b->...a", G, ytz)
        return tau, dest
