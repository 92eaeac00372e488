"""Free-surface detection by the number-density ratio (paper eq. 40, read as n* < beta n0)."""

from __future__ import annotations

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.errors import ConfigError
from lagbench.methods import METHODS
from lagbench.neighbors import find_neighbors
from lagbench.particles import FLUID
from lagbench.simulation import build_stepper
from lagbench.strategies.density_weight import number_density
from lagbench.strategies.free_surface import FREE_SURFACE, BetaNumberDensity
from lagbench.strategies.weights import WEIGHTS

from .helpers import L0, RADIUS, beta_surface, jittered_lattice

SIDE = 20
BETAS = [0.90, 0.95, 0.97]


def detect(points, beta):
    return beta_surface(find_neighbors(points, RADIUS * L0), WEIGHTS.resolve("mps"), beta)


@pytest.fixture
def block():
    """A 20 x 20 lattice block and the lattice index (row, column) of each particle."""
    points = jittered_lattice((SIDE, SIDE), L0)
    return points, np.rint(points / L0).astype(int)


def ring_distance(index):
    """Lattice rows between a particle and the outside of the block (0: the outer row)."""
    return np.minimum(index, SIDE - 1 - index).min(axis=1)


@pytest.mark.parametrize("beta", BETAS)
def test_bulk_never_flagged(block, beta):
    points, index = block
    surface = detect(points, beta)
    # A particle two rows in holds its complete 2.1 l0 cloud: n = n0 exactly.
    assert not surface[ring_distance(index) >= 2].any()


@pytest.mark.parametrize("beta", BETAS)
def test_every_outer_row_particle_flagged(block, beta):
    points, index = block
    surface = detect(points, beta)
    outer = ring_distance(index) == 0
    assert outer.sum() == 4 * (SIDE - 1)
    assert surface[outer].all()


@pytest.mark.parametrize("beta", BETAS)
def test_exactly_the_outer_row_is_flagged(block, beta):
    """The second row misses only the weak (0, +-2 l0) neighbours: n = 0.99 n0, kept."""
    points, index = block
    np.testing.assert_array_equal(detect(points, beta), ring_distance(index) == 0)


@pytest.mark.parametrize("angle", [0.3, np.pi / 4, 2.0])
@pytest.mark.parametrize("shift", [(0.0, 0.0), (12.3, -4.56), (-1e3, 1e3)])
def test_invariant_under_rotation_and_translation(block, angle, shift):
    points, _ = block
    c, s = np.cos(angle), np.sin(angle)
    moved = points @ np.array([[c, -s], [s, c]]).T + np.array(shift)
    for beta in BETAS:
        np.testing.assert_array_equal(detect(moved, beta), detect(points, beta))


def test_three_dimensional_block():
    points = jittered_lattice((8, 8, 8), L0)
    index = np.rint(points / L0).astype(int)
    depth = np.minimum(index, 7 - index).min(axis=1)
    surface = detect(points, 0.95)
    assert surface[depth == 0].all()
    assert not surface[depth >= 2].any()


@pytest.mark.parametrize("beta", [0.0, 1.0, -0.5, 1.5])
def test_beta_outside_unit_interval_refused(beta):
    with pytest.raises(ConfigError, match="beta"):
        BetaNumberDensity(beta=beta)
    with pytest.raises(ConfigError, match="between 0 and 1"):
        FREE_SURFACE.resolve(f"beta:beta={beta}")
    with pytest.raises(ConfigError, match="beta"):
        build_config("dam_break", {"beta": beta})


def test_config_beta_reaches_the_detector():
    config = build_config("dam_break", {"beta": "0.9"})
    assert config.strategy("free_surface").beta == 0.9


def test_min_neighbours_flags_a_close_pair():
    """Two particles 0.1 l0 apart: the MPS weight makes n = 20 > n0, so the pure beta test
    keeps them; the neighbour-count criterion flags them."""
    pair = np.array([[0.0, 0.0], [0.1 * L0, 0.0]])
    pairs = find_neighbors(pair, RADIUS * L0)
    weight = WEIGHTS.resolve("mps")
    assert not beta_surface(pairs, weight).any()
    assert beta_surface(pairs, weight, min_neighbours=0.5).all()


@pytest.mark.parametrize("fraction", [-0.1, 1.5])
def test_min_neighbours_outside_unit_interval_refused(fraction):
    with pytest.raises(ConfigError, match="min_neighbours"):
        BetaNumberDensity(min_neighbours=fraction)


# --- every registered detector ------------------------------------------------------------

def detect_with(name, points):
    """Run the free-surface detector ``name`` (default parameters) on a lattice block."""
    from lagbench.strategies.approximation import Calibration
    from lagbench.strategies.density_weight import number_density

    weight = WEIGHTS.resolve("mps")
    pairs = find_neighbors(points, RADIUS * L0)
    calib = Calibration.of_lattice(points.shape[1], L0, RADIUS * L0, weight)
    return FREE_SURFACE.resolve(name).detect(number_density(pairs, weight), pairs, calib)


DETECTORS = [
    name for name in FREE_SURFACE.names()
    if FREE_SURFACE.get_class(name).detects_surface
]


@pytest.mark.parametrize("name", DETECTORS)
@pytest.mark.parametrize("dim", [2, 3], ids=["2d", "3d"])
def test_every_detector_flags_exactly_the_outer_row(name, dim):
    side = SIDE if dim == 2 else 8
    points = jittered_lattice((side,) * dim, L0)
    index = np.rint(points / L0).astype(int)
    depth = np.minimum(index, side - 1 - index).min(axis=1)
    np.testing.assert_array_equal(detect_with(name, points), depth == 0)


def test_none_flags_nothing():
    points = jittered_lattice((SIDE, SIDE), L0)
    assert not detect_with("none", points).any()


def test_neighbour_count_flags_a_close_pair():
    """The pair that fools the pure beta test (test_min_neighbours_flags_a_close_pair)."""
    pair = np.array([[0.0, 0.0], [0.1 * L0, 0.0]])
    assert detect_with("neighbours", pair).all()


def test_divergence_is_d_on_a_full_cloud():
    from lagbench.strategies.free_surface import DivergenceOfPosition

    points = jittered_lattice((12, 12, 12), L0)
    pairs = find_neighbors(points, RADIUS * L0)
    div = DivergenceOfPosition().divergence(pairs, L0)
    interior = np.all((points > 2.5 * L0) & (points < 8.5 * L0), axis=1)
    np.testing.assert_allclose(div[interior], 3.0, rtol=1e-12)


@pytest.mark.parametrize(
    "spec", ["neighbours:fraction=0", "neighbours:fraction=1.2", "divergence:threshold=1",
             "divergence:threshold=-0.5", "divergence:weight=nope"]
)
def test_detector_parameters_refused(spec):
    with pytest.raises(ConfigError, match="fraction|unknown weight"):
        FREE_SURFACE.resolve(spec)


# The presets whose beta = 0.95 belongs to the paper's radius 2.1 l0, not to their own
# (lagbench/methods.py, sph_viscous_mach): at 3.0-3.1 l0 a surface at rest's second row has
# n = 0.92-0.93 n0 and is flagged too.
FLAGS_TWO_ROWS = {"sph_shifted", "sph_viscous", "divergence_quartic"}


def tank_at_rest(name):
    """The hydrostatic tank as built with preset ``name`` (lattice fluid, walls, nothing
    moved): its stepper, the number density of every particle, each particle's row below
    the flat top, and the fluid more than r_e from a side wall."""
    stepper = build_stepper(build_config("hydrostatic", {"method": name}))
    ps = stepper.ps
    pairs = find_neighbors(ps.position, stepper.re, stepper.setup.box)
    density = number_density(pairs, stepper.density_weight)
    fluid = ps.kind == FLUID
    x, y = ps.position[:, 0], ps.position[:, 1]
    depth = np.rint((y[fluid].max() - y) / stepper.l0).astype(int)
    interior = fluid & (x > x[fluid].min() + stepper.re) & (x < x[fluid].max() - stepper.re)
    return stepper, pairs, density, depth, interior


@pytest.mark.parametrize("name", sorted(METHODS))
def test_each_preset_flags_the_rows_of_a_tank_at_rest_its_docstring_says(name):
    """The rows of the tank at rest whose interior particles the preset's own detector
    flags: the outer row alone, or the two of FLAGS_TWO_ROWS."""
    stepper, pairs, density, depth, interior = tank_at_rest(name)
    surface = stepper.free_surface.detect(density, pairs, stepper.calib)
    rows = {int(k) for k in range(6) if surface[interior & (depth == k)].all()}
    partly = {int(k) for k in depth[interior & surface]} - rows
    assert not partly, f"rows {sorted(partly)} are flagged only in part"
    assert rows == ({0, 1} if name in FLAGS_TWO_ROWS else {0})


@pytest.mark.parametrize("name, outer, second", [
    ("paper", 0.676, 0.992), ("sph_viscous_mach", 0.643, 0.925),
])
def test_the_rows_of_a_surface_at_rest_have_the_number_densities_beta_is_set_between(
    name, outer, second
):
    """n / n0 of the tank's outer and second rows (interior columns, MPS weight) at 2.1 l0
    and 3.0 l0, the figures lagbench/methods.py places each preset's beta between."""
    stepper, _, density, depth, interior = tank_at_rest(name)
    ratio = density / stepper.calib.n0
    for row, expected in ((0, outer), (1, second)):
        np.testing.assert_allclose(ratio[interior & (depth == row)], expected, atol=5e-4)
    assert outer < stepper.free_surface.beta < second
