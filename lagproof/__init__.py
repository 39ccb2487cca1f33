"""lagproof: verification tools for networked Euler-Lagrange systems.

Symbolic manipulator dynamics derived from the Lagrangian, property proofs,
leader-follower graphs, LMI certificates in exact arithmetic, controllers and
closed-loop simulation.
"""

from lagproof.dynamics import ArmParameters, NumericArm, PlanarArm, Regressor
from lagproof.models import planar_arm
from lagproof.properties import (
    PropertyResult,
    alternative_coriolis,
    check_positive_definite,
    check_property1,
    check_property2,
    check_property3,
)
from lagproof.symbolic import compare_matrices, trig_is_zero

__version__ = "0.1.0"

__all__ = [
    "ArmParameters",
    "NumericArm",
    "PlanarArm",
    "PropertyResult",
    "Regressor",
    "__version__",
    "alternative_coriolis",
    "check_positive_definite",
    "check_property1",
    "check_property2",
    "check_property3",
    "compare_matrices",
    "planar_arm",
    "trig_is_zero",
]
