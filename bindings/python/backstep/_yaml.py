"""A tiny YAML emitter: Python values -> the text the C++ loader validates.

A scenario given as a dict is written out as YAML and loaded with
``load_scenario_string`` so that the one loader (src/backstep_io/) checks it
exactly as it checks a file. Overrides become the CLI's ``KEY=VALUE`` strings.
Strings are always quoted, so a value never changes type on the way.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from typing import Any, List, Union

__all__ = ["dump_mapping", "flow", "override_strings", "Overrides"]

Overrides = Union[None, str, Mapping[str, Any], Sequence[str]]

_PLAIN_KEY = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")


def _scalar(value: Any) -> str:
    # numpy scalars and 0-d arrays carry .item(); bool before int (bool is an int).
    if hasattr(value, "item") and not isinstance(value, (str, bytes)) and getattr(value, "ndim", 0) == 0:
        value = value.item()
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # a JSON string is a YAML double-quoted scalar
    raise TypeError(f"cannot write {type(value).__name__} {value!r} as YAML (numbers, strings, booleans, "
                    f"lists and dicts only)")


def _key(key: Any) -> str:
    if not isinstance(key, str):
        raise TypeError(f"scenario keys must be strings, not {type(key).__name__} {key!r}")
    return key if _PLAIN_KEY.match(key) else json.dumps(key, ensure_ascii=False)


def _is_sequence(value: Any) -> bool:
    if hasattr(value, "tolist") and getattr(value, "ndim", 0) > 0:
        return True
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes))


def flow(value: Any) -> str:
    """One value in YAML flow style: ``5``, ``"circular"``, ``[0, 2, 0]``, ``{bias: 0.3}``."""
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{_key(k)}: {flow(v)}" for k, v in value.items()) + "}"
    if _is_sequence(value):
        items = value.tolist() if hasattr(value, "tolist") else value
        return "[" + ", ".join(flow(v) for v in items) + "]"
    return _scalar(value)


def dump_mapping(data: Mapping[str, Any], indent: int = 0) -> str:
    """A mapping as block-style YAML (lists in flow style)."""
    pad = "  " * indent
    lines: List[str] = []
    for key, value in data.items():
        if isinstance(value, Mapping) and value:
            lines.append(f"{pad}{_key(key)}:")
            lines.append(dump_mapping(value, indent + 1).rstrip("\n"))
        else:
            lines.append(f"{pad}{_key(key)}: {flow(value)}")
    return "\n".join(lines) + "\n"


def override_strings(overrides: Overrides) -> List[str]:
    """Overrides as the CLI's ``--set KEY=VALUE`` strings.

    Accepts None, one ``"KEY=VALUE"`` string, a list of them, or a mapping
    ``{"controller.gains.k_y": 5}`` (values written as YAML flow values).
    """
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        return [f"{k}={flow(v)}" for k, v in overrides.items()]
    if isinstance(overrides, Sequence):
        out = []
        for item in overrides:
            if not isinstance(item, str):
                raise TypeError(f"overrides: expected 'KEY=VALUE' strings, got {type(item).__name__} {item!r}")
            out.append(item)
        return out
    raise TypeError(f"overrides: expected a dict, a list of 'KEY=VALUE' strings or None, "
                    f"not {type(overrides).__name__}")
