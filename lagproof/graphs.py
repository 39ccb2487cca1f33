"""Directed leader-follower graphs: adjacency, Laplacian, pinning and ``H = L + B`` (Sect. 2).

Conventions (the paper's, Sect. 2)
----------------------------------
* Followers are agents ``1..N``; the leader is agent ``0``.  Arrays are indexed
  ``0..N-1`` (array row ``i`` is paper agent ``i + 1``); every message that names
  agents uses the paper's numbering ``1..N``.
* ``a_ij > 0`` when agent ``i`` *receives* information from agent ``j``; the paper's
  edge ``(j, i)`` ("agent i can obtain information from agent j") and the arrow
  ``j -> i`` of Fig. 1 both point in the direction information flows.
* ``L = [l_ij]`` with ``l_ii = sum_k a_ik`` and ``l_ij = -a_ij``; ``B = diag(b_10..b_N0)``
  with ``b_i0 > 0`` when follower ``i`` receives the leader's position; ``H = L + B``.

The graph *with the leader* has a spanning tree rooted at the leader iff every
follower is reachable from the leader along information arrows; then ``H`` is a
nonsingular M-matrix, hence positive stable (all eigenvalues in the open right
half-plane) -- the fact Sect. 2 relies on.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

__all__ = [
    "GraphReport",
    "LeaderGraph",
    "laplacian_matrix",
    "leading_principal_minors",
    "pinned_laplacian",
    "random_leader_graph",
    "unreachable_agents",
]

#: Absolute tolerance for deciding that a printed ``H`` entry is zero / a row sum is
#: non-negative in :meth:`LeaderGraph.from_H` (printed matrices are exact small
#: integers or short decimals, so anything this small is round-off).
H_ZERO_TOL = 1e-12


def _as_square(name: str, a: Any) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name} must be a square 2-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} has non-finite entries")
    return arr


def _agent_id(arg: str, entry: Any, value: Any) -> int:
    """An agent number from user input; non-integers (e.g. ``1.7``) are rejected, not truncated."""
    if isinstance(value, bool):
        raise ValueError(f"{arg} entry {entry!r}: agent id {value!r} is not an integer")
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating) and float(value).is_integer():
        return int(value)
    raise ValueError(f"{arg} entry {entry!r}: agent id {value!r} is not an integer")


def _weight(arg: str, entry: Any, value: Any) -> float:
    """A finite positive weight from user input (a zero weight would silently drop the arrow)."""
    try:
        w = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{arg} entry {entry!r}: weight {value!r} is not a number") from None
    if not (np.isfinite(w) and w > 0):
        raise ValueError(f"{arg} entry {entry!r}: weight {value!r} must be finite and positive")
    return w


def laplacian_matrix(adjacency: np.ndarray) -> np.ndarray:
    """Graph Laplacian ``L = diag(A 1) - A`` of Sect. 2 (``l_ii = sum_k a_ik``, ``l_ij = -a_ij``).

    Parameters
    ----------
    adjacency : (N, N) array
        ``a_ij > 0`` when agent ``i`` receives from agent ``j``; zero diagonal.

    Returns
    -------
    ndarray, shape (N, N)
        The Laplacian ``L`` (zero row sums).
    """
    A = _as_square("adjacency", adjacency)
    return np.diag(A.sum(axis=1)) - A


def pinned_laplacian(adjacency: np.ndarray, pinning: np.ndarray) -> np.ndarray:
    """``H = L + B`` with ``B = diag(b_10, ..., b_N0)`` (Sect. 2).

    Parameters
    ----------
    adjacency : (N, N) array
        Follower adjacency, as for :func:`laplacian_matrix`.
    pinning : (N,) array
        Leader weights ``b_i0 >= 0`` (``> 0`` when agent ``i`` receives from the leader).

    Returns
    -------
    ndarray, shape (N, N)
        ``H = L + diag(pinning)``.
    """
    b = np.asarray(pinning, dtype=float)
    return laplacian_matrix(adjacency) + np.diag(b)


def unreachable_agents(adjacency: np.ndarray, pinning: np.ndarray) -> tuple[int, ...]:
    """Followers (paper numbering ``1..N``) the leader cannot reach along information arrows.

    Breadth-first search from the leader: the leader reaches every pinned agent
    (``b_i0 > 0``), and agent ``j`` reaches agent ``i`` when ``a_ij > 0``.  The empty
    tuple means the leader-augmented graph has a spanning tree rooted at the leader.

    Parameters
    ----------
    adjacency : (N, N) array
        Follower adjacency (``a_ij > 0``: ``i`` receives from ``j``).
    pinning : (N,) array
        Leader weights ``b_i0``.

    Returns
    -------
    tuple of int
        The unreachable followers in increasing order, numbered ``1..N``.
    """
    A = np.asarray(adjacency, dtype=float)
    b = np.asarray(pinning, dtype=float)
    N = A.shape[0]
    seen = np.zeros(N, dtype=bool)
    queue = deque(int(i) for i in np.flatnonzero(b > 0))
    seen[list(queue)] = True
    receivers = [np.flatnonzero(A[:, j] > 0) for j in range(N)]  # who listens to j
    while queue:
        j = queue.popleft()
        for i in receivers[j]:
            if not seen[i]:
                seen[i] = True
                queue.append(int(i))
    return tuple(int(i) + 1 for i in np.flatnonzero(~seen))


def leading_principal_minors(M: np.ndarray) -> tuple[Fraction, ...]:
    """Exact leading principal minors of a matrix with (decimal-exact) float entries.

    Entries are converted with ``Fraction(repr(x))`` -- the shortest decimal that
    round-trips, i.e. the printed value -- and the minors come from fraction-free
    elimination (python-flint ``fmpz_mat.fflu``), so the signs are exact.

    Parameters
    ----------
    M : (n, n) array
        The matrix; each float is read as its shortest round-tripping decimal.

    Returns
    -------
    tuple of Fraction
        The ``n`` leading principal minors ``det M[:k, :k]``, ``k = 1..n``, exactly.
    """
    from flint import fmpz_mat

    M = np.asarray(M, dtype=float)
    F = [[Fraction(repr(float(x))) for x in row] for row in M]
    den = math.lcm(*(x.denominator for row in F for x in row)) if F else 1
    Z = fmpz_mat([[int(x * den) for x in row] for row in F])
    P, _, _, U = Z.fflu()
    n = M.shape[0]
    identity = fmpz_mat([[int(i == j) for j in range(n)] for i in range(n)])
    if P != identity:  # noqa: SIM300
        # a zero leading minor forced a row exchange: report minors directly
        return tuple(
            Fraction(int(fmpz_mat([r[:k] for r in Z.tolist()[:k]]).det()), den**k)
            for k in range(1, n + 1)
        )
    return tuple(Fraction(int(U[k, k]), den ** (k + 1)) for k in range(n))


@dataclass(frozen=True)
class GraphReport:
    """Spectrum and spanning-tree facts of a leader-follower graph.

    Attributes
    ----------
    eigenvalues : tuple of complex
        Eigenvalues of ``H`` sorted by real part, then imaginary part (rounded to 12 digits).
    min_real_part : float
        Smallest real part of an eigenvalue of ``H``.
    positive_stable : bool
        All eigenvalues in the open right half-plane, decided *exactly*: ``H`` is a
        Z-matrix, so it is positive stable iff all its leading principal minors are
        positive (nonsingular M-matrix criterion).
    has_spanning_tree : bool
        The leader reaches every follower.
    unreachable : tuple of int
        Followers (``1..N``) the leader cannot reach.
    pinned : tuple of int
        Followers (``1..N``) with ``b_i0 > 0``.
    minors : tuple of Fraction
        Exact leading principal minors of ``H``.
    message : str
        One-line summary.
    """

    eigenvalues: tuple[complex, ...]
    min_real_part: float
    positive_stable: bool
    has_spanning_tree: bool
    unreachable: tuple[int, ...]
    pinned: tuple[int, ...]
    minors: tuple[Fraction, ...]
    message: str


@dataclass(frozen=True, eq=False)
class LeaderGraph:
    """A directed leader-follower graph with a spanning tree rooted at the leader (Sect. 2).

    Parameters
    ----------
    adjacency : (N, N) array_like
        ``a_ij >= 0``, ``a_ij > 0`` when agent ``i`` receives from agent ``j``; zero diagonal.
    pinning : (N,) array_like
        ``b_i0 >= 0``, positive when agent ``i`` receives the leader's position.
    require_spanning_tree : bool, default True
        Reject graphs in which the leader cannot reach every follower (the paper's
        standing assumption).  Set to False only to study such graphs.

    Raises
    ------
    ValueError
        Non-square or non-finite adjacency, negative weights, self-loops, size
        mismatch, no pinned agent, or (when required) agents the leader cannot reach
        -- the message names them.
    """

    adjacency: np.ndarray
    pinning: np.ndarray
    require_spanning_tree: bool = True

    def __post_init__(self) -> None:
        A = _as_square("adjacency", self.adjacency)
        b = np.array(self.pinning, dtype=float)
        if A.shape[0] < 1:
            raise ValueError("adjacency must have at least one agent")
        if b.ndim != 1 or b.shape[0] != A.shape[0]:
            raise ValueError(
                f"pinning must have shape ({A.shape[0]},) to match adjacency, got {b.shape}"
            )
        if not np.all(np.isfinite(b)):
            raise ValueError("pinning has non-finite entries")
        if np.any(A < 0):
            i, j = np.argwhere(A < 0)[0]
            raise ValueError(f"adjacency has a negative weight a_{i + 1}{j + 1} = {A[i, j]}")
        if np.any(np.diag(A) != 0):
            i = int(np.flatnonzero(np.diag(A) != 0)[0])
            raise ValueError(f"adjacency has a self-loop at agent {i + 1} (a_ii must be 0)")
        if np.any(b < 0):
            i = int(np.flatnonzero(b < 0)[0])
            raise ValueError(f"pinning has a negative weight b_{i + 1}0 = {b[i]}")
        if self.require_spanning_tree:
            missing = unreachable_agents(A, b)
            if missing:
                # at most 10 named: an N = 20000 chain must not print 19,999 numbers
                who = ", ".join(map(str, missing[:10])) + (
                    f", ... ({len(missing)} agents in all)" if len(missing) > 10 else ""
                )
                raise ValueError(
                    "no spanning tree rooted at the leader: the leader cannot reach "
                    f"agent(s) {who} (numbered 1..N as in the paper)"
                )
        A.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "adjacency", A)
        object.__setattr__(self, "pinning", b)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LeaderGraph):
            return NotImplemented
        return bool(
            np.array_equal(self.adjacency, other.adjacency)
            and np.array_equal(self.pinning, other.pinning)
        )

    __hash__ = None  # type: ignore[assignment]  # arrays: equality without hashing

    # ------------------------------------------------------------------ properties
    @property
    def N(self) -> int:
        """Number of followers."""
        return int(self.adjacency.shape[0])

    @property
    def laplacian(self) -> np.ndarray:
        """``L`` of Sect. 2."""
        return laplacian_matrix(self.adjacency)

    @property
    def B(self) -> np.ndarray:
        """``B = diag(b_10, ..., b_N0)`` of Sect. 2."""
        return np.diag(self.pinning)

    @property
    def H(self) -> np.ndarray:
        """``H = L + B`` of Sect. 2."""
        return self.laplacian + self.B

    @property
    def pinned(self) -> tuple[int, ...]:
        """Followers (numbered ``1..N``) that receive the leader's position."""
        return tuple(int(i) + 1 for i in np.flatnonzero(self.pinning > 0))

    def edges(self) -> list[tuple[int, int, float]]:
        """Information arrows ``(j, i, a_ij)`` (``j -> i``; leader = 0), sorted."""
        out = [(0, int(i) + 1, float(self.pinning[i])) for i in np.flatnonzero(self.pinning > 0)]
        for i, j in np.argwhere(self.adjacency > 0):
            out.append((int(j) + 1, int(i) + 1, float(self.adjacency[i, j])))
        return sorted(out)

    # ---------------------------------------------------------------- constructors
    @classmethod
    def from_adjacency(cls, A: Any, b: Any) -> LeaderGraph:
        """From adjacency ``A`` (``a_ij > 0``: i receives from j) and pinning vector ``b``."""
        return cls(np.asarray(A, dtype=float), np.asarray(b, dtype=float))

    @classmethod
    def from_edges(
        cls,
        N: int,
        edges: Iterable[tuple[int, int] | tuple[int, int, float]],
        pinned: Iterable[int] | Mapping[int, float] = (),
    ) -> LeaderGraph:
        """From information arrows between agents numbered ``0`` (leader) and ``1..N``.

        Parameters
        ----------
        N : int
            Number of followers.
        edges : iterable of ``(j, i)`` or ``(j, i, w)``
            Agent ``i`` receives from agent ``j`` with weight ``w`` (default 1): the
            paper's edge ``(j, i)`` and Fig. 1's arrow ``j -> i``.  ``j = 0`` pins ``i``.
        pinned : iterable of int or mapping int -> float
            Followers receiving the leader (weight 1, or the mapped weight).

        Raises
        ------
        ValueError
            Naming the bad entry: an agent id that is not an integer (``1.7`` is not
            truncated to 1) or out of range, a self-loop, a weight that is not finite
            and positive, the same arrow ``j -> i`` given twice, or the same agent pinned
            twice (in ``pinned``, as an edge ``(0, i)``, or both) -- a second entry
            would otherwise silently overwrite the first.
        """
        if isinstance(N, bool) or not isinstance(N, int | np.integer) or N < 1:
            raise ValueError(f"N must be a positive integer, got {N!r}")
        A = np.zeros((N, N))
        b = np.zeros(N)
        # where each weight came from, so a second entry for the same slot is named
        seen_pin: dict[int, str] = {}
        seen_edge: dict[tuple[int, int], str] = {}
        items = pinned.items() if isinstance(pinned, Mapping) else ((p, 1.0) for p in pinned)
        for p, w in items:
            p_id = _agent_id("pinned", p, p)
            if not 1 <= p_id <= N:
                raise ValueError(f"pinned agent {p!r} is not in 1..{N}")
            if p_id in seen_pin:
                raise ValueError(f"pinned agent {p!r} is given twice")
            seen_pin[p_id] = f"pinned agent {p!r}"
            b[p_id - 1] = _weight("pinned", p, w)
        for e in edges:
            if len(e) not in (2, 3):
                raise ValueError(f"edges entries must be (j, i) or (j, i, w), got {e!r}")
            j, i = _agent_id("edges", e, e[0]), _agent_id("edges", e, e[1])
            w = _weight("edges", e, e[2]) if len(e) == 3 else 1.0
            if not (0 <= j <= N and 1 <= i <= N):
                raise ValueError(f"edges entry {e!r}: sender must be in 0..{N}, receiver in 1..{N}")
            if i == j:
                raise ValueError(f"edges entry {e!r} is a self-loop")
            if j == 0:
                if i in seen_pin:
                    raise ValueError(
                        f"edges entry {e!r} pins agent {i}, which is already pinned by "
                        f"{seen_pin[i]}"
                    )
                seen_pin[i] = f"edges entry {e!r}"
                b[i - 1] = w
            else:
                if (j, i) in seen_edge:
                    raise ValueError(
                        f"edges entry {e!r} duplicates {seen_edge[(j, i)]} (arrow {j} -> {i})"
                    )
                seen_edge[(j, i)] = f"edges entry {e!r}"
                A[i - 1, j - 1] = w
        return cls(A, b)

    @classmethod
    def from_networkx(cls, G: Any) -> LeaderGraph:
        """From a networkx ``DiGraph`` with leader node ``0`` and followers ``1..N``.

        An edge ``u -> v`` (attribute ``weight``, default 1) means ``v`` receives from ``u``.
        """
        import networkx as nx

        if not isinstance(G, nx.DiGraph):
            raise ValueError(f"G must be a networkx DiGraph, got {type(G).__name__}")
        nodes = set(G.nodes)
        N = len(nodes) - 1
        if 0 not in nodes or nodes != set(range(N + 1)):
            raise ValueError(f"G must have nodes 0 (leader) and 1..N, got {sorted(nodes, key=str)}")
        if G.in_degree(0) > 0:
            raise ValueError("G: the leader (node 0) must not receive information")
        edges = [(u, v, d.get("weight", 1.0)) for u, v, d in G.edges(data=True)]
        return cls.from_edges(N, edges)

    @classmethod
    def from_H(cls, H: Any) -> LeaderGraph:
        """Reconstruct ``a_ij = -h_ij`` (``i != j``) and ``b_i0 = sum_j h_ij`` from a printed ``H``.

        Raises
        ------
        ValueError
            If ``H`` has a positive off-diagonal entry or a negative row sum (it is then
            not of the form ``L + B`` with non-negative weights).
        """
        Hm = _as_square("H", H)
        off = Hm - np.diag(np.diag(Hm))
        if np.any(off > H_ZERO_TOL):
            i, j = np.argwhere(off > H_ZERO_TOL)[0]
            raise ValueError(f"H has a positive off-diagonal entry h_{i + 1}{j + 1}")
        A = np.where(-off > H_ZERO_TOL, -off, 0.0)
        b = Hm.sum(axis=1)
        if np.any(b < -H_ZERO_TOL):
            i = int(np.flatnonzero(b < -H_ZERO_TOL)[0])
            raise ValueError(f"H row {i + 1} has a negative sum, so b_{i + 1}0 < 0")
        b = np.where(np.abs(b) > H_ZERO_TOL, b, 0.0)
        return cls(A, b)

    def to_networkx(self) -> Any:
        """The graph as a networkx ``DiGraph`` (leader node 0, arrows = information flow)."""
        import networkx as nx

        G = nx.DiGraph()
        G.add_nodes_from(range(self.N + 1))
        G.add_weighted_edges_from(self.edges())
        return G

    # ---------------------------------------------------------------------- report
    def report(self) -> GraphReport:
        """Eigenvalues of ``H``, positive stability (exact) and spanning-tree facts."""
        H = self.H
        ev = np.linalg.eigvals(H)
        ev = np.round(ev.real, 12) + 1j * np.round(ev.imag, 12)
        ev = sorted((complex(z) for z in ev), key=lambda z: (z.real, z.imag))
        minors = leading_principal_minors(H)
        stable = all(m > 0 for m in minors)
        missing = unreachable_agents(self.adjacency, self.pinning)
        msg = (
            f"N={self.N}, pinned agents {list(self.pinned)}, "
            + ("spanning tree rooted at the leader" if not missing else f"unreachable {missing}")
            + f"; min Re eig(H) = {min(z.real for z in ev):.6g}; "
            + ("H positive stable" if stable else "H NOT positive stable")
        )
        return GraphReport(
            eigenvalues=tuple(ev),
            min_real_part=float(min(z.real for z in ev)),
            positive_stable=stable,
            has_spanning_tree=not missing,
            unreachable=missing,
            pinned=self.pinned,
            minors=minors,
            message=msg,
        )

    spanning_tree_report = report


def random_leader_graph(
    N: int, seed: int, p: float = 0.3, n_pinned: int = 1, weighted: bool = False
) -> LeaderGraph:
    """A seeded random directed graph with a spanning tree rooted at the leader.

    A random spanning tree (each follower ``k`` in a random order receives from an
    earlier one, the first from the leader) is overlaid with Erdos-Renyi arrows of
    probability ``p`` and ``n_pinned - 1`` extra pinned agents.  Weights are 1, or
    uniform in ``[0.5, 1.5]`` (rounded to 2 decimals) when ``weighted``.

    Parameters
    ----------
    N : int
        Number of followers (``>= 1``).
    seed : int
        Seed of ``numpy.random.default_rng``: the same seed gives the same graph.
    p : float
        Probability of each extra arrow, in ``[0, 1]``.
    n_pinned : int
        Number of followers that receive from the leader (at least one).
    weighted : bool
        Draw the weights instead of using 1.

    Returns
    -------
    LeaderGraph
        A graph whose leader reaches every follower.

    Raises
    ------
    TypeError
        If ``N``, ``seed`` or ``n_pinned`` is not an integer (``2.5``, ``True``), ``p`` is not
        a number or ``weighted`` not a bool.
    ValueError
        If ``N < 1``, ``n_pinned < 1`` or ``p`` is outside ``[0, 1]``.
    """
    for name, v in (("N", N), ("n_pinned", n_pinned)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise TypeError(f"{name} must be an integer, got {v!r} ({type(v).__name__})")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise TypeError(f"seed must be an integer, got {seed!r} ({type(seed).__name__})")
    if isinstance(p, bool) or not isinstance(p, int | float | np.integer | np.floating):
        raise TypeError(f"p must be a number in [0, 1], got {p!r} ({type(p).__name__})")
    if not isinstance(weighted, bool | np.bool_):
        raise TypeError(f"weighted must be True or False, got {weighted!r}")
    if N < 1:
        raise ValueError(f"N must be >= 1, got {N}")
    if not 0 <= p <= 1:
        raise ValueError(f"p must be in [0, 1], got {p}")
    if n_pinned < 1:
        raise ValueError(f"n_pinned must be >= 1 (the leader must reach someone), got {n_pinned}")
    rng = np.random.default_rng(seed)
    order = rng.permutation(N)
    A = np.zeros((N, N))
    b = np.zeros(N)
    b[order[0]] = 1.0
    for k in range(1, N):
        A[order[k], order[rng.integers(0, k)]] = 1.0
    A = np.maximum(A, (rng.random((N, N)) < p).astype(float))
    np.fill_diagonal(A, 0.0)
    extra = rng.choice(N, size=min(max(n_pinned - 1, 0), N), replace=False)
    b[extra] = 1.0
    if weighted:
        A = A * np.round(rng.uniform(0.5, 1.5, (N, N)), 2)
        b = b * np.round(rng.uniform(0.5, 1.5, N), 2)
    return LeaderGraph(A, b)
