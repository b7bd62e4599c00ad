"""Readable text of scalar CasADi SX expressions, for the command line and reports.

CasADi's own printer names every shared sub-expression ``@1, @2, ...``, which
is compact but hard to read for a transformation matrix entry. This printer
writes the expression tree out in ordinary infix notation with the fewest
parentheses that keep its meaning.
"""

from __future__ import annotations

import math

import casadi as ca

_BINARY = {ca.OP_ADD: ("+", 1), ca.OP_SUB: ("-", 1), ca.OP_MUL: ("*", 2), ca.OP_DIV: ("/", 2)}
_FUNCS = {ca.OP_SIN: "sin", ca.OP_COS: "cos", ca.OP_TAN: "tan", ca.OP_ASIN: "asin",
          ca.OP_ACOS: "acos", ca.OP_ATAN: "atan", ca.OP_SQRT: "sqrt", ca.OP_EXP: "exp",
          ca.OP_LOG: "log", ca.OP_FABS: "abs", ca.OP_SINH: "sinh", ca.OP_COSH: "cosh",
          ca.OP_TANH: "tanh"}
_NAMED_CONSTANTS = {math.pi: "pi", math.pi / 2: "pi/2", -math.pi / 2: "-pi/2", -math.pi: "-pi"}


def expression_text(expr: ca.SX) -> str:
    """Infix text of a scalar SX expression, e.g. ``cos(theta)*sin(psi)``."""
    expr = ca.SX(expr)
    if expr.numel() != 1:
        raise ValueError(f"expected a scalar expression, got shape {expr.shape}")
    return _text(expr.nz[0] if hasattr(expr, "nz") else expr, 0)


def _constant(value: float) -> str:
    for const, name in _NAMED_CONSTANTS.items():
        if abs(value - const) < 1e-15:
            return name
    return f"{value:.12g}"


def _text(e: ca.SX, parent_precedence: int) -> str:
    if e.is_symbolic():
        return e.name()
    if e.is_constant():
        text = _constant(float(e))
        return f"({text})" if text.startswith("-") and parent_precedence > 0 else text
    op = e.op()
    if op == ca.OP_NEG:
        text = "-" + _text(e.dep(0), 3)
        return f"({text})" if parent_precedence > 0 else text
    if op in _FUNCS:
        return f"{_FUNCS[op]}({_text(e.dep(0), 0)})"
    if op == ca.OP_INV:
        text = f"1/{_text(e.dep(0), 3)}"
        return f"({text})" if parent_precedence > 2 else text
    if op == ca.OP_TWICE:
        text = f"2*{_text(e.dep(0), 2)}"
        return f"({text})" if parent_precedence > 2 else text
    if op == ca.OP_SQ:
        return f"{_text(e.dep(0), 4)}^2"
    if op in (ca.OP_POW, ca.OP_CONSTPOW):
        return f"{_text(e.dep(0), 4)}^{_text(e.dep(1), 4)}"
    if op == ca.OP_ATAN2:
        return f"atan2({_text(e.dep(0), 0)}, {_text(e.dep(1), 0)})"
    if op in _BINARY:
        symbol, prec = _BINARY[op]
        left = _text(e.dep(0), prec)
        right = _text(e.dep(1), prec + (1 if op in (ca.OP_SUB, ca.OP_DIV) else 0))
        text = f"{left}{symbol}{right}" if prec == 2 else f"{left} {symbol} {right}"
        return f"({text})" if prec < parent_precedence else text
    return str(e)
