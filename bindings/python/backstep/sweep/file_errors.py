"""Errors that name the file, the line and the key, for the project's YAML files read in Python.

The sweep file (sweep/spec.py) and the tuning file (tune/space.py) are read alike: the values
and their lines from yaml_lines.load_with_lines, then typed access through :class:`Reader`,
every refusal a ``_core.ConfigError`` (as the C++ scenario loader's) carrying ``file``,
``line``, ``key`` and ``detail``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NoReturn, Optional, Sequence, Tuple

from .. import _core
from .yaml_lines import KeyPath, Lines, format_key

__all__ = ["Reader", "closest", "raise_at", "show", "where"]


def _line_of(lines: Lines, key: KeyPath) -> int:
    """The line of `key`, or of its nearest written parent (a default has none of its own)."""
    k = tuple(key)
    while k and k not in lines:
        k = k[:-1]
    return lines.get(k, 0)


def where(path: str, lines: Lines, key: KeyPath) -> str:
    """``file:line`` of `key` (``file`` alone when no line is known)."""
    line = _line_of(lines, key)
    return f"{path}:{line}" if line else path


def raise_at(path: str, lines: Lines, key: KeyPath, message: str) -> NoReturn:
    k = format_key(key)
    e = _core.ConfigError(f"{where(path, lines, key)}: {k + ': ' if k else ''}{message}")
    e.file, e.line, e.key, e.detail = path, _line_of(lines, key), k, message
    raise e


def show(value: Any) -> str:
    """What a value is, for "expected X, got Y"."""
    if isinstance(value, Mapping):
        return "a map"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if value is None:
        return "nothing (null)"
    return f"{type(value).__name__} {value!r}"


def closest(name: str, options: Sequence[str]) -> Optional[str]:
    """The option a misspelt name most likely meant, if one is close."""
    import difflib

    m = difflib.get_close_matches(name, list(options), n=1, cutoff=0.6)
    return m[0] if m else None


class Reader:
    """Typed access to a parsed file; every failure names file, line and key."""

    def __init__(self, path: str, lines: Lines):
        self.path, self.lines = path, lines

    def fail(self, key: KeyPath, message: str) -> NoReturn:
        raise_at(self.path, self.lines, key, message)

    def mapping(self, value: Any, key: KeyPath, allowed: Sequence[str], required: Sequence[str] = ()) -> Mapping:
        if not isinstance(value, Mapping):
            self.fail(key, f"expected a map with {', '.join(allowed)}, got {show(value)}")
        for k in value:
            if k not in allowed:
                close = closest(str(k), allowed)
                self.fail(key + (k,), "unknown key" + (f"; did you mean {close}?" if close else
                                                        f"; expected one of {', '.join(allowed)}"))
        for k in required:
            if k not in value:
                self.fail(key, f"missing key {k!r}")
        return value

    def number(self, value: Any, key: KeyPath, what: str = "a number", check: Any = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(key, f"expected {what}, got {show(value)}")
        if check is not None and not check(value):
            self.fail(key, f"= {value!r}: expected {what}")
        return float(value)

    def integer(self, value: Any, key: KeyPath, what: str, check: Any = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"expected {what} (an integer), got {show(value)}")
        if check is not None and not check(value):
            self.fail(key, f"= {value!r}: expected {what}")
        return int(value)

    def string(self, value: Any, key: KeyPath, what: str = "a string") -> str:
        if not isinstance(value, str):
            self.fail(key, f"expected {what}, got {show(value)}")
        return value

    def numbers(self, value: Any, key: KeyPath, what: str, count: Optional[int] = None) -> Tuple[float, ...]:
        if not isinstance(value, list) or not value or (count is not None and len(value) != count):
            self.fail(key, f"expected {what}, got {show(value)}")
        return tuple(self.number(v, key + (i,), "a number") for i, v in enumerate(value))
