"""The imperfect digital controller of the robustness Monte Carlo: own model, noise, delay.

Holds :class:`ImperfectController`, which wraps one of the distributed laws -- eq. (3),
eq. (12) or eqs. (14)+(15) -- and evaluates it as a digital controller sees it, with
its two helpers:

* model error: laws (3)/(12) cancel ``M_i, C_i, G_i`` exactly, so the controller is given
  its own parameters (a :class:`lagproof.simulate.FastPlant`, offset from the plant's)
  and computes the model terms from them at the measured state;
* measurement noise on ``q`` and ``q̇``: Gaussian, per-agent standard deviations, from
  counter-based standard normals (:class:`_BlockNoise`): the noise of replica ``r`` at
  sample ``k`` is a function of ``(seed, r, agent, k)`` only -- block ``k // block`` of
  replica ``r`` is ``np.random.default_rng([seed, r, block])``'s, :data:`NOISE_BLOCK`
  samples at once -- so it does not depend on the chunking or on which other replicas
  share the chunk;
* communication delay (:class:`_DelayedGraph`): the consensus error of the coupling uses
  neighbours' and the leader's positions -- and, for law (14), velocities -- received
  ``d_i`` samples late (the compact coupling only).

The controller also records the peak applied torque per agent.  The replicas' random
draws are :mod:`lagproof.draws`; running the Monte Carlo is :mod:`lagproof.robustness`
(which re-exports :class:`ImperfectController`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse

from lagproof.controllers import (
    ControlLaw,
    GraphArrays,
    InformationUse,
)
from lagproof.simulate import FastPlant

__all__ = ["NOISE_BLOCK", "ImperfectController"]


#: Samples of measurement noise generated at once per replica (memory: block · agents · 2n).
NOISE_BLOCK = 500


class _BlockNoise:
    """Standard normals for (replica, agent, sample), a function of ``(seed, r, k)`` only.

    Block ``b = k // block`` of replica ``r`` is ``default_rng([seed, r, b])``'s
    ``standard_normal((block, N, m))``: cheap (one generator call per replica and block,
    not per sample) and independent of which other replicas share the chunk.
    """

    def __init__(
        self, seed: int, replicas: Sequence[int], N: int, m: int, block: int = NOISE_BLOCK
    ):
        self.seed, self.replicas, self.N, self.m, self.block = seed, list(replicas), N, m, block
        self.b: int | None = None
        self.buf: np.ndarray | None = None

    def __call__(self, k: int) -> np.ndarray:
        b = k // self.block
        if b != self.b:
            self.buf = np.concatenate(
                [
                    np.random.default_rng([self.seed, r, b]).standard_normal(
                        (self.block, self.N, self.m)
                    )
                    for r in self.replicas
                ],
                axis=1,
            )
            self.b = b
        return self.buf[k % self.block]


class _DelayedGraph:
    """``consensus_error`` with neighbours' and leader's values ``delay_i`` samples late.

    ``e_i(t) = Σ_j a_ij (x_i(t) − x_j(t − d_i)) + b_i0 (x_i(t) − x_0(t − d_i))``; before the
    history fills, the first value is held.  Successive calls within one controller
    evaluation (law (14) asks for positions, then velocities) use separate histories.
    """

    def __init__(self, graph: GraphArrays, delay: np.ndarray):
        self.graph = graph
        A = scipy.sparse.csr_matrix(graph.adjacency)
        self.b = np.asarray(graph.pinning, float)
        self.diag = np.asarray(graph.in_degree, float) + self.b
        self.delay = np.asarray(delay, dtype=int)
        self.D = int(self.delay.max(initial=0))
        self.groups = []
        for d in np.unique(self.delay):
            rows = np.flatnonzero(self.delay == d)
            self.groups.append((int(d), rows, A[rows]))
        self.hist: list[np.ndarray] = []
        self.hist0: list[np.ndarray] = []
        self.k = 0
        self.slot = 0

    @property
    def N(self) -> int:
        return self.graph.N

    @property
    def pinning(self) -> np.ndarray:
        return self.graph.pinning

    def begin(self, k: int) -> None:
        self.k, self.slot = k, 0

    def consensus_error(self, x: np.ndarray, x0: np.ndarray) -> np.ndarray:
        s, L = self.slot, self.D + 1
        self.slot += 1
        x0 = np.asarray(x0, float)
        if s == len(self.hist):  # first call: the history before t = 0 holds the first value
            self.hist.append(np.repeat(x[None], L, axis=0))
            self.hist0.append(np.repeat(x0[None], L, axis=0))
        H, H0 = self.hist[s], self.hist0[s]
        H[self.k % L] = x
        H0[self.k % L] = x0
        out = self.diag[:, None] * x
        for d, rows, Ad in self.groups:
            j = max(self.k - d, 0) % L  # sample k - d (position 0 still holds k = 0 early on)
            out[rows] -= Ad @ H[j] + self.b[rows, None] * H0[j]
        return out

    def printed_eq3_error(self, q: np.ndarray, q0: np.ndarray) -> np.ndarray:
        raise ValueError("communication delay is implemented for the compact coupling only")

    def state(self) -> dict:
        return {"hist": [h.copy() for h in self.hist], "hist0": [h.copy() for h in self.hist0]}

    def restore(self, st: dict, rows: np.ndarray) -> None:
        self.hist = [h[:, rows].copy() for h in st["hist"]]
        self.hist0 = [h.copy() for h in st["hist0"]]


class ImperfectController(ControlLaw):
    """A law evaluated as a digital controller sees it: own model, noisy, delayed data.

    At every sample the inner law gets the *measured* state ``q + n_q``, ``q̇ + n_q̇``
    (Gaussian, per-agent standard deviations; counter-based noise, see the module
    docstring), model terms ``M, C q̇, G`` computed from its own parameters at the
    measured state (law (3)/(12) cancel them exactly), and a graph whose coupling uses
    neighbours' values ``delay_i`` samples late.  It also records the peak applied torque.
    Evaluations repeated at the same instant and state (segment boundaries) return the
    cached output, so noise and histories advance once per sample.

    Parameters
    ----------
    inner : ControlLaw
    model : FastPlant or None
        The controller's model (``None``: the plant's own terms).
    noise_q, noise_dq : (M,) arrays
        Noise standard deviations per agent.
    delay : (M,) int array
        Delay per agent in base samples.
    hold : (M,) int array
        Sampling period per agent in base samples (for the peak torque).
    noise : _BlockNoise or None
        Source of the standard normals (``None``: no noise).
    graph : GraphArrays
        The stacked graph (for the delayed coupling).
    """

    discontinuous = True

    def __init__(
        self,
        inner: ControlLaw,
        model: FastPlant | None,
        noise_q: np.ndarray,
        noise_dq: np.ndarray,
        delay: np.ndarray,
        hold: np.ndarray,
        noise: _BlockNoise | None,
        graph: GraphArrays,
    ):
        self.inner, self.model = inner, model
        self.equation = inner.equation
        self.estimate_name = inner.estimate_name
        self.noise_q = np.asarray(noise_q, float)[:, None]
        self.noise_dq = np.asarray(noise_dq, float)[:, None]
        self.noisy = noise is not None and bool(
            np.any(self.noise_q > 0) or np.any(self.noise_dq > 0)
        )
        self.hold = np.asarray(hold, dtype=int)
        self.every_sample = bool(np.all(self.hold == 1))
        self.noise = noise
        self.delayed = _DelayedGraph(graph, delay) if np.any(np.asarray(delay) > 0) else None
        self.k = 0
        self.cache: tuple | None = None
        self.peak = np.zeros(len(self.hold))

    def n_estimates(self, n: int, d: int) -> int:
        return self.inner.n_estimates(n, d)

    def check(self, N: int, n: int, d: int) -> None:
        self.inner.check(N, n, d)

    @property
    def information_claimed(self) -> InformationUse:
        return self.inner.information_claimed

    @property
    def information_needed(self) -> InformationUse:
        return self.inner.information_needed

    def evaluate(self, t, q, dq, est, leader, graph, terms, plant):
        """Inner law at the measured state with the controller's model (class docstring)."""
        c = self.cache
        if c is not None and c[0] == t and np.array_equal(c[1], q) and np.array_equal(c[2], dq):
            return c[3], c[4]
        k = self.k
        if self.noisy:
            z = self.noise(k)
            n = q.shape[1]
            qm = q + self.noise_q * z[:, :n]
            dqm = dq + self.noise_dq * z[:, n:]
        else:
            qm, dqm = q, dq
        model = self.model if self.model is not None else plant
        if self.model is not None or self.noisy:
            terms = model.terms(qm, dqm)
        g = graph
        if self.delayed is not None:
            self.delayed.begin(k)
            g = self.delayed
        tau, dest = self.inner.evaluate(t, qm, dqm, est, leader, g, terms, model)
        if self.every_sample:
            np.maximum(self.peak, np.abs(tau).max(axis=1), out=self.peak)
        else:  # only the agents sampling now apply the new torque
            due = (k % self.hold) == 0
            self.peak[due] = np.maximum(self.peak[due], np.abs(tau[due]).max(axis=1))
        self.cache = (t, q.copy(), dq.copy(), tau, dest)
        self.k = k + 1
        return tau, dest

    def state(self) -> dict:
        """Snapshot (for re-running a segment)."""
        return {
            "k": self.k,
            "cache": self.cache,
            "peak": self.peak.copy(),
            "delayed": None if self.delayed is None else self.delayed.state(),
        }

    def restore(self, st: dict, rows: np.ndarray) -> None:
        """Restore a snapshot restricted to agent ``rows`` (the survivors)."""
        self.k = st["k"]
        c = st["cache"]
        self.cache = None if c is None else (c[0], c[1][rows], c[2][rows], c[3][rows], c[4][rows])
        self.peak = st["peak"][rows].copy()
        if self.delayed is not None and st["delayed"] is not None:
            self.delayed.restore(st["delayed"], rows)
