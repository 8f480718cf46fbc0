"""Gas dynamic functions of lambda against an independent inversion (bisection of q)."""
import math

import numpy as np
import pytest
from vce_ros.engine.thermo.gasdyn import (flow_constant, impulse, lam_from_q, pi_lam, q_lam,
                                          static_pressure)

GAMMAS = (1.28, 1.31, 1.35, 1.40)
R_AIR = 287.05


def _lam_by_bisection(qv, k):
    """Subsonic root of q(lambda) = qv by bisection (q rises from 0 to 1 on [0, 1])."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if q_lam(mid, k) < qv else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("k", GAMMAS)
def test_lam_from_q_inverts_q_to_1e_12(k):
    for qv in np.concatenate([np.linspace(1e-4, 0.999, 400), [0.9999, 0.99999]]):
        assert lam_from_q(qv, k) == pytest.approx(_lam_by_bisection(qv, k), abs=1e-12), qv
    assert lam_from_q(1.2, k) == 1.0 and lam_from_q(0.0, k) == 0.0


@pytest.mark.parametrize("k", GAMMAS)
def test_static_pressure_and_impulse_match_the_flow_they_carry(k):
    """Static pressure from the stream's own state; impulse ps a + w v, v = lambda a_cr."""
    pt, tt, a = 2.5e5, 450.0, 0.4
    capacity = flow_constant(k, R_AIR) * pt * a / math.sqrt(tt)
    a_cr = math.sqrt(2.0 * k / (k + 1.0) * R_AIR * tt)
    for w in np.linspace(0.01, 0.999, 200) * capacity:
        lam = _lam_by_bisection(w / capacity, k)
        ps = pt * pi_lam(lam, k)
        assert static_pressure(w, pt, tt, a, k, R_AIR) == pytest.approx(ps, rel=1e-12)
        assert impulse(w, pt, tt, a, k, R_AIR) == pytest.approx(ps * a + w * lam * a_cr,
                                                                rel=1e-12)
    choked = pt * pi_lam(1.0, k)
    assert static_pressure(1.5 * capacity, pt, tt, a, k, R_AIR) == pytest.approx(choked,
                                                                                 rel=1e-14)
    assert static_pressure(0.0, pt, tt, a, k, R_AIR) == pt
    assert impulse(0.0, pt, tt, a, k, R_AIR) == pytest.approx(pt * a, rel=1e-15)
