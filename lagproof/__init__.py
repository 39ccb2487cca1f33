"""lagproof: verification tools for networked Euler-Lagrange systems.

Symbolic manipulator dynamics derived from the Lagrangian (:mod:`lagproof.dynamics`,
:mod:`lagproof.models`), property proofs (:mod:`lagproof.properties`), leader-follower
graphs (:mod:`lagproof.graphs`), LMIs and exact rational certificates
(:mod:`lagproof.lmi`, :mod:`lagproof.certify`), controllers and closed-loop simulation
(:mod:`lagproof.controllers`, :mod:`lagproof.simulate`, :mod:`lagproof.metrics`) and
machine-checked proof steps (:mod:`lagproof.proofs`).

The names below are the stable public API; everything else is reachable through
its module.
"""

from lagproof.cache import SimulationCache, UncacheableInput
from lagproof.certify import (
    Certificate,
    CertificationResult,
    FeasibilityResult,
    certify,
    certify_feasible,
    check_certificate,
    refute,
)
from lagproof.controllers import Eq3Gains, Eq3Law, Eq11Law, Eq12Law, Eq14Gains, Eq14Law
from lagproof.dynamics import ArmParameters, NumericArm, PlanarArm, Regressor
from lagproof.graphs import GraphReport, LeaderGraph, random_leader_graph
from lagproof.leaders import FunctionLeader, SinusoidLeader
from lagproof.lmi import (
    Gains,
    LMIResult,
    ThresholdResult,
    maximise_margin,
    minimise_threshold,
    phi,
    phi_blocks,
    theorem2_threshold,
)
from lagproof.metrics import chattering_index, residual_error, settling_time
from lagproof.models import planar_arm
from lagproof.properties import (
    PropertyResult,
    alternative_coriolis,
    check_positive_definite,
    check_property1,
    check_property2,
    check_property3,
)
from lagproof.robustness import MonteCarloResult, PerturbationRanges, monte_carlo
from lagproof.scenario import load_simulation_scenario
from lagproof.simulate import (
    AdaptiveSettings,
    InitialState,
    Network,
    SampledSettings,
    SimulationBudget,
    SimulationBudgetExceeded,
    SimulationDiverged,
    SimulationResult,
    SinusoidDisturbance,
    simulate,
)
from lagproof.sweep import run_sweep
from lagproof.symbolic import compare_matrices, trig_is_zero
from lagproof.synthesis import GainFamily, SynthesisResult, margin_map, synthesize

__version__ = "0.1.0"

__all__ = [
    "AdaptiveSettings",
    "ArmParameters",
    "Certificate",
    "CertificationResult",
    "Eq3Gains",
    "Eq3Law",
    "Eq11Law",
    "Eq12Law",
    "Eq14Gains",
    "Eq14Law",
    "FeasibilityResult",
    "FunctionLeader",
    "GainFamily",
    "Gains",
    "GraphReport",
    "InitialState",
    "LMIResult",
    "LeaderGraph",
    "MonteCarloResult",
    "Network",
    "NumericArm",
    "PerturbationRanges",
    "PlanarArm",
    "PropertyResult",
    "Regressor",
    "SampledSettings",
    "SimulationBudget",
    "SimulationBudgetExceeded",
    "SimulationCache",
    "SimulationDiverged",
    "SimulationResult",
    "SinusoidDisturbance",
    "SinusoidLeader",
    "SynthesisResult",
    "ThresholdResult",
    "UncacheableInput",
    "__version__",
    "alternative_coriolis",
    "certify",
    "certify_feasible",
    "chattering_index",
    "check_certificate",
    "check_positive_definite",
    "check_property1",
    "check_property2",
    "check_property3",
    "compare_matrices",
    "load_simulation_scenario",
    "margin_map",
    "maximise_margin",
    "minimise_threshold",
    "monte_carlo",
    "phi",
    "phi_blocks",
    "planar_arm",
    "random_leader_graph",
    "refute",
    "residual_error",
    "run_sweep",
    "settling_time",
    "simulate",
    "synthesize",
    "theorem2_threshold",
    "trig_is_zero",
]
