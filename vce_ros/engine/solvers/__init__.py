"""Solvers: flow path, NR, CLM_V, CLM_ImV, steady state, LU and the ``Simulation`` driver.

Modules: flowpath (stations and sections shared by the solvers), nr (CLM_NR), volumetric
(CLM_V, conventional), improved (CLM_ImV, collaborative update), status (step status codes
and the volume guard), steady, linalg, steppers (one adapter per solver), simulation.

May import: numpy, numba, ``engine.thermo``, ``engine.components``, ``engine.maps`` and the
other modules of ``engine.solvers``.
"""
