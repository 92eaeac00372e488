"""The PySPH adapter (lagbench/peers/pysph_runner.py, its cases in pysph_cases.py): its
geometry is lagbench's, particle for particle, and (where PySPH is installed) a short run
scores through lagbench score.

PySPH is not a dependency of lagbench; the test that runs it skips where it is absent."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lagbench.config import build_config
from lagbench.peers import pysph_cases as cases
from lagbench.peers import pysph_runner as runner
from lagbench.scenes.tank import TankGeometry


@pytest.mark.parametrize("scene", ["dam_break", "hydrostatic", "dam_break_pressure"])
def test_the_adapters_tanks_are_lagbenchs_particle_for_particle(scene):
    case = cases.make_case(scene, cases.SCHEMES[scene][0], None)
    config = build_config(scene)
    particles = config.scene_object().build(config).particles
    fluid = particles.position[particles.fluid]
    np.testing.assert_allclose(np.column_stack(case.tank.fluid()), fluid, atol=1e-15)
    assert case.dx == pytest.approx(config.l0, rel=1e-15)
    geometry = TankGeometry(case.dx, case.tank.nx, case.tank.ny, case.tank.nx_tank, 1, 1)
    for face in ("left_face", "floor", "right_face"):
        assert getattr(case.tank, face) == pytest.approx(getattr(geometry, face), rel=1e-15)


@pytest.mark.slow
def test_a_short_pysph_run_scores_through_lagbench_score(tmp_path):
    pytest.importorskip("pysph", reason="PySPH is not installed: it is no dependency of "
                                        "lagbench (reference_data/peers/README.md)")
    from lagbench.cli import main

    out = tmp_path / "drop.csv"
    assert runner.main(["elliptical_drop", "wcsph", "--out", str(out), "--t-end", "0.0004",
                        "--work", str(tmp_path / "work")]) == 0
    particles = tmp_path / "drop_particles.csv"
    assert main(["score", "elliptical_drop", str(out), "--particles", str(particles),
                 "--set", "t_end=0.0004", "--out", str(tmp_path / "scored")]) == 0
    summary = json.loads((tmp_path / "scored" / "summary.json").read_text())
    assert abs(summary["metrics"]["semi_major_axis_rel_error"]) < 0.01
