"""Cost before work: estimate memory and time of a certification route, refuse the unaffordable.

``python -m lagproof certify`` gates CI jobs, so a scenario of any size must end with an
exit status, never an allocator abort, a kill by the OOM killer or an unbounded run.
Before anything of size ``N`` is built, :func:`require_affordable` estimates the peak
memory and the CPU time of the chosen route from ``N`` (followers) and ``n`` (joints) and
refuses (:class:`CostError`, a ``ValueError``: exit 2) when the memory exceeds what the
machine has, or the time exceeds :func:`max_seconds`, naming the estimate and the route
that would work.

Estimates (bytes ``B``, CPU seconds ``T``; ``B0`` is the interpreter with numpy,
cvxpy and flint loaded; the coefficients are fitted to peak RSS and CPU time measured
on the project machine (chain graphs, n = 2) and rounded *up*, see ``tests/test_cost.py``)::

    margin       (lagproof's structured interior point, lagproof.lmi.maximise_margin_barrier;
                  the default: [lmi] normalisation = "joint", structured = true)
                 B = B0 + 2.2 N⁴ + 6000 n N² + 2000 n N²
                 T = I (1.3e-12 N⁶ + 4e-9 n N⁴) + exact(N, n),   I = MARGIN_MAX_ITERATIONS
                 the one dense object is the Newton matrix of the N(N+1)/2 entries of P
                 (8 (N(N+1)/2 + 1)² bytes), factored in place; everything else is a
                 2N × 2N joint block or an N²-sized batch of the Schur assembly.
    margin-sdp   (cvxpy + Clarabel, lagproof.lmi.maximise_margin: [lmi] normalisation
                  "trace"/"unit" or structured = false, which lagproof's solver does not do)
                 B = B0 + 350 n N⁴            T = 35 (n/2) (N/30)⁵
                 a general-purpose conic solver keeps a dense scaling block of size
                 (2N²)² per PSD cone of size 2N (the full form: (2nN²)²) in its KKT
                 system; cvxpy's canonicalisation of an N = 300 chain asked for one
                 260 GB block.
    feasibility  (Riccati candidates + exact LDLᵀ / residual proof, certify_feasible)
                 B = B0 + 2000 n N²           T = 3 (n/2) (N/120)³ + exact(N, n)
    given-P      (a P from [lmi].P: exact proof or refutation only)
                 B = B0 + 2000 n N²           T = exact(N, n)
    check        (--check: exact re-verification, joint blocks, no solver)
                 B = B0 + 2000 n N²           T = exact(N, n)

    exact(N, n) = n · 1.2 (2N/128)³  for 2N <= LDL_MAX_SIZE (LDLᵀ on Bareiss big integers)
                  n · 0.6 (2N/256)³ + 2 (N/256)³   otherwise (float Cholesky, exact residual)

Measured (``benchmarks/bench_margin_route.py``: CPU s / peak RSS of the whole CLI run,
chain graph, n = 2, one BLAS thread, times include ~1 s of interpreter start-up that the
estimates leave out): margin N = 40: 2.1 s / 153 MiB, N = 60: 5.7 s / 191 MiB, N = 90:
27.6 s / 331 MiB, N = 120: 75.7 s / 661 MiB (the Newton matrix alone: 402 MiB), N = 150:
245 s / 1.28 GiB (estimate 1130 s / 1.62 GiB); margin-sdp N = 20: 5.7 s / 264 MiB,
N = 30: 32.3 s / 617 MiB (and N = 40: 105 s / 1.56 GB on a contended machine);
feasibility N = 120: 5.6 s / 155 MB; check N = 60 (ldl): 2.1 s, N = 120 (residual):
2.5 s, N = 150: 4.1 s.  The margin estimate assumes the iteration budget is used up
(typical runs need 15-30 of the 60 iterations), so it bounds the run rather than
predicting it.

Exact arithmetic also grows with the size of the rationals: every time above is
multiplied by ``max(1, bits/128)^1.5``, where ``bits`` (:func:`entry_bits`) bounds the
bit length of the integer-scaled entries (common denominator plus the largest
numerator), so a P whose entries all have different
100-digit denominators is refused instead of running for days.

The machine's memory is ``MemAvailable`` from ``/proc/meminfo`` (else
``SC_PAGE_SIZE · SC_PHYS_PAGES``); the environment variable ``LAGPROOF_MEMORY_BYTES``
overrides it and ``LAGPROOF_MAX_SECONDS`` the time bound (default 3600 s).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from lagproof.config import defaults

__all__ = [
    "BASE_BYTES",
    "MARGIN_MAX_ITERATIONS",
    "ROUTES",
    "CostError",
    "CostEstimate",
    "available_memory",
    "entry_bits",
    "estimate",
    "max_seconds",
    "montecarlo_estimate",
    "require_affordable",
    "require_affordable_montecarlo",
    "require_affordable_synthesis",
]

#: The routes :func:`estimate` knows.
ROUTES = ("margin", "margin-sdp", "feasibility", "given-P", "check")

#: Iteration budget of the structured margin solver under ``certify`` (each iteration is
#: one in-place factorisation of the Newton matrix); the margin estimate assumes all of it.
MARGIN_MAX_ITERATIONS = 60

#: Resident size of the interpreter with numpy, scipy, sympy, cvxpy/Clarabel and flint imported
#: and a small problem solved: a peak of 211 MB was measured for the margin route at N = 12
#: (the CLI imports more since the synthesis and sweep commands), so 256 MiB with margin.
BASE_BYTES = 256 * 2**20

#: Largest exact block size handled by LDLᵀ (mirrors ``lagproof.certify.LDL_MAX_SIZE``).
_LDL_MAX = 160

#: Cap of :func:`entry_bits`' common-denominator computation.
MAX_LCM_BITS = 100_000

#: Default bound on the estimated CPU time of any route (``LAGPROOF_MAX_SECONDS``).
DEFAULT_MAX_SECONDS = defaults["cost.max_seconds"]


class CostError(ValueError):
    """The estimated memory or time of a route exceeds what is available (exit 2)."""


@dataclass(frozen=True)
class CostEstimate:
    """Estimated peak memory and CPU time of one route.

    Attributes
    ----------
    route : str
    N, n : int
    bytes : int
        Estimated peak resident memory.
    seconds : float
        Estimated CPU time (single core, uncontended).
    """

    route: str
    N: int
    n: int
    bytes: int
    seconds: float

    def describe(self) -> str:
        """``"~1.2 GB, ~40 s"`` (for messages)."""
        return f"~{_gb(self.bytes)}, ~{_secs(self.seconds)}"


def _gb(b: float) -> str:
    if b >= 2**40:
        return f"{b / 2**40:.3g} TB"
    if b >= 2**30:
        return f"{b / 2**30:.3g} GB"
    return f"{b / 2**20:.3g} MB"


def _secs(t: float) -> str:
    if t >= 86400:
        return f"{t / 86400:.3g} days"
    if t >= 3600:
        return f"{t / 3600:.3g} h"
    return f"{t:.3g} s"


def _exact_seconds(N: float, n: float, exact: str = "auto") -> float:
    m = 2 * N
    if exact == "ldl" or (exact == "auto" and m <= _LDL_MAX):
        return n * 1.2 * (m / 128) ** 3
    return n * 0.6 * (m / 256) ** 3 + 2.0 * (N / 256) ** 3


def entry_bits(*matrices: Any) -> int:
    """Upper bound on the bit length of the integer-scaled entries of exact matrices.

    ``bits(lcm of the denominators) + max bits(numerator)``; the lcm is accumulated only
    while it stays below :data:`MAX_LCM_BITS` (then that cap is returned, which no time
    bound accepts), so this costs at most a few hundred big-integer gcds.

    Parameters
    ----------
    *matrices : sequences of sequences of Fraction

    Returns
    -------
    int
    """
    lcm, num = 1, 0
    for M in matrices:
        for row in M:
            for x in row:
                d = x.denominator
                if lcm % d:
                    lcm = lcm * d // math.gcd(lcm, d)
                    if lcm.bit_length() > MAX_LCM_BITS:
                        return MAX_LCM_BITS + num
                num = max(num, abs(x.numerator).bit_length())
    return lcm.bit_length() + num


def estimate(
    N: int,
    n: int,
    route: str,
    exact: str = "auto",
    bits: int | None = None,
    repeats: int = 1,
) -> CostEstimate:
    """Estimated peak memory and CPU time of ``route`` for ``N`` followers with ``n`` joints.

    Parameters
    ----------
    N : int
        Number of followers (``>= 1``).
    n : int
        Joints per agent (``>= 1``).
    route : {"margin", "margin-sdp", "feasibility", "given-P", "check"}
        See the module docstring for the formula of each route.
    exact : {"auto", "ldl", "residual"}
        The exact proof method (``"auto"``: LDLᵀ up to block size 160, as ``certify``).
    bits : int, optional
        :func:`entry_bits` of the exact data (default: typical, 128).
    repeats : int
        The route runs this many times one after the other (e.g. the margin solves of a
        gain synthesis): the time is multiplied, the peak memory is not.

    Returns
    -------
    CostEstimate

    Raises
    ------
    TypeError
        ``N`` or ``n`` not an integer.
    ValueError
        ``N`` or ``n`` < 1, or an unknown route.
    """
    for name, v in (("N", N), ("n", n), ("repeats", repeats)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise TypeError(f"{name} must be an integer, got {v!r}")
        if v < 1:
            raise ValueError(f"{name} must be >= 1, got {v}")
    if route not in ROUTES:
        raise ValueError(f"route must be one of {ROUTES}, got {route!r}")
    # floats: N may be astronomically large (a hostile N = 10**4000 must not overflow)
    Nf, nf = float(min(N, 10**60)), float(min(n, 10**60))
    if route == "margin":
        b = BASE_BYTES + 2.2 * Nf**4 + 8000.0 * nf * Nf**2
        per_iteration = 1.3e-12 * Nf**6 + 4e-9 * nf * Nf**4
        t = MARGIN_MAX_ITERATIONS * per_iteration + _exact_seconds(Nf, nf, exact)
    elif route == "margin-sdp":
        b = BASE_BYTES + 350.0 * nf * Nf**4
        t = 35.0 * (nf / 2) * (Nf / 30) ** 5
    else:
        b = BASE_BYTES + 2000.0 * nf * Nf**2
        t = _exact_seconds(Nf, nf, exact)
        if route == "feasibility":  # Riccati candidates and the phase-I barrier
            t += 3.0 * (nf / 2) * (Nf / 120) ** 3
    if exact not in ("auto", "ldl", "residual"):
        raise ValueError(f"exact must be 'auto', 'ldl' or 'residual', got {exact!r}")
    if bits is not None and bits > 128:
        t *= (min(float(bits), 1e60) / 128) ** 1.5
    t *= float(min(repeats, 10**60))
    return CostEstimate(route, N, n, int(min(b, 1e300)), float(min(t, 1e300)))


def available_memory() -> int:
    """Bytes this process may use: ``LAGPROOF_MEMORY_BYTES``, else MemAvailable, else RAM.

    Returns
    -------
    int
    """
    env = os.environ.get("LAGPROOF_MEMORY_BYTES")
    if env:
        try:
            return int(env)
        except ValueError:
            raise ValueError(
                f"LAGPROOF_MEMORY_BYTES must be an integer number of bytes, got {env!r}"
            ) from None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30  # unknown platform: assume a small machine


def max_seconds() -> float:
    """The time bound: ``LAGPROOF_MAX_SECONDS`` or :data:`DEFAULT_MAX_SECONDS`.

    Returns
    -------
    float
    """
    env = os.environ.get("LAGPROOF_MAX_SECONDS")
    if not env:
        return DEFAULT_MAX_SECONDS
    try:
        v = float(env)
    except ValueError:
        raise ValueError(f"LAGPROOF_MAX_SECONDS must be a number of seconds, got {env!r}") from None
    if not v > 0:
        raise ValueError(f"LAGPROOF_MAX_SECONDS must be positive, got {env!r}")
    return v


def _advice(N: int, n: int, route: str, mem: int, limit: float) -> str:
    if route == "margin-sdp":
        s = estimate(N, n, "margin")
        if s.bytes <= mem and s.seconds <= limit:
            return (
                'use [lmi] normalisation = "joint" and structured = true (the defaults): '
                f"lagproof's structured solver, estimated {s.describe()}; or --feasibility"
            )
    if route in ("margin", "margin-sdp"):
        f = estimate(N, n, "feasibility")
        if f.bytes <= mem and f.seconds <= limit:
            return (
                'use --feasibility (or goal = "feasibility" in [lmi]): any certified P, '
                f"estimated {f.describe()}"
            )
    return (
        "no route fits: reduce N (or n), or raise LAGPROOF_MEMORY_BYTES / "
        "LAGPROOF_MAX_SECONDS on a larger machine"
    )


def require_affordable(
    N: int,
    n: int,
    route: str,
    where: str = "problem",
    exact: str = "auto",
    bits: int | None = None,
    repeats: int = 1,
) -> CostEstimate:
    """The estimate of ``route``, or :class:`CostError` if it does not fit the machine.

    Parameters
    ----------
    N, n : int
        Followers and joints.
    route : str
        One of :data:`ROUTES`.
    where : str
        Prefix of the message (file name).
    exact, bits, repeats
        As in :func:`estimate`.

    Returns
    -------
    CostEstimate
        When the estimated memory is at most :func:`available_memory` and the time at
        most :func:`max_seconds`.

    Raises
    ------
    CostError
        With the estimate, the limit and the route that would work.
    """
    est = estimate(N, n, route, exact, bits, repeats)
    mem, limit = available_memory(), max_seconds()
    if est.bytes > mem or est.seconds > limit:
        what = (
            f"needs {_gb(est.bytes)} of memory but {_gb(mem)} is available"
            if est.bytes > mem
            else f"needs ~{_secs(est.seconds)} of CPU time, beyond the bound of {_secs(limit)}"
        )
        times = f" x {repeats} runs" if repeats > 1 else ""
        raise CostError(
            f"{where}: route {route!r}{times} for N = {N}, n = {n} {what} "
            f"(estimate {est.describe()}); " + _advice(N, n, route, mem, limit)
        )
    return est


# ----------------------------------------------------------------- the Monte Carlo
#: Sampled-mode cost per ZOH sample of one chunk: a fixed part (the Python of one sample:
#: law call, bookkeeping; s) and a part per agent (the compiled RK4 step and law kernel,
#: numpy's per-agent work; s).  Measured on the project machine (AMD EPYC, 2 cores) with
#: ``benchmarks/bench_mc_kernel.py``: 10 replicas of Example 1 (40 agents) 210 µs per
#: sample; 1,000 replicas in chunks of 500 (2,000 agents) 2.15 ms per sample; the
#: coefficients below reproduce both within 15 % (rounded up).
MC_SECONDS_PER_SAMPLE = 1.8e-4
MC_SECONDS_PER_AGENT_SAMPLE = 1.1e-6
#: Set-up per replica (draws, perturbed arms, metrics; s).
MC_SECONDS_PER_REPLICA = 2e-3
#: Start-up of one spawned worker process (interpreter, imports, kernels from disk; s).
MC_SECONDS_PER_WORKER = 2.5


def montecarlo_estimate(
    replicas: int, N: int, n: int, horizon: float, sample_period: float,
    chunk_size: int, workers: int = 1, laws: int = 1,
    record_every: int = defaults["run.record_every"],
) -> CostEstimate:  # fmt: skip
    """Estimated wall time and peak memory of :func:`lagproof.robustness.monte_carlo`.

    ``T = laws · (⌈chunks / workers⌉ · K · (a + b · agents per chunk) + replicas · c)``
    (plus one worker start-up when the chunks run on several processes)
    with ``K = horizon / sample_period`` samples and the coefficients above; memory: per
    chunk (each worker holds one) the dense block-diagonal adjacency ``8 A²`` bytes for
    ``A = chunk · N`` agents, the recorded trajectories (``5 · 8 · A · n`` bytes per recorded
    sample, every ``record_every``-th of ``K``) and the noise block.

    Parameters
    ----------
    replicas, N, n : int
        Replicas, agents per replica, joints.
    horizon, sample_period : float
        Seconds simulated and the ZOH period (s).
    chunk_size, workers, laws, record_every : int
        Replicas per chunk, processes, law variants run, samples per recorded sample.

    Returns
    -------
    CostEstimate
    """
    K = horizon / sample_period
    chunk = min(chunk_size, replicas)
    chunks = math.ceil(replicas / chunk)
    agents = chunk * N
    rounds = math.ceil(chunks / max(1, workers))
    seconds = laws * (
        rounds * K * (MC_SECONDS_PER_SAMPLE + MC_SECONDS_PER_AGENT_SAMPLE * agents)
        + replicas * MC_SECONDS_PER_REPLICA
    ) + (MC_SECONDS_PER_WORKER if workers > 1 and chunks > 1 else 0.0)
    per_chunk = (
        8.0 * agents**2
        + 5 * 8.0 * agents * n * (K / max(1, record_every) + 1)
        + 8.0 * 500 * agents * 2 * n
    )
    return CostEstimate(
        route="montecarlo",
        N=N,
        n=n,
        bytes=int(BASE_BYTES + min(workers, chunks) * per_chunk),
        seconds=seconds,
    )


def require_affordable_montecarlo(
    where: str, label: str = "the Monte Carlo", **kw: Any
) -> CostEstimate:
    """:func:`montecarlo_estimate`, or :class:`CostError` if it does not fit (exit 2).

    Parameters
    ----------
    where : str
        Prefix of the message (file name).
    label : str
        What is estimated, for the message (``simulate`` runs one replica of this engine).
    **kw
        The arguments of :func:`montecarlo_estimate`.

    Returns
    -------
    CostEstimate

    Raises
    ------
    CostError
        With the estimate, the limit and a size that fits.
    """
    est = montecarlo_estimate(**kw)
    mem, limit = available_memory(), max_seconds()
    if est.bytes <= mem and est.seconds <= limit:
        return est
    what = (
        f"needs {_gb(est.bytes)} of memory but {_gb(mem)} is available"
        if est.bytes > mem
        else f"needs ~{_secs(est.seconds)}, beyond the bound of {_secs(limit)}"
    )
    # what fits: the largest horizon (time and the recorded trajectories are linear in it),
    # the largest replica count (time linear), the chunk size (the dense adjacency)
    fixes = []
    h = kw["horizon"]
    for _ in range(200):
        h /= 1.5
        e = montecarlo_estimate(**{**kw, "horizon": h})
        if e.bytes <= mem and e.seconds <= limit:
            fixes.append(f"a horizon of about {h:.3g} s")
            break
    r = kw["replicas"]
    while r > 1:
        r = max(1, int(r / 1.5))
        e = montecarlo_estimate(**{**kw, "replicas": r, "chunk_size": min(kw["chunk_size"], r)})
        if e.bytes <= mem and e.seconds <= limit:
            fixes.append(f"about {r} replicas")
            break
    c = kw["chunk_size"]
    while c > 1 and est.bytes > mem:
        c = max(1, c // 2)
        e = montecarlo_estimate(**{**kw, "chunk_size": c})
        if e.bytes <= mem and e.seconds <= limit:
            fixes.append(f"--chunk-size {c}")
            break
    fix = ("use " + " or ".join(fixes)) if fixes else "use a smaller problem"
    if est.seconds > limit:
        fix += " (LAGPROOF_MAX_SECONDS raises the time bound)"
    raise CostError(f"{where}: {label} {what} (estimate {est.describe()}); {fix}")


# ----------------------------------------------------------------- the gain synthesis
#: Fixed cost of one float margin solve of the synthesis search beyond the route's
#: N-dependent estimate (assembly, the barrier's Python, the lattice bookkeeping; s).
#: Measured on the project machine: Example 1 (N = 4, n = 2), per-joint family, 599
#: solves in 25 s, i.e. 42 ms each; rounded up.
SYNTHESIS_SECONDS_PER_SOLVE = 0.05


def require_affordable_synthesis(
    N: int, n: int, solves: int, where: str = "problem", bits: int | None = None
) -> CostEstimate:
    """The margin route ``solves`` times plus the per-solve overhead, or :class:`CostError`.

    Parameters
    ----------
    N, n : int
        Followers and joints.
    solves : int
        Upper bound on the margin solves (:func:`lagproof.synthesis.margin_solves`).
    where : str
        Prefix of the message (file name).
    bits : int, optional
        As in :func:`estimate`.

    Returns
    -------
    CostEstimate
        An upper bound: the search usually stops before its evaluation budget.

    Raises
    ------
    CostError
        When the memory or the time does not fit (with the route that would).
    """
    est = estimate(N, n, "margin", bits=bits, repeats=solves)
    seconds = est.seconds + solves * SYNTHESIS_SECONDS_PER_SOLVE
    out = CostEstimate(route="synthesis", N=N, n=n, bytes=est.bytes, seconds=seconds)
    mem, limit = available_memory(), max_seconds()
    if est.bytes > mem:
        raise CostError(
            f"{where}: one margin solve for N = {N}, n = {n} needs {_gb(est.bytes)} of memory "
            f"but {_gb(mem)} is available: the synthesis cannot run here (a smaller N can)"
        )
    if seconds > limit:
        raise CostError(
            f"{where}: the synthesis needs up to ~{_secs(seconds)} ({solves} margin solves), "
            f"beyond the bound of {_secs(limit)}; use fewer --starts or --family scalar "
            "(LAGPROOF_MAX_SECONDS raises the bound)"
        )
    return out
