"""Other codes' results, scored by lagbench's own metrics.

:mod:`lagbench.peers.score` reads a time series in the columns of lagbench's
``timeseries.csv`` that a scene's metrics read (the scene's ``results_layout``) and writes a
run folder whose ``summary.json`` holds the same metrics, marked external
(``lagbench score``). :mod:`lagbench.peers.trixiparticles` converts TrixiParticles.jl's
published dam-break series into that layout. ``pysph_runner.py`` runs PySPH's schemes on
lagbench's scenes; it needs PySPH, which lagbench does not install.
"""
