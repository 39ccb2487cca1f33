"""Every default of the library, kept in one registry (as python-control's ``config.defaults``).

A default is typed once, here, with its unit and the reason for its value; the functions and
dataclasses that take the setting read it from :data:`defaults`.  Two settings that look
alike but answer different questions have two entries, each saying why (a single run's
blow-up bound ``simulate.state_bound`` is looser than the bound at which a Monte Carlo
replica is declared diverged, ``run.state_bound``).

The registry is read-only: a result must not depend on a global that another cell or
thread changed, so a caller who wants another value passes it explicitly (every entry is an
argument or a scenario key of its own).  :func:`describe` lists the entries, for the
documentation and ``--help`` texts.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

__all__ = ["DEFAULTS", "Default", "defaults", "describe"]


@dataclass(frozen=True)
class Default:
    """One default.

    Parameters
    ----------
    key : str
        ``"<where>.<name>"``: where the setting is taken (``simulate``, ``run`` for the sampled
        runs of the Monte Carlo, sweep, synthesis and ``simulate`` command, ``law``, ``cost``).
    value : Any
        The default.
    unit : str
        Unit ("" for none).
    why : str
        Why this value.
    """

    key: str
    value: Any
    unit: str
    why: str

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or self.key.count(".") != 1:
            raise ValueError(f"default key {self.key!r} must be '<where>.<name>'")
        if not isinstance(self.why, str) or not self.why.strip():
            raise ValueError(f"default {self.key!r} needs a reason")


#: Every default, in one table.
DEFAULTS: tuple[Default, ...] = (
    # ---- lagproof.simulate.simulate (one run)
    Default("simulate.rtol", 1e-8, "", "adaptive mode: far below the tracking errors judged"),
    Default("simulate.atol", 1e-9, "", "adaptive mode: far below the tracking errors judged"),
    Default("simulate.output_dt", 0.01, "s", "adaptive mode's output grid: 100 samples per s"),
    Default(
        "simulate.sample_period",
        1e-3,
        "s",
        "zero-order hold of the sampled mode: 1 ms, fast against the loops' time constants",
    ),
    Default("simulate.substeps", 1, "", "RK4 steps per held sample"),
    Default("simulate.record_every", 1, "", "a single run keeps every sample"),
    Default(
        "simulate.state_bound",
        1e6,
        "",
        "|q|, |q̇|, estimates beyond which one run counts as blown up (loose: a run is "
        "reported, not classified)",
    ),
    Default(
        "simulate.max_evals",
        2_000_000,
        "",
        "plant evaluations of one run: the paper's longest runs need about 5e5; a stiff run "
        "of law (14) would otherwise take many minutes before it stopped",
    ),
    # ---- sampled runs of montecarlo, sweep, synthesize and the simulate command (RunSettings)
    Default("run.horizon", 60.0, "s", "long enough for the paper's loops to settle"),
    Default("run.substeps", 1, "", "RK4 steps per held sample"),
    Default("run.record_every", 50, "", "every 50th sample (50 ms) for the error metrics"),
    Default("run.fine_window", 5.0, "s", "final window of full-rate torque for chattering"),
    Default(
        "run.state_bound",
        1e4,
        "",
        "a replica beyond it is classified as diverged: 1e4 rad or rad/s is no tracking",
    ),
    Default("run.settle_q", 0.05, "rad", "settling threshold on |q_i - q0|"),
    Default("run.residual_fraction", 0.1, "", "residual error over the last 10 % of the run"),
    Default("run.f_cut", 5.0, "Hz", "chattering is the torque's power above 5 Hz"),
    Default("run.segment", 10.0, "s", "a failed chunk re-runs one 10 s segment"),
    # ---- arms
    Default("arms.g", 9.8, "m/s^2", "gravity of [arms] when not given (the paper's 9.8)"),
    # ---- laws
    Default(
        "law.K3",
        0.5,
        "",
        "gain of the sgn term's smooth part of laws (3)/(12) when a scenario gives none "
        "(Example 1 prints none)",
    ),
    Default("law.coupling", "compact", "", "eq. (3)'s coupling in its compact form"),
    Default("law.adaptation", "rate", "", "eq. (9) read as an update law (df̂/dt = γ W)"),
    # ---- cost estimates
    Default("cost.max_seconds", 3600.0, "s", "a command refuses work estimated above 1 h"),
)


class _Defaults(Mapping):
    """Every default of lagproof: key (``"<where>.<name>"``) → value, read-only.

    The entries, with units and reasons, are :data:`lagproof.config.DEFAULTS`;
    :func:`lagproof.config.describe` lists them.
    """

    def __init__(self, entries: tuple[Default, ...]) -> None:
        self._values = MappingProxyType({d.key: d.value for d in entries})

    def __getitem__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            close = difflib.get_close_matches(str(key), list(self._values), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise KeyError(f"no default {key!r}{hint}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"lagproof.config.defaults({len(self)} entries)"


#: Key → value, read-only.
defaults: Mapping[str, Any] = _Defaults(DEFAULTS)

if len(defaults) != len(DEFAULTS):  # pragma: no cover - guarded by a test as well
    raise RuntimeError("lagproof.config: a default key appears twice")


def describe(prefix: str = "") -> str:
    """The defaults whose key starts with ``prefix``, one line each (``key = value unit: why``).

    Parameters
    ----------
    prefix : str
        E.g. ``"run."``; empty for all.

    Returns
    -------
    str
    """
    lines = []
    for d in DEFAULTS:
        if d.key.startswith(prefix):
            unit = f" {d.unit}" if d.unit else ""
            lines.append(f"{d.key} = {d.value!r}{unit}: {d.why}")
    return "\n".join(lines)
