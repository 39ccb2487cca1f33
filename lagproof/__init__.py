"""lagproof: verification tools for networked Euler-Lagrange systems.

Symbolic manipulator dynamics derived from the Lagrangian (:mod:`lagproof.dynamics`,
:mod:`lagproof.models`), property proofs (:mod:`lagproof.properties`), leader-follower
graphs (:mod:`lagproof.graphs`), LMIs and exact rational certificates
(:mod:`lagproof.lmi`, :mod:`lagproof.certify`), controllers and closed-loop simulation
(:mod:`lagproof.controllers`, :mod:`lagproof.simulate`, :mod:`lagproof.metrics`) and
machine-checked proof steps (:mod:`lagproof.proofs`).

The names below are the stable public API; everything else is reachable through
its module.

Imports are lazy (PEP 562): ``import lagproof`` loads none of the subpackages, so that the
command line starts fast (``python -m lagproof --help``) and a user pays for what she uses;
``lagproof.X`` imports the module defining ``X`` on first access.  The functions
:func:`lagproof.certify.certify` and :func:`lagproof.simulate.simulate` are not re-exported
here: their names are those of their (sub)packages, which a function must not hide.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Public name -> the module that defines it (the stable public API).
_EXPORTS: dict[str, str] = {
    "defaults": "lagproof.config",
    "Choice": "lagproof.provenance",
    "Correction": "lagproof.provenance",
    "collecting": "lagproof.provenance",
    "SimulationCache": "lagproof.cache",
    "UncacheableInput": "lagproof.cache",
    "Certificate": "lagproof.certify",
    "ExactProblem": "lagproof.certify.exact",
    "CertificationResult": "lagproof.certify",
    "certify_feasible": "lagproof.certify",
    "check_certificate": "lagproof.certify",
    "FeasibilityResult": "lagproof.certify",
    "refute": "lagproof.certify",
    "Eq11Law": "lagproof.controllers",
    "Eq12Law": "lagproof.controllers",
    "Eq14Gains": "lagproof.controllers",
    "Eq14Law": "lagproof.controllers",
    "Eq3Gains": "lagproof.controllers",
    "Eq3Law": "lagproof.controllers",
    "ArmParameters": "lagproof.dynamics",
    "NumericArm": "lagproof.dynamics",
    "PlanarArm": "lagproof.dynamics",
    "Regressor": "lagproof.dynamics",
    "GraphReport": "lagproof.graphs",
    "LeaderGraph": "lagproof.graphs",
    "random_leader_graph": "lagproof.graphs",
    "FunctionLeader": "lagproof.leaders",
    "SinusoidLeader": "lagproof.leaders",
    "Gains": "lagproof.lmi",
    "LMIResult": "lagproof.lmi",
    "maximise_margin": "lagproof.lmi",
    "minimise_threshold": "lagproof.lmi",
    "phi": "lagproof.lmi",
    "phi_blocks": "lagproof.lmi",
    "theorem2_threshold": "lagproof.lmi",
    "ThresholdResult": "lagproof.lmi",
    "chattering_index": "lagproof.metrics",
    "residual_error": "lagproof.metrics",
    "settling_time": "lagproof.metrics",
    "ClosedLoopMetrics": "lagproof.metrics",
    "closed_loop_metrics": "lagproof.metrics",
    "LawPlugin": "lagproof.laws",
    "get_law": "lagproof.laws",
    "law_names": "lagproof.laws",
    "NominalRun": "lagproof.nominal",
    "run_nominal": "lagproof.nominal",
    "planar_arm": "lagproof.models",
    "alternative_coriolis": "lagproof.properties",
    "check_positive_definite": "lagproof.properties",
    "check_property1": "lagproof.properties",
    "check_property2": "lagproof.properties",
    "check_property3": "lagproof.properties",
    "PropertyResult": "lagproof.properties",
    "monte_carlo": "lagproof.robustness",
    "MonteCarloResult": "lagproof.robustness",
    "ImperfectController": "lagproof.imperfect",
    "DisturbanceSpec": "lagproof.scenario.model",
    "InitialSpec": "lagproof.scenario.model",
    "LawSection": "lagproof.scenario.model",
    "LawSpec": "lagproof.scenario.model",
    "MonteCarloSetup": "lagproof.scenario.model",
    "PerturbationRanges": "lagproof.scenario.model",
    "RunSettings": "lagproof.scenario.model",
    "LMISection": "lagproof.scenario.model",
    "Scenario": "lagproof.scenario.model",
    "load_scenario": "lagproof.scenario.simulation",
    "AdaptiveSettings": "lagproof.simulate",
    "InitialState": "lagproof.simulate",
    "Network": "lagproof.simulate",
    "SampledSettings": "lagproof.simulate",
    "SimulationBudget": "lagproof.simulate",
    "SimulationBudgetExceeded": "lagproof.simulate",
    "SimulationDiverged": "lagproof.simulate",
    "SimulationResult": "lagproof.simulate",
    "SinusoidDisturbance": "lagproof.simulate",
    "run_sweep": "lagproof.sweep",
    "load_spec": "lagproof.sweep",
    "SweepSpec": "lagproof.sweep",
    "compare_matrices": "lagproof.symbolic",
    "trig_is_zero": "lagproof.symbolic",
    "GainFamily": "lagproof.margins",
    "margin_map": "lagproof.margins",
    "SynthesisResult": "lagproof.synthesis",
    "synthesize": "lagproof.synthesis",
}

__all__ = sorted([*_EXPORTS, "__version__"], key=lambda n: (n.lower(), n))


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'lagproof' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later accesses skip this hook
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
