"""Thermodynamic properties of dry air and lean kerosene/air combustion products.

Units are SI throughout: temperature K, specific enthalpy J/kg, specific heat, gas constant
and entropy function J/(kg K).  Composition is the fuel-air ratio ``far`` (kg fuel per kg
dry air, ``0 <= far <= 1/L0``).  All public functions are ``numba.njit(cache=True)`` over
plain floats, raise no exceptions and are cheap enough to be called millions of times.

Method
------
* Species N2, O2, Ar, CO2 and H2O are ideal gases described by NASA 7-coefficient
  polynomials with two temperature ranges switched at 1000 K::

      cp/Ru  = a1 + a2 T + a3 T^2 + a4 T^3 + a5 T^4
      h/(Ru) = a1 T + a2 T^2/2 + a3 T^3/3 + a4 T^4/4 + a5 T^5/5 (+ a6)
      s0/Ru  = a1 ln T + a2 T + a3 T^2/2 + a4 T^3/3 + a5 T^4/4 (+ a7)

  Coefficients a1..a5 are the NASA Glenn fits (McBride, Gordon & Reno, NASA TM-4513;
  valid 200-6000 K, as in Cantera ``data/nasa_gas.yaml`` and Burcat's database).  The
  functions here are used on 150-3500 K (mild extrapolation below 200 K).  a6 and a7 are
  not needed: enthalpy and entropy are sensible quantities referred to ``T_REF``.
* Dry air by mole: N2 0.78084, O2 0.209476, Ar 0.00934, CO2 0.000314 (normalised to 1).
  Fuel is C12H23 (liquid), burned completely to CO2 and H2O (vapour).  Molar masses from
  standard atomic weights (C 12.0107, H 1.00794, N 14.0067, O 15.9994, Ar 39.948).
* Two base mixtures are precomputed at import (plain numpy): (a) dry air and (b)
  stoichiometric products (all O2 consumed).  Their coefficient sets are mass-weighted
  per kg of mixture (mole fractions times ``RU`` divided by the mixture molar mass).
  One kg of dry air plus ``far`` kg of fuel gives ``far*(1+L0)`` kg of stoichiometric
  products and ``1 - far*L0`` kg of unburned air, so per kg of mixture the stoichiometric
  product mass fraction is ``y = far*(1+L0)/(1+far)``.  Ideal-gas mixture properties are
  mass-weighted, hence h, cp, R and phi are exact linear blends of the two base sets in
  ``y`` (phi excludes the entropy of mixing, as is standard in performance codes).
* Datum: ``h(T_REF, far) = 0`` and ``phi(T_REF, far) = 0`` for every composition.  This
  datum is consistent with ``HF_LHV`` (lower heating value at ``T_REF``, water as vapour),
  so a combustor balance
  ``m_air h(T3, 0) + m_f (eta HF_LHV + h_fuel(Tf)) = (m_air + m_f) h(T4, far)`` is correct.
* Range switch at 1000 K: the NASA fits match there only to a few parts in 1e5, so the
  high-range h and phi of each base set get a constant offset (computed at import) that
  makes them equal to the low-range values at exactly 1000 K; h and phi are therefore
  continuous.  cp may show a tiny step (~1e-4 relative) at 1000 K; this is accepted.
* Inverses ``t_from_h`` and ``t_from_phi`` use Newton's method with cp (resp. cp/T) as
  derivative, iterates clipped to [``T_MIN``, ``T_MAX``] = [150, 3500] K, at most
  ``_MAX_ITER`` = 30 iterations, stopping after a step below ``_LAST_STEP_K`` = 1e-5 K (by
  quadratic convergence the error after it is below 1e-11 K) or one below 1e-13 relative (a
  clipped iterate).  A target
  outside the tabulated range returns the nearest clip bound.
"""
import math

import numpy as np

from vce_ros.engine.jit import njit

# ---------------------------------------------------------------------------------------
# Public constants
# ---------------------------------------------------------------------------------------
RU = 8.314462618
"""Universal gas constant, J/(mol K)."""
T_REF = 298.15
"""Enthalpy / entropy-function datum temperature, K."""
HF_LHV = 43.0e6
"""Fuel lower heating value at T_REF (water as vapour), J/kg."""
CP_FUEL = 2000.0
"""Specific heat of liquid fuel, J/(kg K)."""
T_MIN = 150.0
"""Lower clip bound of the temperature inverses, K."""
T_MAX = 3500.0
"""Upper clip bound of the temperature inverses, K."""
T_SWITCH = 1000.0
"""Temperature at which the low/high NASA polynomial ranges switch, K."""
ALPHA_INF = 1.0e30
"""Excess-air coefficient returned for far <= 0 (stands for infinity)."""

# ---------------------------------------------------------------------------------------
# Species data: NASA 7-coefficient polynomials a1..a5 (cp/Ru), NASA Glenn fits
# (McBride, Gordon & Reno, NASA TM-4513; 200-1000-6000 K) as in Cantera data/nasa_gas.yaml
# (identical values in Burcat's database).  Index [species, range, k]; range 0: T < 1000 K
# (low), range 1: T >= 1000 K (high).  Order: N2, O2, Ar, CO2, H2O.
# ---------------------------------------------------------------------------------------
_SPECIES = ("N2", "O2", "AR", "CO2", "H2O")
_A_SPECIES = np.array(
    [
        # N2
        [
            [3.53100528, -1.23660987e-04, -5.02999437e-07, 2.43530612e-09, -1.40881235e-12],
            [2.95257626, 1.39690057e-03, -4.92631691e-07, 7.86010367e-11, -4.60755321e-15],
        ],
        # O2
        [
            [3.78245636, -2.99673415e-03, 9.847302e-06, -9.68129508e-09, 3.24372836e-12],
            [3.66096083, 6.56365523e-04, -1.41149485e-07, 2.05797658e-11, -1.29913248e-15],
        ],
        # AR
        [
            [2.5, 0.0, 0.0, 0.0, 0.0],
            [2.5, 0.0, 0.0, 0.0, 0.0],
        ],
        # CO2
        [
            [2.35677352, 8.98459677e-03, -7.12356269e-06, 2.45919022e-09, -1.43699548e-13],
            [4.63659493, 2.74131991e-03, -9.95828531e-07, 1.60373011e-10, -9.16103468e-15],
        ],
        # H2O
        [
            [4.19864056, -2.0364341e-03, 6.52040211e-06, -5.48797062e-09, 1.77197817e-12],
            [2.67703787, 2.97318329e-03, -7.7376969e-07, 9.44336689e-11, -4.26900959e-15],
        ],
    ],
    dtype=np.float64,
)

# Molar masses, kg/mol (standard atomic weights).
_M_C = 12.0107e-3
_M_H = 1.00794e-3
_M_SPECIES = np.array([28.0134e-3, 31.9988e-3, 39.948e-3, 44.0095e-3, 18.01528e-3])

# Dry air composition by mole (N2, O2, Ar, CO2, H2O), normalised.
_X_AIR_RAW = np.array([0.78084, 0.209476, 0.00934, 0.000314, 0.0])
_X_AIR = _X_AIR_RAW / _X_AIR_RAW.sum()

# Fuel C12H23.
_FUEL_C = 12.0
_FUEL_H = 23.0
_M_FUEL = _FUEL_C * _M_C + _FUEL_H * _M_H


def _base_sets():
    """Build the per-kg coefficient sets of dry air and stoichiometric products.

    Returns (cp_coeffs[2, 2, 5] in J/(kg K) per power of T, R[2] in J/(kg K), L0) where
    base index 0 is dry air and 1 is stoichiometric products.
    """
    m_air = float(np.dot(_X_AIR, _M_SPECIES))
    o2_per_fuel = _FUEL_C + _FUEL_H / 4.0  # mol O2 per mol fuel
    n_air = o2_per_fuel / _X_AIR[1]  # mol air per mol fuel
    l0 = n_air * m_air / _M_FUEL
    # Stoichiometric products per mol fuel.
    n_prod = n_air * _X_AIR.copy()
    n_prod[1] = 0.0
    n_prod[3] += _FUEL_C
    n_prod[4] += _FUEL_H / 2.0
    mass_prod = n_air * m_air + _M_FUEL
    # Element balance check of the product mass (kept as a cheap import-time sanity check).
    assert abs(float(np.dot(n_prod, _M_SPECIES)) - mass_prod) < 1e-9 * mass_prod
    cp_sets = np.empty((2, 2, 5))
    r_sets = np.empty(2)
    for b, (moles, mass) in enumerate(((_X_AIR, m_air), (n_prod, mass_prod))):
        for r in range(2):
            cp_sets[b, r, :] = RU * np.dot(moles, _A_SPECIES[:, r, :]) / mass
        r_sets[b] = RU * float(np.sum(moles)) / mass
    return cp_sets, r_sets, float(l0)


def _poly_h(c, t):
    """Indefinite integral of cp (no constant), J/kg, for numpy coefficient vector c."""
    return t * (c[0] + t * (c[1] / 2 + t * (c[2] / 3 + t * (c[3] / 4 + t * c[4] / 5))))


def _poly_s(c, t):
    """Indefinite integral of cp/T (no constant), J/(kg K), for numpy coefficient vector c."""
    return c[0] * math.log(t) + t * (c[1] + t * (c[2] / 2 + t * (c[3] / 3 + t * c[4] / 4)))


_CP_SETS, _R_SETS, _L0 = _base_sets()

L0 = _L0
"""Stoichiometric air/fuel mass ratio of C12H23 with the dry air above (about 14.67)."""
FAR_STOICH = 1.0 / L0
"""Stoichiometric fuel-air ratio, kg fuel / kg air."""
R_AIR = float(_R_SETS[0])
"""Gas constant of dry air, J/(kg K)."""

# Integration constants: low range referred to T_REF, high range matched at T_SWITCH.
_H_CONST = np.empty((2, 2))
_S_CONST = np.empty((2, 2))
for _b in range(2):
    _lo = _CP_SETS[_b, 0]
    _hi = _CP_SETS[_b, 1]
    _H_CONST[_b, 0] = -_poly_h(_lo, T_REF)
    _S_CONST[_b, 0] = -_poly_s(_lo, T_REF)
    _H_CONST[_b, 1] = _poly_h(_lo, T_SWITCH) + _H_CONST[_b, 0] - _poly_h(_hi, T_SWITCH)
    _S_CONST[_b, 1] = _poly_s(_lo, T_SWITCH) + _S_CONST[_b, 0] - _poly_s(_hi, T_SWITCH)

# Flattened per-range arrays for the jitted kernels: value = air + y * (stoich - air).
# _CA/_CD: cp coefficients [range, k]; _HA/_HD: h constants [range]; _SA/_SD: phi constants.
_CA = np.ascontiguousarray(_CP_SETS[0])
_CD = np.ascontiguousarray(_CP_SETS[1] - _CP_SETS[0])
_HA = np.ascontiguousarray(_H_CONST[0])
_HD = np.ascontiguousarray(_H_CONST[1] - _H_CONST[0])
_SA = np.ascontiguousarray(_S_CONST[0])
_SD = np.ascontiguousarray(_S_CONST[1] - _S_CONST[0])
_RA = R_AIR
_RD = float(_R_SETS[1] - _R_SETS[0])
_ONE_PLUS_L0 = 1.0 + L0
_MAX_ITER = 30
_LAST_STEP_K = 1e-5  # a Newton step this small is the last: |f''/2f'| < 2e-3 /K for h, phi


# ---------------------------------------------------------------------------------------
# Jitted kernels
# ---------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _y_stoich(far):
    """Mass fraction of stoichiometric products in the mixture at fuel-air ratio far."""
    return far * _ONE_PLUS_L0 / (1.0 + far)


@njit(cache=True, error_model="numpy")
def _coeffs(t, y):
    """Blend cp coefficients (J/(kg K) per power of T) for temperature t and fraction y."""
    r = 0 if t < T_SWITCH else 1
    c0 = _CA[r, 0] + y * _CD[r, 0]
    c1 = _CA[r, 1] + y * _CD[r, 1]
    c2 = _CA[r, 2] + y * _CD[r, 2]
    c3 = _CA[r, 3] + y * _CD[r, 3]
    c4 = _CA[r, 4] + y * _CD[r, 4]
    return r, c0, c1, c2, c3, c4


@njit(cache=True, error_model="numpy")
def _h_cp(t, y):
    """Return (h, cp) at temperature t (K) and stoichiometric-product mass fraction y."""
    r, c0, c1, c2, c3, c4 = _coeffs(t, y)
    cpv = c0 + t * (c1 + t * (c2 + t * (c3 + t * c4)))
    hv = t * (c0 + t * (c1 * 0.5 + t * (c2 / 3.0 + t * (c3 * 0.25 + t * c4 * 0.2))))
    hv += _HA[r] + y * _HD[r]
    return hv, cpv


@njit(cache=True, error_model="numpy")
def _phi_cp(t, y):
    """Return (phi, cp) at temperature t (K) and stoichiometric-product mass fraction y."""
    r, c0, c1, c2, c3, c4 = _coeffs(t, y)
    cpv = c0 + t * (c1 + t * (c2 + t * (c3 + t * c4)))
    pv = c0 * math.log(t) + t * (c1 + t * (c2 * 0.5 + t * (c3 / 3.0 + t * c4 * 0.25)))
    pv += _SA[r] + y * _SD[r]
    return pv, cpv


@njit(cache=True, error_model="numpy")
def _clip(t):
    """Clip a temperature iterate to [T_MIN, T_MAX] (NaN maps to T_MIN)."""
    if t > T_MAX:
        return T_MAX
    if t >= T_MIN:
        return t
    return T_MIN


# ---------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def h(T, far):
    """Sensible specific enthalpy, J/kg, zero at T_REF for every composition.

    T: static or total temperature, K.  far: fuel-air ratio, kg fuel / kg dry air.
    """
    return _h_cp(T, _y_stoich(far))[0]


@njit(cache=True, error_model="numpy")
def cp(T, far):
    """Specific heat at constant pressure, J/(kg K), at temperature T (K) and far."""
    _r, c0, c1, c2, c3, c4 = _coeffs(T, _y_stoich(far))
    return c0 + T * (c1 + T * (c2 + T * (c3 + T * c4)))


@njit(cache=True, error_model="numpy")
def gas_constant(far):
    """Specific gas constant R, J/(kg K), of the mixture at fuel-air ratio far."""
    return _RA + _y_stoich(far) * _RD


@njit(cache=True, error_model="numpy")
def gamma(T, far):
    """Ratio of specific heats cp/(cp - R), dimensionless, at T (K) and far."""
    c = cp(T, far)
    return c / (c - gas_constant(far))


@njit(cache=True, error_model="numpy")
def phi(T, far):
    """Entropy function: integral of cp/T dT from T_REF to T, J/(kg K).

    The isentropic relation is phi(T2) - phi(T1) = R ln(p2/p1).  Entropy of mixing is
    excluded.
    """
    return _phi_cp(T, _y_stoich(far))[0]


@njit(cache=True, error_model="numpy")
def _invert(target, far, t_guess, entropy):
    """Newton on T for h(T) = target (entropy False) or phi(T) = target (entropy True).

    Derivatives cp and cp/T; iterates clipped to [T_MIN, T_MAX]; stops after a step below
    ``_LAST_STEP_K`` (the error after it is then below 1e-11 K) or 1e-13 relative, or after
    _MAX_ITER iterations.
    """
    y = _y_stoich(far)
    t = _clip(t_guess)
    for _ in range(_MAX_ITER):
        if entropy:
            pv, cpv = _phi_cp(t, y)
            dt = (target - pv) * t / cpv
        else:
            hv, cpv = _h_cp(t, y)
            dt = (target - hv) / cpv
        t_new = _clip(t + dt)
        step = abs(t_new - t)
        t = t_new
        if step < _LAST_STEP_K or step < 1e-13 * t:
            break
    return t


@njit(cache=True, error_model="numpy")
def t_from_h(hval, far, t_guess):
    """Temperature, K, whose sensible enthalpy at far equals hval (J/kg), by Newton.

    t_guess (K) may be anything in 150-3000 K; iterates are clipped to [150, 3500] K.
    Converges to within 1e-11 K in at most 30 iterations (``_invert``).
    """
    return _invert(hval, far, t_guess, False)


@njit(cache=True, error_model="numpy")
def t_from_phi(phival, far, t_guess):
    """Temperature, K, whose entropy function at far equals phival (J/(kg K)), by Newton.

    Derivative dphi/dT = cp/T.  t_guess (K) may be anything in 150-3000 K; iterates are
    clipped to [150, 3500] K.  Converges to within 1e-11 K (``_invert``).
    """
    return _invert(phival, far, t_guess, True)


@njit(cache=True, error_model="numpy")
def t_isentropic_near(t_in, far, pr, t_guess):
    """Exit temperature, K, of an isentropic process from t_in (K) with pressure ratio pr.

    pr = p_exit/p_inlet (> 1 compression, < 1 expansion); solves phi(T2) = phi(T1) + R ln(pr)
    from t_guess (K: e.g. the component's last result, which saves Newton iterations), or
    with t_guess not a temperature (0, NaN) from the constant-gamma estimate.
    """
    y = _y_stoich(far)
    p1, cp1 = _phi_cp(t_in, y)
    rg = _RA + y * _RD
    lnpr = math.log(pr)
    if not t_guess > 0.0:
        t_guess = t_in * math.exp(lnpr * rg / cp1)
    return t_from_phi(p1 + rg * lnpr, far, t_guess)


@njit(cache=True, error_model="numpy")
def t_isentropic(t_in, far, pr):
    """``t_isentropic_near`` from the constant-gamma estimate."""
    return t_isentropic_near(t_in, far, pr, 0.0)


@njit(cache=True, error_model="numpy")
def h_fuel(t_fuel):
    """Sensible enthalpy of liquid fuel at t_fuel (K), J/kg: CP_FUEL*(t_fuel - T_REF)."""
    return CP_FUEL * (t_fuel - T_REF)


@njit(cache=True, error_model="numpy")
def far_from_alpha(alpha):
    """Fuel-air ratio (kg/kg) for excess-air coefficient alpha: 1/(alpha*L0).

    alpha >= ALPHA_INF (1e30, also inf) returns exactly 0.0.
    """
    if alpha >= ALPHA_INF:
        return 0.0
    return 1.0 / (alpha * L0)


@njit(cache=True, error_model="numpy")
def alpha_from_far(far):
    """Excess-air coefficient alpha = 1/(far*L0), dimensionless.

    far <= 0 (pure air) returns ALPHA_INF = 1e30 instead of inf, so that downstream
    arithmetic stays finite.
    """
    if far <= 0.0:
        return ALPHA_INF
    return 1.0 / (far * L0)


@njit(cache=True, error_model="numpy")
def far_of_mixture(w_a, far_a, w_b, far_b):
    """Fuel-air ratio (kg/kg) of two mixed streams; fuel mass and air mass are conserved.

    w_a, w_b: total stream mass flows (air + fuel), kg/s; far_a, far_b: their fuel-air
    ratios.  Returns 0.0 if the mixed air flow is not positive.
    """
    air_a = w_a / (1.0 + far_a)
    air_b = w_b / (1.0 + far_b)
    air = air_a + air_b
    if air <= 0.0:
        return 0.0
    return (air_a * far_a + air_b * far_b) / air
