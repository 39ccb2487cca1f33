"""Scenario files: one model of a closed-loop scenario, one reader of its TOML format.

:mod:`lagproof.scenario.model`
    The model (:class:`Scenario`: graph, arms, law and its gains, disturbance, sampling,
    initial state, run settings, perturbations, LMI goal) and its typed sections: frozen
    dataclasses validated in ``__post_init__``.
:mod:`lagproof.scenario.exact`
    The exact part of the reader (:func:`~lagproof.scenario.exact.read_exact`): graph,
    gains and ``P`` as rationals, bounded before any work; what ``certify`` proves.
:mod:`lagproof.scenario.simulation`
    The reader itself (:func:`load_scenario`): the exact part first, then the simulation
    sections as floats derived from the same numbers.
"""

from lagproof.scenario.exact import GOALS, margin_route, read_exact
from lagproof.scenario.model import (
    InitialSpec,
    LawSection,
    LMISection,
    Scenario,
)
from lagproof.scenario.simulation import (
    KEYS,
    SECTIONS,
    check_sections,
    exact_graph,
    load_scenario,
    parse_sections,
    scenario_from_dict,
    validate_sections,
)

__all__ = [
    "GOALS",
    "KEYS",
    "SECTIONS",
    "InitialSpec",
    "LMISection",
    "LawSection",
    "Scenario",
    "check_sections",
    "exact_graph",
    "load_scenario",
    "margin_route",
    "parse_sections",
    "read_exact",
    "scenario_from_dict",
    "validate_sections",
]
