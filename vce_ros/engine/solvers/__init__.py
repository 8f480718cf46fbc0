"""Solvers: flow path, NR, volumetric, steady state, LU and the ``Simulation`` driver.

Modules: flowpath (stations and sections shared by the solvers), nr, volumetric (conventional
and improved), steady, linalg, simulation.

May import: numpy, numba, ``engine.thermo``, ``engine.components``, ``engine.maps`` and the
other modules of ``engine.solvers``.
"""
