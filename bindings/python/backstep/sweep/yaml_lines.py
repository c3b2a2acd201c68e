"""YAML as plain Python values plus the line of every key, for errors that say where.

PyYAML's ``safe_load`` forgets where a value was written; a sweep file's
errors must name the file, the line and the key (``robustness.yaml:41:
categories.mass.parameters.scale.grid: ...``), as the C++ scenario loader's
do. This walks the node tree PyYAML composes and records each value's line
under its key path; duplicate keys, which ``safe_load`` silently merges, are
errors.

A YAML alias shares its anchor's node, but the value built here copies it at
every reference: nine anchors of ten references each make 10⁹ values from a
few lines (an "alias bomb"). As the C++ scenario loader does
(src/backstep_io/config_loader.cpp), a document may expand to at most
:data:`MAX_NODES` values, :data:`MAX_DEPTH` levels deep (the depth cap also
stops an anchor that contains its own alias).
"""

from __future__ import annotations

from typing import Any, Dict, Tuple

import yaml

__all__ = ["load_with_lines", "format_key", "Lines", "YamlError", "MAX_NODES", "MAX_DEPTH"]

MAX_NODES = 100_000  # values a document may expand to (the C++ loader's kMaxNodes)
MAX_DEPTH = 64  # nesting levels (the C++ loader's kMaxDepth)

KeyPath = Tuple[Any, ...]
Lines = Dict[KeyPath, int]


class YamlError(ValueError):
    """Not YAML, or a duplicate key: ``line`` and ``key`` say where."""

    def __init__(self, message: str, line: int = 0, key: KeyPath = ()):
        super().__init__(message)
        self.line, self.key = line, key


def format_key(key: KeyPath) -> str:
    """``("categories", "mass", "grid", 2)`` -> ``categories.mass.grid[2]``."""
    out = ""
    for part in key:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def load_with_lines(text: str) -> Tuple[Any, Lines]:
    """The document's value (as ``yaml.safe_load`` gives it) and the 1-based line of each key path."""
    loader = yaml.SafeLoader(text)
    try:
        try:
            node = loader.get_single_node()
        except RecursionError:  # PyYAML composes recursively: thousands of nested brackets
            raise YamlError(f"nested more than {MAX_DEPTH} levels deep", loader.get_mark().line + 1) from None
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            raise YamlError(f"not valid YAML: {getattr(e, 'problem', None) or e}",
                            mark.line + 1 if mark is not None else 0) from None
        lines: Lines = {}
        if node is None:
            return None, lines
        return _walk(loader, node, (), lines, [0], 0, node.start_mark.line + 1), lines
    finally:
        loader.dispose()


def _walk(loader: yaml.SafeLoader, node: yaml.Node, key: KeyPath, lines: Lines, used: list, depth: int,
          key_line: int) -> Any:
    """``used[0]``: the values built so far in this document (a one-element list: shared by the recursion);
    ``key_line``: the line of the innermost map key above, where a reference is written (an alias's own mark
    is its anchor's)."""
    used[0] += 1
    if used[0] > MAX_NODES:
        raise YamlError(f"the document expands to more than {MAX_NODES} values (each YAML alias expands to a "
                        f"copy of its anchor)", key_line, key[:8])
    if depth > MAX_DEPTH:  # the key shown is its first levels (the rest is mostly "[0]")
        raise YamlError(f"nested more than {MAX_DEPTH} levels deep (an anchor that contains its own alias, or "
                        f"too many brackets)", key_line, key[:8])
    lines.setdefault(key, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        out: Dict[Any, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise YamlError("a key must be a plain name", key_node.start_mark.line + 1, key)
            k = loader.construct_object(key_node, deep=True)
            if not isinstance(k, (str, int, float, bool)) or k is None:
                raise YamlError("a key must be a plain name", key_node.start_mark.line + 1, key)
            if k in out:
                raise YamlError(f"duplicate key {k!r}", key_node.start_mark.line + 1, key + (k,))
            lines[key + (k,)] = key_node.start_mark.line + 1
            out[k] = _walk(loader, value_node, key + (k,), lines, used, depth + 1, key_node.start_mark.line + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_walk(loader, v, key + (i,), lines, used, depth + 1, key_line) for i, v in enumerate(node.value)]
    try:
        return loader.construct_object(node, deep=True)
    except yaml.YAMLError as e:
        raise YamlError(f"not valid YAML: {e}", node.start_mark.line + 1, key) from None
