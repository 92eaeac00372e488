"""Verification scenes against their exact solutions: poisson_mms (static), elliptical_drop,
taylor_green (periodic). The hydrostatic tank's pressure_error_l2 is checked in
test_outputs.py, on the run it already makes.

Each scene is held to what its method must reach (an error bound, an order), and its
measured figures to the golden references of tests/reference/ (tests/golden.py), whose
tolerances let round-off pass and show a change of method.
"""

from __future__ import annotations

import numpy as np
import pytest

import lagbench.simulation as simulation
from lagbench.config import build_config
from lagbench.neighbors import find_neighbors, wrap
from lagbench.scenes.elliptical_drop import exact_axes
from lagbench.simulation import simulate
from lagbench.verification.orders import observed_order, order_study

from . import golden


def test_poisson_mms_is_static_and_accurate(monkeypatch):
    def no_time_loop(*args, **kwargs):
        raise AssertionError("a static scene entered the time loop")

    monkeypatch.setattr(simulation, "run_steps", no_time_loop)
    result = simulate(build_config("poisson_mms", {"method": "paper_remedied", "l0": 1 / 16}))
    assert result.ok, result.status
    assert result.steps == 0 and result.t_reached == 0.0 and result.timeseries.empty
    m = result.metrics
    assert m["error_l2"] < 0.025 and m["error_max"] < 0.03 and m["grad_error_l2"] < 0.02
    assert m["n_kernel_rows"] == 0
    golden.assert_matches("poisson_mms_lattice_16", result)


def test_poisson_mms_order_on_a_lattice_coarse():
    study = golden.CASES["poisson_mms_order_mls2"].measure()
    assert study.order() >= 1.8
    golden.assert_matches("poisson_mms_order_mls2", study)


def test_observed_order_is_the_least_squares_slope():
    l0 = np.array([0.1, 0.05, 0.025, 0.0125])
    assert observed_order(l0, 3.0 * l0**2) == pytest.approx(2.0)
    assert observed_order(l0, 1.0 / l0) == pytest.approx(-1.0)


@pytest.mark.slow
def test_observed_orders_on_poisson_mms():
    """The orders table of the README (1/l0 = 16, 32, 64, 128)."""
    lattice = order_study("mls2", "collocation", 0.0)
    assert lattice.order() >= 1.8
    # Collocation itself converges on jittered clouds...
    pure = order_study("mls2", "collocation:kernel_below=0", 0.2)
    assert pure.order() >= 1.0
    # ...but the default hands rows with sparse clouds (< 0.85 of a lattice cloud) to the
    # MPS kernel, whose rows are inconsistent there: the default does not converge.
    default = order_study("mls2", "collocation", 0.2)
    assert default.order() < 0.5
    # The kernel Laplacian: second order on a lattice; on a jittered cloud its consistency
    # error grows like 1/l0 and the gradient of its solution does not converge, while the
    # solution itself (a symmetric M-matrix) converges at about first order.
    assert order_study("kernel", "collocation", 0.0).order() >= 1.8
    kernel = order_study("kernel", "collocation", 0.2)
    assert kernel.order("laplacian_error_l2") < -0.5
    assert kernel.order("grad_error_l2") < 0.3
    assert 0.7 <= kernel.order("error_l2") <= 1.4
    # Galerkin (P1 on a Delaunay triangulation), linear base: measured 2.05 on the lattice,
    # 2.02 at jitter 0.2.
    assert order_study("mls1", "galerkin", 0.0).order() >= 1.5
    assert order_study("mls1", "galerkin", 0.2).order() >= 1.5
    # Moving least squares, quadratic base, pure collocation: measured 2.01 at jitter 0.2.
    assert order_study("mls2:moving=true", "collocation:kernel_below=0", 0.2).order() >= 1.5


def test_elliptical_drop_exact_semi_axis():
    A, a = exact_axes(0.0076)
    assert 1 / a == pytest.approx(1.9445, abs=5e-5)
    assert A == pytest.approx(70.31, abs=0.01)


def test_elliptical_drop_coarse():
    result = golden.CASES["elliptical_drop_coarse"].measure()
    assert result.ok, result.status
    m = result.metrics
    assert abs(m["semi_major_axis_rel_error"]) < 0.01
    assert abs(m["centre_pressure_rel_error"]) < 0.15
    golden.assert_matches("elliptical_drop_coarse", result)


@pytest.mark.slow
def test_elliptical_drop_default_within_one_percent():
    result = simulate(build_config("elliptical_drop", {"method": "divergence_quartic"}))
    assert result.ok, result.status
    m = result.metrics
    assert m["semi_major_axis_exact"] == pytest.approx(1.9445, abs=1e-4)
    # Measured: 1.9383 m (-0.32 %).
    assert abs(m["semi_major_axis"] / 1.9445 - 1) < 0.01


def taylor_green(n: int, t_end: float = 0.02):
    overrides = {"method": "divergence", "l0": 1 / n, "t_end": t_end}
    return simulate(build_config("taylor_green", overrides))


def test_taylor_green_coarse_velocity_converges():
    runs = golden.CASES["taylor_green_coarse"].measure()
    coarse, fine = runs
    assert coarse.ok and fine.ok, (coarse.status, fine.status)
    errors = [r.metrics["velocity_error_l2"] for r in (coarse, fine)]
    golden.assert_matches("taylor_green_coarse", runs)
    assert errors[1] < 0.002
    assert observed_order([1 / 16, 1 / 32], errors) >= 1.0
    ps = fine.particles
    assert np.all((ps.position >= 0.0) & (ps.position < 1.0))  # wrapped into the box
    assert abs(ps.pressure.mean()) < 1e-9 * np.abs(ps.pressure).max()  # sum p = 0


@pytest.mark.slow
def test_taylor_green_velocity_order_at_a_short_time():
    errors = [taylor_green(n).metrics["velocity_error_l2"] for n in (16, 32, 64, 128)]
    # Measured: 0.0053, 0.0012, 0.00063, 0.00033; slope 1.30.
    assert observed_order([1 / n for n in (16, 32, 64, 128)], errors) >= 1.0


def test_periodic_neighbours_use_the_minimum_image_and_positions_wrap():
    box = np.ones(2)
    position = np.array([[0.01, 0.5], [0.99, 0.5], [1.0 - 1e-17, 0.2], [-1e-18, 0.3]])
    pairs = find_neighbors(position, 0.05, box)
    first = pairs.i == 0
    assert list(pairs.j[first]) == [1]
    assert pairs.rij[first][0] == pytest.approx([-0.02, 0.0])
    wrapped = wrap(position, box)
    assert np.all((wrapped >= 0.0) & (wrapped < 1.0))


def test_zero_mean_system_fixes_the_constant_of_a_periodic_laplacian():
    import scipy.sparse.linalg as spla

    from lagbench.particles import lattice
    from lagbench.strategies.approximation import KernelMPS
    from lagbench.strategies.laplacian import LAPLACIANS
    from lagbench.strategies.pressure.equations import assemble

    n, l0 = 12, 1 / 12
    position = lattice((n, n), l0, (l0 / 2, l0 / 2))
    pairs = find_neighbors(position, 2.1 * l0, np.ones(2))
    stencil = LAPLACIANS.resolve("collocation").stencil(KernelMPS().operators(pairs, l0), l0)
    rows = np.ones(n * n, dtype=bool)
    b = np.random.default_rng(1).normal(size=n * n)
    # Without a Dirichlet particle every unknown is an unanchored island: nothing is solved.
    assert len(assemble(stencil, rows, None, b, 1.0, 1.0, 0.0, l0).unknowns) == 0
    system = assemble(stencil, rows, None, b, 1.0, 1.0, 0.0, l0, zero_mean=True)
    solution = spla.spsolve(system.matrix.tocsc(), system.rhs)
    p, lam = solution[:-1], solution[-1]
    K = system.matrix[:-1, :-1]
    s = system.matrix[0, -1]
    assert p[0] == pytest.approx(0.0, abs=1e-12)
    # K p = b up to one uniform source, which is b's mean for this symmetric kernel K.
    assert np.allclose(K @ p + s * lam, b)
    assert s * lam == pytest.approx(b.mean())


def test_poisson_mms_jittered_coarse():
    # Measured error_l2 at 1/l0 = 16, 32: 0.0224, 0.00524 without kernel rows (slope 2.1);
    # the default hands 19 and 49 rows to the kernel and its error falls only 0.0325 -> 0.0112.
    pure = order_study("mls2", "collocation:kernel_below=0", 0.2, (16, 32))
    assert pure.order() >= 1.5
    overrides = {"method": "paper_remedied", "l0": 1 / 32, "jitter": 0.2}
    result = simulate(build_config("poisson_mms", overrides))
    assert result.metrics["n_kernel_rows"] > 0
    assert result.metrics["error_l2"] > 1.5 * pure.errors["error_l2"][-1]


def test_periodic_operators_see_across_the_box():
    """An MLS Laplacian on a periodic lattice is as accurate at the box faces as inside:
    the clouds there are completed by the minimum image."""
    from lagbench.particles import lattice
    from lagbench.strategies.approximation import QuadraticLeastSquares
    from lagbench.strategies.laplacian import LAPLACIANS

    n, l0 = 32, 1 / 32
    x = lattice((n, n), l0, (l0 / 2, l0 / 2))
    f = np.sin(2 * np.pi * x[:, 0]) * np.cos(2 * np.pi * x[:, 1])
    pairs = find_neighbors(x, 2.1 * l0, np.ones(2))
    stencil = LAPLACIANS.resolve("collocation").stencil(
        QuadraticLeastSquares().operators(pairs, l0), l0
    )
    error = np.abs(stencil.apply(f) + 8 * np.pi**2 * f) / (8 * np.pi**2)
    face = np.any((x < 2 * l0) | (x > 1 - 2 * l0), axis=1)
    assert pairs.counts.min() == pairs.counts.max() == 12
    assert error[face].max() < 1.2 * error[~face].max() < 0.02


def test_galerkin_runs_the_periodic_taylor_green_vortex():
    """The Galerkin Laplacian on the torus (its periodic images): with a consistent source
    and gradient the vortex's pressure error after 0.02 s falls from 1/l0 = 16 to 32 as the
    collocation Laplacian's does (0.110 to 0.043; Galerkin 0.126 to 0.041)."""
    errors = []
    for l0 in (1 / 16, 1 / 32):
        result = simulate(build_config("taylor_green", {
            "laplacian": "galerkin", "approximation": "mls1", "gradient": "mls",
            "source": "mixed:gamma=0", "l0": l0, "t_end": 0.02}))
        assert result.ok
        errors.append(result.metrics["pressure_error_l2"])
    assert errors[1] < 0.05 and errors[0] / errors[1] > 2.5


def test_a_laplacian_without_a_periodic_box_is_refused_before_running(monkeypatch):
    from lagbench.errors import ConfigError
    from lagbench.simulation import build_stepper
    from lagbench.strategies.laplacian import GalerkinP1

    monkeypatch.setattr(GalerkinP1, "periodic", False)
    config = build_config("taylor_green", {"laplacian": "galerkin", "approximation": "mls1"})
    with pytest.raises(ConfigError, match="does not support the periodic box.*use collocation"):
        build_stepper(config)


def test_a_solver_without_a_pivot_for_the_bordered_system_is_refused_before_running():
    from lagbench.errors import UnsupportedConfiguration
    from lagbench.simulation import build_stepper

    config = build_config("taylor_green", {"solver": "ilu_bicgstab"})
    with pytest.raises(UnsupportedConfiguration, match="bordered pressure system.*auto"):
        build_stepper(config)
    assert build_stepper(build_config("taylor_green", {"solver": "amg"})).solver.bordered


def test_build_stepper_gives_a_stepper_for_static_and_stepped_scenes():
    from lagbench.simulation import build_stepper
    from lagbench.stepper import Stepper

    static = build_stepper(build_config("poisson_mms", {"l0": "0.125"}))
    stepped = build_stepper(build_config("hydrostatic", {"l0": "0.0292"}))
    assert isinstance(static, Stepper) and isinstance(stepped, Stepper)
    assert static.static and not stepped.static
    assert static.ps is static.setup.particles and static.ps.n > 0
