"""Pressure Laplacians: ``collocation`` (strong form) and ``galerkin`` (weak form, P1 on a
Delaunay triangulation), registered on :data:`LAPLACIANS`; :func:`pressure_stencil` builds a
step's rows (see base.py)."""

from .base import LAPLACIANS, Laplacian, Stencil, WeakForm, merge_rows, pressure_stencil
from .collocation import PointCollocation
from .galerkin import GalerkinP1, Mesh
from .moment import MomentCollocation, moment_ratio

__all__ = [
    "LAPLACIANS", "GalerkinP1", "Laplacian", "Mesh", "MomentCollocation", "PointCollocation",
    "Stencil", "WeakForm", "merge_rows", "moment_ratio", "pressure_stencil",
]
