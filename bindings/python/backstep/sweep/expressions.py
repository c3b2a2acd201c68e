"""Arithmetic expressions in a sweep file's overrides: ``"1.3 * plant.wheel_radius"``.

A category maps its parameters to scenario overrides; a string value there is
an expression over the category's parameters and a few names of the base
scenario (``ref.x``, ``robot.half_track``, ``seed``, ...). Only arithmetic is
allowed (numbers, + - * / // % **, unary -, the functions of :data:`FUNCTIONS`,
dotted names, lists and quoted strings): the text is parsed with :mod:`ast` and
evaluated node by node, never with eval().
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Mapping
from typing import Any, Callable, Dict, FrozenSet

__all__ = ["Expression", "ExpressionError", "FUNCTIONS", "CONSTANTS"]

FUNCTIONS: Dict[str, Callable[..., Any]] = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "atan2": math.atan2, "asin": math.asin, "acos": math.acos,
    "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "abs": abs, "min": min, "max": max,
    "radians": math.radians, "degrees": math.degrees, "round": round, "int": int, "float": float,
}
CONSTANTS: Dict[str, float] = {"pi": math.pi, "e": math.e}

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


class ExpressionError(ValueError):
    """A malformed expression or one that cannot be evaluated (the message says why)."""


class Expression:
    """One parsed expression; ``names`` are the free (dotted) names it reads."""

    __slots__ = ("text", "_tree", "names")

    def __init__(self, text: str):
        self.text = text
        try:
            self._tree = ast.parse(text.strip(), mode="eval").body
        except SyntaxError as e:
            raise ExpressionError(f"{text!r} is not an expression ({e.msg})") from None
        names: set = set()
        self._check(self._tree, names)
        self.names: FrozenSet[str] = frozenset(names)

    def _check(self, node: ast.AST, names: set) -> None:
        if isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float, str)) or isinstance(node.value, bool):
                raise ExpressionError(f"{self.text!r}: {node.value!r} is not a number or a string")
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            self._check(node.left, names)
            self._check(node.right, names)
        elif isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            self._check(node.operand, names)
        elif isinstance(node, (ast.Name, ast.Attribute)):
            names.add(_dotted(node, self.text))
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise ExpressionError(f"{self.text!r}: {what}() is not one of the functions "
                                      f"{', '.join(sorted(FUNCTIONS))}")
            for a in node.args:
                self._check(a, names)
        elif isinstance(node, (ast.List, ast.Tuple)):
            for a in node.elts:
                self._check(a, names)
        else:
            raise ExpressionError(f"{self.text!r}: {ast.unparse(node)!r} is not allowed (numbers, names, "
                                  f"+ - * / // % **, function calls and lists only)")

    def __call__(self, env: Mapping[str, Any]) -> Any:
        return self._eval(self._tree, env)

    def _eval(self, node: ast.AST, env: Mapping[str, Any]) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.BinOp):
            try:
                return _BINARY[type(node.op)](self._eval(node.left, env), self._eval(node.right, env))
            except (ArithmeticError, TypeError, ValueError) as e:
                raise ExpressionError(f"{self.text!r}: {e}") from None
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self._eval(node.operand, env))
        if isinstance(node, (ast.Name, ast.Attribute)):
            name = _dotted(node, self.text)
            if name in env:
                return env[name]
            if name in CONSTANTS:
                return CONSTANTS[name]
            known = sorted(set(env) | set(CONSTANTS))
            raise ExpressionError(f"{self.text!r}: unknown name {name!r}; known names: {', '.join(known)}")
        if isinstance(node, ast.Call):
            args = [self._eval(a, env) for a in node.args]
            try:
                return FUNCTIONS[node.func.id](*args)  # type: ignore[attr-defined]
            except (ArithmeticError, TypeError, ValueError) as e:
                raise ExpressionError(f"{self.text!r}: {e}") from None
        if isinstance(node, (ast.List, ast.Tuple)):
            return [self._eval(a, env) for a in node.elts]
        raise AssertionError(node)  # _check() admitted nothing else

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"


def _dotted(node: ast.AST, text: str) -> str:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        raise ExpressionError(f"{text!r}: {ast.unparse(node)!r} is not a name")
    parts.append(node.id)
    return ".".join(reversed(parts))
