"""An NLP assembled from small per-instance functions and their own derivative blocks.

A transcribed optimal-control problem is a sum of small pieces: the collocation
or shooting equations of one interval, the path constraints at one point, the
boundary conditions, the objective terms. Each family of such pieces is a
:class:`Block`: one small function ``F(z, c) -> (g, f)`` of the NLP entries ``z``
an instance reads (e.g. the states at the node and the collocation points of
interval k, its controls, the final time) and of per-instance constants ``c``
(e.g. the interval's fraction of the horizon), evaluated at M instances.

:class:`StructuredNlp` differentiates each block function once, on its few
variables (SX for SX functions: cheap), maps the function and its Jacobian and
Lagrangian-Hessian blocks over the instances (``Function.map``) and scatters the
block nonzeros into the global sparsity patterns with precomputed index arrays.
The results are the functions CasADi's Ipopt interface takes as ``grad_f``,
``jac_g`` and ``hess_lag``, so that no derivative of the whole NLP graph is ever
formed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from symfd.errors import OcpSpecError


@dataclass(frozen=True)
class Block:
    """One function evaluated at M instances.

    Attributes
    ----------
    function : ``(z, c) -> (g, f)``: the instance's constraint values and its
        objective contribution (scalar); SX or MX
    variables : (nz, M) int: the NLP entries of ``z`` at each instance (distinct
        within an instance)
    constants : (nc, M) float: ``c`` at each instance
    rows : (ng, M) int: the NLP constraint rows of ``g`` at each instance
    objective : whether ``f`` is part of the NLP objective
    """

    function: ca.Function
    variables: np.ndarray
    constants: np.ndarray
    rows: np.ndarray
    objective: bool

    @property
    def instances(self) -> int:
        """Number of instances M."""
        return self.variables.shape[1]


class StructuredNlp:
    """The NLP ``min sum f_b  s.t.  g`` of the blocks, with block-wise exact derivatives.

    Parameters
    ----------
    name : prefix of the CasADi Function names
    w : the NLP variables (MX symbol, a column)
    n_g : number of NLP constraints; every constraint row is the output of exactly
        one block instance
    blocks : the blocks
    """

    def __init__(self, name: str, w: ca.MX, n_g: int, blocks: Sequence[Block]) -> None:
        n_w = w.numel()
        self.name, self.w, self.n_w, self.n_g = name, w, n_w, n_g
        self.blocks = [b for b in blocks if b.instances > 0]
        for b in self.blocks:
            _check_block(b, n_w, n_g)
        covered = np.concatenate([b.rows.ravel(order="F") for b in self.blocks] or [[]])
        if not np.array_equal(np.sort(covered), np.arange(n_g)):
            raise OcpSpecError(f"{name}: expected the blocks' constraint rows to cover rows "
                               f"0..{n_g - 1} exactly once, got {covered.size} rows of which "
                               f"{np.unique(covered).size} distinct")
        self._g_order = np.argsort(covered.astype(int), kind="stable")
        self.p = ca.MX.sym("p", 0, 1)
        self._parts = [_BlockDerivatives(b) for b in self.blocks]
        self._z = [self._instance_values(b) for b in self.blocks]
        self.f, self.g = self._values([part.values(z) for part, z in self._pairs()])

    # ------------------------------------------------------------ values
    def _instance_values(self, b: Block) -> ca.MX:
        """The (nz, M) matrix of the instances' variables."""
        idx = b.variables.ravel(order="F").tolist()
        return ca.reshape(self.w[idx], b.variables.shape[0], b.instances)

    def _pairs(self) -> list[tuple[_BlockDerivatives, ca.MX]]:
        return list(zip(self._parts, self._z, strict=True))

    def _values(self, outputs: Sequence[tuple[ca.MX | None, ca.MX | None]]
                ) -> tuple[ca.MX, ca.MX]:
        """Objective and constraints from the blocks' ``(g, f)`` (either may be None)."""
        f, g = ca.MX(0), []
        for b, (gb, fb) in zip(self.blocks, outputs, strict=True):
            if gb is not None and b.rows.shape[0]:
                g.append(ca.vec(gb))
            if fb is not None and b.objective:
                f += ca.sum2(fb)
        if not g:
            return f, ca.MX(0, 1)
        return f, ca.vertcat(*g)[self._g_order.tolist()]

    # ------------------------------------------------------------ derivatives
    def gradient_function(self) -> ca.Function:
        """``<name>_grad_f(x, p) -> (f, grad_f_x)``: Ipopt's ``grad_f``."""
        parts, pos, values = [], [], []
        for b, (part, z) in zip(self.blocks, self._pairs(), strict=True):
            if not b.objective:
                values.append((None, None))
                continue
            fb, grad_b = part.gradient(z)
            values.append((None, fb))
            parts.append(ca.vec(grad_b))
            pos.append(b.variables[part.grad_cols, :].ravel(order="F"))
        nz = ca.vertcat(*parts) if parts else ca.MX(0, 1)
        cols = _cat(pos)
        grad = ca.densify(_scatter(nz, cols, np.zeros_like(cols), self.n_w, 1))  # Ipopt: dense
        f, _ = self._values(values)
        return ca.Function(f"{self.name}_grad_f", [self.w, self.p], [f, grad],
                           ["x", "p"], ["f", "grad_f_x"])

    def jacobian_function(self) -> ca.Function:
        """``<name>_jac_g(x, p) -> (g, jac_g_x)``: Ipopt's ``jac_g``."""
        parts, rows, cols, values = [], [], [], []
        for b, (part, z) in zip(self.blocks, self._pairs(), strict=True):
            gb, jac_b = part.jacobian(z)
            values.append((gb, None))
            parts.append(ca.vec(jac_b))
            rows.append(b.rows[part.jac_rows, :].ravel(order="F"))
            cols.append(b.variables[part.jac_cols, :].ravel(order="F"))
        nz = ca.vertcat(*parts) if parts else ca.MX(0, 1)
        jac = _scatter(nz, _cat(rows), _cat(cols), self.n_g, self.n_w)
        _, g = self._values(values)
        return ca.Function(f"{self.name}_jac_g", [self.w, self.p], [g, jac],
                           ["x", "p"], ["g", "jac_g_x"])

    def hessian_function(self) -> ca.Function:
        """``<name>_hess_lag(x, p, lam_f, lam_g) -> triu(hess)``: Ipopt's ``hess_lag``.

        The upper triangle of the Hessian of ``lam_f f + lam_g' g``.
        """
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.n_g)
        parts, rows, cols = [], [], []
        for b, (part, z) in zip(self.blocks, self._pairs(), strict=True):
            if part.hess_rows.size == 0:
                continue
            sigma = ca.repmat(lam_f if b.objective else ca.MX(0), 1, b.instances)
            lam = ca.reshape(lam_g[b.rows.ravel(order="F").tolist()], b.rows.shape[0],
                             b.instances)
            parts.append(ca.vec(part.hessian(z, sigma, lam)))
            r = b.variables[part.hess_rows, :].ravel(order="F")
            c = b.variables[part.hess_cols, :].ravel(order="F")
            rows.append(np.minimum(r, c))
            cols.append(np.maximum(r, c))
        nz = ca.vertcat(*parts) if parts else ca.MX(0, 1)
        hess = _scatter(nz, _cat(rows), _cat(cols), self.n_w, self.n_w)
        return ca.Function(f"{self.name}_hess_lag", [self.w, self.p, lam_f, lam_g], [hess],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])

    def solver_options(self) -> dict[str, ca.Function]:
        """The ``nlpsol`` options that give Ipopt these derivative functions."""
        return {"grad_f": self.gradient_function(), "jac_g": self.jacobian_function(),
                "hess_lag": self.hessian_function()}


class _BlockDerivatives:
    """A block function's Jacobian, gradient and Lagrangian-Hessian nonzeros, mapped."""

    def __init__(self, block: Block) -> None:
        fun, m = block.function, block.instances
        sym = ca.SX.sym if fun.is_a("SXFunction") else ca.MX.sym
        nz, nc, ng = (block.variables.shape[0], block.constants.shape[0],
                      block.rows.shape[0])
        z, c = sym("z", nz), sym("c", nc)
        sigma, lam = sym("sigma"), sym("lam", ng)
        g, f = fun(z, c)
        base = fun.name()
        jac = ca.jacobian(g, z)
        grad = ca.gradient(f, z).T
        hess = ca.triu(ca.hessian(sigma * f + ca.dot(lam, g), z)[0])
        self.jac_rows, self.jac_cols = _pattern(jac)
        _, self.grad_cols = _pattern(grad)
        self.hess_rows, self.hess_cols = _pattern(hess)
        self._constants = ca.DM(block.constants)
        self._value = fun.map(m)
        self._jac = ca.Function(f"{base}_jac", [z, c], [g, _nonzeros(jac)], ["z", "c"],
                                ["g", "jac_g_z"]).map(m)
        self._grad = ca.Function(f"{base}_grad", [z, c], [f, _nonzeros(grad)], ["z", "c"],
                                 ["f", "grad_f_z"]).map(m)
        self._hess = ca.Function(f"{base}_hess", [z, c, sigma, lam], [_nonzeros(hess)],
                                 ["z", "c", "sigma", "lam"], ["triu_hess_z_z"]).map(m)

    def values(self, z: ca.MX) -> tuple[ca.MX, ca.MX]:
        """(g, f) of the instances: (ng, M) and (1, M)."""
        return tuple(self._value(z, self._constants))

    def jacobian(self, z: ca.MX) -> tuple[ca.MX, ca.MX]:
        """(g, nonzeros): (ng, M) and the Jacobian nonzeros (nnz, M) of the instances."""
        return tuple(self._jac(z, self._constants))

    def gradient(self, z: ca.MX) -> tuple[ca.MX, ca.MX]:
        """(f, nonzeros): (1, M) and the objective-gradient nonzeros (nnz, M)."""
        return tuple(self._grad(z, self._constants))

    def hessian(self, z: ca.MX, sigma: ca.MX, lam: ca.MX) -> ca.MX:
        """(nnz, M): the upper-triangle Lagrangian-Hessian nonzeros of each instance."""
        return self._hess(z, self._constants, sigma, lam)


def _check_block(b: Block, n_w: int, n_g: int) -> None:
    fun, m = b.function, b.instances
    shapes = {"variables": (b.variables.shape, (fun.numel_in(0), m)),
              "constants": (b.constants.shape, (fun.numel_in(1), m)),
              "rows": (b.rows.shape, (fun.numel_out(0), m))}
    for what, (got, want) in shapes.items():
        if tuple(got) != want:
            raise OcpSpecError(f"block {fun.name()}: {what} of shape {got}: expected {want}")
    if fun.numel_out(1) != 1:
        raise OcpSpecError(f"block {fun.name()}: objective of {fun.numel_out(1)} entries: "
                           "expected a scalar")
    if b.variables.size and not (b.variables.min() >= 0 and b.variables.max() < n_w):
        raise OcpSpecError(f"block {fun.name()}: variable index outside 0..{n_w - 1}")
    if b.rows.size and not (b.rows.min() >= 0 and b.rows.max() < n_g):
        raise OcpSpecError(f"block {fun.name()}: constraint row outside 0..{n_g - 1}")
    for k in range(m):
        if np.unique(b.variables[:, k]).size != b.variables.shape[0]:
            raise OcpSpecError(f"block {fun.name()}: instance {k} reads an NLP variable "
                               "twice: expected distinct variables")


def _pattern(expr: ca.SX | ca.MX) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the structural nonzeros, in CasADi's (column-major) order."""
    rows, cols = expr.sparsity().get_triplet()
    return np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)


def _nonzeros(expr: ca.SX | ca.MX) -> ca.SX | ca.MX:
    """The nonzeros of ``expr`` as a dense column."""
    return ca.sparsity_cast(expr, ca.Sparsity.dense(expr.nnz(), 1))


def _cat(parts: Sequence[np.ndarray]) -> np.ndarray:
    return np.concatenate(parts) if parts else np.zeros(0, int)


def _scatter(nz: ca.MX, rows: np.ndarray, cols: np.ndarray, n_rows: int,
             n_cols: int) -> ca.MX:
    """The sparse (n_rows, n_cols) matrix with entries ``nz`` at ``(rows, cols)``.

    Entries at the same position are summed; a pattern without repeats is a single
    nonzero permutation.
    """
    key = cols.astype(np.int64) * max(n_rows, 1) + rows
    unique, where = np.unique(key, return_inverse=True)
    sp = ca.Sparsity.triplet(n_rows, n_cols, (unique % max(n_rows, 1)).tolist(),
                             (unique // max(n_rows, 1)).tolist())
    if unique.size == key.size:  # each target once: a permutation of the nonzeros
        order = np.empty(key.size, dtype=int)
        order[where] = np.arange(key.size)
        values = nz[order.tolist()] if key.size else ca.MX(0, 1)
    else:
        add = ca.DM(ca.Sparsity.triplet(unique.size, key.size, where.tolist(),
                                        list(range(key.size))), 1.0)
        values = ca.mtimes(add, nz)
    return ca.MX(sp, values) if unique.size else ca.MX(n_rows, n_cols)


__all__ = ["Block", "StructuredNlp"]
