"""The strategy families: every choice of a method, each a registry of named strategies.

=====================  ==================  ============================================
family (config key)    registry            module
=====================  ==================  ============================================
approximation          APPROXIMATIONS      :mod:`.approximation`
laplacian              LAPLACIANS          :mod:`.laplacian`
gradient               GRADIENTS           :mod:`.gradient`
pressure               PRESSURE_EQUATIONS  :mod:`.pressure` (with the Mach-number alpha)
source                 SOURCES             :mod:`.source`
free_surface           FREE_SURFACE        :mod:`.free_surface`
walls                  WALL_MODELS         :mod:`.walls`
shifting               SHIFTING            :mod:`.shifting`
viscosity              VISCOSITY           :mod:`.viscosity`
collision_*            (parameters)        :mod:`.collisions`
weight                 WEIGHTS             :mod:`.weights`
density_weight         WEIGHTS             :mod:`.density_weight` (the number density)
solver                 SOLVERS             :mod:`.solver` (with the kept AMG hierarchy)
=====================  ==================  ============================================
"""

__all__ = [
    "approximation", "collisions", "density_weight", "free_surface", "gradient", "laplacian",
    "pressure", "shifting", "solver", "source", "viscosity", "walls", "weights",
]
