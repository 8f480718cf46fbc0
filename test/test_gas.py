"""Tests of vce_ros.engine.thermo.gas against published air tables and internal consistency."""

import math

import numpy as np
import pytest

from vce_ros.engine.thermo import gas

# Ideal-gas cp of air, J/(kg K): NBS Circular 564 (1955), "Tables of Thermal Properties of
# Gases", as reproduced at ent.ohiou.edu/~thermo (Potter, specific_heat/air_Cp_Cv.html).
CP_AIR_NBS = [
    (250.0, 1003.0),
    (300.0, 1005.0),
    (400.0, 1013.0),
    (500.0, 1029.0),
    (600.0, 1051.0),
    (700.0, 1075.0),
    (800.0, 1099.0),
    (900.0, 1121.0),
    (1000.0, 1142.0),
]

# Ideal-gas properties of air, Cengel Table A-17 / Moran & Shapiro Table A-22 (from Keenan
# & Kaye, Gas Tables): T (K), h (kJ/kg), s0 (kJ/(kg K)).
AIR_TABLE_A17 = {
    300.0: (300.19, 1.70203),
    500.0: (503.02, 2.21952),
    800.0: (821.95, 2.71787),
    1000.0: (1046.04, 2.96770),
    1400.0: (1515.42, 3.36200),
    1500.0: (1635.97, 3.44516),
    1600.0: (1757.57, 3.52353),
    2000.0: (2252.1, 3.8005),
}

FARS = [0.0, 0.01, 0.03, 1.0 / gas.L0]
T_GRID = np.linspace(220.0, 2400.0, 110)


@pytest.mark.parametrize("t,cp_ref", CP_AIR_NBS)
def test_cp_air_vs_nbs_table(t, cp_ref):
    """Dry-air cp matches NBS Circular 564 to 0.3 %."""
    assert gas.cp(t, 0.0) == pytest.approx(cp_ref, rel=3e-3)


def test_cp_air_1500_vs_table_a17():
    """Dry-air cp at 1500 K matches the Table A-17 enthalpy slope to 0.3 %."""
    # central difference of Table A-17 enthalpies around 1500 K: 1210.75 J/(kg K)
    h14, h16 = AIR_TABLE_A17[1400.0][0], AIR_TABLE_A17[1600.0][0]
    cp_ref = (h16 - h14) * 1e3 / 200.0
    assert gas.cp(1500.0, 0.0) == pytest.approx(cp_ref, rel=3e-3)


@pytest.mark.parametrize("t", [500.0, 800.0, 1000.0, 1500.0, 2000.0])
def test_enthalpy_difference_vs_table(t):
    """h(T) - h(300 K) of dry air matches Table A-17 to 0.3 %."""
    dh_ref = (AIR_TABLE_A17[t][0] - AIR_TABLE_A17[300.0][0]) * 1e3
    assert gas.h(t, 0.0) - gas.h(300.0, 0.0) == pytest.approx(dh_ref, rel=3e-3)


@pytest.mark.parametrize("t", [500.0, 1000.0, 1500.0, 2000.0])
def test_entropy_function_difference_vs_table(t):
    """phi(T) - phi(300 K) of dry air matches Table A-17 s0 to 0.3 %."""
    ds_ref = (AIR_TABLE_A17[t][1] - AIR_TABLE_A17[300.0][1]) * 1e3
    assert gas.phi(t, 0.0) - gas.phi(300.0, 0.0) == pytest.approx(ds_ref, rel=3e-3)


def test_gas_constant_and_gamma_of_air():
    """R of air is 287.0 J/(kg K) and gamma(300 K) is 1.400."""
    assert gas.gas_constant(0.0) == pytest.approx(287.0, abs=0.1)
    assert gas.gamma(300.0, 0.0) == pytest.approx(1.400, abs=0.002)
    assert gas.R_AIR == gas.gas_constant(0.0)


def test_stoichiometric_ratio():
    """L0 of C12H23 with air lies in the accepted 14.5-14.8 band."""
    assert 14.5 <= gas.L0 <= 14.8
    assert gas.FAR_STOICH == pytest.approx(1.0 / gas.L0)


@pytest.mark.parametrize("far", FARS)
def test_datum_zero_at_t_ref(far):
    """Enthalpy and phi are zero at T_REF for every composition."""
    assert abs(gas.h(gas.T_REF, far)) < 1e-8
    assert abs(gas.phi(gas.T_REF, far)) < 1e-11


@pytest.mark.parametrize("far", FARS)
def test_continuity_at_range_switch(far):
    """Enthalpy and phi are continuous at 1000 K; the cp step is tiny."""
    lo, hi = np.nextafter(1000.0, 0.0), 1000.0
    assert gas.h(lo, far) == pytest.approx(gas.h(hi, far), abs=1e-6)
    assert gas.phi(lo, far) == pytest.approx(gas.phi(hi, far), abs=1e-9)
    assert gas.cp(lo, far) == pytest.approx(gas.cp(hi, far), rel=1e-4)


@pytest.mark.parametrize("far", FARS)
def test_t_from_h_inverse(far):
    """t_from_h inverts h to 1e-9 K from any guess."""
    for t in T_GRID:
        hv = gas.h(t, far)
        for guess in (150.0, 300.0, 1000.0, 3000.0):
            assert abs(gas.t_from_h(hv, far, guess) - t) < 1e-9


@pytest.mark.parametrize("far", FARS)
def test_t_from_phi_inverse(far):
    """t_from_phi inverts phi to 1e-9 K from any guess."""
    for t in T_GRID:
        pv = gas.phi(t, far)
        for guess in (150.0, 300.0, 1000.0, 3000.0):
            assert abs(gas.t_from_phi(pv, far, guess) - t) < 1e-9


@pytest.mark.parametrize("far", FARS)
def test_cp_is_derivative_of_h_and_phi(far):
    """The cp equals dh/dT and cp/T equals dphi/dT (central differences)."""
    dt = 1e-2
    for t in np.linspace(220.0, 2400.0, 45):
        if abs(t - 1000.0) < 1.0:
            continue
        dh = (gas.h(t + dt, far) - gas.h(t - dt, far)) / (2 * dt)
        dphi = (gas.phi(t + dt, far) - gas.phi(t - dt, far)) / (2 * dt)
        c = gas.cp(t, far)
        assert dh == pytest.approx(c, rel=1e-6)
        assert dphi == pytest.approx(c / t, rel=1e-6)


def test_properties_are_linear_blends_in_product_fraction():
    """h, cp, phi and R blend linearly in the product mass fraction."""
    fs = 1.0 / gas.L0
    far = 0.02
    y = far * (1.0 + gas.L0) / (1.0 + far)
    for t in (300.0, 900.0, 1700.0):
        for fn in (gas.h, gas.cp, gas.phi):
            blend = (1.0 - y) * fn(t, 0.0) + y * fn(t, fs)
            assert fn(t, far) == pytest.approx(blend, rel=1e-12, abs=1e-9)
    rb = (1.0 - y) * gas.gas_constant(0.0) + y * gas.gas_constant(fs)
    assert gas.gas_constant(far) == pytest.approx(rb, rel=1e-13)


def test_combustor_energy_balance():
    """Burning far = 0.025 into 800 K air gives a physically sensible T4."""
    # Burning far = 0.025 in air at 800 K (eta = 1, fuel at T_REF).  The temperature rise
    # of about 835 K agrees with the standard combustor charts (e.g. Walsh & Fletcher,
    # Gas Turbine Performance): a mean products cp of about 1.23 kJ/(kg K) gives
    # dT = far*LHV/((1+far)*cp) = 1.05e6/1230 = 853 K.
    far, t3 = 0.025, 800.0
    h4 = (gas.h(t3, 0.0) + far * (gas.HF_LHV + gas.h_fuel(gas.T_REF))) / (1.0 + far)
    t4 = gas.t_from_h(h4, far, 1000.0)
    assert 1600.0 < t4 < 1700.0
    # residual of the balance is zero at the solved T4
    lhs = gas.h(t3, 0.0) + far * gas.HF_LHV
    assert lhs == pytest.approx((1.0 + far) * gas.h(t4, far), rel=1e-12)


def test_stoichiometric_flame_temperature_without_dissociation():
    """Stoichiometric flame temperature from T_REF is about 2400 K."""
    fs = 1.0 / gas.L0
    h4 = fs * gas.HF_LHV / (1.0 + fs)
    t_ad = gas.t_from_h(h4, fs, 1500.0)
    assert 2300.0 < t_ad < 2500.0


def test_isentropic_compression_and_expansion():
    """t_isentropic matches constant-gamma estimate and is reversible."""
    t2 = gas.t_isentropic(288.15, 0.0, 2.0)
    assert t2 == pytest.approx(288.15 * 2.0 ** (0.4 / 1.4), abs=1.0)
    assert gas.t_isentropic(t2, 0.0, 0.5) == pytest.approx(288.15, abs=1e-9)
    # expansion of hot products and back
    t5 = gas.t_isentropic(1600.0, 0.025, 1.0 / 3.0)
    assert t5 < 1600.0
    assert abs(gas.t_isentropic(t5, 0.025, 3.0) - 1600.0) < 1e-9
    # phi relation holds
    r = gas.gas_constant(0.025)
    assert gas.phi(t5, 0.025) - gas.phi(1600.0, 0.025) == pytest.approx(
        r * math.log(1.0 / 3.0), rel=1e-12
    )


def test_h_fuel():
    """Liquid fuel enthalpy is CP_FUEL*(T - T_REF)."""
    assert gas.h_fuel(gas.T_REF) == 0.0
    assert gas.h_fuel(gas.T_REF + 10.0) == pytest.approx(10.0 * gas.CP_FUEL)


def test_alpha_far_conversion():
    """The alpha and far values convert into each other; far = 0 maps to ALPHA_INF."""
    assert gas.alpha_from_far(0.0) == gas.ALPHA_INF
    assert gas.far_from_alpha(gas.ALPHA_INF) == 0.0
    assert gas.far_from_alpha(math.inf) == 0.0
    assert gas.alpha_from_far(1.0 / gas.L0) == pytest.approx(1.0)
    for alpha in (1.0, 2.5, 4.0):
        assert gas.alpha_from_far(gas.far_from_alpha(alpha)) == pytest.approx(alpha, rel=1e-14)


def test_far_of_mixture_conserves_fuel_and_air():
    """far_of_mixture conserves fuel and air mass."""
    w_a, far_a, w_b, far_b = 30.0, 0.0, 20.0, 0.03
    far = gas.far_of_mixture(w_a, far_a, w_b, far_b)
    air = w_a / (1 + far_a) + w_b / (1 + far_b)
    fuel = w_a * far_a / (1 + far_a) + w_b * far_b / (1 + far_b)
    assert far == pytest.approx(fuel / air, rel=1e-14)
    assert (1.0 + far) * air == pytest.approx(w_a + w_b, rel=1e-14)
    assert gas.far_of_mixture(10.0, 0.02, 5.0, 0.02) == pytest.approx(0.02, rel=1e-14)
    assert gas.far_of_mixture(0.0, 0.0, 0.0, 0.0) == 0.0


def test_cp_positive_and_gamma_physical_over_range():
    """The gamma stays physical over the whole clip range."""
    for far in FARS:
        for t in np.linspace(gas.T_MIN, gas.T_MAX, 200):
            g = gas.gamma(t, far)
            assert 1.2 < g < 1.41
