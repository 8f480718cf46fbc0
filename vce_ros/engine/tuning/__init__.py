"""Tuning and measuring the solvers: adaptive volumes, co-operating lines and J, PSO, fidelity.

Modules: adaptive, cooperating, pso, fidelity (a transient against a reference run), linear
(linear models at a trim point).

May import: numpy, yaml, control (python-control), ``engine.definition``,
``engine.scenario``, ``engine.solvers`` and the other modules of ``engine.tuning``.
"""
