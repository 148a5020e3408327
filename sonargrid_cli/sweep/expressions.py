"""Safe arithmetic expressions for tied sweep parameters (``p1: "1 - p4"``).

An expression is parsed once with :mod:`ast` and evaluated by walking the tree;
nothing is ever passed to :func:`eval`. The grammar is deliberately tiny:

* numeric literals (``int`` or ``float``; not ``bool``, not complex), all
  evaluated as ``float``;
* parameter names (identifiers that do not start with ``_``);
* binary ``+ - * / **``, unary ``-`` and ``+``, parentheses;
* calls ``min(a, b, ...)`` and ``max(a, b, ...)`` (two or more arguments) and
  ``abs(a)``, positional arguments only.

Anything else (attribute access, subscripts, comparisons, other calls, lambdas,
strings, ``__import__`` ...) is rejected when the expression is parsed.
Evaluation failures (division by zero, overflow, a complex or non-finite
result, an unbound name) raise :class:`ExpressionError`.
"""

from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass, field
from typing import Callable, Mapping

from sonargrid_cli.errors import SonargridError

__all__ = ["Expression", "ExpressionError", "parse_expression", "FUNCTIONS", "MAX_LENGTH"]

#: Longest expression text accepted (characters).
MAX_LENGTH = 500

_BINARY: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY: dict[type, Callable[[float], float]] = {
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}
_SYMBOL = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}

#: Functions an expression may call, with (min, max) argument counts.
FUNCTIONS: dict[str, tuple[Callable[..., float], int, int | None]] = {
    "min": (min, 2, None),
    "max": (max, 2, None),
    "abs": (abs, 1, 1),
}


class ExpressionError(SonargridError, ValueError):
    """An expression that cannot be parsed, is not allowed, or cannot be evaluated."""


def _describe(node: ast.AST) -> str:
    """Short human name of a disallowed node, e.g. 'attribute access'."""
    names = {
        ast.Attribute: "attribute access",
        ast.Subscript: "subscripts",
        ast.Compare: "comparisons",
        ast.BoolOp: "boolean operators",
        ast.Lambda: "lambda",
        ast.IfExp: "conditional expressions",
        ast.Call: "calls",
        ast.List: "lists",
        ast.Tuple: "tuples",
        ast.Dict: "dicts",
        ast.Set: "sets",
        ast.JoinedStr: "f-strings",
        ast.NamedExpr: "assignment expressions",
    }
    for kind, text in names.items():
        if isinstance(node, kind):
            return text
    if isinstance(node, ast.BinOp):
        return f"operator {type(node.op).__name__}"
    if isinstance(node, ast.UnaryOp):
        return f"unary operator {type(node.op).__name__}"
    return type(node).__name__


def _check(node: ast.AST, text: str, names: set[str]) -> None:
    """Reject every node outside the grammar; collect the parameter names used."""
    if isinstance(node, ast.Expression):
        _check(node.body, text, names)
    elif isinstance(node, ast.Constant):
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ExpressionError(f"{text!r}: literal {value!r} is not allowed (numbers only)")
    elif isinstance(node, ast.Name):
        if node.id.startswith("_"):
            raise ExpressionError(f"{text!r}: name {node.id!r} is not allowed")
        if node.id in FUNCTIONS:
            raise ExpressionError(f"{text!r}: {node.id!r} is a function; call it as {node.id}(...)")
        names.add(node.id)
    elif isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        _check(node.left, text, names)
        _check(node.right, text, names)
    elif isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        _check(node.operand, text, names)
    elif isinstance(node, ast.Call):
        func = node.func
        if not isinstance(func, ast.Name) or func.id not in FUNCTIONS:
            shown = func.id if isinstance(func, ast.Name) else _describe(func)
            raise ExpressionError(
                f"{text!r}: call of {shown!r} is not allowed (allowed: {', '.join(FUNCTIONS)})"
            )
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise ExpressionError(f"{text!r}: {func.id}() takes positional arguments only")
        _, lo, hi = FUNCTIONS[func.id]
        n = len(node.args)
        if n < lo or (hi is not None and n > hi):
            want = str(lo) if hi == lo else f"at least {lo}"
            raise ExpressionError(f"{text!r}: {func.id}() takes {want} argument(s), got {n}")
        for arg in node.args:
            _check(arg, text, names)
    else:
        raise ExpressionError(f"{text!r}: {_describe(node)} not allowed (arithmetic only)")


def _eval(node: ast.AST, env: Mapping[str, float]) -> float:
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        try:
            return float(env[node.id])
        except KeyError:
            raise ExpressionError(f"name {node.id!r} has no value") from None
    if isinstance(node, ast.BinOp):
        left = _eval(node.left, env)
        right = _eval(node.right, env)
        try:
            result = _BINARY[type(node.op)](left, right)
        except ZeroDivisionError:
            raise ExpressionError(
                f"division by zero in {left!r} {_SYMBOL[type(node.op)]} {right!r}"
            ) from None
        except OverflowError:
            raise ExpressionError(
                f"overflow in {left!r} {_SYMBOL[type(node.op)]} {right!r}"
            ) from None
        if isinstance(result, complex):
            raise ExpressionError(f"{left!r} ** {right!r} is not a real number")
        return result
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, env))
    if isinstance(node, ast.Call):
        func = FUNCTIONS[node.func.id][0]  # type: ignore[attr-defined]
        args = [_eval(a, env) for a in node.args]
        return float(func(*args))
    raise ExpressionError(f"cannot evaluate {_describe(node)}")  # unreachable after _check


@dataclass(frozen=True)
class Expression:
    """A parsed, checked arithmetic expression.

    Attributes
    ----------
    text : str
        The source text, as written.
    names : frozenset of str
        Parameter names the expression refers to.
    """

    text: str
    names: frozenset[str]
    _tree: ast.Expression = field(repr=False, compare=False)

    def evaluate(self, env: Mapping[str, float]) -> float:
        """Evaluate with parameter values from ``env``.

        Returns
        -------
        float
            The value; always finite.

        Raises
        ------
        ExpressionError
            On a missing name, division by zero, overflow, or a complex,
            infinite or NaN result.
        """
        try:
            value = _eval(self._tree.body, env)
        except RecursionError:
            raise ExpressionError(f"{self.text!r}: expression is nested too deeply") from None
        if not math.isfinite(value):
            raise ExpressionError(f"{self.text!r} gives a non-finite value ({value})")
        return value


def parse_expression(text: str) -> Expression:
    """Parse and check ``text``; raise :class:`ExpressionError` if it is not allowed.

    Examples
    --------
    >>> e = parse_expression("1 - p4")
    >>> sorted(e.names), e.evaluate({"p4": 0.98})
    (['p4'], 0.020000000000000018)
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise ExpressionError("expression is empty")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"{text!r}: invalid syntax ({exc.msg})") from None
    except (RecursionError, MemoryError, ValueError):
        raise ExpressionError(f"{text!r}: cannot be parsed") from None
    names: set[str] = set()
    try:
        _check(tree, text, names)
    except RecursionError:
        raise ExpressionError(f"{text!r}: expression is nested too deeply") from None
    return Expression(text=text, names=frozenset(names), _tree=tree)
