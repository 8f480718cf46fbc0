"""Engine components: combustor, nozzle, turbomachine, shaft, mixer, volume.

May import: numpy, numba (``njit`` through ``engine.jit``), ``engine.thermo``, ``engine.maps`` and
the other modules of
``engine.components``.
"""
