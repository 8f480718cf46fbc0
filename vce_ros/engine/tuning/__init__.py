"""Tuning of the virtual volumes: adaptive volume table, co-operating lines and J, PSO.

Modules: adaptive, cooperating, pso.

May import: numpy, yaml, ``engine.definition``, ``engine.scenario``, ``engine.solvers`` and the
other modules of ``engine.tuning``.
"""
