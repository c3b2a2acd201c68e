"""Arithmetic expressions in a sweep file's overrides: ``"1.3 * plant.wheel_radius"``.

A category maps its parameters to scenario overrides; a string value there is
an expression over the category's parameters and a few names of the base
scenario (``ref.x``, ``robot.half_track``, ``seed``, ...). Only arithmetic is
allowed (numbers, + - * / // % **, unary -, the functions of :data:`FUNCTIONS`,
dotted names, lists and quoted strings): the text is parsed with :mod:`ast` and
evaluated node by node, never with eval().

A sweep file is input, so evaluating one is bounded: an expression is at
most :data:`MAX_TEXT` characters and :data:`MAX_DEPTH` operations deep, the
operands of arithmetic and of the functions are numbers (a string or a list
is a value, never an operand: ``'x' * 10 ** 11`` is refused, not built), an
integer result must lie within ±2^63 (checked before a power is computed:
``10 ** 10 ** 10`` is refused at once), a result must be real, and running
out of memory or stack while evaluating is an :class:`ExpressionError` too.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Mapping
from typing import Any, Callable, Dict, FrozenSet

__all__ = ["Expression", "ExpressionError", "FUNCTIONS", "CONSTANTS", "MAX_TEXT", "MAX_DEPTH", "MAX_INT"]

MAX_TEXT = 10_000  # characters of one expression
MAX_DEPTH = 100  # nested operations, calls and lists
MAX_INT = 2 ** 63  # an integer result beyond ±MAX_INT is an error (a scenario value is a double or an int64)

def _round(x: Any, digits: Any = None) -> Any:
    """round(), with its digits bounded: round(5, -10 ** 8) would compute 10 ** (10 ** 8)."""
    if digits is None:
        return round(x)
    if not isinstance(digits, int) or abs(digits) > 400:
        raise ValueError(f"round's digits must be an integer within ±400, not {digits!r}")
    return round(x, digits)


FUNCTIONS: Dict[str, Callable[..., Any]] = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "atan2": math.atan2, "asin": math.asin, "acos": math.acos,
    "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "abs": abs, "min": min, "max": max,
    "radians": math.radians, "degrees": math.degrees, "round": _round, "int": int, "float": float,
}
CONSTANTS: Dict[str, float] = {"pi": math.pi, "e": math.e}

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod, ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


class ExpressionError(ValueError):
    """A malformed expression or one that cannot be evaluated (the message says why); ``path``: where in the
    template being evaluated (spec.evaluate fills it in: ``("initial_pose", 0)``)."""

    path: tuple = ()


class Expression:
    """One parsed expression; ``names`` are the free (dotted) names it reads."""

    __slots__ = ("text", "_tree", "names")

    def __init__(self, text: str):
        self.text = text
        if len(text) > MAX_TEXT:
            raise ExpressionError(f"{_short(text)}: an expression is at most {MAX_TEXT} characters, "
                                  f"this one {len(text)}")
        try:
            self._tree = ast.parse(text.strip(), mode="eval").body
        except SyntaxError as e:
            raise ExpressionError(f"{_short(text)} is not an expression ({e.msg})") from None
        except (MemoryError, RecursionError):  # the parser's own limits on nesting
            raise ExpressionError(f"{_short(text)}: nested too deeply (at most {MAX_DEPTH} levels)") from None
        names: set = set()
        self._check(self._tree, names, 0)
        self.names: FrozenSet[str] = frozenset(names)

    def _check(self, node: ast.AST, names: set, depth: int) -> None:
        if depth > MAX_DEPTH:
            raise ExpressionError(f"{_short(self.text)}: nested more than {MAX_DEPTH} levels deep")
        depth += 1
        if isinstance(node, (ast.BinOp, ast.UnaryOp, ast.Call)):  # their operands are numbers
            for a in (node.left, node.right) if isinstance(node, ast.BinOp) else \
                    (node.operand,) if isinstance(node, ast.UnaryOp) else node.args:
                if isinstance(a, ast.Constant) and isinstance(a.value, str) or \
                        isinstance(a, (ast.List, ast.Tuple)) and not _takes_a_list(node):
                    raise ExpressionError(f"{_short(self.text)}: {_short(ast.unparse(a))} is not a number (a string "
                                          f"or a list is a value, not an operand)")
        if isinstance(node, ast.Constant):
            if not isinstance(node.value, (int, float, str)) or isinstance(node.value, bool):
                raise ExpressionError(f"{_short(self.text)}: {node.value!r} is not a number or a string")
            if isinstance(node.value, int) and abs(node.value) > MAX_INT:
                raise ExpressionError(f"{_short(self.text)}: an integer beyond ±2^63")
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            self._check(node.left, names, depth)
            self._check(node.right, names, depth)
        elif isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            self._check(node.operand, names, depth)
        elif isinstance(node, (ast.Name, ast.Attribute)):
            names.add(_dotted(node, self.text))
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS or node.keywords:
                what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise ExpressionError(f"{_short(self.text)}: {what}() is not one of the functions "
                                      f"{', '.join(sorted(FUNCTIONS))}")
            for a in node.args:
                self._check(a, names, depth)
        elif isinstance(node, (ast.List, ast.Tuple)):
            for a in node.elts:
                self._check(a, names, depth)
        else:
            raise ExpressionError(f"{_short(self.text)}: {ast.unparse(node)!r} is not allowed (numbers, names, "
                                  f"+ - * / // % **, function calls and lists only)")

    def __call__(self, env: Mapping[str, Any]) -> Any:
        try:
            return self._eval(self._tree, env)
        except (MemoryError, RecursionError, OverflowError) as e:  # a bound above missed something: still one error
            raise ExpressionError(f"{_short(self.text)}: cannot be evaluated ({type(e).__name__}: {e})") from None

    def _eval(self, node: ast.AST, env: Mapping[str, Any]) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.BinOp):
            left = self._number(node.left, env)
            right = self._number(node.right, env)
            if isinstance(node.op, ast.Pow):
                self._check_power(left, right)
            try:
                value = _BINARY[type(node.op)](left, right)
            except (ArithmeticError, TypeError, ValueError) as e:
                raise ExpressionError(f"{_short(self.text)}: {_reason(e)}") from None
            return self._result(value)
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self._number(node.operand, env))
        if isinstance(node, (ast.Name, ast.Attribute)):
            name = _dotted(node, self.text)
            if name in env:
                return env[name]
            if name in CONSTANTS:
                return CONSTANTS[name]
            known = sorted(set(env) | set(CONSTANTS))
            raise ExpressionError(f"{_short(self.text)}: unknown name {name!r}; known names: {', '.join(known)}")
        if isinstance(node, ast.Call):
            if _takes_a_list(node):
                args = [self._numbers(a, env) for a in node.args]
            else:
                args = [self._number(a, env) for a in node.args]
            try:
                value = FUNCTIONS[node.func.id](*args)  # type: ignore[attr-defined]
            except (ArithmeticError, TypeError, ValueError) as e:
                raise ExpressionError(f"{_short(self.text)}: {_reason(e)}") from None
            return self._result(value)
        if isinstance(node, (ast.List, ast.Tuple)):
            return [self._eval(a, env) for a in node.elts]
        raise AssertionError(node)  # _check() admitted nothing else

    def _number(self, node: ast.AST, env: Mapping[str, Any]) -> Any:
        """An operand's value, which must be a number (not a string, list or boolean)."""
        v = self._eval(node, env)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ExpressionError(f"{_short(self.text)}: {_short(ast.unparse(node))} is {_kind(v)}, not a number")
        return v

    def _numbers(self, node: ast.AST, env: Mapping[str, Any]) -> Any:
        """min's and max's argument: a number or a list of numbers."""
        if not isinstance(node, (ast.List, ast.Tuple)):
            return self._number(node, env)
        return [self._number(a, env) for a in node.elts]

    def _check_power(self, base: Any, exponent: Any) -> None:
        """Refuse an integer power beyond ±MAX_INT before computing it (10 ** 10 ** 10 has 10^10 digits)."""
        if isinstance(base, int) and isinstance(exponent, int) and exponent > 0 and abs(base) > 1 and \
                (abs(base).bit_length() - 1) * exponent > MAX_INT.bit_length() - 1:
            raise ExpressionError(f"{_short(self.text)}: {base} ** {exponent} is beyond ±2^63")

    def _result(self, v: Any) -> Any:
        if isinstance(v, complex):  # (-8) ** 0.5
            raise ExpressionError(f"{_short(self.text)}: the result {v} is not a real number")
        if isinstance(v, int) and not isinstance(v, bool) and abs(v) > MAX_INT:
            raise ExpressionError(f"{_short(self.text)}: an integer result beyond ±2^63")
        return v

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"


def _takes_a_list(node: ast.AST) -> bool:
    """min and max take a list of numbers as well as numbers."""
    return isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("min", "max")


def _reason(e: Exception) -> str:
    return "the result is beyond a float's range" if isinstance(e, OverflowError) else str(e)


def _kind(v: Any) -> str:
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    return f"{type(v).__name__} {v!r}"


def _short(text: str) -> str:
    """An expression as an error shows it: its first 60 characters."""
    return repr(text) if len(text) <= 60 else repr(text[:60]) + f"... ({len(text)} characters)"


def _dotted(node: ast.AST, text: str) -> str:
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        raise ExpressionError(f"{text!r}: {ast.unparse(node)!r} is not a name")
    parts.append(node.id)
    return ".".join(reversed(parts))
