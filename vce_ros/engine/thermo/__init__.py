"""Thermodynamics: gas properties (gas), gas dynamics functions (gasdyn), atmosphere.

May import: numpy, numba (``njit`` through ``engine.jit``) and the other modules of
``engine.thermo`` only.
"""
