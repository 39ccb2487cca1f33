"""Provenance by construction: the corrections and choices a computation actually used.

A verification suite must not judge a *corrected* form of a paper's statement and report
that the statement holds *as printed*.  Declaring the dependence by hand (``depends_on``)
is what goes wrong: a check that runs a corrected law and forgets to say so comes out
``reproduced``.  Here the code that implements a corrected form, or reads a value the
paper does not print, says so itself when it runs, and every enclosing computation sees
it:

* a :class:`Correction` is a named object (what is printed, what is used instead, where
  the correction is proven); library code that implements it calls :func:`record`;
* a :class:`Choice` is a value the paper does not give (a threshold, a horizon, a gain,
  a sampling period, a replica count): its default, the range a careful reader would
  accept, and why; reading :attr:`Choice.value` records it;
* :func:`collecting` opens a scope that gathers everything recorded inside it (nested
  scopes all see it); :func:`memo` is a cache that replays what the first call recorded
  on every later hit, so sharing a computation never hides what it used;
* :func:`overriding` evaluates choices at other values (a sensitivity study): memoised
  results are keyed by the active overrides.

Recording costs one set update per active scope and nothing when none is open.  Worker
processes (e.g. the Monte Carlo's) do not share scopes: the parent records what it hands
them (the law's corrections) before dispatching.
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, TypeVar

__all__ = [
    "REGISTRY",
    "Charged",
    "Choice",
    "Correction",
    "Used",
    "collecting",
    "current_overrides",
    "isolated",
    "lookup",
    "memo",
    "overriding",
    "record",
    "register",
    "watching",
]

_SLUG = re.compile(r"^[a-z0-9]+(?:[-_.][a-z0-9]+)*$")


def _text(owner: str, name: str, value: Any) -> None:
    if not isinstance(value, str) or not value.strip():
        raise ValueError(f"{owner}: {name} must be a non-empty string, got {value!r}")


@dataclass(frozen=True)
class Correction:
    """A named correction of what a paper prints, with where it is proven.

    Parameters
    ----------
    name : str
        Slug, e.g. ``"eq3-compact-coupling"``.
    printed : str
        What the paper prints.
    used : str
        What the computation uses instead.
    proof : str
        Where the correction is proven (a ledger claim id, a test).
    """

    name: str
    printed: str
    used: str
    proof: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _SLUG.match(self.name):
            raise ValueError(f"correction name {self.name!r} is not a slug")
        for key in ("printed", "used", "proof"):
            _text(f"correction {self.name!r}", key, getattr(self, key))
        register(self)

    kind = "correction"

    def to_dict(self) -> dict[str, str]:
        """JSON form (``kind``, ``name``, ``printed``, ``used``, ``proof``)."""
        return {
            "kind": self.kind,
            "name": self.name,
            "printed": self.printed,
            "used": self.used,
            "proof": self.proof,
        }


@dataclass(frozen=True)
class Choice:
    """A value the paper does not give, chosen by the suite, with its accepted range.

    Parameters
    ----------
    name : str
        Slug, e.g. ``"track-strict-limit"``.
    default : float or int or str
        The value used unless :func:`overriding` says otherwise.
    accepted : tuple
        ``(low, high)`` for a number (inclusive), or the accepted options for a string.
    why : str
        Why this default and this range.
    unit : str
        Unit of a number ("" for none).
    explored : bool
        Whether the ledger recomputes verdicts at the ends of ``accepted`` (False when a
        different value needs new simulations the reproduction does not run; the ledger
        says so).
    """

    name: str
    default: Any
    accepted: tuple
    why: str
    unit: str = ""
    explored: bool = True

    kind = "choice"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _SLUG.match(self.name):
            raise ValueError(f"choice name {self.name!r} is not a slug")
        _text(f"choice {self.name!r}", "why", self.why)
        acc = tuple(self.accepted)
        object.__setattr__(self, "accepted", acc)
        if isinstance(self.default, str):
            if self.default not in acc:
                raise ValueError(f"choice {self.name!r}: default {self.default!r} not in {acc}")
        else:
            ok = (
                len(acc) == 2
                and all(isinstance(v, int | float) and math.isfinite(v) for v in acc)
                and isinstance(self.default, int | float)
                and acc[0] <= self.default <= acc[1]
            )
            if not ok:
                raise ValueError(
                    f"choice {self.name!r}: accepted must be (low, high) with low <= default "
                    f"<= high, got default {self.default!r}, accepted {acc!r}"
                )
        register(self)

    @property
    def value(self) -> Any:
        """The value in force (an override, else the default); reading it records the choice."""
        record(self)
        _note_reads((self.name,))
        return _OVERRIDES.get().get(self.name, self.default)

    @property
    def held(self) -> Any:
        """The default, recorded as used but held fixed: for a computation that cannot
        re-evaluate the choice cheaply (e.g. a metric computed inside a Monte Carlo), so
        the ledger reports the choice as used and not explored."""
        record(self)
        return self.default

    def ends(self) -> tuple:
        """The values a sensitivity study evaluates besides the default (range ends)."""
        return tuple(v for v in dict.fromkeys(self.accepted) if v != self.default)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (every field, and ``kind``)."""
        return {
            "kind": self.kind,
            "name": self.name,
            "default": self.default,
            "accepted": list(self.accepted),
            "unit": self.unit,
            "why": self.why,
            "explored": self.explored,
        }


#: Every correction and choice defined so far, by name (defining one registers it).
REGISTRY: dict[str, Correction | Choice] = {}


def register(item: Correction | Choice) -> None:
    """Add ``item`` to :data:`REGISTRY`; a second, different item of the same name is an error.

    Parameters
    ----------
    item : Correction or Choice

    Raises
    ------
    ValueError
        Another item of that name is defined differently.
    """
    old = REGISTRY.get(item.name)
    if old is not None and old.to_dict() != item.to_dict():
        raise ValueError(f"{item.kind} {item.name!r} is already defined differently")
    REGISTRY.setdefault(item.name, item)


def lookup(name: str) -> Correction | Choice:
    """The registered correction or choice called ``name``.

    Parameters
    ----------
    name : str

    Returns
    -------
    Correction or Choice

    Raises
    ------
    KeyError
        Naming the unknown name and the known ones.
    """
    try:
        return REGISTRY[name]
    except KeyError:
        raise KeyError(f"no correction or choice {name!r}; known: {sorted(REGISTRY)}") from None


class Used:
    """What a scope recorded: names of corrections and choices, in first-use order."""

    def __init__(self) -> None:
        self._names: dict[str, None] = {}

    def add(self, name: str) -> None:
        self._names[name] = None

    @property
    def names(self) -> tuple[str, ...]:
        """Every recorded name, sorted."""
        return tuple(sorted(self._names))

    @property
    def corrections(self) -> tuple[str, ...]:
        """The recorded corrections, sorted."""
        return tuple(n for n in self.names if REGISTRY[n].kind == "correction")

    @property
    def choices(self) -> tuple[str, ...]:
        """The recorded choices, sorted."""
        return tuple(n for n in self.names if REGISTRY[n].kind == "choice")

    def take(self) -> tuple[str, ...]:
        """The recorded names (sorted), and forget them (the next claim starts afresh)."""
        out = self.names
        self._names.clear()
        return out


_SCOPES: ContextVar[tuple[Used, ...]] = ContextVar("lagproof_provenance_scopes", default=())
#: Choices read by the running memoised computations (one dict per open :func:`memo` call);
#: unlike the record scopes, :func:`isolated` does not hide reads: a memo's key must name
#: every choice its value depends on.
_READS: ContextVar[tuple[dict[str, None], ...]] = ContextVar("lagproof_choice_reads", default=())
_NO_OVERRIDES: Mapping[str, Any] = MappingProxyType({})
_OVERRIDES: ContextVar[Mapping[str, Any]] = ContextVar(
    "lagproof_provenance_overrides", default=_NO_OVERRIDES
)


def _note_reads(names: tuple[str, ...]) -> None:
    """Tell every open :func:`memo` computation that it depends on these choices."""
    for reads in _READS.get():
        for n in names:
            reads[n] = None


def record(*items: Correction | Choice | str) -> None:
    """Say that the running computation uses these corrections or choices.

    Parameters
    ----------
    *items : Correction, Choice or str
        Objects, or names of registered ones.

    Raises
    ------
    KeyError
        An unregistered name.
    """
    scopes = _SCOPES.get()
    if not scopes:
        return
    for item in items:
        name = item if isinstance(item, str) else item.name
        if name not in REGISTRY:
            lookup(name)
        for s in scopes:
            s.add(name)


@contextmanager
def collecting() -> Iterator[Used]:
    """Gather everything recorded inside the ``with`` block (and pass it to outer scopes).

    Yields
    ------
    Used
    """
    used = Used()
    token = _SCOPES.set((*_SCOPES.get(), used))
    try:
        yield used
    finally:
        _SCOPES.reset(token)


@contextmanager
def watching() -> Iterator[dict[str, None]]:
    """The names of the choices whose value (:attr:`Choice.value`) is read inside the block.

    Reads inside :func:`isolated` blocks and replayed :func:`memo` hits count too: this is
    what the block's result depends on.

    Yields
    ------
    dict
        Choice name → None, in first-read order (filled while the block runs).
    """
    reads: dict[str, None] = {}
    token = _READS.set((*_READS.get(), reads))
    try:
        yield reads
    finally:
        _READS.reset(token)


@contextmanager
def isolated() -> Iterator[Used]:
    """Like :func:`collecting`, but hide the block's records from the enclosing scopes.

    For code that attributes provenance itself at a finer grain: e.g. one stacked
    simulation of several independent runs, whose members are then handed out through
    :class:`Charged` (each charged with its own corrections).

    Yields
    ------
    Used
    """
    used = Used()
    token = _SCOPES.set((used,))
    try:
        yield used
    finally:
        _SCOPES.reset(token)


class Charged(Mapping):
    """A read-only mapping of results that records each value's provenance when it is read.

    Values carry the names they used in an attribute (default ``corrections``, as
    :class:`lagproof.simulate.SimulationResult` does); ``m[key]``, ``m.values()`` and
    ``m.items()`` record them to every enclosing scope, so whoever reads a result is
    charged with it, and only with it.

    Parameters
    ----------
    items : mapping
        The results.
    attribute : str
        Name of the attribute holding a value's provenance (names).
    """

    def __init__(self, items: Mapping[Any, Any], attribute: str = "corrections") -> None:
        self._items = dict(items)
        self._attribute = attribute

    def __getitem__(self, key: Any) -> Any:
        value = self._items[key]
        record(*getattr(value, self._attribute, ()))
        return value

    def __iter__(self) -> Iterator[Any]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)


def current_overrides() -> Mapping[str, Any]:
    """The choice values in force inside :func:`overriding` (empty outside).

    Returns
    -------
    mapping
        Choice name → value.
    """
    return _OVERRIDES.get()


@contextmanager
def overriding(values: Mapping[str, Any]) -> Iterator[None]:
    """Evaluate the named choices at other values inside the ``with`` block.

    Parameters
    ----------
    values : mapping
        Choice name → value; each must be registered and within its accepted range.

    Yields
    ------
    None

    Raises
    ------
    KeyError, ValueError
        An unknown choice, or a value outside its accepted range.
    """
    for name, v in values.items():
        c = lookup(name)
        if c.kind != "choice":
            raise ValueError(f"{name!r} is a correction, not a choice: it cannot be overridden")
        if isinstance(c.default, str):
            if v not in c.accepted:
                raise ValueError(f"choice {name!r}: {v!r} not in {c.accepted}")
        elif not (isinstance(v, int | float) and c.accepted[0] <= v <= c.accepted[1]):
            raise ValueError(f"choice {name!r}: {v!r} outside its accepted range {c.accepted}")
    token = _OVERRIDES.set({**_OVERRIDES.get(), **values})
    try:
        yield
    finally:
        _OVERRIDES.reset(token)


F = TypeVar("F", bound=Callable[..., Any])


def memo(fn: F) -> F:
    """A cache (like :func:`functools.cache`) that keeps provenance true.

    The first call runs inside its own :func:`collecting` scope; the cached value is stored
    with what it recorded, and every later hit records the same again, so a computation
    shared by several claims is charged to each.  A cached value is reused while every
    choice its computation read (:attr:`Choice.value`, also inside :func:`isolated`) has
    the value it had then: overriding a choice the computation never read does not
    recompute it.

    Parameters
    ----------
    fn : callable
        With hashable arguments.

    Returns
    -------
    callable
        The cached function (``cache_clear()`` empties it).
    """
    # args → [(the choices the computation read, their values then, value, recorded)]
    store: dict[Any, list[tuple[tuple[str, ...], tuple, Any, tuple[str, ...]]]] = {}

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        key = (args, tuple(sorted(kwargs.items())))
        overrides = _OVERRIDES.get()
        entries = store.setdefault(key, [])
        for read, values, value, names in entries:
            # a hit when every choice the first computation read has the same value now:
            # overriding a choice it never read (e.g. a threshold applied to its result)
            # cannot change it
            if tuple(overrides.get(n, REGISTRY[n].default) for n in read) == values:
                record(*names)
                _note_reads(read)
                return value
        with watching() as reads, collecting() as used:
            value = fn(*args, **kwargs)
        read = tuple(sorted(reads))
        entries.append(
            (read, tuple(overrides.get(n, REGISTRY[n].default) for n in read), value, used.names)
        )
        record(*used.names)
        _note_reads(read)
        return value

    wrapper.cache_clear = store.clear  # type: ignore[attr-defined]
    return wrapper  # type: ignore[return-value]
