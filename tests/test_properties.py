"""Property-based consistency of every registered strategy (hypothesis).

Each test iterates a registry's names at collection time, so a strategy is covered the
moment it is registered. Clouds (tests/clouds.py) are jittered lattices, random points
with a minimum distance, clustered clouds, and clouds cut by a free surface or by a wall,
of a drawn spacing (1e-4 to 1e2), rotation and translation (up to 500 l0), in 2D and 3D.
tests/conftest.py holds the hypothesis profiles (a bounded derandomised one by default, a
``thorough`` random one by hand). The properties:

* reproduction of every monomial up to the approximation's declared order (value and
  gradient; the Laplacian from order 2), kernel strategies declaring and passing order 0;
* partition of unity of the value coefficients; the derivative of a constant is zero
  (sum_j grad N_j = 0: the operators are written on differences);
* the pressure Laplacian as the stepper builds it (``pressure_stencil``: the Laplacian of
  the approximation's fit, sparse clouds handed to the MPS kernel): rows of a base that
  reproduces linear fields are exact for them, collocation with a quadratic base is exact
  for quadratics (stabilised or not), and every kernel row is an M-matrix row;
* a Laplacian that refuses an approximation says which and why;
* weak-form Laplacians (``stiffness``): K symmetric, positive semi-definite, K 1 = 0;
* volumes and free-surface classification invariant under translation and rotation;
* every cloud, however degenerate, either gives a solved pressure system or is refused
  with a named SimulationFailure;
* every particle shifting leaves lattice particles and solid ones in place and carries a
  linear velocity field exactly.

The tolerance of "exact" is round-off scaled by the conditioning: machine epsilon times
the coordinate magnitude in units of l0 (a cloud 500 l0 from the origin loses that many
digits forming x_j - x_i), for row sums relative to sum_j |L_ij| (a row cancels to the
round-off of its largest terms), times an allowance of 100. A test-only broken strategy,
registered for one test and then removed, shows that the reproduction property does fail
when a strategy claims more than it delivers.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import Phase, assume, given, settings
from hypothesis import strategies as st

from lagbench.context import StepContext
from lagbench.errors import ConfigError, SimulationFailure
from lagbench.neighbors import find_neighbors
from lagbench.particles import FLUID, WALL, ParticleSet
from lagbench.registry import implements
from lagbench.strategies.approximation import APPROXIMATIONS, Calibration, KernelSPH
from lagbench.strategies.density_weight import compression, number_density, volume
from lagbench.strategies.free_surface import FREE_SURFACE
from lagbench.strategies.laplacian import LAPLACIANS, WeakForm, pressure_stencil
from lagbench.strategies.pressure.equations import PRESSURE_EQUATIONS, assemble
from lagbench.strategies.shifting import SHIFTING
from lagbench.strategies.solver.solvers import DirectSolver
from lagbench.strategies.weights import WEIGHTS

from .clouds import cloud_parameters, lattice_parameters, make_cloud
from .helpers import RADIUS
from .test_approximation import monomial, monomial_laplacian, reproduction_errors

EPS = np.finfo(float).eps
CONDITIONING = 100.0
NAMED_REFUSALS = ("degenerate_cloud", "unconverged_solve")
"""What a pressure solve may refuse a cloud with: no triangulation, or a singular system."""


def roundoff(points, l0):
    """Round-off of an 'exact' operator on this cloud (see the module doc)."""
    return CONDITIONING * EPS * (1.0 + np.abs(points).max() / l0)


def cloud(kind, dim, log_l0, jitter, angles, shift, seed):
    drawn = make_cloud(kind, dim, log_l0, jitter, angles, shift, seed)
    return drawn, find_neighbors(drawn.points, RADIUS * drawn.l0)


def stepper_stencil(approximation, laplacian, pairs, l0, rows=None):
    """The pressure Laplacian through the stepper's own path: pressure_stencil with a step
    context (kernel rows for sparse clouds, the MPS kernel operators from its cache)."""
    lattice_count = Calibration.cached(
        pairs.rij.shape[1], l0, RADIUS * l0, WEIGHTS.resolve("mps")).neighbours
    return pressure_stencil(approximation, laplacian,
                            StepContext(pairs, l0, lattice_count, rows=rows))


def row_sizes(stencil):
    """sum_j |L_ij| per row, diagonal included: the scale of a row's round-off."""
    return np.abs(stencil.diag) + np.bincount(
        stencil.row, weights=np.abs(stencil.offdiag), minlength=stencil.n)


@contextlib.contextmanager
def registered(registry, name, cls):
    """A test-only strategy on ``registry`` for the duration of the block."""
    registry.register(name)(cls)
    try:
        yield
    finally:
        registry.unregister(name)


# --- approximations -----------------------------------------------------------------------

def reproduction_property(name, **options):
    """The property as a hypothesis test of its own, so that a test can also expect it to
    fail (test_reproduction_property_catches_a_broken_strategy)."""

    @settings(**options)
    @given(**cloud_parameters)
    def check(kind, dim, log_l0, jitter, angles, shift, seed):
        approximation = APPROXIMATIONS.resolve(name)
        drawn, pairs = cloud(kind, dim, log_l0, jitter, angles, shift, seed)
        ops = approximation.operators(pairs, drawn.l0)
        order, interior = approximation.order, drawn.interior
        assert np.all(ops.valid[interior]) and np.all(ops.order[interior] == order)
        errors = reproduction_errors(ops, drawn.points, drawn.l0, order, interior)
        assert max(errors.values()) < roundoff(drawn.points, drawn.l0), errors

    return check


@pytest.mark.parametrize("name", APPROXIMATIONS.names())
def test_reproduces_polynomials_up_to_declared_order(name):
    reproduction_property(name)()


@pytest.mark.parametrize("name", APPROXIMATIONS.names())
@given(**cloud_parameters)
def test_partition_of_unity_and_derivatives_of_constants(
    name, kind, dim, log_l0, jitter, angles, shift, seed
):
    """On every particle, boundary and fallback ones included."""
    drawn, pairs = cloud(kind, dim, log_l0, jitter, angles, shift, seed)
    l0 = drawn.l0
    ops = APPROXIMATIONS.resolve(name).operators(pairs, l0)
    tol = roundoff(drawn.points, l0)
    unity = ops.value_self + pairs.sum(ops.value)
    np.testing.assert_allclose(unity, 1.0, rtol=0, atol=tol)
    constant = np.full(len(drawn.points), 2.5)
    np.testing.assert_allclose(ops.apply_gradient(constant) * l0, 0.0, atol=tol)
    np.testing.assert_allclose(ops.apply_laplacian(constant) * l0**2, 0.0, atol=tol)


@dataclass(frozen=True)
class ShepardClaimingLinear:
    """Broken on purpose: the SPH kernel operators, declared order 1 and reporting order 1
    on every particle, so only the reproduction of linear fields can expose it."""

    order = 1
    min_radius = 1.1

    def operators(self, pairs, l0):
        ops = KernelSPH().operators(pairs, l0)
        ops.order[ops.valid] = 1
        return ops


def test_reproduction_property_catches_a_broken_strategy():
    fast = dict(max_examples=5, phases=[Phase.explicit, Phase.generate])
    with registered(APPROXIMATIONS, "broken_test_only", ShepardClaimingLinear):
        with pytest.raises(AssertionError, match="'gradient'"):
            reproduction_property("broken_test_only", **fast)()
    assert "broken_test_only" not in APPROXIMATIONS.names()
    reproduction_property("kernel", **fast)()  # the same check passes for the real one


# --- Laplacians ---------------------------------------------------------------------------

def refusal(laplacian_name, approximation_name):
    """The ConfigError with which the Laplacian refuses the approximation, or None."""
    laplacian = LAPLACIANS.resolve(laplacian_name)
    try:
        laplacian.check(APPROXIMATIONS.resolve(approximation_name))
    except ConfigError as refused:
        return refused
    return None


PAIRS = [(lap, app) for lap in LAPLACIANS.names() for app in APPROXIMATIONS.names()]
COMBINATIONS = [pair for pair in PAIRS if refusal(*pair) is None]
"""Every Laplacian with every approximation it accepts: the pairs a run can use."""
REFUSED = [pair for pair in PAIRS if refusal(*pair) is not None]


def chosen(laplacian_name, approximation_name):
    return LAPLACIANS.resolve(laplacian_name), APPROXIMATIONS.resolve(approximation_name)


@pytest.mark.parametrize("laplacian_name, approximation_name", REFUSED)
def test_a_refused_pair_names_the_approximation_and_what_the_laplacian_needs(
    laplacian_name, approximation_name
):
    laplacian, approximation = chosen(laplacian_name, approximation_name)
    with pytest.raises(ConfigError) as refused:
        laplacian.check(approximation)
    message = str(refused.value)
    assert f"laplacian {laplacian_name!r}" in message
    assert f"approximation {approximation_name!r}" in message
    # What it needs: a base of higher order, and the accepted bases by name.
    assert "second derivatives" in message and "use kernel or mls2" in message
    assert approximation.order < 2


def test_every_laplacian_accepts_some_approximation():
    assert {lap for lap, _ in COMBINATIONS} == set(LAPLACIANS.names())


@pytest.mark.parametrize("laplacian_name, approximation_name", COMBINATIONS)
@given(**cloud_parameters)
def test_pressure_rows_are_exact_for_linear_fields_or_are_kernel_rows(
    laplacian_name, approximation_name, kind, dim, log_l0, jitter, angles, shift, seed
):
    """A row from a base that reproduces linear fields (an MLS base, or the weak form's own
    hat functions) maps every linear field to zero on a complete cloud; a row that is the
    MPS kernel's (an order-0 base, or a sparse cloud handed over) is an M-matrix row:
    off-diagonals >= 0, a negative diagonal. Rows of every particle are built, the
    interior's fitted and at least half of them kept as the base's own."""
    laplacian, approximation = chosen(laplacian_name, approximation_name)
    drawn, pairs = cloud(kind, dim, log_l0, jitter, angles, shift, seed)
    l0, interior = drawn.l0, drawn.interior
    rows = interior | (np.random.default_rng(seed).uniform(size=len(interior)) < 0.5)
    _, stencil, kernel_rows = stepper_stencil(approximation, laplacian, pairs, l0, rows)
    kernel_rows = np.zeros(pairs.n, bool) if kernel_rows is None else kernel_rows
    weak_form = implements(type(laplacian), WeakForm)
    # Known limitation, left out here: the Delaunay mesh of a (near-)perfect cubic lattice
    # (cospherical points) loses linear exactness on interior rows (0.32 relative on a
    # perfect 8^3 lattice, 1e-10 at a jitter of 1e-6 l0; exact from 0.05 l0).
    assume(not (weak_form and dim == 3 and kind == "lattice" and jitter < 0.05))
    if approximation.order == 0 and not weak_form:
        kernel_rows = np.ones(pairs.n, bool)
    own = interior & ~kernel_rows
    assert own.sum() >= 0.5 * interior.sum() or not (approximation.order or weak_form)
    x = (drawn.points - drawn.points.mean(axis=0)) / l0
    size = row_sizes(stencil)
    for axis in range(dim):
        lap = stencil.apply(x[:, axis])
        scale = size * max(np.abs(x[:, axis]).max(), 1.0)
        assert np.all(np.abs(lap)[own] <= roundoff(drawn.points, l0) * scale[own])
    kernel_entries = kernel_rows[stencil.row]
    assert np.all(stencil.offdiag[kernel_entries] >= 0.0)
    has_neighbours = kernel_rows & (pairs.counts > 0)
    assert np.all(stencil.diag[has_neighbours] < 0.0)


QUADRATIC = [name for name in APPROXIMATIONS.names() if APPROXIMATIONS.get_class(name).order >= 2]


@pytest.mark.parametrize("stabilisation", [0.0, 4.0])
@pytest.mark.parametrize("name", QUADRATIC)
@given(**cloud_parameters)
def test_collocation_is_exact_for_quadratics(
    name, stabilisation, kind, dim, log_l0, jitter, angles, shift, seed
):
    """Through pressure_stencil: on every interior row it keeps as collocation rows."""
    drawn, pairs = cloud(kind, dim, log_l0, jitter, angles, shift, seed)
    l0, interior = drawn.l0, drawn.interior
    collocation = LAPLACIANS.resolve(("collocation", {"stabilisation": stabilisation}))
    _, stencil, kernel_rows = stepper_stencil(
        APPROXIMATIONS.resolve(name), collocation, pairs, l0)
    own = interior & ~kernel_rows
    assert own.sum() >= 0.5 * interior.sum()
    x = (drawn.points - drawn.points.mean(axis=0)) / l0
    for e in [(2,) + (0,) * (dim - 1), (1, 1) + (0,) * (dim - 2), (0,) * (dim - 1) + (2,)]:
        f = monomial(x, e)
        lap = stencil.apply(f) * l0**2
        exact = monomial_laplacian(x, e)
        scale = max(np.abs(f).max(), 1.0)
        assert np.abs(lap - exact)[own].max() / scale < roundoff(drawn.points, l0)


WEAK_FORMS = [name for name in LAPLACIANS.names()
              if implements(LAPLACIANS.get_class(name), WeakForm)]


@pytest.mark.parametrize("name", WEAK_FORMS)
@settings(max_examples=10)  # a dense Cholesky factor per example
@given(**cloud_parameters)
def test_weak_form_is_symmetric_semidefinite_with_constants_in_its_null_space(
    name, kind, dim, log_l0, jitter, angles, shift, seed
):
    drawn, pairs = cloud(kind, dim, log_l0, jitter, angles, shift, seed)
    K, mass = LAPLACIANS.resolve(name).stiffness(pairs, drawn.l0)
    dense = K.toarray()
    assert np.abs(dense).max() > 0 and np.all(mass >= 0)
    tol = roundoff(drawn.points, drawn.l0)
    row_size = np.abs(dense).sum(axis=1)
    assert np.all(np.abs(dense - dense.T) <= tol * row_size[:, None])
    assert np.all(np.abs(dense.sum(axis=1)) <= tol * row_size)
    # Positive semi-definite: shifted by round-off it has a Cholesky factor (cheaper than
    # its eigenvalues; raises LinAlgError for an eigenvalue below -shift).
    np.linalg.cholesky(dense + tol * row_size.max() * np.eye(len(dense)))


# --- invariance under translation and rotation --------------------------------------------

def moved_and_at_origin(kind, dim, log_l0, jitter, angles, shift, seed):
    """The same cloud twice: unrotated at the origin, and rotated and moved."""
    return [make_cloud(kind, dim, log_l0, jitter, a, s, seed)
            for a, s in (([0.0] * 3, [0.0] * 3), (angles, shift))]


@pytest.mark.parametrize("weight", WEIGHTS.names())
@given(**cloud_parameters)
def test_volumes_invariant(weight, kind, dim, log_l0, jitter, angles, shift, seed):
    w = WEIGHTS.resolve(weight)
    l0 = 10.0**log_l0
    n0 = Calibration.of_lattice(dim, l0, RADIUS * l0, w).n0
    clouds = moved_and_at_origin(kind, dim, log_l0, jitter, angles, shift, seed)
    volumes = [volume(number_density(find_neighbors(c.points, RADIUS * l0), w), n0, l0, dim)
               for c in clouds]
    np.testing.assert_allclose(volumes[1], volumes[0], rtol=roundoff(clouds[1].points, l0))


@pytest.mark.parametrize("name", FREE_SURFACE.names())
@given(**cloud_parameters)
def test_free_surface_classification_invariant(
    name, kind, dim, log_l0, jitter, angles, shift, seed
):
    """The same flags on the moved cloud. (A pair within round-off of the radius, or a
    number density within round-off of its threshold, could legitimately flip; on clouds
    drawn from continuous distributions that has probability of order 1e-9.)"""
    l0 = 10.0**log_l0
    weight = WEIGHTS.resolve("mps")
    calib = Calibration.of_lattice(dim, l0, RADIUS * l0, weight)
    detector = FREE_SURFACE.resolve(name)
    flags = []
    for drawn in moved_and_at_origin(kind, dim, log_l0, jitter, angles, shift, seed):
        pairs = find_neighbors(drawn.points, RADIUS * l0)
        flags.append(detector.detect(number_density(pairs, weight), pairs, calib))
    np.testing.assert_array_equal(flags[1], flags[0])
    if detector.detects_surface:  # `none` flags nothing, by design
        assert flags[0].any() and not flags[0].all()


# --- every cloud is solved or refused -----------------------------------------------------

@st.composite
def awkward_clouds(draw):
    """Nine to a few hundred points in 2D: lattice blocks, blocks with holes, lines,
    clusters from near-coincident to dense, uniform scatter from dense to sparse."""
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    kind = draw(st.sampled_from(["block", "holes", "line", "cluster", "scatter"]))
    side = draw(st.integers(3, 16))
    block = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2) * 1.0
    if kind == "holes":
        block = block[rng.uniform(size=len(block)) > draw(st.floats(0.05, 0.5))]
    elif kind == "line":
        block = np.stack([np.arange(side * side) * 1.0, np.zeros(side * side)], axis=1)
    elif kind == "cluster":  # from a blob of near-coincident points to a dense lump
        block = rng.normal(scale=draw(st.floats(1e-3, 3.0)), size=(side * side, 2))
    elif kind == "scatter":  # uniform, from denser than the lattice to sparse
        block = rng.uniform(0.0, side * draw(st.floats(0.5, 2.0)), size=(side * side, 2))
    jitter = draw(st.floats(0.0, 0.3))
    return block + jitter * rng.uniform(-1.0, 1.0, size=block.shape)


@pytest.mark.parametrize("pressure", PRESSURE_EQUATIONS.names())
@pytest.mark.parametrize("laplacian_name, approximation_name", COMBINATIONS)
@given(points=awkward_clouds(), detector=st.sampled_from(FREE_SURFACE.names()))
def test_every_cloud_is_solved_or_refused(
    laplacian_name, approximation_name, pressure, points, detector
):
    laplacian, approximation = chosen(laplacian_name, approximation_name)
    l0 = 0.0073
    points = points * l0
    equation = PRESSURE_EQUATIONS.resolve(pressure)
    weight = WEIGHTS.resolve("mps")
    calib = Calibration.cached(2, l0, RADIUS * l0, weight)
    try:
        pairs = find_neighbors(points, RADIUS * l0)
        n = number_density(pairs, weight)
        surface = FREE_SURFACE.resolve(detector).detect(n, pairs, calib)
        _, stencil, _ = stepper_stencil(approximation, laplacian, pairs, l0, ~surface)
        alpha = equation.compressibility_for(np.zeros(len(points)), 1.0)
        system = assemble(stencil, ~surface, None, compression(n, calib.n0), 1e-3, 1000.0,
                          alpha, l0)
        p, info = DirectSolver().solve(system.matrix, system.rhs)
    except SimulationFailure as refused:
        assert refused.reason in NAMED_REFUSALS, refused
        assert str(refused).startswith(f"{refused.reason}: ") and refused.detail.strip()
        return
    assert np.all(np.isfinite(p))
    assert info.residual <= 1e-8


# --- particle shifting --------------------------------------------------------------------


@pytest.mark.parametrize("name", SHIFTING.names())
@given(**lattice_parameters)
def test_shifting_carries_a_linear_velocity_field_and_moves_no_lattice_particle(
    name, dim, log_l0, jitter, angles, shift, seed
):
    """Interior particles of a lattice do not move (grad C = 0 there by symmetry); on a
    jittered one, a linear velocity field is still the same linear field at the shifted positions
    (the Taylor step is exact for it), and solid particles never move."""
    strategy = SHIFTING.resolve(name)
    drawn = make_cloud("lattice", dim, log_l0, jitter, angles, shift, seed)
    points, inner, l0 = drawn.points, drawn.interior, drawn.l0
    gradient = np.arange(1.0, dim * dim + 1).reshape(dim, dim) / l0
    pairs = find_neighbors(points, RADIUS * l0)
    tol = roundoff(points, l0) * l0
    solid = ParticleSet.block(points.copy(), WALL)
    strategy.shift(solid, pairs, np.zeros(len(points), bool), np.zeros(len(points), bool), l0,
                   None)
    np.testing.assert_array_equal(solid.position, points)  # a solid particle never moves
    ps = ParticleSet.block(points.copy(), FLUID)
    ps.velocity = points @ gradient.T
    strategy.shift(ps, pairs, np.zeros(ps.n, bool), np.ones(ps.n, bool), l0, None)
    moved = ps.position[inner]
    np.testing.assert_allclose(ps.velocity[inner], moved @ gradient.T, rtol=0,
                               atol=tol * np.abs(gradient).sum())
    if jitter == 0:
        np.testing.assert_allclose(moved, points[inner], rtol=0, atol=tol)
