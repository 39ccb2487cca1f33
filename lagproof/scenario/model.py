"""The scenario model: the law and its gains, the disturbance of eq. (2), the run settings,
the perturbation ranges and the nominal set-up a run or a Monte Carlo starts from.

These are the types a scenario file is read into (:mod:`lagproof.scenario.simulation`)
and that :mod:`lagproof.nominal` (one run), :mod:`lagproof.robustness` (the Monte Carlo),
:mod:`lagproof.synthesis` and :mod:`lagproof.sweep` consume: frozen dataclasses,
validated in ``__post_init__``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from fractions import Fraction
from typing import Any

import numpy as np

from lagproof.config import defaults
from lagproof.controllers import ControlLaw, GraphArrays
from lagproof.dynamics import ArmParameters
from lagproof.graphs import LeaderGraph
from lagproof.laws import LawPlugin, get_law, registry, same_family
from lagproof.leaders import SinusoidLeader
from lagproof.lmi.gains import Gains
from lagproof.models import planar_arm
from lagproof.network import ReplicaDisturbance
from lagproof.simulate import InitialState

__all__ = [
    "DisturbanceSpec",
    "InitialSpec",
    "LMISection",
    "LawSection",
    "LawSpec",
    "MonteCarloSetup",
    "PerturbationRanges",
    "ReplicaDisturbance",
    "RunSettings",
    "Scenario",
]


def _range(name: str, v: Any, integer: bool = False, nonneg: bool = True) -> tuple[float, float]:
    """A ``(lo, hi)`` range from a number or a pair (errors name the parameter)."""
    if isinstance(v, bool):
        raise ValueError(f"{name} must be a number or [lo, hi], got {v!r}")
    if isinstance(v, int | float | np.integer | np.floating):
        lo = hi = v
    elif isinstance(v, list | tuple) and len(v) == 2:
        lo, hi = v
    else:
        raise ValueError(f"{name} must be a number or [lo, hi], got {v!r}")
    for x in (lo, hi):
        if isinstance(x, bool) or not isinstance(x, int | float | np.integer | np.floating):
            raise ValueError(f"{name} must be a number or [lo, hi], got {v!r}")
        if not math.isfinite(float(x)):
            raise ValueError(f"{name} must be finite, got {v!r}")
        if integer and float(x) != int(x):
            raise ValueError(f"{name} must hold integers, got {v!r}")
    lo, hi = (int(lo), int(hi)) if integer else (float(lo), float(hi))
    if lo > hi:
        raise ValueError(f"{name}: lo > hi in {v!r}")
    if nonneg and lo < 0:
        raise ValueError(f"{name} must be >= 0, got {v!r}")
    return lo, hi


@dataclass(frozen=True)
class PerturbationRanges:
    """What each replica varies (module docstring); every default means "unperturbed".

    Parameters
    ----------
    initial_q, initial_dq, initial_est : float
        Half-widths of the uniform offsets added to every entry of ``q(0)`` (rad),
        ``q̇(0)`` (rad/s) and the estimator state ``f̂(0)`` / ``Θ̂(0)``.
    plant : float
        Relative half-width: each plant mass and length is ``nominal · (1 + U(−p, p))``
        (centres of mass and inertias follow as uniform rods, ``lc = l/2``, ``J = m lc²/3``).
    model : float
        Relative half-width of the errors of the parameters law (3)/(12) is given, relative
        to the plant's (ignored by law (14), which adapts).
    disturbance_scale, disturbance_freq : (lo, hi)
        Uniform per-replica multipliers of the disturbance amplitude and frequencies.
    hold : (lo, hi) of int
        Per-replica sampling period ``hold · h`` (uniform integer).
    noise_q, noise_dq : (lo, hi)
        Per-replica standard deviation of the Gaussian measurement noise (uniform).
    delay : (lo, hi) of int
        Per-replica communication delay in base samples ``h`` (uniform integer).
    """

    initial_q: float = 0.0
    initial_dq: float = 0.0
    initial_est: float = 0.0
    plant: float = 0.0
    model: float = 0.0
    disturbance_scale: tuple[float, float] = (1.0, 1.0)
    disturbance_freq: tuple[float, float] = (1.0, 1.0)
    hold: tuple[int, int] = (1, 1)
    noise_q: tuple[float, float] = (0.0, 0.0)
    noise_dq: tuple[float, float] = (0.0, 0.0)
    delay: tuple[int, int] = (0, 0)

    def __post_init__(self) -> None:
        for name in ("initial_q", "initial_dq", "initial_est", "plant", "model"):
            v = getattr(self, name)
            lo, _ = _range(name, v)
            object.__setattr__(self, name, float(lo))
        for name in ("plant", "model"):
            if getattr(self, name) >= 1:
                raise ValueError(f"{name} must be < 1 (relative errors keep parameters > 0)")
        for name in ("disturbance_scale", "disturbance_freq", "noise_q", "noise_dq"):
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        for name in ("hold", "delay"):
            object.__setattr__(self, name, _range(name, getattr(self, name), integer=True))
        if self.hold[0] < 1:
            raise ValueError(f"hold must be >= 1 (integer multiples of h), got {self.hold!r}")

    @classmethod
    def from_dict(cls, d: dict) -> PerturbationRanges:
        """From a ``[perturbations]`` table (unknown keys raise, naming them)."""
        allowed = {f.name for f in cls.__dataclass_fields__.values()}
        bad = set(d) - allowed
        if bad:
            raise ValueError(
                f"[perturbations]: unknown key(s) {sorted(bad)}; allowed: {sorted(allowed)}"
            )
        try:
            return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()})
        except ValueError as exc:
            raise ValueError(f"[perturbations].{exc}") from exc

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class DisturbanceSpec:
    """``f_ij(t) = scale · amp_j · trig_j(freq_j t + phase_j · i)`` of eq. (2), ``i = 1..N``.

    Parameters
    ----------
    scale : float
    amp, freq, phase_per_agent : tuple of float (length n)
    kind : tuple of {"sin", "cos"}
    """

    scale: float
    amp: tuple[float, ...]
    freq: tuple[float, ...]
    phase_per_agent: tuple[float, ...]
    kind: tuple[str, ...]

    def __post_init__(self) -> None:
        n = len(self.amp)
        for name in ("freq", "phase_per_agent", "kind"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"[disturbance].{name} must have length {n} like amp")
        if any(k not in ("sin", "cos") for k in self.kind):
            raise ValueError(f"[disturbance].kind entries must be 'sin' or 'cos', got {self.kind}")
        vals = [self.scale, *self.amp, *self.freq, *self.phase_per_agent]
        if not all(math.isfinite(float(v)) for v in vals):
            raise ValueError("[disturbance] values must be finite")

    @property
    def n(self) -> int:
        """Joints."""
        return len(self.amp)

    def arrays(
        self, N: int, scale: float = 1.0, freq: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(gain, angular frequency, phase)`` arrays (N, n) with the given multipliers."""
        i = np.arange(1, N + 1, dtype=float)[:, None]
        shift = np.array([np.pi / 2 if k == "cos" else 0.0 for k in self.kind])
        gain = np.broadcast_to(scale * self.scale * np.asarray(self.amp, float), (N, self.n))
        w = np.broadcast_to(freq * np.asarray(self.freq, float), (N, self.n))
        return gain.copy(), w.copy(), np.asarray(self.phase_per_agent, float) * i + shift

    def bound(self) -> np.ndarray:
        """``f*_j = |scale · amp_j|`` (n,)."""
        return np.abs(self.scale * np.asarray(self.amp, float))


@dataclass(frozen=True)
class LawSpec:
    """The law and its gains, as the scenario file gives them.

    The law is any registered :class:`lagproof.laws.LawPlugin` (lagproof's ``"3"``,
    ``"12"``, ``"14"`` or a plugin's); its fields below are those of lagproof's own laws,
    ``params`` holds a plugin law's own ``[law]`` parameters.

    Parameters
    ----------
    equation : str
        A registered law name (:func:`lagproof.laws.law_names`).
    K1, K2, beta, K3 : (N, n) arrays or None
        Laws (3)/(12) (``K3`` default ``lagproof.config.defaults["law.K3"]``).
    gamma : float or None
        Adaptation gain of eq. (9).
    coupling : {"compact", "printed"}
    c1, Gamma, c2 : float or None
        Law (14)+(15) (``Gamma``: scalar, ``Γ_i = Gamma · I``).
    adaptation : {"rate", "printed"}
        Reading of eq. (9) for laws (3)/(12) (:class:`lagproof.controllers.Eq3Gains`).
    params : tuple of (str, float) pairs
        A plugin law's ``[law]`` parameters (its :attr:`~lagproof.laws.LawPlugin.parameters`).
    """

    equation: str
    K1: Any = None
    K2: Any = None
    beta: Any = None
    K3: Any = defaults["law.K3"]
    gamma: float | None = None
    coupling: str = defaults["law.coupling"]
    c1: float | None = None
    Gamma: float | None = None
    c2: float | None = None
    adaptation: str = defaults["law.adaptation"]
    params: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        plugin = get_law(self.equation)
        if self.adaptation not in ("rate", "printed"):
            raise ValueError(f"adaptation must be 'rate' or 'printed', got {self.adaptation!r}")
        params = tuple(sorted((str(k), float(v)) for k, v in dict(self.params).items()))
        own = set(self.__dataclass_fields__)
        known = {k for p in registry().values() for k in p.parameters} - own
        for k, _ in params:  # a registered law's parameter (kept for with_equation)
            if k not in known:
                raise ValueError(
                    f"[law].{k} is not a parameter of a registered law "
                    f"(law {self.equation!r} takes {', '.join(plugin.parameters) or 'none'})"
                )
        object.__setattr__(self, "params", params)

    @property
    def plugin(self) -> LawPlugin:
        """The registered law (:mod:`lagproof.laws`)."""
        return get_law(self.equation)

    def value(self, key: str) -> Any:
        """A gain or parameter by its scenario key (``None`` when not given)."""
        if key in self.__dataclass_fields__ and key != "params":
            return getattr(self, key)
        return dict(self.params).get(key)

    def with_equation(self, equation: str) -> LawSpec:
        """The same gains under another law (validated when built)."""
        return replace(self, equation=str(equation))

    def check(self) -> None:
        """Raise ``ValueError`` naming every missing gain and parameter of this law."""
        plugin = self.plugin
        need = plugin.required
        missing = [k for k in need if self.value(k) is None]
        if missing:  # every missing key at once, each in its section
            where = [plugin.where(k) for k in need]
            gone = [plugin.where(k) for k in missing]
            raise ValueError(
                f"law ({self.equation}) needs {', '.join(where)}; missing: {', '.join(gone)}"
            )

    def build(self, R: int) -> ControlLaw:
        """The law for ``R`` stacked replicas (per-agent gains tiled)."""
        self.check()
        law = self.plugin.build(self, R)
        if not isinstance(law, ControlLaw):
            raise TypeError(
                f"law {self.equation!r}: build returned {type(law).__name__}, not a ControlLaw"
            )
        return law

    def n_estimates(self, n: int, d: int) -> int:
        """Estimator length per agent (``n`` for f̂, ``d`` for Θ̂)."""
        return self.plugin.n_estimates(n, d)


@dataclass(frozen=True)
class LawSection:
    """``[law]`` as a scenario file gives it: the law's name and the parameters given.

    :meth:`Scenario.law_spec` joins it with the
    scenario's gains into the :class:`LawSpec` a run builds.

    Parameters
    ----------
    equation : str
        A registered law name (:func:`lagproof.laws.law_names`).
    coupling : {"compact", "printed"}
        Eq. (3)'s coupling.
    params : tuple of (str, float) pairs
        Every other ``[law]`` key given (positive numbers), sorted by key: the parameters
        of any registered law, so that ``--law`` can pick another law of the same file.
    """

    equation: str = "3"
    coupling: str = defaults["law.coupling"]
    params: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.equation, str) or not self.equation:
            raise ValueError(f"[law].equation must be a law name, got {self.equation!r}")
        if self.coupling not in ("compact", "printed"):
            raise ValueError(
                f"[law].coupling must be 'compact' or 'printed', got {self.coupling!r}"
            )
        params = tuple(sorted((str(k), float(v)) for k, v in self.params))
        for k, v in params:
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"[law].{k} must be positive, got {v}")
        object.__setattr__(self, "params", params)

    def get(self, key: str, default: Any = None) -> Any:
        """The value of ``[law].key`` (``equation``, ``coupling`` or a parameter)."""
        if key in ("equation", "coupling"):
            return getattr(self, key)
        return dict(self.params).get(key, default)


@dataclass(frozen=True, eq=False)
class InitialSpec:
    """``[initial]``: the paper's stacked state ``x0``, or per-agent ``q``, ``dq`` (, ``est``).

    Parameters
    ----------
    x0 : 1-D array or None
        ``[q_1, q̇_1, x̂_1, q_2, ...]`` as Example 1 prints it.
    q, dq : (N, n) arrays or None
        Initial angles and velocities (both, or ``x0``).
    est : (N, p) array or None
        Initial estimator state; zeros when absent.
    """

    x0: np.ndarray | None = None
    q: np.ndarray | None = None
    dq: np.ndarray | None = None
    est: np.ndarray | None = None

    def __post_init__(self) -> None:
        given = {k for k in ("x0", "q", "dq", "est") if getattr(self, k) is not None}
        if "x0" in given and given - {"x0"}:
            raise ValueError("[initial]: give either x0 or q, dq (, est)")
        if "x0" not in given and not {"q", "dq"} <= given:
            raise ValueError("[initial] needs x0, or q and dq")
        for k in given:
            arr = np.array(getattr(self, k), dtype=float)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"[initial].{k} must be finite")
            arr.setflags(write=False)
            object.__setattr__(self, k, arr)

    def state(self, N: int, n: int, p: int, where: str = "scenario", law: str = "3"):
        """The :class:`~lagproof.simulate.InitialState` of ``N`` agents, ``p`` estimates each.

        Raises
        ------
        ValueError
            ``x0`` or ``est`` of the wrong length, naming ``where`` and the law.
        """
        if self.x0 is not None:
            if self.x0.shape != (N * (2 * n + p),):
                raise ValueError(
                    f"{where}: [initial].x0 must have N (2n + p) = {N * (2 * n + p)} "
                    f"values for law ({law}), got {self.x0.size}"
                )
            return InitialState.from_stacked(self.x0, N, n, p)
        est = np.zeros((N, p)) if self.est is None else self.est
        if est.shape != (N, p):
            raise ValueError(f"{where}: [initial].est must be N x p = {N} x {p}")
        return InitialState(self.q, self.dq, est)


@dataclass(frozen=True)
class RunSettings:
    """Sampled-data simulation and metric settings.

    Parameters
    ----------
    horizon : float
        Seconds simulated.
    sample_period : float
        Base period ``h`` (s); replicas sample at ``hold · h``.
    substeps : int
        RK4 steps per base period.
    record_every : int
        Keep every k-th base sample for the error metrics.
    fine_window : float
        Final window (s) of full-rate torque for the chattering index.
    state_bound : float
        Blow-up bound on ``|q|``, ``|q̇|``, estimates.
    settle_q : float
        Settling threshold on ``|q_i − q0|`` (rad).
    residual_fraction : float
        Residual window as a fraction of the horizon.
    f_cut : float
        Chattering cut-off (Hz).
    segment : float
        Length (s) of the segments a chunk is advanced by (a failure re-runs one segment).
    """

    # defaults from the one registry (lagproof.config, where each says why)
    horizon: float = defaults["run.horizon"]
    sample_period: float = defaults["simulate.sample_period"]
    substeps: int = defaults["run.substeps"]
    record_every: int = defaults["run.record_every"]
    fine_window: float = defaults["run.fine_window"]
    state_bound: float = defaults["run.state_bound"]
    settle_q: float = defaults["run.settle_q"]
    residual_fraction: float = defaults["run.residual_fraction"]
    f_cut: float = defaults["run.f_cut"]
    segment: float = defaults["run.segment"]

    def sampled(self) -> dict[str, Any]:
        """The :func:`lagproof.simulate.simulate` keywords of a sampled run with these
        settings (the one place they are spelled out for every caller).

        Returns
        -------
        dict
            ``mode``, ``sample_period``, ``substeps``, ``record_every``, ``fine_window``,
            ``state_bound``.
        """
        return {
            "mode": "sampled",
            "sample_period": self.sample_period,
            "substeps": self.substeps,
            "record_every": self.record_every,
            "fine_window": self.fine_window,
            "state_bound": self.state_bound,
        }

    def __post_init__(self) -> None:
        for name in ("horizon", "sample_period", "fine_window", "state_bound", "settle_q"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (
                isinstance(v, int | float) and math.isfinite(v) and v > 0
            ):
                raise ValueError(f"[simulation].{name} must be a positive number, got {v!r}")
            object.__setattr__(self, name, float(v))
        for name in ("substeps", "record_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"[simulation].{name} must be a positive integer, got {v!r}")
        if not 0 < self.residual_fraction <= 1:
            raise ValueError("[simulation].residual_fraction must be in (0, 1]")
        if not (self.f_cut > 0 and self.f_cut < 0.5 / self.sample_period):
            raise ValueError("[simulation].f_cut must be in (0, Nyquist of sample_period)")
        if not self.segment > 0:
            raise ValueError("[simulation].segment must be positive")
        samples = round(self.horizon / self.sample_period)
        least = 2 * self.record_every
        if samples < least:  # the metrics need a recorded trajectory
            raise ValueError(
                f"[simulation]: horizon {self.horizon:g} s is {samples} sample period(s) of "
                f"{self.sample_period:g} s; it must span at least 2 x record_every = "
                f"{least} of them ({least * self.sample_period:g} s)"
            )
        if abs(samples * self.sample_period - self.horizon) > 1e-9 * max(1.0, self.horizon):
            raise ValueError(
                f"[simulation]: horizon {self.horizon} is not a whole number of sample periods "
                f"{self.sample_period}"
            )


@dataclass(frozen=True, eq=False)
class MonteCarloSetup:
    """The nominal scenario a Monte Carlo perturbs.

    Parameters
    ----------
    params : sequence of ArmParameters
        Nominal plant parameters, one per agent (uniform rods: masses and lengths are
        perturbed, ``lc``, ``J`` follow).
    graph : GraphArrays
    leader : Leader
    disturbance : DisturbanceSpec or None
    initial : InitialState
        Nominal initial state for the setup's law.
    law : LawSpec
    settings : RunSettings
    initial_est : dict, optional
        Nominal estimator states per law equation (``{"14": (N, d) array}``) used when
        another law is run; default zeros.
    """

    params: tuple[ArmParameters, ...]
    graph: GraphArrays
    leader: Any
    disturbance: DisturbanceSpec | None
    initial: InitialState
    law: LawSpec
    settings: RunSettings = field(default_factory=RunSettings)
    initial_est: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        params = tuple(self.params)
        object.__setattr__(self, "params", params)
        if not params or any(not isinstance(p, ArmParameters) for p in params):
            raise ValueError("params must be a non-empty sequence of ArmParameters")
        if len({p.n for p in params}) != 1:
            raise ValueError("all arms must have the same number of links")
        if len(params) != self.graph.N:
            raise ValueError(f"graph has {self.graph.N} agents, params {len(params)}")
        if self.initial.q.shape != (self.N, self.n):
            raise ValueError(f"initial q must be ({self.N}, {self.n}), got {self.initial.q.shape}")
        if int(self.leader.n) != self.n:
            raise ValueError(f"leader has n = {self.leader.n}, arms n = {self.n}")
        if self.disturbance is not None and self.disturbance.n != self.n:
            raise ValueError(f"disturbance has n = {self.disturbance.n}, arms n = {self.n}")

    @property
    def N(self) -> int:
        """Agents per replica."""
        return len(self.params)

    @property
    def n(self) -> int:
        """Joints."""
        return self.params[0].n

    @property
    def d(self) -> int:
        """Grouped parameters per arm."""
        return planar_arm(self.n).numeric(self.params[0]).theta.shape[-1]

    def est0(self, equation: str) -> np.ndarray:
        """Nominal estimator state for ``equation``: the setup's own, a given one, or zeros."""
        p = self.law.with_equation(equation).n_estimates(self.n, self.d)
        if same_family(equation, self.law.equation):
            return np.asarray(self.initial.est, float)
        if equation in self.initial_est:
            est = np.asarray(self.initial_est[equation], float)
            if est.shape != (self.N, p):
                raise ValueError(f"initial_est[{equation!r}] must be ({self.N}, {p})")
            return est
        return np.zeros((self.N, p))


@dataclass(frozen=True)
class LMISection:
    """``[lmi]``: how ``certify`` and ``synthesize`` treat Theorem 1's LMI.

    Parameters
    ----------
    normalisation : str
        Margin normalisation (:data:`lagproof.lmi.NORMALISATIONS`); ``"joint"`` (the
        default) is solved by lagproof's structured interior point, the others by cvxpy.
    structured : bool
        Whether the LMI is solved on the joint blocks of Φ (``False``: the full ``2nN``
        LMI with cvxpy).
    decimals : int
        Decimal places ``P`` is rounded to before the exact proof.
    P : tuple of tuple of Fraction or None
        A given ``P`` (``[lmi].P``) to certify instead of solving, or None.
    goal : {"margin", "feasibility"}
        Maximise the margin of Theorem 1's ``Φ ≻ 0``, or only prove feasibility.
    """

    normalisation: str = "joint"
    structured: bool = True
    decimals: int = 8
    P: tuple[tuple[Fraction, ...], ...] | None = None
    goal: str = "margin"


@dataclass(frozen=True, eq=False)
class Scenario:
    """One closed-loop scenario: what a scenario file describes, read once.

    ``certify`` takes the graph, the exact ``problem`` and ``lmi``; ``synthesize``,
    ``montecarlo``, ``sweep`` and ``simulate`` the simulation sections too.  Read by
    :func:`lagproof.scenario.load_scenario` (exact numbers kept exact in ``problem``, floats
    derived from them for simulation).

    Attributes
    ----------
    name : str
        ``name`` key of the file, else the file's stem.
    graph : LeaderGraph
        The leader-follower graph of ``[graph]`` (``H = L + B``, Sect. 2).
    n : int
        Joints per agent (from ``[gains].n`` or ``[arms]``).
    problem : ExactProblem or None
        Theorem 1's exact data when ``[gains]`` is given (as ``certify`` reads it):
        ``H``, the diagonal gains ``K1``, ``K2``, ``beta``, the Φ form and the Lyapunov form.
    gains : Gains or None
        Float ``K1, K2, beta`` and (when given) ``K3`` (N, n) arrays of ``[gains]``
        (:class:`lagproof.lmi.Gains`; a run takes ``K3`` from ``defaults["law.K3"]`` when
        the file gives none).
    params, leader, disturbance : parsed sections or None
        Per-agent :class:`ArmParameters`, the :class:`SinusoidLeader` and the
        :class:`DisturbanceSpec` of eq. (2).
    initial : InitialSpec or None
        ``[initial]``: the stacked state ``x0``, or ``q``, ``dq`` (, ``est``) (N x n) arrays.
    law : LawSection or None
        ``[law]``: ``equation`` (a registered law), ``coupling`` and the positive law
        parameters given (``gamma`` of eq. (9), ``c1``, ``c2``, ``Gamma`` of eqs. (14)-(15)).
    settings : RunSettings
        Simulation settings of ``[simulation]`` (defaults when absent).
    perturbations : PerturbationRanges
        Monte Carlo perturbation ranges of ``[perturbations]`` (defaults when absent).
    lmi : LMISection
        ``[lmi]`` (defaults when absent).
    """

    name: str
    graph: LeaderGraph
    n: int
    problem: Any = None
    gains: Gains | None = None
    params: tuple[ArmParameters, ...] | None = None
    leader: SinusoidLeader | None = None
    disturbance: DisturbanceSpec | None = None
    initial: InitialSpec | None = None
    law: LawSection | None = None
    settings: RunSettings = field(default_factory=RunSettings)
    perturbations: PerturbationRanges = field(default_factory=PerturbationRanges)
    lmi: LMISection = field(default_factory=LMISection)

    def __post_init__(self) -> None:
        if not isinstance(self.graph, LeaderGraph):
            raise TypeError(f"{self.name}: graph must be a LeaderGraph")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 1:
            raise ValueError(f"{self.name}: n must be a positive integer, got {self.n!r}")
        if self.gains is not None and (self.gains.N, self.gains.n) != (self.N, self.n):
            raise ValueError(
                f"{self.name}: gains are {self.gains.N} x {self.gains.n}, the scenario "
                f"has N = {self.N}, n = {self.n}"
            )
        if self.params is not None and len(self.params) != self.N:
            raise ValueError(f"{self.name}: {len(self.params)} arms for N = {self.N} agents")

    # the [lmi] options, read where certify reads them
    @property
    def normalisation(self) -> str:
        """``[lmi].normalisation``."""
        return self.lmi.normalisation

    @property
    def structured(self) -> bool:
        """``[lmi].structured``."""
        return self.lmi.structured

    @property
    def decimals(self) -> int:
        """``[lmi].decimals``."""
        return self.lmi.decimals

    @property
    def P(self) -> tuple[tuple[Fraction, ...], ...] | None:
        """``[lmi].P``."""
        return self.lmi.P

    @property
    def goal(self) -> str:
        """``[lmi].goal``."""
        return self.lmi.goal

    @property
    def N(self) -> int:
        """Agents."""
        return self.graph.N

    def law_spec(self, equation: str | None = None) -> LawSpec:
        """The law (``equation`` overrides ``[law].equation``) with its gains."""
        section = self.law or LawSection()
        base = {"coupling": section.coupling, **dict(section.params)}
        eq = str(equation) if equation is not None else section.equation
        get_law(eq, "--law" if equation is not None else "[law].equation")
        g = self.gains
        fields = set(LawSpec.__dataclass_fields__) - {"params", "equation"}
        # the file may carry several laws' parameters (for --law): this law's own are kept
        own = {k: v for k, v in base.items() if k in fields}
        # every registered law's parameters the file gives are kept (for with_equation)
        extra = tuple((k, v) for k, v in sorted(base.items()) if k not in fields)
        spec = LawSpec(
            equation=eq,
            K1=None if g is None else g.K1,
            K2=None if g is None else g.K2,
            beta=None if g is None else g.beta,
            K3=defaults["law.K3"] if g is None or g.K3 is None else g.K3,
            params=extra,
            **own,
        )
        spec.check()
        return spec

    def setup(
        self, equation: str | None = None, settings: RunSettings | None = None
    ) -> MonteCarloSetup:
        """The :class:`~lagproof.scenario.model.MonteCarloSetup` (needs arms, leader, initial)."""
        for name in ("params", "leader", "initial"):
            if getattr(self, name) is None:
                sec = {"params": "arms"}.get(name, name)
                raise ValueError(f"{self.name}: section [{sec}] is required to simulate")
        law = self.law_spec(equation)
        N, n = self.N, self.n
        d = planar_arm(n).numeric(self.params[0]).theta.shape[-1]
        own = (self.law or LawSection()).equation
        p_own = get_law(own).n_estimates(n, d)
        init = self.initial.state(N, n, p_own, self.name, own)
        p_req = law.n_estimates(n, d)
        est = init.est if same_family(own, law.equation) else np.zeros((N, p_req))
        return MonteCarloSetup(
            params=self.params,
            graph=GraphArrays.from_leader_graph(self.graph),
            leader=self.leader,
            disturbance=self.disturbance,
            initial=InitialState(init.q, init.dq, est),
            law=law,
            settings=settings or self.settings,
            initial_est={own: init.est},
        )
