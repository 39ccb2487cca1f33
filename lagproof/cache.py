"""Content-addressed cache of closed-loop runs (:class:`~lagproof.simulate.SimulationResult`).

A run is identified by a SHA-256 **key** of everything that determines it:

* its inputs, in a canonical form (:func:`canonical`): the plant (arm type and
  every agent's :class:`~lagproof.dynamics.ArmParameters`), the graph, the
  disturbance, the law and its gains, the leader, the initial state, and the
  validated settings of the chosen mode (horizon, mode, tolerances, output
  grid, sampling period, hold, fine window, state bound:
  :func:`lagproof.simulate.simulation_settings`); floats enter bit-exactly
  (``float.hex``), arrays by dtype, shape and a digest of their bytes;
* the code that computes it: the source files of :mod:`lagproof.simulate` and
  of every ``lagproof`` module it imports (transitively), of the modules that
  define the classes met in the inputs (e.g. a law defined in a test), and the
  versions of Python, numpy, scipy and sympy.  Editing any of them gives new keys,
  so a stale result is never served;
* :data:`FORMAT_VERSION` of the files below.

The budget (``max_evals``, ``max_wall_time``) is not part of the key: a run that
finishes within its budget does not depend on it.  Inputs that cannot be put
in canonical form (a disturbance or leader given as a Python function, a class
without a source file) raise :class:`UncacheableInput`; :meth:`SimulationCache.simulate`
then runs them uncached.

Storage: ``<dir>/<key[:2]>/<key>.npz`` (the arrays, uncompressed, no pickles)
and ``<key>.json`` beside it (the scalar fields, the digest of every array, the
canonical inputs and the code versions, for inspection).  Both are written
atomically (temporary file, then rename).  A result is trusted only if the JSON
parses, names the same key and format, the NPZ holds exactly the listed arrays
and each array's digest matches: a partial, truncated or tampered entry is
deleted and recomputed (counted in :attr:`CacheStats.corrupt`).  Concurrent
writers of one key write identical arrays, so either file pair is valid.

Directory: the environment variable :data:`CACHE_ENV` (``LAGPROOF_CACHE_DIR``)
if set, else ``.lagproof-cache/`` in the source checkout that contains this
package (git-ignored), else ``$XDG_CACHE_HOME/lagproof`` (``~/.cache/lagproof``)
for an installed package.  Never the current working directory.

On top of the disk, each :class:`SimulationCache` keeps an in-process memo
(key → result), and :meth:`SimulationCache.active` routes every
:func:`lagproof.simulate.simulate` call made inside a ``with`` block through
the cache, so code that calls ``simulate`` itself (e.g. a set-up module) is
cached without changes.  Cached results are read-only (their arrays cannot be
written), so a caller cannot corrupt what later callers get.
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import hashlib
import importlib.util
import inspect
import io
import json
import platform
import sys
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import scipy
import sympy as sp

from lagproof._atomic import atomic_write_bytes, atomic_write_text
from lagproof._cachedir import CACHE_ENV, default_cache_dir
from lagproof.dynamics import NumericArm
from lagproof.simulate import (
    _SIMULATE_HOOK,
    FastPlant,
    SimulationResult,
    _simulate_uncached,
    simulation_settings,
    with_provenance,
)

__all__ = [
    "CACHE_ENV",
    "FORMAT_VERSION",
    "CacheStats",
    "SimulationCache",
    "UncacheableInput",
    "canonical",
    "default_cache",
    "default_cache_dir",
    "simulation_key",
]

#: Version of the on-disk layout; part of every key.
FORMAT_VERSION = 1

#: Array fields of SimulationResult; the first eight are always present.
_ARRAYS = ("t", "q", "dq", "estimates", "tau", "q0", "dq0", "ddq0", "hold", "t_fine", "tau_fine")
_REQUIRED = _ARRAYS[:8]
#: Scalar fields of SimulationResult (stored in the JSON metadata).
_SCALARS = (
    "mode",
    "law",
    "estimate_name",
    "method",
    "rtol",
    "atol",
    "sample_period",
    "substeps",
    "nfev",
)


class UncacheableInput(TypeError):
    """An input has no canonical form (e.g. a Python function), so no key can be built."""


# -- canonical form of the inputs -------------------------------------------------------------


def _array_digest(a: np.ndarray) -> str:
    a = np.ascontiguousarray(a)
    h = hashlib.sha256()
    h.update(f"{a.dtype.str}|{a.shape}|".encode())
    h.update(a.tobytes())
    return h.hexdigest()


def _class_name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


#: Canonical forms of library classes that are neither dataclasses nor plain records:
#: what determines their numbers (derived caches such as lambdified functions are left out).
_ENCODERS: dict[type, Callable[[Any], dict[str, Any]]] = {
    NumericArm: lambda a: {"arm": a.arm, "params": a.params},
    FastPlant: lambda f: {"numeric": f.numeric},
}


def canonical(obj: Any, modules: set[str] | None = None, path: str = "input") -> Any:
    """A JSON-serialisable canonical form of ``obj`` that determines its numbers.

    Floats are kept bit-exactly (``float.hex``), arrays by dtype, shape and a
    SHA-256 of their bytes, dataclasses by their ``__init__`` fields, other
    objects by their attributes, each tagged with its class.

    Parameters
    ----------
    obj : object
        Numbers, strings, ``None``, sequences, dicts, numpy arrays, sympy
        expressions, dataclasses, or objects whose attributes are of these kinds.
    modules : set of str, optional
        Filled with the modules of the classes met (their source belongs in the key).
    path : str
        Where ``obj`` sits in the inputs (for the error message).

    Returns
    -------
    object
        Nested lists/dicts of JSON scalars.

    Raises
    ------
    UncacheableInput
        A function, class, module or other object without a canonical form.
    """
    modules = set() if modules is None else modules
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return {"int": int(obj)}
    if isinstance(obj, float | np.floating):
        return {"float": float(obj).hex()}
    if isinstance(obj, complex | np.complexfloating):
        return {"complex": [float(obj.real).hex(), float(obj.imag).hex()]}
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in "biufc":
            raise UncacheableInput(f"{path}: array of dtype {obj.dtype} has no canonical form")
        return {"ndarray": _array_digest(obj)}
    if isinstance(obj, list | tuple):
        return {"seq": [canonical(v, modules, f"{path}[{i}]") for i, v in enumerate(obj)]}
    if isinstance(obj, dict):
        items = [
            [canonical(k, modules, f"{path} key"), canonical(v, modules, f"{path}[{k!r}]")]
            for k, v in obj.items()
        ]
        return {"dict": sorted(items, key=lambda kv: json.dumps(kv[0], sort_keys=True))}
    if isinstance(obj, sp.Basic):
        return {"sympy": sp.srepr(obj)}
    if isinstance(obj, type) or inspect.isroutine(obj) or inspect.ismodule(obj):
        raise UncacheableInput(
            f"{path}: {obj!r} is code, not data; it has no canonical form (give it as a "
            "dataclass, e.g. SinusoidDisturbance / SinusoidLeader, to make the run cacheable)"
        )
    cls = type(obj)
    modules.add(cls.__module__)
    for base, encode in _ENCODERS.items():
        if isinstance(obj, base):
            data = encode(obj)
            break
    else:
        if dataclasses.is_dataclass(obj):
            data = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init}
        elif hasattr(obj, "__dict__"):
            data = dict(vars(obj))
        else:
            raise UncacheableInput(f"{path}: {cls.__name__} object has no canonical form")
    fields = {k: canonical(v, modules, f"{path}.{k}") for k, v in sorted(data.items())}
    return {"class": _class_name(cls), "fields": fields}


# -- the code that computes a run ----------------------------------------------------------


def _module_file(name: str) -> Path | None:
    mod = sys.modules.get(name)
    file = getattr(mod, "__file__", None)
    if file is None:
        spec = importlib.util.find_spec(name) if mod is None else None
        file = getattr(spec, "origin", None)
    return Path(file) if file and str(file).endswith(".py") else None


def _lagproof_imports(source: str) -> set[str]:
    """``lagproof`` modules imported by a module's source (``import x``, ``from x import y``)."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "lagproof")
        elif (
            isinstance(node, ast.ImportFrom)
            and node.level == 0
            and (node.module or "").split(".")[0] == "lagproof"
        ):
            found.add(node.module)
            # ``from lagproof import simulate`` imports a submodule
            found.update(
                f"{node.module}.{a.name}"
                for a in node.names
                if _is_submodule(f"{node.module}.{a.name}")
            )
    return found


def _is_submodule(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


_SOURCE_DIGESTS: dict[str, str] = {}


def _source_digest(name: str) -> str:
    """SHA-256 of a module's source file (memoised: a process runs one version of the code)."""
    if name not in _SOURCE_DIGESTS:
        file = _module_file(name)
        if file is None or not file.is_file():
            raise UncacheableInput(
                f"module {name!r} has no source file, so a change of its code could not be "
                "detected; define the classes used in the inputs in a module file"
            )
        _SOURCE_DIGESTS[name] = hashlib.sha256(file.read_bytes()).hexdigest()
    return _SOURCE_DIGESTS[name]


def code_fingerprint(modules: set[str]) -> dict[str, Any]:
    """Digests of the source of ``modules``, of :mod:`lagproof.simulate` and their imports.

    Follows ``lagproof`` imports transitively (parsed from the source), so a change
    in any library module the computation uses gives a different fingerprint.

    Parameters
    ----------
    modules : set of str
        Modules of the classes met in the inputs (from :func:`canonical`).

    Returns
    -------
    dict
        ``{"sources": {module: sha256}, "versions": {...}}``.
    """
    frozen = frozenset(modules)
    if frozen not in _CODE_FINGERPRINTS:
        _CODE_FINGERPRINTS[frozen] = _code_fingerprint(frozen)
    return _CODE_FINGERPRINTS[frozen]


_CODE_FINGERPRINTS: dict[frozenset[str], dict[str, Any]] = {}


def _code_fingerprint(modules: frozenset[str]) -> dict[str, Any]:
    todo = sorted({"lagproof.simulate", "lagproof.cache", *modules})
    seen: dict[str, str] = {}
    while todo:
        name = todo.pop()
        if name in seen or name == "builtins":
            continue
        seen[name] = _source_digest(name)
        file = _module_file(name)
        todo.extend(sorted(_lagproof_imports(file.read_text(encoding="utf-8"))))
    return {
        "sources": dict(sorted(seen.items())),
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "sympy": sp.__version__,
            # the compiled kernels agree with the numpy path to rounding, not bit for bit
            "kernels": _kernels_version(),
        },
    }


def _kernels_version() -> str:
    from lagproof.kernels import version

    return version()


def simulation_key(
    network: Any, law: Any, leader: Any, initial: Any, t_final: float, **kwargs: Any
) -> tuple[str, dict[str, Any]]:
    """The cache key of ``simulate(network, law, leader, initial, t_final, **kwargs)``.

    Parameters
    ----------
    network, law, leader, initial, t_final, **kwargs
        As for :func:`lagproof.simulate.simulate`; the budget arguments
        (``max_evals``, ``max_wall_time``) are ignored.

    Returns
    -------
    key : str
        64 hex digits.
    document : dict
        The canonical inputs and code fingerprint the key is the SHA-256 of.

    Raises
    ------
    UncacheableInput
        An input without canonical form.
    TypeError, ValueError
        Invalid settings (as :func:`simulate` would raise).
    """
    kw = {k: v for k, v in kwargs.items() if k not in ("max_evals", "max_wall_time")}
    settings = simulation_settings(law, t_final, **kw)
    modules: set[str] = set()
    inputs = {
        name: canonical(value, modules, name)
        for name, value in (
            ("network", network),
            ("law", law),
            ("leader", leader),
            ("initial", initial),
            ("settings", settings),
        )
    }
    doc = {"format": FORMAT_VERSION, "inputs": inputs, "code": code_fingerprint(modules)}
    blob = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest(), doc


# -- the cache ---------------------------------------------------------------------------------


@dataclasses.dataclass
class CacheStats:
    """Counters of one :class:`SimulationCache` (mutable: updated as it serves runs).

    Attributes
    ----------
    memory_hits, disk_hits, misses : int
        Served from the in-process memo / from disk / computed.
    corrupt : int
        Disk entries found damaged (deleted and recomputed).
    uncacheable : int
        Runs computed without a key (:class:`UncacheableInput`).
    """

    memory_hits: int = 0
    disk_hits: int = 0
    misses: int = 0
    corrupt: int = 0
    uncacheable: int = 0


def _freeze(r: SimulationResult) -> SimulationResult:
    for name in _ARRAYS:
        a = getattr(r, name)
        if a is not None:
            a.setflags(write=False)
    return r


class SimulationCache:
    """Disk cache plus in-process memo of simulation results, keyed by :func:`simulation_key`.

    Parameters
    ----------
    directory : path, optional
        Cache folder (default :func:`default_cache_dir`).
    disk : bool
        Read and write the disk cache (``False``: memo only).
    memory : bool
        Keep results in an in-process memo.
    """

    def __init__(
        self, directory: Path | str | None = None, *, disk: bool = True, memory: bool = True
    ):
        self.directory = Path(directory) if directory is not None else default_cache_dir()
        self.disk, self.memory = bool(disk), bool(memory)
        self.stats = CacheStats()
        self._memo: dict[str, SimulationResult] = {}
        self._warned = False

    # -- files --------------------------------------------------------------------------
    def paths(self, key: str) -> tuple[Path, Path]:
        """``(npz, json)`` paths of an entry."""
        if len(key) != 64 or any(c not in "0123456789abcdef" for c in key):
            raise ValueError(f"key must be 64 lowercase hex digits, got {key!r}")
        folder = self.directory / key[:2]
        return folder / f"{key}.npz", folder / f"{key}.json"

    def _discard(self, key: str) -> None:
        for p in self.paths(key):
            with contextlib.suppress(OSError):
                p.unlink()

    def load(self, key: str) -> SimulationResult | None:
        """The stored result of ``key``, or ``None`` if absent or damaged (then deleted).

        Parameters
        ----------
        key : str

        Returns
        -------
        SimulationResult or None
        """
        npz, meta_path = self.paths(key)
        if not meta_path.exists() and not npz.exists():
            return None
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            if meta.get("key") != key or meta.get("format") != FORMAT_VERSION:
                raise ValueError("key or format mismatch")
            digests = meta["arrays"]
            with np.load(io.BytesIO(npz.read_bytes()), allow_pickle=False) as z:
                if set(z.files) != set(digests) or not set(_REQUIRED) <= set(digests):
                    raise ValueError(f"arrays {sorted(z.files)} != {sorted(digests)}")
                arrays = {name: z[name] for name in z.files}
            for name, a in arrays.items():
                if _array_digest(a) != digests[name]:
                    raise ValueError(f"digest of {name!r} does not match")
            scalars = {k: meta["scalars"][k] for k in _SCALARS}
            result = SimulationResult(**{n: arrays.get(n) for n in _ARRAYS}, **scalars)
            T, N = result.t.shape[0], result.q.shape[1]
            if (
                result.q.shape[0] != T
                or result.dq.shape != result.q.shape
                or (result.estimates.shape[:2] != (T, N))
            ):
                raise ValueError("inconsistent array shapes")
        except Exception as exc:  # any damage: never trust, recompute
            self.stats.corrupt += 1
            warnings.warn(
                f"discarding damaged simulation cache entry {key[:12]}… ({exc})",
                RuntimeWarning,
                stacklevel=2,
            )
            self._discard(key)
            return None
        return _freeze(result)

    def store(self, key: str, result: SimulationResult, document: dict[str, Any]) -> None:
        """Write ``result`` under ``key`` (atomically: arrays first, then the metadata).

        Parameters
        ----------
        key : str
        result : SimulationResult
        document : dict
            The canonical inputs (from :func:`simulation_key`), kept for inspection.
        """
        arrays = {
            n: np.asarray(getattr(result, n)) for n in _ARRAYS if getattr(result, n) is not None
        }
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        meta = {
            "key": key,
            "format": FORMAT_VERSION,
            "arrays": {n: _array_digest(a) for n, a in arrays.items()},
            "scalars": {k: getattr(result, k) for k in _SCALARS},
            "document": document,
        }
        npz, meta_path = self.paths(key)
        try:
            atomic_write_bytes(npz, buf.getvalue())
            atomic_write_text(meta_path, json.dumps(meta, indent=1, sort_keys=True) + "\n")
        except OSError as exc:
            if not self._warned:
                warnings.warn(
                    f"simulation cache {self.directory} not writable ({exc}); "
                    "results are kept in memory only",
                    RuntimeWarning,
                    stacklevel=2,
                )
                self._warned = True

    # -- serving runs -------------------------------------------------------------------
    def simulate(
        self,
        network: Any,
        law: Any,
        leader: Any,
        initial: Any,
        t_final: float,
        **kwargs: Any,
    ) -> SimulationResult:
        """:func:`lagproof.simulate.simulate`, served from the memo or disk when possible.

        Parameters
        ----------
        network, law, leader, initial, t_final, **kwargs
            As for :func:`lagproof.simulate.simulate`.

        Returns
        -------
        SimulationResult
            Read-only arrays; equal to an uncached run's.
        """
        try:
            key, doc = simulation_key(network, law, leader, initial, t_final, **kwargs)
        except UncacheableInput:
            self.stats.uncacheable += 1
            return with_provenance(
                law, network, _simulate_uncached(network, law, leader, initial, t_final, **kwargs)
            )
        if self.memory and key in self._memo:
            self.stats.memory_hits += 1
            return with_provenance(law, network, self._memo[key])
        result = self.load(key) if self.disk else None
        if result is not None:
            self.stats.disk_hits += 1
        else:
            self.stats.misses += 1
            result = _freeze(_simulate_uncached(network, law, leader, initial, t_final, **kwargs))
            if self.disk:
                self.store(key, result, doc)
        result = with_provenance(law, network, result)
        if self.memory:
            self._memo[key] = result
        return result

    def contains(self, key: str) -> bool:
        """Whether ``key`` is in the memo or has (undamaged-looking) files on disk."""
        npz, meta = self.paths(key)
        return key in self._memo or (self.disk and npz.is_file() and meta.is_file())

    def clear_memory(self) -> None:
        """Forget the in-process memo (the disk entries stay)."""
        self._memo.clear()

    @contextlib.contextmanager
    def active(self) -> Iterator[SimulationCache]:
        """Route every :func:`lagproof.simulate.simulate` call in the block through this cache.

        Yields
        ------
        SimulationCache
            ``self``.
        """
        token = _SIMULATE_HOOK.set(self.simulate)
        try:
            yield self
        finally:
            _SIMULATE_HOOK.reset(token)


_DEFAULT: dict[Path, SimulationCache] = {}


def default_cache() -> SimulationCache:
    """The process-wide cache at :func:`default_cache_dir` (one memo per directory).

    Returns
    -------
    SimulationCache
    """
    d = default_cache_dir()
    if d not in _DEFAULT:
        _DEFAULT[d] = SimulationCache(d)
    return _DEFAULT[d]
