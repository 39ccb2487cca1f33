"""The paper's Example 1 and Example 2 as simulation set-ups, built from :mod:`paper_repro.data`.

Choices for what the paper leaves open (their influence is measured in
:mod:`paper_repro.checks.simulation`):

* ``K3`` (Example 1 prints none): :data:`K3_DEFAULT` per joint, all agents.
* Gains ``K1 = 0.08 (diag(1.4, 0.76) ⊗ I4)`` etc.: the one reading of these
  printed products for the whole project is :func:`example1_gains`, with the
  names of :data:`GAIN_READINGS` and the default :data:`GAIN_READING_DEFAULT`
  (``"per-joint"``: every agent gets ``0.08 diag(1.4, 0.76)``).  The simulations,
  the LMI checks and the Lyapunov corroboration all use it; a caller that needs
  another reading passes its name (the LMI checks go through all of them, the
  pointwise bound of eq. (10) uses ``"per-agent-pairs"``, see
  :mod:`paper_repro.corroboration`).
* Horizons: :data:`HORIZON_EX1` and :data:`HORIZON_EX2` (Fig. 8 prints 80 s).
* Sampling of the discontinuous laws: ZOH at :data:`SAMPLE_PERIOD`, one RK4
  step per sample.
* Law (14) is smooth and is solved adaptively (``DOP853``, rtol/atol below).

Results are cached per process (figures and ledger share one run).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Literal

import numpy as np

from lagproof.certify import ExactProblem
from lagproof.config import defaults
from lagproof.controllers import (
    Eq3FamilyLaw,
    Eq3Gains,
    Eq3Law,
    Eq12Law,
    Eq14Gains,
    Eq14Law,
    GraphArrays,
    law_corrections,
)
from lagproof.dynamics import ArmParameters
from lagproof.graphs import LeaderGraph
from lagproof.leaders import SinusoidLeader
from lagproof.lmi import Gains
from lagproof.models import planar_arm
from lagproof.provenance import Charged, Choice, isolated, memo
from lagproof.scenario import InitialSpec, LawSection, Scenario
from lagproof.scenario.model import DisturbanceSpec
from lagproof.simulate import (
    InitialState,
    Network,
    SimulationResult,
    SinusoidDisturbance,
    simulate,
)
from paper_repro.data import EXAMPLE1, EXAMPLE2, H_PRINTED, example_arm_parameters

__all__ = [
    "EX1_VARIANTS",
    "EX2_ATOL",
    "EX2_RTOL",
    "FINE_WINDOW",
    "GAIN_READINGS",
    "GAIN_READING_DEFAULT",
    "HORIZON_EX1",
    "HORIZON_EX2",
    "K3_DEFAULT",
    "SAMPLE_PERIOD",
    "ExampleSetup",
    "GainReading",
    "example1",
    "example1_gains",
    "example1_problem",
    "example1_scenario",
    "example2",
    "example2_H_P",
    "example2_scenario",
    "paper_graph",
    "run_example1",
    "run_example1_batch",
    "run_example1_printed_adaptation",
    "run_example2",
]

#: The suite's choices behind every run of the examples (the paper gives none of them).
#: They are held at their defaults in the runs (each value needs its own simulation); the
#: ledger's choice entries ex1-k3-choice, ex1-horizon-choice and ex1-sampling-choice re-judge
#: the Example 1 verdicts at other values.
K3_CHOICE = Choice(
    "ex1-k3",
    defaults["law.K3"],  # the library's default K3, so that scenario files agree
    (0.1, 2.0),
    "Example 1 prints no K3 (the gain of the sgn term's smooth part); 0.5 I lies between "
    "0.1 and 2, which the stacked Example 1 batch also runs (its K3=0.1 and K3=2 variants): "
    "the verdicts on its law (3)/(12) runs are re-judged there",
    "",
)
HORIZON_EX1_CHOICE = Choice(
    "ex1-horizon",
    120.0,
    (30.0, 120.0),
    "the text gives no horizon for Figs. 2-4; 120 s lets the slow loop (K1 + K2 about 0.2) "
    "settle; the Example 1 tracking verdicts are re-judged on the same run truncated at 30 s "
    "(ex1-horizon-choice also at 60 s)",
    "s",
)
HORIZON_EX2_CHOICE = Choice(
    "ex2-horizon",
    80.0,
    (80.0, 240.0),
    "Example 2's figures end near 80 s; the ledger also runs 3x longer (LONG_HORIZON_EX2)",
    "s",
    explored=False,
)
SAMPLE_PERIOD_CHOICE = Choice(
    "zoh-period",
    defaults["simulate.sample_period"],
    (1e-3, 5e-3),
    "the paper does not say how the discontinuous laws were integrated; a 1 ms zero-order "
    "hold; the verdicts on the Example 1 batch's law (3)/(12) runs are re-judged on its "
    "5 ms variant (the batch also runs 2 ms)",
    "s",
)
#: Chosen K3 (Example 1 prints none): the same diagonal on both joints of every agent.
K3_DEFAULT = K3_CHOICE.default
#: Chosen horizons (s).  Example 1 converges slowly (K1 + K2 ≈ 0.2): see the ledger.
HORIZON_EX1 = HORIZON_EX1_CHOICE.default
HORIZON_EX2 = HORIZON_EX2_CHOICE.default
#: Chosen zero-order-hold period (s) of the sampled-data runs of the sgn laws.
SAMPLE_PERIOD = SAMPLE_PERIOD_CHOICE.default
#: The held choices each named run (paper_repro.runs.paper_run) uses.
RUN_CHOICES = {
    "example1": (K3_CHOICE, HORIZON_EX1_CHOICE, SAMPLE_PERIOD_CHOICE),
    "example1_batch": (K3_CHOICE, HORIZON_EX1_CHOICE, SAMPLE_PERIOD_CHOICE),
    "example1_printed_adaptation": (K3_CHOICE, HORIZON_EX1_CHOICE, SAMPLE_PERIOD_CHOICE),
    "example2": (HORIZON_EX2_CHOICE,),
}
#: Adaptive-mode tolerances for Example 2.
EX2_RTOL = 1e-8
EX2_ATOL = 1e-9


@dataclass(frozen=True, eq=False)
class ExampleSetup:
    """Everything ``simulate`` needs for one of the paper's examples."""

    network: Network
    law: Eq3Law | Eq12Law | Eq14Law
    leader: SinusoidLeader
    initial: InitialState


def paper_graph() -> GraphArrays:
    """The printed ``H`` of Example 1 (also Example 2): ``a_ij = −H_ij``, ``b_i`` = row sums.

    Built by :meth:`lagproof.graphs.LeaderGraph.from_H` (which also checks the
    spanning tree rooted at the leader).
    """
    return GraphArrays.from_leader_graph(LeaderGraph.from_H(H_PRINTED))


def _plant(example: dict):
    params = [ArmParameters.from_dict(d) for d in example_arm_parameters(example)]
    return planar_arm(example["n"]).numeric(params)


#: The readings of Example 1's printed gains ``s (diag(a_1, ..., a_n) ⊗ I_N)``, by name:
#: ``(kron, stacking)`` = which Kronecker order builds the ``nN`` diagonal and in which
#: stacking of the state it is read (unstacked by
#: :meth:`lagproof.lmi.Gains.from_stacked_diagonals`).
GAIN_READINGS = {
    # joint k gets s a_k for every agent: the printed diag ⊗ I_N read in the joint-major
    # stacking (= I_N ⊗ diag in the paper's agent-major stacking)
    "per-joint": ("diag⊗I", "joint-major"),
    # the printed Kronecker product taken literally in the paper's agent-major stacking:
    # for Example 1 agents 1-2 get s a_1, agents 3-4 get s a_2 (on both joints)
    "per-agent-pairs": ("diag⊗I", "agent-major"),
    # I_N ⊗ diag (the paper's K1 = diag(K_11, ..., K_1N), K_1i = s diag(a)) combined with
    # I_n ⊗ H and I_n ⊗ P (joint-major) instead of H ⊗ I_n, P ⊗ I_n: mixed Kronecker
    # orders; for Example 1 agents 1, 3 get s a_1 and agents 2, 4 get s a_2
    "per-agent-alternating": ("I⊗diag", "joint-major"),
}
#: Type of a gain-reading name (the keys of :data:`GAIN_READINGS`).
GainReading = Literal["per-joint", "per-agent-pairs", "per-agent-alternating"]
#: The project's reading of Example 1's gains: per-joint gains shared by all agents.  It
#: is the physically natural one (one gain per joint, the same controller design on every
#: arm, as in Example 2 where every agent shares c1 and Γ) and the one under which the
#: printed and the derived Φ of Theorem 1 coincide (so it does not depend on the
#: erratum thm1-eq10-line3); the other readings are checked explicitly where they matter.
GAIN_READING_DEFAULT = "per-joint"


def example1_gains(gain_reading: GainReading = GAIN_READING_DEFAULT) -> Gains:
    """Example 1's ``K1``, ``K2``, ``β`` (Sect. 4) under one of :data:`GAIN_READINGS`.

    Each printed diagonal entry is the typed product (``0.08 · 1.4 = 0.112``) computed
    exactly and rounded to float once, so that :func:`lagproof.certify.to_fraction`
    reads it back as the intended short fraction (``14/125``).

    Parameters
    ----------
    gain_reading : {"per-joint", "per-agent-pairs", "per-agent-alternating"}
        How ``s (diag(a_1, a_2) ⊗ I4)`` is read (see :data:`GAIN_READINGS`).

    Returns
    -------
    Gains
        Per-agent, per-joint diagonals of shape (N, n).

    Raises
    ------
    ValueError
        Unknown ``gain_reading``.
    """
    if gain_reading not in GAIN_READINGS:
        raise ValueError(f"gain_reading must be one of {list(GAIN_READINGS)}, got {gain_reading!r}")
    kron, stacking = GAIN_READINGS[gain_reading]
    ex = EXAMPLE1
    N, n = ex["N"], ex["n"]

    def diagonal(name: str) -> np.ndarray:
        scale, factors = ex[name]
        v = np.array([float(Fraction(str(scale)) * Fraction(str(x))) for x in factors])
        return np.kron(v, np.ones(N)) if kron == "diag⊗I" else np.kron(np.ones(N), v)

    return Gains.from_stacked_diagonals(
        N, n, diagonal("K1"), diagonal("K2"), diagonal("beta"), stacking=stacking
    )


def example2_H_P() -> tuple[np.ndarray, np.ndarray]:
    """``H`` (printed, shared with Example 1) and ``P = 0.23 I`` of Example 2 (Sect. 4).

    Returns
    -------
    H, P : ndarray (4, 4)
        Fresh copies (callers may modify them).
    """
    ex = EXAMPLE2
    return np.array(H_PRINTED, dtype=float), ex["P_scale"] * np.eye(ex["N"])


def example1(
    law: Literal["eq3", "eq12"] = "eq3",
    K3: float = K3_DEFAULT,
    coupling: Literal["compact", "printed"] = "compact",
    gain_reading: GainReading = GAIN_READING_DEFAULT,
    adaptation: Literal["rate", "printed"] = "rate",
) -> ExampleSetup:
    """Example 1 (Sect. 4): four two-link arms, law (3) (or (12)), disturbance ``f_i``.

    Parameters
    ----------
    law : {"eq3", "eq12"}
    K3 : float
        The unspecified gain (positive).
    coupling : {"compact", "printed"}
        Reading of the coupling sum of eq. (3) (see :mod:`lagproof.controllers`).
    gain_reading : {"per-joint", "per-agent-pairs", "per-agent-alternating"}
        Reading of ``diag(·, ·) ⊗ I4`` (:func:`example1_gains`).
    adaptation : {"rate", "printed"}
        Reading of eq. (9) (see :class:`~lagproof.controllers.Eq3Gains`).
    """
    # built from the one scenario of Example 1 (example1_scenario), not a second time
    sc = example1_scenario(gain_reading, K3, coupling)
    cls = {"eq3": Eq3Law, "eq12": Eq12Law}.get(law)
    if cls is None:
        raise ValueError(f"law must be 'eq3' or 'eq12', got {law!r}")
    g = sc.gains
    gains = Eq3Gains(
        K1=g.K1,
        K2=g.K2,
        K3=K3,
        beta=g.beta,
        gamma=sc.law.get("gamma"),
        coupling=coupling,
        adaptation=adaptation,
    )
    return ExampleSetup(
        network=_network(sc),
        law=cls(gains),
        leader=sc.leader,
        initial=sc.initial.state(sc.N, sc.n, sc.n),
    )


def _network(sc: Scenario) -> Network:
    """The simulated network of a paper's :class:`~lagproof.scenario.Scenario`."""
    d = sc.disturbance
    dist = (
        None
        if d is None
        else SinusoidDisturbance(
            N=sc.N,
            scale=float(d.scale),
            amp=tuple(d.amp),
            freq=tuple(d.freq),
            phase_per_agent=tuple(d.phase_per_agent),
            kind=tuple(d.kind),
        )
    )
    plant = planar_arm(sc.n).numeric(list(sc.params))
    return Network(plant, GraphArrays.from_leader_graph(sc.graph), disturbance=dist)


def example1_problem() -> ExactProblem:
    """Example 1's exact Theorem 1 data: printed H, the paper's gains as typed (per joint)."""
    g = example1_gains(GAIN_READING_DEFAULT)  # what the simulations run (example1())
    N, n = 4, 2
    # the gains as the paper types them: scale * value, exactly (0.08 * 1.4 = 14/125)
    from fractions import Fraction

    def exact(name: str) -> list[list[Fraction]]:
        scale, vals = EXAMPLE1[name]
        return [[Fraction(str(scale)) * Fraction(str(v)) for v in vals] for _ in range(N)]

    prob = ExactProblem(
        [[Fraction(str(x)) for x in row] for row in paper_graph().H],
        exact("K1"),
        exact("K2"),
        exact("beta"),
    )
    # the same numbers as the simulation's gains (the exact reading of what is simulated)
    if not all(
        np.allclose(getattr(prob.gains(), k), np.broadcast_to(getattr(g, k), (N, n)))
        for k in ("K1", "K2", "beta")
    ):
        raise RuntimeError("Example 1's simulated gains differ from the exact per-joint reading")
    return prob


def example1_scenario(
    gain_reading: GainReading = GAIN_READING_DEFAULT,
    K3: float = K3_DEFAULT,
    coupling: Literal["compact", "printed"] = "compact",
) -> Scenario:
    """Example 1 as one :class:`lagproof.scenario.Scenario`, built from the paper's data.

    The same network as :func:`example1` (printed ``H``, arms, leader, disturbance of
    eq. (2), the printed ``x(0)``, law (3) with ``γ``), with Theorem 1's exact data
    (:func:`example1_problem`); ``scenarios/example1.toml`` is checked against it by a test.

    Parameters
    ----------
    gain_reading, K3, coupling
        As in :func:`example1`.

    Returns
    -------
    Scenario
    """
    ex = EXAMPLE1
    N, n = ex["N"], ex["n"]
    g = example1_gains(gain_reading)
    d = ex["disturbance"]
    return Scenario(
        name="example1",
        graph=LeaderGraph.from_H(H_PRINTED),
        n=n,
        problem=example1_problem() if gain_reading == GAIN_READING_DEFAULT else None,
        gains=Gains(
            np.broadcast_to(g.K1, (N, n)),
            np.broadcast_to(g.K2, (N, n)),
            np.broadcast_to(g.beta, (N, n)),
            np.full((N, n), K3),
        ),
        params=tuple(ArmParameters.from_dict(p) for p in example_arm_parameters(ex)),
        leader=SinusoidLeader.from_spec(ex["leader"]),
        disturbance=DisturbanceSpec(
            d["scale"],
            tuple(d["amp"]),
            tuple(d["freq"]),
            tuple(d["phase_per_agent"]),
            tuple(d["kind"]),
        ),
        initial=InitialSpec(x0=np.asarray(ex["x0"], dtype=float)),
        law=LawSection("3", coupling, (("gamma", float(ex["gamma"])),)),
    )


def example2(c1: float | None = None) -> ExampleSetup:
    """Example 2 (Sect. 4): four two-link arms, law (14) with adaptation (15), no disturbance.

    Parameters
    ----------
    c1 : float, optional
        Override of the printed ``c1`` (for sensitivity runs).
    """
    # built from the one scenario of Example 2 (example2_scenario), not a second time
    sc = example2_scenario()
    net = _network(sc)
    gains = Eq14Gains(
        c1=sc.law.get("c1") if c1 is None else c1, Gamma=sc.law.get("Gamma"), c2=sc.law.get("c2")
    )
    return ExampleSetup(
        network=net,
        law=Eq14Law(gains),
        leader=sc.leader,
        initial=sc.initial.state(sc.N, sc.n, net.plant.d),
    )


def example2_scenario() -> Scenario:
    """Example 2 as one :class:`lagproof.scenario.Scenario`, built from the paper's data.

    The network of :func:`example2` (printed ``H``, arms, leader, the printed ``x(0)``, law
    (14) with adaptation (15): ``c1``, ``Γ_i = Γ I``, ``c2``; no disturbance, no Φ);
    ``scenarios/example2.toml`` is checked against it by a test.

    Returns
    -------
    Scenario
    """
    ex = EXAMPLE2
    params = (("Gamma", float(ex["Gamma_scale"])), ("c1", float(ex["c1"])), ("c2", float(ex["c2"])))
    return Scenario(
        name="example2",
        graph=LeaderGraph.from_H(H_PRINTED),
        n=ex["n"],
        params=tuple(ArmParameters.from_dict(p) for p in example_arm_parameters(ex)),
        leader=SinusoidLeader.from_spec(ex["leader"]),
        initial=InitialSpec(x0=np.asarray(ex["x0"], dtype=float)),
        law=LawSection("14", params=params),
    )


#: Example 1 variants simulated together in one stacked network per law:
#: (name, K3, coupling, gain reading, sampling period in units of SAMPLE_PERIOD).
EX1_VARIANTS = (
    ("base", K3_DEFAULT, "compact", GAIN_READING_DEFAULT, 1),
    ("K3=0.1", 0.1, "compact", GAIN_READING_DEFAULT, 1),
    ("K3=2", 2.0, "compact", GAIN_READING_DEFAULT, 1),
    ("printed_coupling", K3_DEFAULT, "printed", GAIN_READING_DEFAULT, 1),
    ("agent_block_gains", K3_DEFAULT, "compact", "per-agent-pairs", 1),
    ("h=2ms", K3_DEFAULT, "compact", GAIN_READING_DEFAULT, 2),
    ("h=5ms", K3_DEFAULT, "compact", GAIN_READING_DEFAULT, 5),
)
#: Output spacing of the states (the torque is also kept at full rate over FINE_WINDOW).
EX1_RECORD_EVERY = 10
#: Final window (s) over which the applied torque is kept at every sample (chattering).
FINE_WINDOW = 20.0


@memo
def run_example1_batch(horizon: float = HORIZON_EX1) -> dict[tuple[str, str], SimulationResult]:
    """Every :data:`EX1_VARIANTS` of Example 1 under laws (3) and (12), as one stacked run.

    The variants are independent copies of the 4-agent network (block-diagonal
    graph), so each block evolves as it would alone (checked in
    ``tests/test_simulate.py``); stacking only amortises the per-sample Python
    overhead.  Law (3) and law (12) blocks share one
    :class:`~lagproof.controllers.Eq3FamilyLaw` with per-agent exponent
    ``p = 2`` / ``p = 0``.  The printed coupling reading of eq. (3) is the compact
    form on :meth:`~lagproof.controllers.GraphArrays.printed_eq3_graph`.  Cached
    per process; keys are ``(law, variant)`` with ``law`` in ``{"eq3", "eq12"}``.
    """
    setups, holds, powers, keys, couplings = [], [], [], [], []
    for law, power in (("eq3", 2.0), ("eq12", 0.0)):
        for name, K3, coupling, reading, hold in EX1_VARIANTS:
            s = example1(law, K3, "compact", reading)
            if coupling == "printed":
                net = s.network
                s = ExampleSetup(
                    Network(net.plant, net.graph.printed_eq3_graph(), net.disturbance),
                    s.law,
                    s.leader,
                    s.initial,
                )
            setups.append(s)
            holds.append(hold)
            powers.append(power)
            keys.append((law, name))
            couplings.append(coupling)
    N, n = setups[0].network.N, setups[0].network.n
    g = [s.law.gains for s in setups]

    def stacked(name: str) -> np.ndarray:
        return np.concatenate([np.broadcast_to(getattr(gi, name), (N, n)) for gi in g])

    gains = Eq3Gains(
        K1=stacked("K1"), K2=stacked("K2"), K3=stacked("K3"), beta=stacked("beta"), gamma=g[0].gamma
    )
    # one stacked run of independent copies: its provenance is attributed per copy (the
    # law-(3) copies do not use law (12)'s correction), and charged to whoever reads one
    with isolated():
        res = simulate(
            Network.stack([s.network for s in setups]),
            Eq3FamilyLaw(gains, np.repeat(np.array(powers), N)),
            setups[0].leader,
            InitialState.stack([s.initial for s in setups]),
            horizon,
            mode="sampled",
            sample_period=SAMPLE_PERIOD,
            hold=np.repeat(np.array(holds), N),
            record_every=EX1_RECORD_EVERY,
            fine_window=FINE_WINDOW,
        )
    g0 = example1().network.graph  # the paper's graph: the coupling reading refers to it
    out = {}
    for k, (key, coupling) in enumerate(zip(keys, couplings, strict=True)):
        fixes = law_corrections(
            "(12)" if key[0] == "eq12" else "(3)", coupling, "rate", g0.adjacency, g0.pinning
        )
        member = res.select_agents(slice(k * N, (k + 1) * N))
        out[key] = replace(member, corrections=tuple(sorted(f.name for f in fixes)))
    return Charged(out)


@memo
def run_example1(
    law: Literal["eq3", "eq12"] = "eq3",
    K3: float = K3_DEFAULT,
    coupling: Literal["compact", "printed"] = "compact",
    gain_reading: GainReading = GAIN_READING_DEFAULT,
    horizon: float = HORIZON_EX1,
    sample_period: float = SAMPLE_PERIOD,
) -> SimulationResult:
    """Simulate Example 1 in sampled-data mode (cached per process)."""
    s = example1(law, K3, coupling, gain_reading)
    return simulate(
        s.network, s.law, s.leader, s.initial, horizon, mode="sampled", sample_period=sample_period
    )


#: Output spacing (s) of the adaptive runs.
ADAPTIVE_OUTPUT_DT = 0.01


def _run_adaptive(s: ExampleSetup, horizon: float) -> SimulationResult:
    """Adaptive DOP853 run at :data:`EX2_RTOL`/:data:`EX2_ATOL`, output every ADAPTIVE_OUTPUT_DT."""
    return simulate(
        s.network,
        s.law,
        s.leader,
        s.initial,
        horizon,
        mode="adaptive",
        rtol=EX2_RTOL,
        atol=EX2_ATOL,
        output_dt=ADAPTIVE_OUTPUT_DT,
    )


@memo
def run_example1_printed_adaptation(horizon: float = HORIZON_EX1) -> SimulationResult:
    """Example 1 under law (3) with eq. (9) read literally, ``f̂ = γ W`` (cached per process).

    Then ``f̂ ∘ sgn(M⁻¹η) = γ M⁻¹η`` and the whole law is smooth, so the run is
    adaptive (DOP853, :data:`EX2_RTOL`, :data:`EX2_ATOL`).
    """
    return _run_adaptive(example1("eq3", adaptation="printed"), horizon)


@memo
def run_example2(horizon: float = HORIZON_EX2, c1: float | None = None) -> SimulationResult:
    """Simulate Example 2 adaptively (cached per process)."""
    return _run_adaptive(example2(c1), horizon)
