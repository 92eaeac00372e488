"""Methods: named presets of strategy choices, kept apart from the scenes they run on.

A method is every choice a run makes that is not the scene's own (geometry, end time,
gravity, resolution): the approximation and its operators, the pressure equation and its
source, the wall model, free-surface detection, the weighting radius, the collisions, the
Courant number. ``lagbench run SCENE --method NAME`` (or ``method = "NAME"`` in a study
file) applies one preset; ``--set`` still overrides single choices on top of it. Every
scene runs :data:`DEFAULT_METHOD` when no method is named, so that two scenes run with no
options compare one method, not two.

The presets, each the reading of its sources written out in full (every key of
:data:`METHOD_KEYS`, so a preset never depends on another one's defaults):

``paper``
    The seed method as written: quadratic MLS point collocation on every particle, wall
    particles included; MPS number density, the density source of eq. 37 and the MPS
    gradient; alpha-compressible pressure (eq. 43, alpha = 1e-6 1/Pa) with no clipping; the
    free-surface test n* < beta n0 (eq. 40, beta = 0.95); radius 2.1 l0; no collisions. On
    the seed dam break it blows up within a few steps.
``paper_remedied``
    ``paper`` with the four remedies that take the seed dam break to t = 1 s: MPS kernel
    rows for the wall particles and for fluid clouds holding fewer than 85 % of a lattice
    cloud's neighbours, negative pressures clipped to zero (Koshizuka & Oka 1996), and
    inelastic collisions of pairs closer than 0.8 l0 with restitution 0.2 (Lee et al.
    2011). This is the seed study's baseline.
``at_rest``
    ``paper_remedied`` with five changes that keep the hydrostatic column at rest and still
    run the seed dam break: the mixed source of Tanaka & Masunaga (2010) in rate form with
    gamma = 0.05 (strategies/source.py), the least-squares gradient, wall pressures
    extrapolated from the fluid with a hydrostatic correction (Adami et al. 2012), no clipping, and
    collisions from 0.9 l0 (the least-squares gradient has no pairwise repulsion).
``at_rest_moment``
    ``at_rest`` with the kernel rows chosen by the cloud's moment matrix
    (``collocation_moment``: the smallest eigenvalue of sum_j w r_ij r_ij^T over a lattice
    cloud's below 0.7, after Marrone et al. 2010) instead of by its neighbour count: a
    jittered interior cloud keeps its quadratic collocation row, a thin or one-sided one
    gets the kernel row.
``at_rest_shifted``
    ``at_rest`` with the Fickian particle shifting of Lind et al. (2012) and its
    free-surface correction (strategies/shifting.py).
``at_rest_moment_shifted``
    ``at_rest`` with both: the moment-matrix kernel rows and the shifting.
``at_rest_ecs``
    ``at_rest_moment_shifted`` with the error-compensating source of Khayyer & Gotoh
    (2011) in place of the mixed source: the volume error enters with the weight
    |dt div u*| the step measures, not a constant gamma (strategies/source.py).
``at_rest_mach``
    ``at_rest_moment_shifted`` with alpha from a Mach number of 0.1 of the scene's speed
    scale (Monaghan 1994; strategies/pressure/mach.py) instead of the seed's fixed 1e-6 1/Pa, which
    is a sound speed of 31.6 m/s: 1.75e-6 1/Pa on the seed tank, 1e-9 1/Pa on the drop.
``at_rest_mach_ecs``
    ``at_rest_mach`` with the error-compensating source.
``sph_shifted``
    ``at_rest_moment_shifted`` with SPH operators in the projection, as incompressible SPH
    writes it (Cummins & Rudman 1999; Lind et al. 2012): the Laplacian of Morris et al.
    (1997) on every row and the symmetric gradient (its pair terms push every pair apart
    where the pressure is positive), and collisions only between a fluid and a wall particle
    closer than 0.7 l0 (``collision_pairs = "wall"``), a guard against wall penetration at
    the impact; the fluid's own pairs never collide. The radius is 3.0 l0 (h = 1.5 l0 for
    the Wendland kernel), chosen by P1's noise, which needs no reference curve: 0.23 ρgH
    at H/40, against 0.32 at 2.1 l0. The mixed source weights the volume
    error by gamma (dt / dt_max)^2 (``fixed_rate``), so that its correction per unit time,
    and the pressure it takes, does not grow as the step shrinks. Alpha, the extrapolated
    walls and the shifting are those of ``at_rest_moment_shifted``. The
    symmetric gradient is not exact for a constant pressure near the free surface, so a
    column at rest drifts (4.2 l0 in 1 s on the hydrostatic tank;
    reports/wall_pressure_methods).
``sph_viscous``
    ``sph_shifted`` with an artificial viscosity nu = 0.03 r_e U that vanishes with l0
    (strategies/viscosity.py: the Laplacian of Morris et al. 1997 over the fluid's pairs,
    free-slip walls, U = sqrt(2 g H) in a tank), the part the artificial viscosity plays in
    the weakly compressible SPH of the converged references, at about their level. Without
    it, P1 of the dam break oscillates with a period of 0.06-0.075 in t sqrt(g/H) whatever
    the resolution, the Courant number, gamma or the shifting
    (reports/wall_pressure_viscosity). epsilon = 0.03 was chosen by what needs no reference
    curve: at H/80 P1's noise is 0.066 ρgH (0.076 at epsilon = 0.1, 0.128 without), and the
    fluid keeps the inviscid method's energy (-9.0 % at the end, -17.1 % at 0.1), where a
    larger epsilon slows the seed dam break's front at its coarse spacing.
``sph_viscous_mach``
    ``sph_viscous`` with alpha from a Mach number of 0.1 of the scene's speed scale, as
    ``at_rest_mach`` takes it (strategies/pressure/mach.py). The seed's fixed alpha = 1e-6
    1/Pa is a sound speed of 31.6 m/s whatever the flow: on the elliptical drop, whose
    speeds reach A0 R = 100 m/s, that is a Mach number above 1, and the drop's semi-major
    axis falls 4.6 % short with it; from the drop's own speed scale alpha is 1e-9 1/Pa.
    On the tanks the two alphas are within 15 % of each other (8.5e-7 1/Pa from
    sqrt(2 g H) on Buchner's column). The fluid-wall collisions act from 0.5 l0 instead
    of 0.7 l0, the closest guard that still keeps every particle inside the seed dam
    break's walls (without it one crosses the right wall at t = 0.33 s): on that dam break
    they remove 0.5 % of the initial potential energy, against 2.3 % from 0.7 l0. And
    beta is 0.89 instead of the paper's 0.95, which belongs to the paper's radius: a flat
    surface's outer and second rows at rest have n = 0.676 and 0.992 n0 at 2.1 l0 (MPS
    weight), and 0.95 lies 13 % of the way from the second row down to the outer one; at
    3.0 l0 the rows have 0.643 and 0.925 n0, so 0.95 flags the second row as well and holds
    two rows at p = 0 (as in ``sph_shifted`` and ``sph_viscous``, and, with its quartic
    weight at 3.1 l0, ``divergence_quartic``), and the same place between them is 0.89
    (tests/test_free_surface.py: every preset's flagged rows on a tank at rest).
``sph_surface_ls``
    ``sph_viscous_mach`` with the linear least-squares gradient on the particles the
    free-surface test flags (``gradient = "sph:surface=least_squares"``,
    strategies/gradient.py): at p_i = 0 the symmetric form is the difference form over a
    cloud cut in half, which reads about half a hydrostatic gradient and pushes the top row
    sideways. The fluid-wall collisions are elastic (restitution 1) and remove no energy.
    With ``sph_viscous_mach``'s restitution 0.2 a drop of the seed dam break's returning
    jet, flagged and at p = 0, meets the left wall at 2.7 m/s, is turned by a wall particle
    below it, keeps 2.4 m/s of its speed towards the wall and crosses it between two wall
    particles at t = 0.879 s. From 0.5 l0 the collisions leave a gap: a particle passing
    midway between two wall particles, l0 apart, is 0.5 l0 from each and meets neither;
    one that passes there is mirrored back into the tank (``wall_reflection``), as on the
    seed dam break at Courant 0.5 and radius 2.1 l0 at 0.394 s. A run in which no
    particle crosses is the same to the bit with it or without (tests/test_collision.py).
``divergence_quartic``
    Incompressible pressure (eq. 19, no alpha: alpha p would swamp the Laplacian term at
    MPa pressures) with the divergence source b = -dt div u* (the mixed source at gamma =
    0: the number density of a strained lattice changes although its area does not), the
    least-squares gradient, no collisions (a strained lattice brings neighbours close by
    design), and a quartic number density at radius 3.1 l0 for the free-surface test (it
    stays within 0.6 % of n0 on a lattice stretched by (0.51, 1/0.51), where the MPS
    density at 2.1 l0 reads 1.43 n0). The method the elliptical drop was built with.
``divergence``
    ``divergence_quartic`` at radius 2.1 l0 with the MPS number density and no clipping
    (the pressure of a closed periodic box has both signs about its gauge). The method the
    Taylor-Green vortex was built with.

References
----------
Idelsohn, S. R., Storti, M. A. & Oñate, E. (2001). Lagrangian formulations to solve free
surface incompressible inviscid fluid flows. CMAME 191, 583-593 (the seed method).
Koshizuka, S. & Oka, Y. (1996). Moving-particle semi-implicit method for fragmentation of
incompressible fluid. Nucl. Sci. Eng. 123, 421-434 (MPS kernel, clipping).
Lee, B.-H. et al. (2011). Step-by-step improvement of MPS method in simulating violent
free-surface motions and impact-loads. CMAME 200, 1113-1125 (collisions).
Tanaka, M. & Masunaga, T. (2010). Stabilization and smoothing of pressure in MPS method by
quasi-compressibility. J. Comput. Phys. 229, 4279-4290 (mixed source).
Marrone, S., Colagrossi, A., Le Touzé, D. & Graziani, G. (2010). Fast free-surface
detection and level-set function definition in SPH solvers. J. Comput. Phys. 229,
3652-3663 (the moment-matrix test of ``at_rest_moment``).
Lind, S. J., Xu, R., Stansby, P. K. & Rogers, B. D. (2012). Incompressible smoothed
particle hydrodynamics for free-surface flows. J. Comput. Phys. 231, 1499-1523 (shifting).
Adami, S., Hu, X. Y. & Adams, N. A. (2012). A generalized wall boundary condition for
smoothed particle hydrodynamics. J. Comput. Phys. 231, 7057-7075 (extrapolated walls).
Monaghan, J. J. (1994). Simulating free surface flows with SPH. J. Comput. Phys. 110,
399-406 (the elliptical drop the ``divergence_quartic`` choices answer; the Mach number
of ``at_rest_mach``).
Morris, J. P., Fox, P. J. & Zhu, Y. (1997). Modeling low Reynolds number incompressible
flows using SPH. J. Comput. Phys. 136, 214-226 (the SPH Laplacian of ``sph_shifted``, the
viscous term of ``sph_viscous``).
Monaghan, J. J. (2005). Smoothed particle hydrodynamics. Rep. Prog. Phys. 68, 1703-1759
(the viscosity equivalent to SPH's artificial viscosity).
Cummins, S. J. & Rudman, M. (1999). An SPH projection method. J. Comput. Phys. 152,
584-607 (SPH operators in a projection scheme).
Khayyer, A. & Gotoh, H. (2011). Enhancement of stability and accuracy of the moving
particle semi-implicit method. J. Comput. Phys. 230, 3093-3118 (the error-compensating
source of ``at_rest_ecs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .errors import ConfigError

STRATEGY_KEYS = (
    "approximation", "laplacian", "gradient", "pressure", "free_surface", "walls", "solver",
    "source", "density_weight", "shifting", "viscosity",
)
METHOD_KEYS = STRATEGY_KEYS + (
    "radius", "courant", "beta", "alpha", "collision_distance", "collision_restitution",
    "collision_pairs", "wall_reflection",
)
"""The run keys a method sets and a scene's ``run_defaults`` may not."""


@dataclass(frozen=True)
class Method:
    """A named preset: a value for every key of :data:`METHOD_KEYS`."""

    name: str
    summary: str
    choices: dict[str, Any]
    references: tuple[str, ...]

    def __post_init__(self):
        missing = set(METHOD_KEYS) - set(self.choices)
        extra = set(self.choices) - set(METHOD_KEYS)
        if missing or extra:
            raise ValueError(f"method {self.name!r}: missing {sorted(missing)}, "
                             f"not method keys {sorted(extra)}")


_PAPER = {
    "approximation": "mls2", "laplacian": "collocation:kernel_below=0",
    "gradient": "mps", "pressure": "alpha:clip_negative=false", "free_surface": "beta",
    "walls": "mps:wall_rows=approximation", "solver": "auto", "source": "density",
    "density_weight": "mps", "radius": 2.1, "courant": 0.2, "beta": 0.95, "alpha": 1e-6,
    "collision_distance": 0.0, "collision_restitution": 0.2, "collision_pairs": "all",
    "wall_reflection": False,
    "shifting": "none", "viscosity": "none",
}
_REMEDIED = {
    **_PAPER, "laplacian": "collocation:kernel_below=0.85", "walls": "mps:wall_rows=kernel",
    "pressure": "alpha:clip_negative=true", "collision_distance": 0.8,
}
_AT_REST = {
    **_REMEDIED, "source": "mixed:gamma=0.05", "gradient": "mls", "walls": "extrapolated",
    "pressure": "alpha:clip_negative=false", "collision_distance": 0.9,
}
_AT_REST_MOMENT = {**_AT_REST, "laplacian": "collocation_moment"}
_AT_REST_SHIFTED = {**_AT_REST, "shifting": "lind"}
_AT_REST_MOMENT_SHIFTED = {**_AT_REST_MOMENT, "shifting": "lind"}
_AT_REST_ECS = {**_AT_REST_MOMENT_SHIFTED, "source": "error_compensating"}
_AT_REST_MACH = {**_AT_REST_MOMENT_SHIFTED, "pressure": "alpha_mach"}
_AT_REST_MACH_ECS = {**_AT_REST_MACH, "source": "error_compensating"}
_SPH_SHIFTED = {
    **_AT_REST_MOMENT_SHIFTED, "approximation": "sph", "laplacian": "collocation",
    "gradient": "sph", "source": "mixed:gamma=0.05,fixed_rate=true", "radius": 3.0,
    "collision_distance": 0.7, "collision_pairs": "wall",
}
_SPH_VISCOUS = {**_SPH_SHIFTED, "viscosity": "artificial:epsilon=0.03"}
_SPH_VISCOUS_MACH = {
    **_SPH_VISCOUS, "pressure": "alpha_mach", "collision_distance": 0.5, "beta": 0.89,
}
_SPH_SURFACE_LS = {
    **_SPH_VISCOUS_MACH, "gradient": "sph:surface=least_squares", "collision_restitution": 1.0,
    "wall_reflection": True,
}
_DIVERGENCE_QUARTIC = {
    **_REMEDIED, "pressure": "incompressible", "source": "mixed:gamma=0", "gradient": "mls",
    "collision_distance": 0.0, "density_weight": "quartic", "radius": 3.1,
}
_DIVERGENCE = {
    **_DIVERGENCE_QUARTIC, "pressure": "incompressible:clip_negative=false",
    "density_weight": "mps", "radius": 2.1,
}

METHODS: dict[str, Method] = {m.name: m for m in (
    Method("paper", "the seed method as written: mls2 collocation on every row, density "
           "source, MPS gradient and walls, alpha pressure unclipped, no collisions",
           _PAPER, ("Idelsohn, Storti & Oñate 2001",)),
    Method("paper_remedied", "the seed method with kernel rows for walls and sparse "
           "clouds, clipping and collisions from 0.8 l0 (the seed dam break's reading)",
           _REMEDIED, ("Idelsohn, Storti & Oñate 2001", "Koshizuka & Oka 1996",
                       "Lee et al. 2011")),
    Method("at_rest", "mixed source in rate form, least-squares gradient, extrapolated "
           "walls, no clipping, collisions from 0.9 l0", _AT_REST,
           ("Idelsohn, Storti & Oñate 2001", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lee et al. 2011")),
    Method("at_rest_moment", "at_rest with kernel rows only where the cloud's moment matrix "
           "is thin or one-sided", _AT_REST_MOMENT,
           ("Idelsohn, Storti & Oñate 2001", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lee et al. 2011", "Marrone et al. 2010")),
    Method("at_rest_shifted", "at_rest with Fickian particle shifting and its free-surface "
           "correction", _AT_REST_SHIFTED,
           ("Idelsohn, Storti & Oñate 2001", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lee et al. 2011", "Lind et al. 2012")),
    Method("at_rest_moment_shifted", "at_rest with moment-matrix kernel rows and Fickian "
           "particle shifting", _AT_REST_MOMENT_SHIFTED,
           ("Idelsohn, Storti & Oñate 2001", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lee et al. 2011", "Marrone et al. 2010", "Lind et al. 2012")),
    Method("at_rest_ecs", "at_rest_moment_shifted with the error-compensating source",
           _AT_REST_ECS, ("Idelsohn, Storti & Oñate 2001", "Khayyer & Gotoh 2011",
                          "Adami et al. 2012", "Lee et al. 2011", "Marrone et al. 2010",
                          "Lind et al. 2012")),
    Method("at_rest_mach", "at_rest_moment_shifted with alpha from Mach 0.1 of the scene's "
           "speed scale", _AT_REST_MACH,
           ("Idelsohn, Storti & Oñate 2001", "Monaghan 1994", "Tanaka & Masunaga 2010",
            "Adami et al. 2012", "Lee et al. 2011", "Marrone et al. 2010", "Lind et al. 2012")),
    Method("at_rest_mach_ecs", "at_rest_mach with the error-compensating source",
           _AT_REST_MACH_ECS,
           ("Idelsohn, Storti & Oñate 2001", "Monaghan 1994", "Khayyer & Gotoh 2011",
            "Adami et al. 2012", "Lee et al. 2011", "Marrone et al. 2010", "Lind et al. 2012")),
    Method("sph_shifted", "at_rest_moment_shifted with the SPH Laplacian and symmetric "
           "gradient at radius 3.0 l0, the volume error corrected at a fixed rate per unit "
           "time, and collisions only with the walls, from 0.7 l0", _SPH_SHIFTED,
           ("Idelsohn, Storti & Oñate 2001", "Cummins & Rudman 1999", "Morris et al. 1997",
            "Tanaka & Masunaga 2010", "Adami et al. 2012", "Lind et al. 2012")),
    Method("sph_viscous", "sph_shifted with an artificial viscosity nu = 0.03 r_e U, "
           "vanishing with the spacing", _SPH_VISCOUS,
           ("Idelsohn, Storti & Oñate 2001", "Cummins & Rudman 1999", "Morris et al. 1997",
            "Monaghan 2005", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lind et al. 2012")),
    Method("sph_viscous_mach", "sph_viscous with alpha from Mach 0.1 of the scene's speed "
           "scale, fluid-wall collisions from 0.5 l0 and beta 0.89, which flags one row of a "
           "surface at rest at 3.0 l0", _SPH_VISCOUS_MACH,
           ("Idelsohn, Storti & Oñate 2001", "Cummins & Rudman 1999", "Morris et al. 1997",
            "Monaghan 1994", "Monaghan 2005", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lind et al. 2012")),
    Method("sph_surface_ls", "sph_viscous_mach with the least-squares gradient on the "
           "free-surface particles and elastic fluid-wall collisions", _SPH_SURFACE_LS,
           ("Idelsohn, Storti & Oñate 2001", "Cummins & Rudman 1999", "Morris et al. 1997",
            "Monaghan 1994", "Monaghan 2005", "Tanaka & Masunaga 2010", "Adami et al. 2012",
            "Lind et al. 2012")),
    Method("divergence_quartic", "incompressible, divergence source, least-squares "
           "gradient, no collisions, quartic number density at radius 3.1 l0",
           _DIVERGENCE_QUARTIC, ("Idelsohn, Storti & Oñate 2001", "Tanaka & Masunaga 2010")),
    Method("divergence", "incompressible unclipped, divergence source, least-squares "
           "gradient, no collisions, radius 2.1 l0", _DIVERGENCE,
           ("Idelsohn, Storti & Oñate 2001", "Tanaka & Masunaga 2010")),
)}

DEFAULT_METHOD = "at_rest_moment_shifted"
"""The method of every scene run with no ``--method``, chosen on the scorecard
(studies/scorecard.toml, reports/scorecard): the preset that meets the most bounds."""


def method_named(name: str) -> Method:
    """The preset of that name; an unknown one is refused with the list of presets."""
    if name not in METHODS:
        raise ConfigError(f"unknown method {name!r}; accepted: {', '.join(METHODS)}")
    return METHODS[name]
