"""lagproof: verification tools for networked Euler-Lagrange systems.

Symbolic manipulator dynamics derived from the Lagrangian, property proofs,
leader-follower graphs, LMI certificates in exact arithmetic, controllers and
closed-loop simulation.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
