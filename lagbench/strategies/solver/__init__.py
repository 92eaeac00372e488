"""Linear solvers of the pressure system (:data:`~.solvers.SOLVERS`, solvers.py) and the AMG
hierarchy a run keeps from one solve to the next (kept_hierarchy.py)."""
