"""Gas dynamic functions of the velocity coefficient lambda (velocity / critical speed).

For a stream of total pressure ``pt`` (Pa), total temperature ``tt`` (K), ratio of specific
heats ``k`` and gas constant ``r`` (J/(kg K)) flowing through an area ``a`` (m^2):

* ``pi(lam) = (1 - (k-1)/(k+1) lam^2)^(k/(k-1))``, so ``ps = pt * pi(lam)``;
* ``eps(lam) = (1 - (k-1)/(k+1) lam^2)^(1/(k-1))``;
* ``q(lam) = ((k+1)/2)^(1/(k-1)) lam eps(lam)``, so ``w = K(k, r) pt a q(lam) / sqrt(tt)``;
* ``f(lam) = (1 + lam^2) eps(lam)``: the impulse ``pt a f(lam) = ps a + w v``.

The stream is treated as calorically perfect at its own ``k`` (taken at ``tt``), with
``cp = k r / (k - 1)``, so that the lambda relations and the static-pressure relations
used by the mixers are exactly equivalent.
"""
import math

from vce_ros.engine.jit import njit

ORIFICE_SMOOTH = 1e-4  # relative pressure difference below which the orifice law is smoothed
LAM_LAST_STEP = 1e-5  # a Halley step on lambda below this is the last (``_lam_eps``)


@njit(cache=True, error_model="numpy")
def pi_lam(lam, k):
    """Static-to-total pressure ratio pi(lambda)."""
    return (1.0 - (k - 1.0) / (k + 1.0) * lam * lam) ** (k / (k - 1.0))


@njit(cache=True, error_model="numpy")
def q_lam(lam, k):
    """Relative mass flow density q(lambda), 1 at lambda = 1."""
    base = 1.0 - (k - 1.0) / (k + 1.0) * lam * lam
    return ((k + 1.0) / 2.0) ** (1.0 / (k - 1.0)) * lam * base ** (1.0 / (k - 1.0))


@njit(cache=True, error_model="numpy")
def f_lam(lam, k):
    """Impulse function f(lambda) = (1 + lambda^2) eps(lambda)."""
    base = 1.0 - (k - 1.0) / (k + 1.0) * lam * lam
    return (1.0 + lam * lam) * base ** (1.0 / (k - 1.0))


@njit(cache=True, error_model="numpy")
def flow_constant(k, r):
    """K(k, R) in w = K pt a q(lambda) / sqrt(tt), sqrt(kg K / J)."""
    return math.sqrt(k / r * (2.0 / (k + 1.0)) ** ((k + 1.0) / (k - 1.0)))


@njit(cache=True, error_model="numpy")
def lam_from_pi(pi_val, k):
    """Subsonic lambda for a static-to-total pressure ratio; 1 when choked."""
    if pi_val <= pi_lam(1.0, k):
        return 1.0
    if pi_val >= 1.0:
        return 0.0
    return math.sqrt((k + 1.0) / (k - 1.0) * (1.0 - pi_val ** ((k - 1.0) / k)))


@njit(cache=True, error_model="numpy", inline="always")
def _q_factor(k):
    """((k+1)/2)^(1/(k-1)) = 1 / eps(1): q(lambda) = this * lambda * eps(lambda)."""
    return ((k + 1.0) / 2.0) ** (1.0 / (k - 1.0))


@njit(cache=True, error_model="numpy")
def _lam_eps(qv, k, c):
    """(lambda, eps(lambda)) of the subsonic stream with q(lambda) = qv; c = ``_q_factor(k)``.

    (1, eps(1)) when qv >= 1 (choked), (0, 1) when qv <= 0. Halley's method from
    ``1 - sqrt(1 - qv) (1 - c(k) qv)``, a fit of the inverse within 0.01 for k = 1.28-1.40;
    a step below ``LAM_LAST_STEP`` is the last (the error after it is below 1e-14: two
    iterations from the fit), eps carried to the new lambda to second order (within 1e-15).
    """
    if qv >= 1.0:
        return 1.0, 1.0 / c
    if qv <= 0.0:
        return 0.0, 1.0
    e = 1.0 / (k - 1.0)
    b = (k - 1.0) / (k + 1.0)
    d = 2.0 / (k + 1.0)  # d ln(eps) / d lambda = -d lambda / base
    lam = 1.0 - math.sqrt(1.0 - qv) * (1.0 - (0.11 + 0.2 * (k - 1.28)) * qv)
    for _ in range(50):
        base = 1.0 - b * lam * lam
        eps = base ** e
        q = c * lam * eps
        g1 = 1.0 / lam - d * lam / base  # q' / q
        g2 = g1 * g1 - 1.0 / (lam * lam) - d * (base + 2.0 * b * lam * lam) / (base * base)
        newton = (q - qv) / (q * g1)
        lam_new = lam - newton / (1.0 - 0.5 * newton * g2 / g1)  # g2 = q'' / q
        if lam_new <= 0.0:
            lam_new = 0.5 * lam
        elif lam_new >= 1.0:
            lam_new = 0.5 * (lam + 1.0)
        step = lam_new - lam
        if abs(step) < LAM_LAST_STEP:  # d ln(eps)/d lambda and its derivative, as in g1, g2
            g = -d * lam / base
            g_prime = -d * (base + 2.0 * b * lam * lam) / (base * base)
            return lam_new, eps * (1.0 + g * step + 0.5 * (g * g + g_prime) * step * step)
        lam = lam_new
    return lam, (1.0 - b * lam * lam) ** e


@njit(cache=True, error_model="numpy")
def lam_from_q(qv, k):
    """Subsonic lambda with q(lambda) = qv; 1 when qv >= 1 (choked)."""
    return _lam_eps(qv, k, _q_factor(k))[0]


@njit(cache=True, error_model="numpy", inline="always")
def _lam_eps_of_flow(w, pt, tt, a, k, r):
    """(lambda, eps(lambda)) of flow w (kg/s) at pt (Pa), tt (K) in area a (m^2).

    ``flow_constant(k, r) = sqrt(2 k / (r (k + 1))) / _q_factor(k)``, written so that the
    factor is computed once.
    """
    c = _q_factor(k)
    qv = w * math.sqrt(tt) * c / (math.sqrt(2.0 * k / (r * (k + 1.0))) * pt * a)
    return _lam_eps(qv, k, c)


@njit(cache=True, error_model="numpy")
def static_pressure(w, pt, tt, a, k, r):
    """Static pressure (Pa) of a stream of flow w (kg/s) in area a; choked gives ps at M=1.

    ``pi(lambda) = eps(lambda) (1 - (k-1)/(k+1) lambda^2)``.
    """
    if w <= 0.0 or a <= 0.0:
        return pt
    lam, eps = _lam_eps_of_flow(w, pt, tt, a, k, r)
    return pt * eps * (1.0 - (k - 1.0) / (k + 1.0) * lam * lam)


@njit(cache=True, error_model="numpy")
def _orifice_law(pt, tt, a, ps, k, r):
    """Isentropic flow (kg/s) from pt into ps through a; reverse (negative) when ps > pt."""
    if ps <= pt:
        lam = lam_from_pi(ps / pt, k)
        return flow_constant(k, r) * pt * a * q_lam(lam, k) / math.sqrt(tt)
    lam = lam_from_pi(pt / ps, k)
    return -flow_constant(k, r) * ps * a * q_lam(lam, k) / math.sqrt(tt)


@njit(cache=True, error_model="numpy")
def orifice_flow(pt, tt, a, ps, k, r):
    """Flow (kg/s) from total pressure pt into static pressure ps through area a.

    Choked when ps/pt is below critical; negative (reverse, by symmetry) when ps > pt.
    Within a pressure difference of ``ORIFICE_SMOOTH`` of the higher pressure either way,
    the flow is the odd cubic in that difference that meets the law and its slope there:
    the law's square root has an infinite slope at zero difference, which stalls a Newton
    solve where a flow reverses (a bypass flow passing through zero).
    """
    if a <= 0.0:
        return 0.0
    p_up = max(pt, ps)
    x = (pt - ps) / p_up
    if abs(x) >= ORIFICE_SMOOTH:
        return _orifice_law(pt, tt, a, ps, k, r)
    e = ORIFICE_SMOOTH
    w_e = _orifice_law(p_up, tt, a, p_up * (1.0 - e), k, r)  # slope there ~ w_e / (2 e)
    return w_e * x / e * (1.25 - 0.25 * (x / e) ** 2)


@njit(cache=True, error_model="numpy")
def velocity_at_static(w, tt, a, ps, k, r):
    """Velocity (m/s) of flow w at total temperature tt in area a at static pressure ps.

    Solves ``ps a v = w r (tt - v^2 / (2 cp))`` (continuity with ideal gas), root of
    ``alpha v^2 + v - beta = 0``. Returns (v, dv/dps).
    """
    if w <= 0.0 or a <= 0.0:
        return 0.0, 0.0
    cp = k * r / (k - 1.0)
    alpha = w * r / (2.0 * cp * ps * a)
    beta = w * r * tt / (ps * a)
    v = 2.0 * beta / (1.0 + math.sqrt(1.0 + 4.0 * alpha * beta))
    dv = -v / (ps * (2.0 * alpha * v + 1.0))
    return v, dv


@njit(cache=True, error_model="numpy")
def choked_static(w, tt, a, k, r):
    """Static pressure (Pa) at which flow w (kg/s) at tt (K) fills area a (m^2) at Mach 1.

    The lowest static pressure a subsonic inlet of that area can have.
    """
    if w <= 0.0 or a <= 0.0:
        return 0.0
    return w / a * math.sqrt(2.0 * r * tt / (k * (k + 1.0)))


@njit(cache=True, error_model="numpy")
def choked_total(w, tt, a, k, r):
    """Total pressure (Pa) of flow w (kg/s) at tt (K) choked in area a (m^2)."""
    return w * math.sqrt(tt) / (flow_constant(k, r) * a)


@njit(cache=True, error_model="numpy")
def total_from_static(ps, v, tt, k, r):
    """Total pressure (Pa) of a stream at static pressure ps moving at v (m/s)."""
    cp = k * r / (k - 1.0)
    ts = tt - v * v / (2.0 * cp)
    return ps * (tt / ts) ** (k / (k - 1.0))


@njit(cache=True, error_model="numpy")
def impulse(w, pt, tt, a, k, r):
    """Stream impulse pt a f(lambda) = ps a + w v (N) of flow w in area a."""
    if a <= 0.0:
        return 0.0
    lam, eps = _lam_eps_of_flow(w, pt, tt, a, k, r)
    return pt * a * (1.0 + lam * lam) * eps


@njit(cache=True, error_model="numpy")
def total_pressure_from_impulse(imp, w, tt, a, k, r):
    """Total pressure (Pa) of flow w in area a carrying impulse imp (N); subsonic root."""
    c = ((k + 1.0) / 2.0) ** (1.0 / (k - 1.0))
    z = c * imp * flow_constant(k, r) / (w * math.sqrt(tt))
    disc = z * z - 4.0
    lam = 1.0 if disc <= 0.0 else 0.5 * (z - math.sqrt(disc))
    return w * math.sqrt(tt) / (flow_constant(k, r) * a * q_lam(lam, k))
