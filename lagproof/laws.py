"""The law registry: every control law a scenario can name, found through entry points.

A law that ``simulate``, ``montecarlo`` and ``sweep`` can run is a :class:`LawPlugin`
registered in the entry-point group :data:`ENTRY_POINT_GROUP` (``lagproof.laws``), as a
cvxpy atom is a file and a pytest plugin is an entry point.  lagproof registers its own
three laws there (``pyproject.toml``: ``"3"``, ``"12"``, ``"14"``); a package outside
lagproof adds one with, in its own ``pyproject.toml``::

    [project.entry-points."lagproof.laws"]
    pid = "mypackage.laws:PID"

where ``PID`` is a :class:`LawPlugin` whose ``build`` returns a
:class:`lagproof.controllers.ControlLaw`.  The scenario file then names it in
``[law] equation = "pid"`` with the parameters the plugin declares, and no file of
lagproof changes.

A plugin declares its gains (the ``[gains]`` keys it reads, per-agent-joint diagonals),
its parameters (the ``[law]`` keys it reads), which of them are required, the length of
its per-agent estimator state, whether it uses the follower's model (the Monte Carlo then
gives it the perturbed model it is not told), and what it measures
(:class:`lagproof.controllers.InformationUse`).
"""

from __future__ import annotations

import difflib
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Literal

import numpy as np

from lagproof.controllers import (
    ControlLaw,
    Eq3Gains,
    Eq3Law,
    Eq12Law,
    Eq14Gains,
    Eq14Law,
    InformationUse,
)

__all__ = [
    "ENTRY_POINT_GROUP",
    "LawPlugin",
    "get_law",
    "law_names",
    "registry",
    "same_family",
]

#: The entry-point group laws are registered in.
ENTRY_POINT_GROUP = "lagproof.laws"

#: ``[law]`` keys every law accepts (the law's name; the coupling reading of eq. (3)).
COMMON_LAW_KEYS = ("equation", "coupling")


@dataclass(frozen=True)
class LawPlugin:
    """A control law the scenario file, the simulator, the Monte Carlo and the sweep run.

    Parameters
    ----------
    name : str
        The value of ``[law].equation`` that selects it (the entry point's name).
    title : str
        One line for messages and reports.
    build : callable ``(spec, replicas) -> ControlLaw``
        The law for ``replicas`` stacked copies of the scenario's network (per-agent
        gains tiled); ``spec`` is the :class:`lagproof.scenario.model.LawSpec` read from the
        scenario (``spec.value(key)`` gives a gain or parameter).
    gains : tuple of str
        ``[gains]`` keys it reads.
    parameters : tuple of str
        ``[law]`` keys it reads (positive numbers), beyond :data:`COMMON_LAW_KEYS`.
    required : tuple of str
        Which of ``gains`` and ``parameters`` must be given.
    estimates : {"joints", "parameters"}
        Length of the per-agent estimator state: ``n`` (joints) or ``d`` (the arm's
        grouped dynamic parameters).
    uses_model : bool
        Whether the law uses the follower's model ``M_i, C_i, G_i`` (the Monte Carlo's
        model-error perturbation applies to it).
    measures : InformationUse
        What the law measures (from neighbours, the leader, the follower itself).
    family : str or None
        Laws of one family (same gains type and estimator) can share one stacked network
        in the Monte Carlo (:func:`lagproof.robustness.monte_carlo`); ``None``: alone.
    stack : callable ``(specs, N) -> ControlLaw`` or None
        For a family: one law for a list of unit specs (``N`` agents each), per-agent gains.
    """

    name: str
    title: str
    build: Callable[[Any, int], ControlLaw]
    gains: tuple[str, ...] = ()
    parameters: tuple[str, ...] = ()
    required: tuple[str, ...] = ()
    estimates: Literal["joints", "parameters"] = "joints"
    uses_model: bool = False
    measures: InformationUse | None = None
    family: str | None = None
    stack: Callable[[list, int], ControlLaw] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or len(self.name) > 40:
            raise ValueError(f"law name must be a non-empty string, got {self.name!r}")
        if not callable(self.build):
            raise ValueError(f"law {self.name!r}: build must be callable")
        for field in ("gains", "parameters", "required"):
            v = getattr(self, field)
            if not isinstance(v, tuple) or not all(isinstance(k, str) for k in v):
                raise ValueError(f"law {self.name!r}: {field} must be a tuple of str")
        clash = set(self.parameters) & set(COMMON_LAW_KEYS)
        if clash:
            raise ValueError(f"law {self.name!r}: parameters {sorted(clash)} are reserved")
        unknown = set(self.required) - set(self.gains) - set(self.parameters)
        if unknown:
            raise ValueError(f"law {self.name!r}: required {sorted(unknown)} are not declared")
        if self.estimates not in ("joints", "parameters"):
            raise ValueError(f"law {self.name!r}: estimates must be 'joints' or 'parameters'")
        if self.measures is not None and not isinstance(self.measures, InformationUse):
            raise ValueError(f"law {self.name!r}: measures must be an InformationUse")
        if (self.family is None) != (self.stack is None):
            raise ValueError(f"law {self.name!r}: give both family and stack, or neither")

    def n_estimates(self, n: int, d: int) -> int:
        """Estimator length per agent: ``n`` or ``d``."""
        return n if self.estimates == "joints" else d

    def where(self, key: str) -> str:
        """``"[gains].K1"`` or ``"[law].gamma"``: the scenario key of a gain or parameter."""
        return f"[{'gains' if key in self.gains else 'law'}].{key}"


# ------------------------------------------------------------------ lagproof's own laws
def _tile(a: Any, R: int) -> np.ndarray:
    a = np.asarray(a, float)
    return np.tile(a, (R, 1)) if a.ndim == 2 else a


def _eq3_gains(spec: Any, R: int) -> Eq3Gains:
    return Eq3Gains(
        K1=_tile(spec.K1, R),
        K2=_tile(spec.K2, R),
        K3=_tile(spec.K3, R),
        beta=_tile(spec.beta, R),
        gamma=float(spec.gamma),
        coupling=spec.coupling,
        adaptation=spec.adaptation,
    )


def _eq3_stack(specs: list, N: int) -> ControlLaw:
    """Eqs. (3)/(12) of several units as one Eq3FamilyLaw (per-agent gains and power)."""
    from lagproof.controllers import Eq3FamilyLaw

    n = np.shape(specs[0].K1)[-1]

    def rows(key: str) -> np.ndarray:
        return np.concatenate(
            [np.broadcast_to(np.asarray(getattr(sp, key), float), (N, n)) for sp in specs]
        )

    gains = Eq3Gains(
        K1=rows("K1"),
        K2=rows("K2"),
        K3=rows("K3"),
        beta=rows("beta"),
        gamma=float(specs[0].gamma),
        coupling=specs[0].coupling,
        adaptation=specs[0].adaptation,
    )
    power = np.repeat([2.0 if sp.equation == "3" else 0.0 for sp in specs], N)
    return Eq3FamilyLaw(gains, power)


def _eq14(spec: Any, R: int) -> ControlLaw:
    return Eq14Law(Eq14Gains(c1=float(spec.c1), Gamma=float(spec.Gamma), c2=spec.c2))


_EQ3_COMMON = {
    "gains": ("K1", "K2", "beta", "K3"),
    "parameters": ("gamma",),
    "required": ("K1", "K2", "beta", "gamma"),
    "estimates": "joints",
    "uses_model": True,
    "measures": Eq3Law.INFORMATION_NEEDED,
    "family": "eq3",
    "stack": _eq3_stack,
}

#: Law (3) with adaptation (9) (Theorem 1).
EQ3 = LawPlugin(
    name="3",
    title="law (3) with adaptation (9)",
    build=lambda spec, R: Eq3Law(_eq3_gains(spec, R)),
    **_EQ3_COMMON,  # type: ignore[arg-type]
)
#: Law (12) (Remark 2): law (3) with ``sgn(η)`` for the robust term.
EQ12 = LawPlugin(
    name="12",
    title="law (12) (Remark 2)",
    build=lambda spec, R: Eq12Law(_eq3_gains(spec, R)),
    **_EQ3_COMMON,  # type: ignore[arg-type]
)
#: Law (14) with adaptation (15) (Theorem 2).
EQ14 = LawPlugin(
    name="14",
    title="law (14) with adaptation (15)",
    build=_eq14,
    parameters=("c1", "Gamma", "c2"),
    required=("c1", "Gamma"),
    estimates="parameters",
    uses_model=False,
    measures=Eq14Law.INFORMATION_NEEDED,
)


# ------------------------------------------------------------------ the registry
class RegistryError(ValueError):
    """A registered law cannot be loaded, or lagproof's own laws are not registered."""


@functools.cache
def registry() -> Mapping[str, LawPlugin]:
    """Every law registered in :data:`ENTRY_POINT_GROUP`, by name (loaded once).

    Returns
    -------
    mapping of str -> LawPlugin

    Raises
    ------
    RegistryError
        A registered object is not a :class:`LawPlugin`, two packages register one name,
        or lagproof's own laws are missing (a stale install: ``pip install -e .``).
    """
    out: dict[str, LawPlugin] = {}
    sources: dict[str, str] = {}
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: (e.name, e.value)):
        src = f"entry point {ep.name} = {ep.value!r}"
        if ep.name in out:
            if sources[ep.name] == src:  # the same distribution seen twice on sys.path
                continue
            raise RegistryError(f"law {ep.name!r} is registered twice: {sources[ep.name]}, {src}")
        try:
            obj = ep.load()
        except Exception as exc:  # a broken plugin must not hide the others' names
            raise RegistryError(f"{src} cannot be loaded: {type(exc).__name__}: {exc}") from exc
        if not isinstance(obj, LawPlugin):
            raise RegistryError(f"{src} is a {type(obj).__name__}, not a lagproof.laws.LawPlugin")
        if obj.name != ep.name:
            raise RegistryError(f"{src} names itself {obj.name!r}")
        out[ep.name] = obj
        sources[ep.name] = src
    missing = {"3", "12", "14"} - set(out)
    if missing:
        raise RegistryError(
            f"lagproof's own laws {sorted(missing)} are not registered in the entry-point group "
            f"{ENTRY_POINT_GROUP!r}: reinstall lagproof (pip install -e .)"
        )
    return dict(out)


def law_names() -> tuple[str, ...]:
    """The registered law names, lagproof's first (numerically), then the others sorted.

    Returns
    -------
    tuple of str
    """
    names = list(registry())
    own = sorted((k for k in names if k.isdigit()), key=int)
    return (*own, *sorted(k for k in names if not k.isdigit()))


def get_law(name: Any, where: str = "[law].equation") -> LawPlugin:
    """The registered law called ``name``.

    Parameters
    ----------
    name : str
    where : str
        What named it, for the message.

    Returns
    -------
    LawPlugin

    Raises
    ------
    ValueError
        Naming the registered laws and the closest one.
    """
    reg = registry()
    key = str(name)
    if key in reg:
        return reg[key]
    names = law_names()
    close = difflib.get_close_matches(key, names, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ValueError(
        f"{where} must be one of the registered laws {', '.join(names)} "
        f"(entry-point group {ENTRY_POINT_GROUP!r}), got {name!r}{hint} (a plugin's law "
        "is registered when its package is installed)"
    )


def same_family(a: str, b: str) -> bool:
    """Whether laws ``a`` and ``b`` share an estimator meaning (same name or family).

    Parameters
    ----------
    a, b : str
        Registered law names.

    Returns
    -------
    bool
        ``True`` when an estimator state of one is a valid initial state of the other.
    """
    if a == b:
        return True
    fa, fb = get_law(a).family, get_law(b).family
    return fa is not None and fa == fb
