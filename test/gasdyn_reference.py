"""An independent reference of the gas dynamic functions: plain Python, bisection only.

Shared by the tests that check the model's gas dynamics (``test_gasdyn``) and the mixer
back-solve (``test_improved``) against it; nothing here calls the model's code.
"""
import math


def flow_constant(k, r):
    return math.sqrt(k / r * (2.0 / (k + 1.0)) ** ((k + 1.0) / (k - 1.0)))


def q(lam, k):
    eps = (1 - (k - 1) / (k + 1) * lam ** 2) ** (1 / (k - 1))
    return ((k + 1) / 2) ** (1 / (k - 1)) * lam * eps


def f(lam, k):
    return (1 + lam ** 2) * (1 - (k - 1) / (k + 1) * lam ** 2) ** (1 / (k - 1))


def pi(lam, k):
    return (1 - (k - 1) / (k + 1) * lam ** 2) ** (k / (k - 1))


def bisect(fun, lo, hi, n=200):
    flo = fun(lo)
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        fm = fun(mid)
        if (fm > 0) == (flo > 0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def lam_of_flow(w, pt, tt, a, k, r):
    """Subsonic lambda of flow w at total pressure pt in area a: q(lambda) = w sqrt(T)/(K pt a)."""
    target = w * math.sqrt(tt) / (flow_constant(k, r) * pt * a)
    return bisect(lambda lam: q(lam, k) - target, 1e-12, 1.0)
