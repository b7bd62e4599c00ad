"""One code path for symbolic and numeric evaluation.

The functions here accept CasADi ``SX``, ``MX`` and ``DM`` objects as well as
Python floats and numpy arrays. If any argument is a CasADi object the CasADi
operation is used and a CasADi object is returned; otherwise numpy is used and
numpy arrays (or floats) are returned. Numeric scalar inputs may be arrays of
any shape: matrices built from them then carry that shape in front, e.g. a
rotation matrix of an array of N angles has shape ``(N, 3, 3)``.

Model code in symfd is written once against these functions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

Scalar: TypeAlias = Any
"""A scalar expression: a number, a numpy array of numbers, or a CasADi ``SX``/``MX``/``DM``.

Spelled ``Any`` for the type checker on purpose. The one code path takes all of
these kinds, but only one CasADi kind per expression (``SX + MX`` fails at run
time), and numbers combine with each. A union of the kinds cannot say that: it
makes every operation on two Scalars an error (``SX + MX`` is one of its cases)
and every call into CasADi or numpy an argument error, which hides the real
errors and makes the checker 30 times slower. The run-time checks are
:func:`is_casadi` and :func:`is_symbolic`.
"""

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_casadi(*args: Any) -> bool:
    """True if any argument is a CasADi ``SX``, ``MX`` or ``DM`` object."""
    return any(isinstance(a, _CASADI_TYPES) for a in args)


def is_symbolic(*args: Any) -> bool:
    """True if any argument is a CasADi ``SX`` or ``MX`` object (not a plain ``DM``)."""
    return any(isinstance(a, (ca.SX, ca.MX)) for a in args)


def _unary(np_fun: np.ufunc, ca_fun: Callable[[Any], Any]) -> Callable[[Scalar], Scalar]:
    def fun(x: Scalar) -> Scalar:
        if is_casadi(x):
            return ca_fun(x)
        return np_fun(np.asarray(x, dtype=float)) if np.ndim(x) else float(np_fun(float(x)))

    fun.__name__ = np_fun.__name__
    fun.__doc__ = f"Element-wise {np_fun.__name__} of a number, array or CasADi object."
    return fun


sin = _unary(np.sin, ca.sin)
cos = _unary(np.cos, ca.cos)
tan = _unary(np.tan, ca.tan)
asin = _unary(np.arcsin, ca.asin)
acos = _unary(np.arccos, ca.acos)
atan = _unary(np.arctan, ca.atan)
sqrt = _unary(np.sqrt, ca.sqrt)
exp = _unary(np.exp, ca.exp)
log = _unary(np.log, ca.log)
fabs = _unary(np.abs, ca.fabs)


def atan2(y: Scalar, x: Scalar) -> Scalar:
    """Four-quadrant arctangent of ``y / x``."""
    if is_casadi(y, x):
        return ca.atan2(y, x)
    out = np.arctan2(y, x)
    return out if np.ndim(out) else float(out)


def power(x: Scalar, e: Scalar) -> Scalar:
    """``x`` raised to the power ``e``."""
    if is_casadi(x, e):
        return x**e
    out = np.power(np.asarray(x, dtype=float), e)
    return out if np.ndim(out) else float(out)


def where(cond: Scalar, a: Scalar, b: Scalar) -> Scalar:
    """``a`` where ``cond`` is true, else ``b`` (``casadi.if_else`` for CasADi inputs)."""
    if is_casadi(cond, a, b):
        return ca.if_else(cond, a, b)
    out = np.asarray(np.where(cond, a, b))
    return out if np.ndim(out) else float(out)


def matrix(rows: Sequence[Sequence[Scalar]]) -> Any:
    """Build a matrix from rows of scalar expressions.

    CasADi entries give a CasADi matrix. Numeric entries give a numpy array of
    shape ``S + (n, m)`` where ``S`` is the broadcast shape of the entries.
    """
    flat = [e for row in rows for e in row]
    if is_casadi(*flat):
        kind: Callable[[Scalar], Any] = ca.MX if any(isinstance(e, ca.MX) for e in flat) else (
            ca.SX if any(isinstance(e, ca.SX) for e in flat) else ca.DM)
        return ca.vertcat(*[ca.horzcat(*[kind(e) for e in row]) for row in rows])
    arrays = np.broadcast_arrays(*[np.asarray(e, dtype=float) for e in flat])
    n, m = len(rows), len(rows[0])
    stacked = np.stack(arrays, axis=-1)
    return stacked.reshape(stacked.shape[:-1] + (n, m))


def vector(*entries: Scalar) -> Any:
    """A column vector (CasADi) or a vector with trailing length ``n`` (numpy)."""
    if is_casadi(*entries):
        return ca.vertcat(*entries)
    arrays = np.broadcast_arrays(*[np.asarray(e, dtype=float) for e in entries])
    return np.stack(arrays, axis=-1)


def as_vector3(v: Any) -> Any:
    """A 3-vector as a 3x1 CasADi column or a numpy array with trailing length 3."""
    if is_casadi(v):
        v = ca.reshape(v, -1, 1) if v.shape[1] != 1 else v
        if v.shape[0] != 3:
            raise ValueError(f"expected a 3-vector, got shape {v.shape}")
        return v
    arr = np.asarray(v, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"expected a 3-vector, got shape {arr.shape}")
    return arr


def matmul(a: Any, b: Any) -> Any:
    """Matrix product; numpy operands broadcast over leading dimensions."""
    if is_casadi(a, b):
        return ca.mtimes(_to_casadi_2d(a), _to_casadi_2d(b))
    return np.matmul(a, b)


def matvec(a: Any, v: Any) -> Any:
    """Matrix times 3-vector; numpy operands broadcast over leading dimensions."""
    if is_casadi(a, v):
        return ca.mtimes(_to_casadi_2d(a), _to_casadi_2d(v))
    return np.einsum("...ij,...j->...i", a, v)


def transpose(a: Any) -> Any:
    """Transpose of a matrix (of the last two axes for numpy stacks)."""
    if is_casadi(a):
        return a.T
    return np.swapaxes(a, -1, -2)


def cross(a: Any, b: Any) -> Any:
    """Cross product of two 3-vectors."""
    if is_casadi(a, b):
        return ca.cross(_to_casadi_2d(a), _to_casadi_2d(b))
    return np.cross(a, b)


def dot(a: Any, b: Any) -> Any:
    """Dot product of two vectors."""
    if is_casadi(a, b):
        return ca.dot(_to_casadi_2d(a), _to_casadi_2d(b))
    return np.sum(np.asarray(a) * np.asarray(b), axis=-1)


def component(v: Any, i: int) -> Any:
    """Component ``i`` of a vector (CasADi column or numpy trailing axis)."""
    return v[i] if is_casadi(v) else np.asarray(v)[..., i]


def entry(m: Any, i: int, j: int) -> Any:
    """Entry ``(i, j)`` of a matrix (CasADi) or of a numpy stack of matrices."""
    return m[i, j] if is_casadi(m) else np.asarray(m)[..., i, j]


def skew(v: Any) -> Any:
    """Skew-symmetric cross-product matrix: ``skew(a) @ b == cross(a, b)``."""
    x, y, z = (component(v, i) for i in range(3))
    return matrix([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _to_casadi_2d(a: Any) -> Any:
    if is_casadi(a):
        return a
    arr = np.asarray(a, dtype=float)
    if arr.ndim > 2:
        raise ValueError(f"cannot combine a stack of shape {arr.shape} with a CasADi object")
    return ca.DM(arr)


def det3(m: Any) -> Any:
    """Determinant of a 3x3 matrix (or of each matrix of a numpy stack)."""
    e = lambda i, j: entry(m, i, j)  # noqa: E731
    return (e(0, 0) * (e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1))
            - e(0, 1) * (e(1, 0) * e(2, 2) - e(1, 2) * e(2, 0))
            + e(0, 2) * (e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0)))


def adjugate3(m: Any) -> Any:
    """Adjugate of a 3x3 matrix, ``det(m) inv(m)`` (symbolic zeros stay structural)."""
    e = lambda i, j: entry(m, i, j)  # noqa: E731
    return matrix([
        [e(1, 1) * e(2, 2) - e(1, 2) * e(2, 1), e(0, 2) * e(2, 1) - e(0, 1) * e(2, 2),
         e(0, 1) * e(1, 2) - e(0, 2) * e(1, 1)],
        [e(1, 2) * e(2, 0) - e(1, 0) * e(2, 2), e(0, 0) * e(2, 2) - e(0, 2) * e(2, 0),
         e(0, 2) * e(1, 0) - e(0, 0) * e(1, 2)],
        [e(1, 0) * e(2, 1) - e(1, 1) * e(2, 0), e(0, 1) * e(2, 0) - e(0, 0) * e(2, 1),
         e(0, 0) * e(1, 1) - e(0, 1) * e(1, 0)],
    ])


def inv3(m: Any) -> Any:
    """Inverse of a 3x3 matrix by its adjugate (symbolic zeros stay structural)."""
    adj, det = adjugate3(m), det3(m)
    if is_casadi(adj, det):
        return adj / det
    return adj / np.asarray(det)[..., None, None]


def to_numpy(x: Any) -> np.ndarray:
    """A numeric CasADi ``DM`` or number as a numpy array (SX/MX are rejected)."""
    if is_symbolic(x):
        raise TypeError("a symbolic expression has no numeric value")
    if isinstance(x, ca.DM):
        arr = np.array(x.full())
        return arr.ravel() if 1 in arr.shape and arr.ndim == 2 and x.shape[1] == 1 else arr
    return np.asarray(x, dtype=float)
