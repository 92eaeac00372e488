"""Galerkin pressure Laplacian with a linear base on a background triangulation.

The paper's Section 7: "using some Galerkin weighted residual method, the base functions
may be first order polynomials". The weak form of -lap p = f with test functions N_a,

    sum_b K_ab p_b = sum_b M_ab f_b,     K_ab = int grad N_a . grad N_b dOmega,

is discretised with the linear (P1) hat functions of a Delaunay triangulation of the
particles (tetrahedra in 3D), integrated exactly per simplex, and the lumped mass
M_aa = V_a = sum_{e ni a} |e| / (d + 1). This is the route the same authors took later in
the Particle Finite Element Method (Idelsohn, Oñate & Del Pin 2004), rather than nodal
integration K = G^T V G with a least-squares gradient G. Why:

* Linear patch test, exactly, on every cloud. P1 reproduces linear fields and is
  integrated exactly, so (K p_lin)_a = 0 for every node a inside the mesh. Nodal
  integration passes it only where sum_i V_i grad N_a(x_i) = 0 (the integration constraint
  of Chen et al. 2001), which MLS gradients with particle volumes do not satisfy on a
  jittered or one-sided cloud, and it has zero-energy modes that need a stabilisation.
* No spurious modes: K is the stiffness of a conforming element, positive definite once
  one node is Dirichlet.
* In 2D, Delaunay means the two angles opposite an interior edge sum to at most pi, which
  is exactly the condition for K_ab <= 0: an M-matrix, with the discrete maximum principle
  that the collocation stencil lacks.
* Symmetric positive semi-definite by construction, constants in its null space (the
  gradients of the hat functions of a simplex sum to zero), so CG with smoothed-aggregation
  AMG applies.

The air is not part of the domain: simplices whose circumradius exceeds
``max_circumradius`` l0 are removed (an alpha shape, as PFEM does), so a jet or a splash
is not bridged to the bulk across more than one missing row of particles (a 1.9 l0 gap
has circumradius 1.07 l0 and stays, as the 2.1 l0 kernel cloud couples across it too).
A node left without a simplex has no row; the pressure system treats it as an isolated
particle (p = 0, see pressure._without_floating_islands).

In a periodic box (the Taylor-Green vortex) the cloud is triangulated together with its
images within ``PERIODIC_MARGIN`` circumradii of the box, and each simplex of the torus is
kept once, as the image whose centroid lies in the box; its nodes are the particles the
images came from. The masses then tile the box, and the Poisson problem on the torus
converges at second order on clouds jittered by 0.2 l0 (tests/test_galerkin.py).

Degenerate 3D input (five or more cospherical points, e.g. a perfect cubic lattice): qhull
splits each cube on its own and stitches neighbours with zero-volume tetrahedra; these,
and the near-flat slivers of a nearly perfect lattice (``min_quality``), are dropped, so
the mesh is not conforming across those faces and the patch test holds only to ~1e-3
there. 2D squares share edges, not faces, so a perfect 2D lattice is exact, and so is a
3D cloud in general position (jitter 0.05 l0 or more: tests/test_galerkin.py).

In the stencil form lap p_a = -(1/V_a) sum_b K_ab p_b; ``row_scale`` = V_a tells the
assembly to multiply those rows (and their right-hand sides) by V_a, which gives back the
symmetric weak form (dt^2/rho) K + alpha M.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np
import scipy.sparse as sp

from ...errors import ConfigError, FailureReason, SimulationFailure
from ...neighbors import NeighborList
from .base import LAPLACIANS, Stencil


@dataclass
class Mesh:
    """Simplices (node indices into the particle set) with their volumes and the
    gradients of their hat functions, shape (elements, d + 1, d)."""

    simplices: np.ndarray
    volume: np.ndarray
    grads: np.ndarray


@LAPLACIANS.register("galerkin")
@dataclass(frozen=True)
class GalerkinP1:
    """P1 Galerkin Laplacian on the Delaunay triangulation of the cloud (module docstring).

    Parameters
    ----------
    max_circumradius : float
        In l0: simplices with a larger circumradius are air and are removed. A perfect square
        lattice has 0.71 l0, and a lattice jittered by up to +-0.25 l0 stays below 1 l0 in the
        bulk, so 1.3 removes no bulk simplex.
    min_quality : float
        Simplices flatter than this (volume / longest edge^d, times d!) are dropped: the 3D
        Delaunay meshes of near-lattice clouds hold slivers of vanishing quality.

    References
    ----------
    .. [1] Idelsohn, S. R., Oñate, E. & Del Pin, F. (2004). The particle finite element method: a
       powerful tool to solve incompressible flows with free-surfaces and breaking waves.
       International Journal for Numerical Methods in Engineering 61, 964-989.
    .. [2] Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
       surface incompressible inviscid fluid flows. Computer Methods in Applied Mechanics and
       Engineering 191, 583-593.
    """

    max_circumradius: float = 1.3

    min_quality: float = 1e-8

    def __post_init__(self) -> None:
        if not 0 <= self.min_quality < 1:
            raise ConfigError(f"galerkin min_quality must lie in [0, 1), got {self.min_quality}")
        if not self.max_circumradius > 0:
            raise ConfigError(
                f"galerkin max_circumradius must be > 0 (in l0), got {self.max_circumradius}"
            )

    rowwise = False
    """Its rows come from a triangulation of the whole cloud, not from per-row fits."""
    periodic = True
    """In a periodic box the cloud is triangulated with its images (``periodic_images``)."""

    def check(self, approximation) -> None:
        """Any approximation: the Laplacian's own base is the linear hat functions; the
        approximation still gives the operators of the source and the fallback counts."""

    def kernel_rows(self, cloud: NeighborList, lattice_count: int, forced, l0: float) -> None:
        """None: every row is a Galerkin row. Kernel rows (the walls' or a sparse cloud's)
        would break the symmetry that CG needs; they stand in for collocation rows without
        a maximum principle, and interior Galerkin rows in 2D are M-matrix rows already
        (only edges on the mesh boundary can have an obtuse opposite angle)."""
        return None

    def mesh(self, pairs: NeighborList, l0: float) -> Mesh:
        """The triangulation of every particle of the cloud, without its air simplices."""
        position = _positions(pairs)
        dim = position.shape[1]
        nodes = np.flatnonzero(np.bincount(pairs.i, minlength=pairs.n)
                               + np.bincount(pairs.j, minlength=pairs.n))
        if len(nodes) <= dim:
            return Mesh(np.zeros((0, dim + 1), int), np.zeros(0), np.zeros((0, dim + 1, dim)))
        from scipy.spatial import Delaunay, QhullError  # here: it slows every start-up

        points, owner = position[nodes], nodes
        if pairs.box is not None:
            points, owner = periodic_images(points, nodes, pairs.box,
                                            PERIODIC_MARGIN * self.max_circumradius * l0)
        try:
            local = Delaunay(points).simplices
        except QhullError as exc:  # all points on a line (plane in 3D)
            raise SimulationFailure(
                FailureReason.DEGENERATE_CLOUD,
                f"galerkin: the cloud has no triangulation ({exc})",
            ) from None
        x = points[local]
        if pairs.box is not None:
            # Each simplex of the torus once: the image whose centroid lies in the box.
            centroid = x.mean(axis=1)
            inside = np.all((centroid >= 0) & (centroid < pairs.box), axis=1)
            local, x = local[inside], x[inside]
        simplices = owner[local]
        edges = x[:, 1:] - x[:, :1]  # rows e_k = x_k - x_0
        det = np.linalg.det(edges)
        # Quality: volume over that of a simplex with the longest edge on every axis. A
        # sliver's stiffness grows like 1 / quality and would swamp the whole system.
        longest = np.sqrt(((x[:, :, None] - x[:, None, :]) ** 2).sum(axis=-1)).max(axis=(1, 2))
        flat = np.abs(det) <= self.min_quality * np.maximum(longest, np.finfo(float).tiny) ** dim
        safe = np.where(flat[:, None, None], np.eye(dim), edges)
        # circumcentre c (relative to x_0) solves 2 e_k . c = |e_k|^2
        centre = np.linalg.solve(safe, 0.5 * (safe**2).sum(axis=2)[..., None])[..., 0]
        radius = np.sqrt((centre**2).sum(axis=1))
        keep = ~flat & (radius < self.max_circumradius * l0)
        # lambda = E^-T (x - x_0): grad lambda_k is column k of E^-1, grad lambda_0 = -sum.
        inverse = np.linalg.inv(safe[keep])
        grads = np.swapaxes(inverse, 1, 2)
        grads = np.concatenate([-grads.sum(axis=1, keepdims=True), grads], axis=1)
        return Mesh(simplices[keep], np.abs(det[keep]) / factorial(dim), grads)

    def stiffness(self, pairs: NeighborList, l0: float) -> tuple[sp.csr_matrix, np.ndarray]:
        """K_ab = int grad N_a . grad N_b (n x n, symmetric) and the lumped masses V_a."""
        mesh = self.mesh(pairs, l0)
        k = mesh.simplices.shape[1]
        local = mesh.volume[:, None, None] * np.einsum("ead,ebd->eab", mesh.grads, mesh.grads)
        rows = np.repeat(mesh.simplices, k, axis=1).ravel()
        cols = np.tile(mesh.simplices, (1, k)).ravel()
        K = sp.csr_matrix((local.ravel(), (rows, cols)), shape=(pairs.n, pairs.n))
        mass = np.bincount(mesh.simplices.ravel(), weights=np.repeat(mesh.volume / k, k),
                           minlength=pairs.n)
        return K, mass

    def stencil(self, ops, l0: float) -> Stencil:
        K, mass = self.stiffness(ops.pairs, l0)
        has = mass > 0
        volume = np.where(has, mass, 1.0)
        coo = K.tocoo()
        off = coo.row != coo.col
        row, col = coo.row[off], coo.col[off]
        return Stencil(
            n=K.shape[0],
            row=row,
            col=col,
            offdiag=-coo.data[off] / volume[row],
            diag=-K.diagonal() / volume,
            row_scale=volume,
        )


PERIODIC_MARGIN = 3.0
"""The images of a periodic cloud reach this many times the largest kept circumradius
beyond the box: a simplex of the box's first layer has its vertices within two
circumradii of it, and the margin beyond keeps the triangulation there that of the torus."""


def periodic_images(points: np.ndarray, owner: np.ndarray, box: np.ndarray,
                    margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The points of a periodic box with their images within ``margin`` beyond it, and the
    index each came from (``owner`` of the original). The points lie in [0, box)."""
    dim = points.shape[1]
    shifts = np.stack(np.meshgrid(*([(-1, 0, 1)] * dim), indexing="ij"), -1).reshape(-1, dim)
    shifts = shifts[np.argsort(np.abs(shifts).sum(axis=1), kind="stable")]  # (0, 0) first
    images, owners = [], []
    for shift in shifts:
        moved = points + shift * box
        near = np.all((moved >= -margin) & (moved < box + margin), axis=1)
        images.append(moved[near])
        owners.append(owner[near])
    return np.concatenate(images), np.concatenate(owners)


def _positions(pairs: NeighborList) -> np.ndarray:
    if pairs.position is None:
        raise ConfigError("laplacian 'galerkin' needs a pair list that keeps its positions")
    position = pairs.position
    if pairs.box is None and len(pairs.i) and not np.allclose(
        position[pairs.j] - position[pairs.i], pairs.rij, rtol=0, atol=1e-9 * pairs.radius
    ):
        raise ConfigError("laplacian 'galerkin': the pair list's rij are not its positions' "
                          "differences (a periodic box without its lengths)")
    return position
