"""Scenario files: one TOML format, read exactly for ``certify`` and as floats for simulation.

:mod:`lagproof.scenario.exact`
    The exact reader (:func:`load_scenario`): graph, gains and ``P`` as rationals, bounded
    before any work; what ``python -m lagproof certify`` proves.
:mod:`lagproof.scenario.simulation`
    The simulation sections (arms, leader, disturbance, initial state, law, settings,
    perturbations) as floats (:func:`load_simulation_scenario`), with the graph taken from
    the exact reader, for ``synthesize``, ``montecarlo`` and ``sweep``.
"""

from pathlib import Path

from lagproof.scenario import exact as _exact
from lagproof.scenario.exact import GOALS, Scenario, margin_route
from lagproof.scenario.simulation import (
    KEYS,
    SECTIONS,
    SimulationScenario,
    check_sections,
    exact_graph,
    load_simulation_scenario,
    parse_sections,
    scenario_from_dict,
    validate_sections,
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
    "validate_sections",
]


def load_scenario(path: Path | str, route: str | None = None) -> Scenario:
    """The scenario as ``certify`` reads it, simulation sections validated too.

    :func:`lagproof.scenario.exact.load_scenario` with
    :func:`lagproof.scenario.simulation.validate_sections`.

    Parameters
    ----------
    path : path-like
    route : str or None
        As in :func:`lagproof.scenario.exact.load_scenario`.

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        Bad input, naming the file and key; or too expensive.
    """
    return _exact.load_scenario(path, route, sections=validate_sections)
