"""Pressure equations (:data:`~.equations.PRESSURE_EQUATIONS`): eq. 19 and the
alpha-compressible eq. 43 with the system's assembly (equations.py), and alpha from a Mach
number (mach.py)."""
