"""Bounded exact number parsing for untrusted TOML and JSON inputs.

Scenario files and certificates gate CI jobs, so every number in them is read by one
parser, :func:`parse_exact`, that turns the text *as written* into an exact
:class:`~fractions.Fraction` and refuses anything whose exact value would be
expensive to build (``1e-999999999`` would otherwise construct ``10**999999999``).
:func:`load_toml` and :func:`load_json` read whole documents with every float kept as
its text (converted later by :func:`parse_exact`, so errors name the key) and with
bounded integers, input size and nesting.

Limits (violations raise :class:`NumberLimitError`, a ``ValueError``, naming the key,
the value, the limit and the fix)::

    MAX_DIGITS          = 100     digits in a decimal mantissa ("0.1176", "1.5e-3")
    MAX_EXPONENT        = 400     |exponent| of scientific notation ("1e-400" is the edge)
    MAX_RATIONAL_DIGITS = 4300    digits of each integer of "p/q" (Python's own int limit)
    MAX_INPUT_BYTES     = 64 MiB  size of a TOML or JSON document
    MAX_DEPTH           = 64      nesting of arrays/tables/objects

Parsing a number costs at most ``O(MAX_RATIONAL_DIGITS²)`` digit operations (about
a millisecond) and a document at most ``MAX_INPUT_BYTES`` of them in total.  The limits
are far beyond real use (P is rounded to at most 30 decimals; the exact LDLᵀ pivot of
a 160 × 160 block has about 1000 digits).
"""

from __future__ import annotations

import json
import os
import re
import tomllib
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

__all__ = [
    "MAX_DEPTH",
    "MAX_DIGITS",
    "MAX_EXPONENT",
    "MAX_INPUT_BYTES",
    "MAX_RATIONAL_DIGITS",
    "JsonFloat",
    "NumberLimitError",
    "TomlFloat",
    "load_json",
    "load_toml",
    "parse_exact",
    "read_input",
    "short",
]

MAX_DIGITS = 100
MAX_EXPONENT = 400
MAX_RATIONAL_DIGITS = 4300
MAX_INPUT_BYTES = 64 * 2**20
MAX_DEPTH = 64

#: bit length of the largest accepted integer (``MAX_RATIONAL_DIGITS`` decimal digits)
_MAX_INT_BITS = int(MAX_RATIONAL_DIGITS * 3.3219280948873626) + 1

# TOML floats (underscores between digits allowed) and decimal strings; parsed by hand
_DECIMAL = re.compile(
    r"(?P<sign>[+-]?)(?P<int>[0-9](?:_?[0-9])*)?(?:\.(?P<frac>[0-9](?:_?[0-9])*))?"
    r"(?:[eE](?P<esign>[+-]?)(?P<exp>[0-9](?:_?[0-9])*))?"
)
_RATIONAL = re.compile(r"(?P<num>[+-]?[0-9]+)/(?P<den>[0-9]+)")


class NumberLimitError(ValueError):
    """A number (or document) exceeds a documented parsing limit, or is not a number."""


@dataclass(frozen=True)
class TomlFloat:
    """A TOML float kept as the text written (converted by :func:`parse_exact`).

    Attributes
    ----------
    text : str
        The float literal exactly as it appears in the TOML document (e.g. ``"0.112"``,
        ``"1_000.5"``, ``"1e-13"``), so no digit is lost to binary rounding.
    """

    text: str

    def __repr__(self) -> str:
        return short(self.text)


@dataclass(frozen=True)
class JsonFloat:
    """A JSON float literal kept as its text: certificates require exact strings instead.

    Attributes
    ----------
    text : str
        The number literal exactly as it appears in the JSON document (e.g.
        ``"0.0061"``); a certificate reader rejects it with a message naming the key.
    """

    text: str

    def __repr__(self) -> str:
        return short(self.text)


def short(x: Any, limit: int = 60) -> str:
    """``repr``-like text of ``x`` cut to ``limit`` characters (for error messages).

    Parameters
    ----------
    x : any
        A value from an untrusted document (may be huge).
    limit : int
        Maximum length of the result.

    Returns
    -------
    str
    """
    if isinstance(x, int) and not isinstance(x, bool) and x.bit_length() > 200:
        return f"<integer of {x.bit_length()} bits>"
    s = x if isinstance(x, str) and not isinstance(x, TomlFloat | JsonFloat) else None
    s = repr(s) if s is not None else repr(x)
    if len(s) > limit:
        s = f"{s[: limit - 20]}...<{len(s)} chars>"
    return s


def _fail(key: str, value: Any, what: str, fix: str) -> NumberLimitError:
    return NumberLimitError(f"{key}: {short(value)} {what}; {fix}")


def parse_exact(value: Any, key: str, *, allow_float: bool = True) -> Fraction:
    """The exact rational of a number as written, within the module's limits.

    Parameters
    ----------
    value : int, str, TomlFloat, JsonFloat or Fraction
        ``int`` (TOML/JSON integers), :class:`TomlFloat` (TOML floats, underscores
        allowed), decimal strings ``"0.1176"``, ``"-1.5e-3"`` or rational strings
        ``"p/q"`` (as certificates store them), or a :class:`Fraction`.
        No whitespace, no ``inf``/``nan``.
    key : str
        Where the number comes from, for messages (``"[gains].K1.scale"``).
    allow_float : bool
        Accept :class:`TomlFloat` / :class:`JsonFloat`; ``False`` where a document
        promises exact rational strings (certificates).

    Returns
    -------
    Fraction

    Raises
    ------
    NumberLimitError
        Not a number, non-finite, or beyond :data:`MAX_DIGITS`, :data:`MAX_EXPONENT`
        or :data:`MAX_RATIONAL_DIGITS`.
    TypeError
        Never: wrong types are reported as :class:`NumberLimitError` (a ``ValueError``)
        naming ``key``, because the value comes from a document.
    """
    if isinstance(value, Fraction):
        _check_int(value.numerator, key, value)
        _check_int(value.denominator, key, value)
        return value
    if isinstance(value, bool) or value is None:
        raise _fail(key, value, "is not a number", 'write a number such as 0.5 or "1/2"')
    if isinstance(value, int):
        _check_int(value, key, value)
        return Fraction(value)
    if isinstance(value, JsonFloat | TomlFloat):
        if not allow_float:
            raise _fail(
                key,
                value,
                "is a float, but exact rationals are required here",
                'write it as a string such as "1/3" or "0.25" (floats are never accepted '
                "in certificates, so a stored claim is never rounded)",
            )
        text = value.text
    elif isinstance(value, str):
        text = value
    else:
        raise _fail(key, value, f"is a {type(value).__name__}, not a number", "write a number")
    if len(text) > 2 * MAX_RATIONAL_DIGITS + 2:
        raise _fail(
            key,
            text,
            f"is longer than {2 * MAX_RATIONAL_DIGITS + 2} characters",
            "write a shorter number (limits: lagproof.numbers)",
        )
    m = _RATIONAL.fullmatch(text)
    if m:
        num, den = m["num"], m["den"]
        for part in (num.lstrip("+-"), den):
            if len(part) > MAX_RATIONAL_DIGITS:
                raise _fail(
                    key,
                    text,
                    f"has an integer of {len(part)} digits (limit {MAX_RATIONAL_DIGITS})",
                    "write a rational with shorter numerator and denominator",
                )
        if int(den) == 0:
            raise _fail(key, text, "has a zero denominator", "write p/q with q > 0")
        return Fraction(int(num), int(den))
    m = _DECIMAL.fullmatch(text)
    if not m or (m["int"] is None and m["frac"] is None):
        raise _fail(
            key,
            text,
            "is not a finite number",
            'write a decimal such as 0.25 or 1.5e-3, or a rational string "p/q"',
        )
    ip = (m["int"] or "").replace("_", "")
    fp = (m["frac"] or "").replace("_", "")
    if len(ip) + len(fp) > MAX_DIGITS:
        raise _fail(
            key,
            text,
            f"has {len(ip) + len(fp)} digits (limit {MAX_DIGITS})",
            f'round it to at most {MAX_DIGITS} digits, or write it as "p/q"',
        )
    exp = 0
    if m["exp"] is not None:
        ed = m["exp"].replace("_", "").lstrip("0") or "0"
        if len(ed) > len(str(MAX_EXPONENT)) or int(ed) > MAX_EXPONENT:
            raise _fail(
                key,
                text,
                f"has an exponent beyond ±{MAX_EXPONENT}",
                f"use an exponent of at most {MAX_EXPONENT} in magnitude (such values "
                "are far outside any gain, weight or matrix entry that makes sense)",
            )
        exp = -int(ed) if m["esign"] == "-" else int(ed)
    mant = int(ip + fp) if ip + fp else 0
    e = exp - len(fp)
    x = Fraction(mant * 10**e) if e >= 0 else Fraction(mant, 10**-e)
    return -x if m["sign"] == "-" else x


def _check_int(v: int, key: str, shown: Any) -> None:
    if abs(v).bit_length() > _MAX_INT_BITS:
        raise _fail(
            key,
            shown,
            f"has more than {MAX_RATIONAL_DIGITS} digits",
            "write a shorter number (limits: lagproof.numbers)",
        )


def _check_size(text: str | bytes, where: str) -> None:
    if len(text) > MAX_INPUT_BYTES:
        raise NumberLimitError(
            f"{where}: {len(text)} bytes is larger than the limit of {MAX_INPUT_BYTES} bytes; "
            "such a document describes a problem far beyond what can be certified here"
        )


def _check_tree(x: Any, where: str, depth: int = 0) -> None:
    """Bound nesting depth and integer size of a parsed document (iteratively safe)."""
    if depth > MAX_DEPTH:
        raise NumberLimitError(
            f"{where}: nested deeper than {MAX_DEPTH} levels; matrices need only 2"
        )
    if isinstance(x, dict):
        for v in x.values():
            _check_tree(v, where, depth + 1)
    elif isinstance(x, list):
        for v in x:
            _check_tree(v, where, depth + 1)
    elif isinstance(x, int) and not isinstance(x, bool):
        _check_int(x, f"{where}: an integer", x)


def _read(source: str | bytes, where: str) -> str:
    _check_size(source, where)
    if isinstance(source, bytes):
        try:
            return source.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise NumberLimitError(f"{where}: not UTF-8 text ({exc})") from exc
    return source


def load_toml(source: str | bytes, where: str) -> dict:
    """Parse TOML with floats kept as :class:`TomlFloat` and every limit enforced.

    Parameters
    ----------
    source : str or bytes
        The document (bytes must be UTF-8).
    where : str
        Name for messages (the file name).

    Returns
    -------
    dict

    Raises
    ------
    NumberLimitError
        Too large, too deep, an integer beyond :data:`MAX_RATIONAL_DIGITS` digits, not
        UTF-8, or invalid TOML (the parser's message is included).
    """
    text = _read(source, where)
    try:
        data = tomllib.loads(text, parse_float=TomlFloat)
    except tomllib.TOMLDecodeError as exc:
        raise NumberLimitError(f"{where}: invalid TOML ({exc})") from exc
    except RecursionError as exc:
        raise NumberLimitError(f"{where}: nested deeper than {MAX_DEPTH} levels") from exc
    except ValueError as exc:  # int() digit limit of a decimal integer literal
        raise NumberLimitError(
            f"{where}: an integer has more than {MAX_RATIONAL_DIGITS} digits ({exc})"
        ) from exc
    _check_tree(data, where)
    return data


def load_json(source: str | bytes, where: str) -> Any:
    """Parse JSON with floats kept as :class:`JsonFloat`, bounded integers and nesting.

    Parameters
    ----------
    source : str or bytes
    where : str
        Name for messages.

    Returns
    -------
    Any
        The document; ``NaN``/``Infinity`` and duplicate object keys are rejected.

    Raises
    ------
    NumberLimitError
        As :func:`load_toml`, or invalid JSON.
    """
    text = _read(source, where)

    def parse_int(s: str) -> int:
        if len(s.lstrip("-")) > MAX_RATIONAL_DIGITS:
            raise NumberLimitError(
                f"{where}: an integer of {len(s)} digits (limit {MAX_RATIONAL_DIGITS})"
            )
        return int(s)

    def parse_constant(s: str) -> Any:
        raise NumberLimitError(f"{where}: {s} is not a finite number")

    def pairs(items: list[tuple[str, Any]]) -> dict:
        out: dict = {}
        for k, v in items:
            if k in out:
                raise NumberLimitError(f"{where}: duplicate key {short(k)} in an object")
            out[k] = v
        return out

    try:
        data = json.loads(
            text,
            parse_float=JsonFloat,
            parse_int=parse_int,
            parse_constant=parse_constant,
            object_pairs_hook=pairs,
        )
    except json.JSONDecodeError as exc:
        raise NumberLimitError(f"{where}: not valid JSON ({exc})") from exc
    except RecursionError as exc:
        raise NumberLimitError(f"{where}: nested deeper than {MAX_DEPTH} levels") from exc
    _check_tree(data, where)
    return data


def read_input(path: str | Path, where: str | None = None) -> bytes:
    """The bytes of an input file, read safely: regular files only, bounded size.

    The file is opened non-blocking (a FIFO given as input returns at once instead of
    waiting for a writer), checked to be a regular file after opening (``fstat``: no FIFO,
    device, socket or directory; ``/dev/zero`` reports size 0 and would otherwise be read
    forever), and read to at most :data:`MAX_INPUT_BYTES` + 1 bytes, so the limit applies to
    the bytes actually read, not to a size the file system reports.

    Parameters
    ----------
    path : str or Path
        The file.
    where : str, optional
        Name for messages (default: the file name).

    Returns
    -------
    bytes

    Raises
    ------
    NumberLimitError
        Not a regular file, or larger than the limit (a :class:`ValueError`).
    FileNotFoundError, IsADirectoryError, PermissionError
        As :func:`os.open` raises them.
    """
    import stat

    where = where or Path(path).name
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(f"{where}: is a directory")
        if not stat.S_ISREG(mode):
            kind = (
                "a FIFO (named pipe)"
                if stat.S_ISFIFO(mode)
                else "a character device"
                if stat.S_ISCHR(mode)
                else "a block device"
                if stat.S_ISBLK(mode)
                else "a socket"
                if stat.S_ISSOCK(mode)
                else "not a regular file"
            )
            raise NumberLimitError(
                f"{where}: is {kind}, not a regular file; give the path of a file on disk"
            )
        chunks, total = [], 0
        while total <= MAX_INPUT_BYTES:
            chunk = os.read(fd, min(1 << 20, MAX_INPUT_BYTES + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > MAX_INPUT_BYTES:
        raise NumberLimitError(
            f"{where}: more than the limit of {MAX_INPUT_BYTES} bytes; such a document "
            "describes a problem far beyond what can be certified here"
        )
    return data


def unknown_keys(bad: Any, allowed: Any, label: str) -> str:
    """``"unknown key(s) [...] in LABEL (did you mean ...?); allowed: [...]"``.

    Parameters
    ----------
    bad, allowed : iterable of str
        The offending keys and the keys the table accepts.
    label : str
        Where they are (``"[lmi]"``, ``"top level"``).

    Returns
    -------
    str
        The message, with the closest allowed key for each misspelling (difflib).
    """
    import difflib

    bad, allowed = sorted(map(str, bad)), sorted(map(str, allowed))
    hints = []
    for k in bad:
        close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.75)
        if close:
            hints.append(f"{k!r} -> {close[0]!r}")
    hint = f" (did you mean {', '.join(hints)}?)" if hints else ""
    place = label if label == "top level" else f"in {label}"
    return f"unknown key(s) {bad} {place}{hint}; allowed: {allowed}"
