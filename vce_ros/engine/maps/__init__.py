"""Component maps: the map file format and lookups (tables), the synthetic map generator.

May import: numpy, numba (``njit`` through ``engine.jit``; matplotlib only inside the
generator's plotting function) and the
other module of ``engine.maps``.
"""
