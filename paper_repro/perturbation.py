"""The fragility test's perturbation of the Examples' float inputs (not paper data).

Kept out of :mod:`paper_repro.data` (which may hold no number typed by hand): a relative
perturbation of the Examples' float *simulation inputs*, applied only when the environment
variable :data:`PERTURB_ENV` is set (by ``python -m paper_repro check --second-environment``,
the README's test command: ``paper_repro.__main__.SECOND_ENVIRONMENT``); every real run leaves it
unset, so :data:`paper_repro.data.EXAMPLE1` and ``EXAMPLE2`` are the printed values.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

__all__ = ["PERTURBED_KEYS", "PERTURB_ENV", "maybe_perturbed"]

#: Environment variable of the fragility check (``check --second-environment``): a relative
#: perturbation applied to the Examples' float *simulation inputs* (initial states, arm
#: parameters, gains, disturbance, leader, Γ, c1, c2; not the printed matrices H, P and not
#: the printed values that text checks compare), with alternating signs.  Unset in every
#: real run; the ledger must not change status under a perturbation of 1e-12.
PERTURB_ENV = "PAPER_REPRO_PERTURB"
#: Entries of EXAMPLE1 / EXAMPLE2 that the fragility test perturbs.
PERTURBED_KEYS = (
    "x0",
    "g",
    "mass_law",
    "length_law",
    "gamma",
    "K1",
    "K2",
    "beta",
    "disturbance",
    "leader",
    "Gamma_scale",
    "c1",
    "c2",
)


def _perturb(value: Any, delta: float, counter: list[int]) -> Any:
    """``value`` with every float ``x`` replaced by ``x (1 ± delta)`` (alternating signs)."""
    if isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        counter[0] += 1
        return value * (1 + (delta if counter[0] % 2 else -delta))
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":
        signs = np.where((np.arange(value.size) + counter[0]) % 2 == 0, 1.0, -1.0)
        counter[0] += value.size
        return value * (1 + delta * signs.reshape(value.shape))
    if isinstance(value, tuple):
        return tuple(_perturb(v, delta, counter) for v in value)
    if isinstance(value, list):
        return [_perturb(v, delta, counter) for v in value]
    if isinstance(value, dict):
        return {k: _perturb(v, delta, counter) for k, v in value.items()}
    return value


def maybe_perturbed(example: dict) -> dict:
    raw = os.environ.get(PERTURB_ENV, "")
    if not raw:
        return example
    delta = float(raw)
    counter = [0]
    return {
        k: _perturb(v, delta, counter) if k in PERTURBED_KEYS else v for k, v in example.items()
    }
