"""Scenario files: one TOML format, read exactly for ``certify`` and as floats for simulation.

:mod:`lagproof.scenario.exact`
    The exact reader (:func:`load_scenario`): graph, gains and ``P`` as rationals, bounded
    before any work; what ``python -m lagproof certify`` proves.
:mod:`lagproof.scenario.simulation`
    The simulation sections (arms, leader, disturbance, initial state, law, settings,
    perturbations) as floats (:func:`load_simulation_scenario`), with the graph taken from
    the exact reader, for ``synthesize``, ``montecarlo`` and ``sweep``.
"""

from lagproof.scenario.exact import GOALS, Scenario, load_scenario, margin_route
from lagproof.scenario.simulation import (
    KEYS,
    SECTIONS,
    SimulationScenario,
    check_sections,
    exact_graph,
    load_simulation_scenario,
    parse_sections,
    scenario_from_dict,
)

__all__ = [
    "GOALS",
    "KEYS",
    "SECTIONS",
    "Scenario",
    "SimulationScenario",
    "check_sections",
    "exact_graph",
    "load_scenario",
    "load_simulation_scenario",
    "margin_route",
    "parse_sections",
    "scenario_from_dict",
]
