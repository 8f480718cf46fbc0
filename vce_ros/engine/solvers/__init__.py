"""Solvers: flow path, NR, CLM_V, CLM_ImV, steady state, LU and the ``Simulation`` driver.

Modules: flowpath (stations and sections shared by the solvers), nr (CLM_NR), volumetric
(CLM_V, conventional), collaborative and improved (CLM_ImV: the collaborative update, the
volumes and one step), improved_run (CLM_ImV over per-step commands, with its sub-steps),
front_mixer, status (step status codes and the volume guard), steady, linalg, steppers (one
adapter per solver), simulation.

May import: numpy, numba (``njit`` through ``engine.jit``), ``engine.thermo``,
``engine.components``, ``engine.maps`` and the
other modules of ``engine.solvers``.
"""
