"""Weighted least-squares approximations with a linear or quadratic base (Oñate et al. 1996).

Around each star point x_i the field is fitted by a polynomial in the centred, scaled
coordinate xi = (x - x_i) / h (h = the weighting radius), minimising

    J_i = sum_j w(|x_j - x_i|) (f_j - P(xi_j)^T a)^2        (paper eqs. 25-28)

over the cloud of i (its neighbours and itself). Then a = A_i^{-1} B_i f with the moment
matrix A_i = sum_j w_ij P_j P_j^T, and every operator is a row D P(0)^T A_i^{-1} B_i: the
value uses P(0), the gradient dP/dx(0) / h, the Laplacian sum_k d2P/dx_k2(0) / h^2. The
weight is centred at the star point and frozen while differentiating (the "weighted least
squares" of Oñate et al.; derivatives of the polynomial, not of the weight). Centring and
scaling keep A_i of order one whatever l0 is.

``moving=true`` is the moving least squares of Lancaster & Salkauskas (1981): the weight
moves with the evaluation point, w_j(x) = w(|x_j - x|), and the operators are the exact
derivatives of the shape functions N_j(x) = p(x)^T A(x)^-1 w_j(x) p_j at x = x_i. With
gamma = A^-1 p (so N_j = w_j gamma . p_j) and A gamma = p differentiated,

    d_k gamma = A^-1 (d_k p - d_k A gamma)
    lap gamma = A^-1 (lap p - lap A gamma - 2 sum_k d_k A d_k gamma)
    d_k N_j   = d_k w_j gamma.p_j + w_j d_k gamma.p_j
    lap N_j   = lap w_j gamma.p_j + 2 grad w_j . grad gamma.p_j + w_j lap gamma.p_j

with grad w_j = -w'(r) r_ij / r and lap w_j = w''(r) + (d - 1) w'(r) / r (d w''(0) at the
star point). Both variants reproduce the polynomials of the base exactly; they differ on
every other field, and the moving one needs a weight with two derivatives.

A cloud too small or too flat for the base (fewer points than monomials, or a moment
matrix whose reciprocal condition number in the 1-norm, 1 / (|A|_1 |A^-1|_1), the quantity
LAPACK's xGECON estimates, is below ``rcond``) falls back to the next lower order; the
count of such particles is reported by the stepper.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import numpy as np

from ...compiled.least_squares import fit_clouds, monomial_table
from ...errors import ConfigError
from ...neighbors import NeighborList
from ..weights import WEIGHTS, Weight, Weighted, WendlandWeight
from .base import APPROXIMATIONS
from .operators import Operators


@cache
def exponents(dim: int, order: int) -> tuple[tuple[int, ...], ...]:
    """Monomial exponents of total degree <= order: constant, linear, then quadratic."""
    out = []
    for degree in range(order + 1):
        for combo in itertools.combinations_with_replacement(range(dim), degree):
            out.append(tuple(combo.count(axis) for axis in range(dim)))
    return tuple(out)


def monomials(xi: np.ndarray, order: int) -> np.ndarray:
    """P(xi) for every row of xi, columns in the order of ``exponents``."""
    xi = np.ascontiguousarray(xi, dtype=float)
    return monomial_table(xi, monomial_recipe(xi.shape[1], order))


@cache
def monomial_recipe(dim: int, order: int) -> np.ndarray:
    """Row a = (b, k): monomial a is monomial b times coordinate k, in the order of
    ``exponents`` (row 0, the constant, is unused), the form the compiled loops read."""
    exps = exponents(dim, order)
    recipe = np.zeros((len(exps), 2), dtype=np.int64)
    for a, e in enumerate(exps[1:], start=1):
        axis = max(k for k in range(dim) if e[k] > 0)  # the last factor of the product
        lower = tuple(c - (k == axis) for k, c in enumerate(e))
        recipe[a] = exps.index(lower), axis
    return recipe


def derivative_targets(dim: int, order: int, h: float) -> np.ndarray:
    """Columns: D P(0) for value, d/dx_k (k < dim) and, for order 2, the Laplacian."""
    exps = exponents(dim, order)
    m = len(exps)
    cols = 1 + dim + (1 if order >= 2 else 0)
    t = np.zeros((m, cols))
    t[0, 0] = 1.0
    for row, e in enumerate(exps):
        if sum(e) == 1:
            t[row, 1 + e.index(1)] = 1.0 / h
        if order >= 2 and sum(e) == 2 and max(e) == 2:
            t[row, 1 + dim] = 2.0 / h**2
    return t


@dataclass(frozen=True)
class LeastSquares(Weighted):
    """Base of ``mls1`` and ``mls2``: weighted least squares of a given order."""

    weight: Weight = WendlandWeight()
    rcond: float = 1e-8
    moving: bool = False
    """False: the weight frozen at the star point (weighted least squares); True: moving
    least squares, derivatives of the weight included (module docstring)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.moving and not self.weight.smooth:
            smooth = [n for n in WEIGHTS.names() if WEIGHTS.get_class(n).smooth]
            raise ConfigError(
                f"moving least squares needs a weight with two derivatives; {self.weight.name!r} "
                f"has none (accepted: {', '.join(smooth)})"
            )
    order = 1
    min_radius = 1.1

    def operators(self, pairs: NeighborList, l0: float) -> Operators:
        return least_squares_operators(
            pairs, self.order, self.weight, self.rcond, self.moving
        )


@APPROXIMATIONS.register("mls1")
@dataclass(frozen=True)
class LinearLeastSquares(LeastSquares):
    """Weighted least squares on the linear base [1, x, y]: reproduces linear fields, no
    second derivatives.

    Parameters
    ----------
    weight : Weight
        The weighting function (Wendland); a spec is resolved when the strategy is built.
    rcond : float
        Clouds whose moment matrix has a smaller reciprocal condition number fall back to
        the next lower order.
    moving : bool
        False: the weight frozen at the star point (weighted least squares); True: moving
        least squares, derivatives of the weight included (module docstring).

    References
    ----------
    .. [1] Oñate, E., Idelsohn, S., Zienkiewicz, O. C. & Taylor, R. L. (1996). A finite point
       method in computational mechanics. Applications to convective transport and fluid flow.
       International Journal for Numerical Methods in Engineering 39, 3839-3866.
    .. [2] Lancaster, P. & Salkauskas, K. (1981). Surfaces generated by moving least squares
       methods. Mathematics of Computation 37, 141-158.
    .. [3] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    order = 1
    min_radius = 1.1


@APPROXIMATIONS.register("mls2")
@dataclass(frozen=True)
class QuadraticLeastSquares(LeastSquares):
    """Weighted least squares on the quadratic base [1, x, y, x^2, xy, y^2]: reproduces
    quadratics, so the collocated Laplacian is exact for them. A lattice cloud must hold the
    diagonal neighbours.

    Parameters
    ----------
    weight : Weight
        The weighting function (Wendland); a spec is resolved when the strategy is built.
    rcond : float
        Clouds whose moment matrix has a smaller reciprocal condition number fall back to
        the next lower order.
    moving : bool
        False: the weight frozen at the star point (weighted least squares); True: moving
        least squares, derivatives of the weight included (module docstring).

    References
    ----------
    .. [1] Oñate, E., Idelsohn, S., Zienkiewicz, O. C. & Taylor, R. L. (1996). A finite point
       method in computational mechanics. Applications to convective transport and fluid flow.
       International Journal for Numerical Methods in Engineering 39, 3839-3866.
    .. [2] Lancaster, P. & Salkauskas, K. (1981). Surfaces generated by moving least squares
       methods. Mathematics of Computation 37, 141-158.
    .. [3] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    order = 2
    min_radius = 1.5


def least_squares_operators(
    pairs: NeighborList, order: int, weight, rcond: float, moving: bool = False
) -> Operators:
    h = pairs.radius
    ops = _fit(pairs, order, weight, rcond, moving)
    lower = order - 1
    while lower >= 1 and not ops.valid.all():
        # Only the particles whose cloud failed are refitted at the lower order.
        failed = (ops.order < 0) & (pairs.counts > 0)
        if not failed.any():
            break
        fallback = _fit(pairs.subset(failed[pairs.i]), lower, weight, rcond, moving)
        _substitute(ops, fallback, failed & fallback.valid)
        lower -= 1
    if not ops.valid.all():
        # No linear fit either: a Shepard average, and no derivatives. Most such rows are
        # the particles outside the caller's pairs, with no cloud: their average is the
        # particle's own value (w0 / w0), and they need no weights.
        bad = ops.order < 0
        bad_pair = bad[pairs.i]
        total = np.full(pairs.n, weight.self_weight(h))
        if bad_pair.any():
            # Only the bad rows' pairs are weighed: a handful among all of them.
            rows = pairs.subset(bad_pair)
            w = weight(rows.dist, h)
            total += rows.sum(w)
            ops.value[bad_pair] = w / total[rows.i]
            ops.grad[bad_pair] = 0.0
            ops.lap[bad_pair] = 0.0
        ops.value_self[bad] = weight.self_weight(h) / total[bad]
    return ops


def _fit(pairs: NeighborList, order: int, weight, rcond: float, moving: bool) -> Operators:
    dim, h = pairs.rij.shape[1], pairs.radius
    w = weight(pairs.dist, h)
    targets = derivative_targets(dim, order, h)
    # Only clouds with enough points for the base are factorised: a caller that needs a
    # few rows passes only their pairs, and the rest cost nothing.
    valid, value_self, value, grad, lap, inverse = fit_clouds(
        pairs.indptr, pairs.rij, w, h, weight.self_weight(h), monomial_recipe(dim, order),
        targets, rcond, moving,
    )
    if moving:
        P = monomials(pairs.rij / h, order)
        coef = _moving_coefficients(pairs, P, w, inverse, targets, weight, order)
        value, grad = coef[:, 0], np.ascontiguousarray(coef[:, 1 : 1 + dim])
        lap = np.ascontiguousarray(coef[:, 1 + dim]) if order >= 2 else np.zeros(len(w))
    return Operators(
        pairs=pairs,
        value=value,
        value_self=value_self,
        grad=grad,
        lap=lap,
        valid=valid,
        order=np.where(valid, order, -1).astype(np.int8),
    )


def _moving_coefficients(pairs, P, w, inverse, targets, weight, order) -> np.ndarray:
    """Columns value, d/dx_k, Laplacian of the moving least-squares shape functions of every
    pair (module docstring), from the inverse moment matrices of the fixed fit."""
    n, dim, h = pairs.n, pairs.rij.shape[1], pairs.radius
    i, m = pairs.i, P.shape[1]
    slope = weight.derivative(pairs.dist, h)
    curve = weight.second_derivative(pairs.dist, h)
    at_zero = float(weight.second_derivative(np.zeros(1), h)[0])
    # w'(r) / r, with its limit w''(0) for coincident points (smooth weights: w'(0) = 0).
    slope_over_r = np.divide(slope, pairs.dist, out=np.full_like(slope, at_zero),
                             where=pairs.dist > 0)
    grad_w = -slope_over_r[:, None] * pairs.rij
    outer = (P[:, :, None] * P[:, None, :]).reshape(len(w), m * m)
    dA = pairs.sum((grad_w[:, :, None] * outer[:, None, :]).reshape(len(w), -1))
    dA = dA.reshape(n, dim, m, m)
    gamma = inverse[:, :, 0]
    rhs = targets[:, 1 : 1 + dim].T[None] - np.einsum("nkab,nb->nka", dA, gamma)
    dgamma = np.einsum("nab,nkb->nka", inverse, rhs)
    gamma_p = np.einsum("pm,pm->p", gamma[i], P)
    dgamma_p = np.einsum("pkm,pm->pk", dgamma[i], P)
    value = w * gamma_p
    grad = grad_w * gamma_p[:, None] + w[:, None] * dgamma_p
    lap = np.zeros(len(w))
    if order >= 2:
        lap_w = curve + (dim - 1) * slope_over_r
        lap_A = pairs.sum(lap_w[:, None] * outer).reshape(n, m, m)
        lap_A[:, 0, 0] += dim * at_zero  # the star point's own weight moves too
        rhs = (
            targets[:, 1 + dim][None]
            - np.einsum("nab,nb->na", lap_A, gamma)
            - 2.0 * np.einsum("nkab,nkb->na", dA, dgamma)
        )
        lap_gamma = np.einsum("nab,nb->na", inverse, rhs)
        lap = (
            lap_w * gamma_p
            + 2.0 * np.einsum("pk,pk->p", grad_w, dgamma_p)
            + w * np.einsum("pm,pm->p", lap_gamma[i], P)
        )
    return np.column_stack([value, grad, lap] if order >= 2 else [value, grad])


def _substitute(ops: Operators, other: Operators, rows: np.ndarray) -> None:
    """Copy the operators of ``rows`` from ``other``, fitted on a subset of the same sorted
    pairs that holds every pair of those rows."""
    pair_rows = rows[ops.pairs.i]
    other_rows = rows[other.pairs.i]
    ops.value[pair_rows] = other.value[other_rows]
    ops.value_self[rows] = other.value_self[rows]
    ops.grad[pair_rows] = other.grad[other_rows]
    ops.lap[pair_rows] = other.lap[other_rows]
    ops.order[rows] = other.order[rows]
