"""Tests of vce_ros.engine.maps.tables (format, interpolation) and the default maps."""

import os

import numpy as np
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.maps.generator import (B_E, MAIN_BETAS, N_EXT, default_maps, generate,
                                           main_to_beta)
from vce_ros.engine.maps.tables import (
    CompressorMap,
    TurbineMap,
    compressor_beta_from_pr,
    compressor_lookup,
    compressor_surge_margin,
    format_map,
    pack_map,
    pack_maps,
    parse_map,
    read_map,
    turbine_lookup,
    write_map,
)

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG_MAPS = os.path.join(HERE, "..", "config", "maps")
COMPRESSORS = ("fan", "cdfs", "hpc")
TURBINES = ("hpt", "lpt")


@pytest.fixture(scope="module")
def maps():
    """Load the five maps as shipped in config/maps."""
    return {n: read_map(os.path.join(CONFIG_MAPS, f"{n}.map")) for n in COMPRESSORS + TURBINES}


# ----------------------------------------------------------------- file format


def test_shipped_files_match_generator(maps):
    """The files in config/maps are exactly what the generator produces."""
    gen = default_maps()
    for name, m in maps.items():
        for a, b in zip(m, gen[name]):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", COMPRESSORS + TURBINES)
def test_round_trip(tmp_path, maps, name):
    """write_map then read_map gives identical float64 arrays."""
    m = maps[name]
    path = tmp_path / f"{name}.map"
    write_map(path, m, name, "round trip\nsecond comment line")
    back = read_map(path)
    assert type(back) is type(m)
    for a, b in zip(m, back):
        assert a.dtype == np.float64 and b.dtype == np.float64
        np.testing.assert_array_equal(a, b)
    # perturbed values with many digits also survive exactly
    rng = np.random.default_rng(1)
    m2 = m._replace(eta=m.eta * (1.0 + 1e-9 * rng.random(m.eta.shape)))
    write_map(path, m2, name)
    np.testing.assert_array_equal(read_map(path).eta, m2.eta)


def _text(maps, name):
    return format_map(maps[name], name, "test")


def _replace_block_row(text, block, row, new):
    lines = text.splitlines()
    k = lines.index(block)
    lines[k + 1 + row] = new
    return "\n".join(lines) + "\n"


def test_non_monotone_axis_raises(maps):
    """A non-monotone speed, beta or turbine pr axis raises ValueError naming the block."""
    m = maps["fan"]
    sp = m.speed.copy()
    sp[3], sp[4] = sp[4], sp[3]
    text = _replace_block_row(_text(maps, "fan"), "speed", 0, " ".join(repr(float(v)) for v in sp))
    with pytest.raises(ValueError, match="block 'speed'.*increasing"):
        parse_map(text, "x.map")
    b = maps["fan"].beta.copy()
    b[5] = b[7]
    text = _replace_block_row(_text(maps, "fan"), "beta", 0, " ".join(repr(float(v)) for v in b))
    with pytest.raises(ValueError, match="x.map: block 'beta'"):
        parse_map(text, "x.map")
    p = maps["hpt"].pr.copy()
    p[-1] = p[-3]
    text = _replace_block_row(_text(maps, "hpt"), "pr", 0, " ".join(repr(float(v)) for v in p))
    with pytest.raises(ValueError, match="block 'pr'"):
        parse_map(text, "x.map")


@pytest.mark.parametrize("name", ("fan", "lpt"))
def test_eta_out_of_range_raises(maps, name):
    """An efficiency of 1.0 raises ValueError naming the eta block."""
    row = maps[name].eta[2].copy()
    row[4] = 1.0
    text = _replace_block_row(_text(maps, name), "eta", 2, " ".join(repr(float(v)) for v in row))
    with pytest.raises(ValueError, match="block 'eta'.*0 < eta < 1"):
        parse_map(text, "x.map")


def test_other_validation_errors(maps):
    """PR/Wc monotonicity, table size, NaN, design, kind and foreign blocks are rejected."""
    text = _text(maps, "fan")
    # PR falling with beta on a speed line
    row = maps["fan"].pr[5].copy()
    row[10] = row[12]
    with pytest.raises(ValueError, match="block 'pr'"):
        parse_map(_replace_block_row(text, "pr", 5, " ".join(repr(float(v)) for v in row)))
    # Wc rising with beta
    row = maps["fan"].wc[5].copy()
    row[10] = row[8]
    with pytest.raises(ValueError, match="block 'wc'"):
        parse_map(_replace_block_row(text, "wc", 5, " ".join(repr(float(v)) for v in row)))
    # wrong table size
    row = maps["fan"].wc[5][:-1]
    with pytest.raises(ValueError, match="block 'wc'.*rows"):
        parse_map(_replace_block_row(text, "wc", 5, " ".join(repr(float(v)) for v in row)))
    nb = maps["fan"].beta.size
    with pytest.raises(ValueError, match="block 'eta'.*finite"):
        parse_map(_replace_block_row(text, "eta", 0, " ".join(["nan"] * nb)))
    beta_d = repr(float(maps["fan"].design[1]))
    assert f"design 1.0 {beta_d}" in text
    with pytest.raises(ValueError, match="block 'design'"):
        parse_map(text.replace(f"design 1.0 {beta_d}", f"design 1.5 {beta_d}"))
    with pytest.raises(ValueError, match="block 'kind'"):
        parse_map(text.replace("kind compressor", "kind pump"))
    with pytest.raises(ValueError, match="block 'beta'"):
        parse_map(_text(maps, "hpt").replace("\npr\n", "\nbeta\n"))


def test_generate_writes_valid_files(tmp_path):
    """generate() writes five commented, valid map files."""
    paths = generate(str(tmp_path))
    assert sorted(os.path.basename(p) for p in paths) == sorted(
        f"{n}.map" for n in COMPRESSORS + TURBINES)
    for p in paths:
        with open(p) as fh:
            assert fh.read().startswith("#")
        assert isinstance(read_map(p), (CompressorMap, TurbineMap))


# ----------------------------------------------------------------- interpolation


@pytest.mark.parametrize("name", COMPRESSORS)
def test_compressor_reproduces_nodes(maps, name):
    """Compressor interpolation returns the grid values at the nodes."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    for i, n in enumerate(m.speed):
        for j, b in enumerate(m.beta):
            wc, pr, eta, off = compressor_lookup(pm, n, b)
            assert off == 0.0
            assert abs(wc - m.wc[i, j]) < 1e-12
            assert abs(pr - m.pr[i, j]) < 1e-12
            assert abs(eta - m.eta[i, j]) < 1e-12


@pytest.mark.parametrize("name", TURBINES)
def test_turbine_reproduces_nodes(maps, name):
    """Turbine interpolation returns the grid values at the nodes."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    for i, n in enumerate(m.speed):
        for j, p in enumerate(m.pr):
            wc, eta, off = turbine_lookup(pm, n, p)
            assert off == 0.0
            assert abs(wc - m.wc[i, j]) < 1e-12
            assert abs(eta - m.eta[i, j]) < 1e-12


def _jumps(f, xs, h):
    """Slope jumps |f'(x+) - f'(x-)| at the interior nodes: (interpolant, bilinear).

    The interpolant's one-sided slopes come from finite differences with step h;
    the bilinear (piecewise-linear) scheme's from the secants through the nodes.
    """
    ys = np.array([f(x) for x in xs])
    sec = np.diff(ys) / np.diff(xs)
    lin = np.abs(np.diff(sec))
    herm = np.array([abs((f(x + h) - f(x)) / h - (f(x) - f(x - h)) / h) for x in xs[1:-1]])
    return herm, lin


@pytest.mark.parametrize("name", COMPRESSORS)
def test_compressor_c1(maps, name):
    """Compressor slopes are continuous across grid lines where bilinear ones jump."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    tol = 1e-4
    for field in (0, 1, 2):
        for b0 in (0.12, 0.52, 0.93):
            herm, lin = _jumps(lambda n, b0=b0, k=field: compressor_lookup(pm, n, b0)[k], m.speed, 1e-6)
            assert herm.max() < tol, (field, b0, herm)
            assert lin.min() > tol, (field, b0, lin)  # bilinear would fail here
        for n0 in (0.36, 0.87, 1.07):
            # small step: the steep choke extension is curved (the one-sided slopes of a
            # C1 curve still differ by about h |f''|)
            herm, lin = _jumps(lambda b, n0=n0, k=field: compressor_lookup(pm, n0, b)[k], m.beta, 1e-8)
            assert herm.max() < tol, (field, n0, herm)
            # the choke extension continues the main part with its first secant, so at the
            # junction node (beta = B_E) a bilinear Wc has almost no slope jump either
            lin = np.delete(lin, N_EXT - 1)
            assert lin.min() > tol, (field, n0, lin)


@pytest.mark.parametrize("name", TURBINES)
def test_turbine_c1(maps, name):
    """Turbine slopes are continuous across grid lines where bilinear ones jump."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    tol = 2e-5
    for field in (0, 1):
        for p0 in (1.3, 2.2, 3.4):
            herm, lin = _jumps(lambda n, p0=p0, k=field: turbine_lookup(pm, n, p0)[k], m.speed, 1e-7)
            assert herm.max() < tol, (field, p0, herm)
            assert lin.min() > tol, (field, p0, lin)
        for n0 in (0.55, 0.93, 1.12):
            # small step: the flow is steep and curved towards PR = 1
            herm, lin = _jumps(lambda p, n0=n0, k=field: turbine_lookup(pm, n0, p)[k], m.pr, 1e-8)
            assert herm.max() < tol, (field, n0, herm)
            # the PR lines become straight where choked; bilinear fails on most of them
            assert np.mean(lin > tol) > 0.75, (field, n0, lin)


def test_smooth_between_nodes_not_linear(maps):
    """Midpoint values differ from the linear average where the map is curved."""
    m = maps["hpc"]
    pm = pack_map(m)  # what the njit lookups read
    i = int(np.searchsorted(m.speed, 1.0))
    for j in (0, N_EXT):  # first cell of the choke extension, first of the main part
        _, pr, _, _ = compressor_lookup(pm, 1.0, 0.5 * (m.beta[j] + m.beta[j + 1]))
        assert abs(pr - 0.5 * (m.pr[i, j] + m.pr[i, j + 1])) > 1e-5


# ----------------------------------------------------------------- shapes


@pytest.mark.parametrize("name", COMPRESSORS)
def test_compressor_shape(maps, name):
    """Speed lines, surge line, choke, efficiency peak and design point look right."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    assert m.speed[0] <= 0.2 + 1e-12 and m.speed[-1] >= 1.25 - 1e-12
    assert 12 <= m.speed.size <= 18
    assert np.all(np.diff(m.pr, axis=1) > 0.0)
    assert np.all(np.diff(m.wc, axis=1) < 0.0)
    # the same along finely interpolated speed lines
    for n in np.linspace(m.speed[0], m.speed[-1], 37):
        vals = np.array([compressor_lookup(pm, n, b)[:2] for b in np.linspace(0, 1, 201)])
        assert np.all(np.diff(vals[:, 1]) > 0.0), n
        assert np.all(np.diff(vals[:, 0]) <= 0.0), n
    assert np.all(np.diff(m.pr[:, -1]) > 0.0)  # surge PR rises with speed
    assert np.all(np.diff(m.wc[:, -1]) > 0.0)  # surge flow rises with speed
    assert np.all(np.diff(m.wc[:, 0]) > 0.0)  # choke flow rises with speed
    assert np.all(m.pr[:, 0] > 1.0) and np.all(m.wc > 0.0)
    i, _ = np.unravel_index(np.argmax(m.eta), m.eta.shape)
    assert 0.8 <= m.speed[i] <= 1.05
    # design point: near peak efficiency, with some surge margin
    wc, pr, eta, off = compressor_lookup(pm, m.design[0], m.design[1])
    assert off == 0.0 and m.design[0] == 1.0 and m.design[1] == main_to_beta(0.55)
    assert eta > m.eta.max() - 0.02
    sm = compressor_surge_margin(pm, m.design[0], wc, pr)
    assert 0.15 <= sm <= 0.25


@pytest.mark.parametrize("name", TURBINES)
def test_turbine_shape(maps, name):
    """Turbine flow rises with PR and is choked at the top; eta peaks at design."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    assert np.all(np.diff(m.wc, axis=1) >= 0.0)
    k = int(np.searchsorted(m.speed, 1.0))
    assert m.speed[k] == 1.0
    top = m.pr >= m.pr[0] + 0.8 * (m.pr[-1] - m.pr[0])
    w = m.wc[k, top]
    assert (w.max() - w.min()) / w.max() < 0.01
    # fine check of the interpolated flow
    pf = np.linspace(m.pr[0], m.pr[-1], 400)
    wf = np.array([turbine_lookup(pm, 1.0, p)[0] for p in pf])
    assert np.all(np.diff(wf) >= -1e-12)
    # efficiency peaks at the design point
    _, ed, off = turbine_lookup(pm, m.design[0], m.design[1])
    assert off == 0.0 and ed >= m.eta.max() - 1e-3


# ----------------------------------------------------------------- clamping


def test_compressor_clamping(maps):
    """Out-of-range nc or beta is clamped to the edge and flagged."""
    m = maps["fan"]
    pm = pack_map(m)  # what the njit lookups read
    for n in (0.5, 0.93, 1.0):
        on = compressor_lookup(pm, n, 1.0)
        hi = compressor_lookup(pm, n, 1.3)
        assert on[3] == 0.0 and hi[3] == 1.0
        assert hi[:3] == on[:3]
        lo = compressor_lookup(pm, n, -0.2)
        assert lo[3] == 1.0 and lo[:3] == compressor_lookup(pm, n, 0.0)[:3]
    low = compressor_lookup(pm, 0.1, 0.4)
    assert low[3] == 1.0 and low[:3] == compressor_lookup(pm, m.speed[0], 0.4)[:3]
    high = compressor_lookup(pm, 1.4, 0.4)
    assert high[3] == 1.0 and high[:3] == compressor_lookup(pm, m.speed[-1], 0.4)[:3]
    assert compressor_lookup(pm, 0.77, 0.31)[3] == 0.0
    assert compressor_lookup(pm, np.nan, 0.31)[3] == 1.0


def test_turbine_clamping(maps):
    """Out-of-range nc or pr is clamped to the edge and flagged."""
    m = maps["hpt"]
    pm = pack_map(m)  # what the njit lookups read
    hi = turbine_lookup(pm, 1.0, 50.0)
    assert hi[2] == 1.0 and hi[:2] == turbine_lookup(pm, 1.0, m.pr[-1])[:2]
    lo = turbine_lookup(pm, 1.0, 1.0)
    assert lo[2] == 1.0 and lo[:2] == turbine_lookup(pm, 1.0, m.pr[0])[:2]
    low = turbine_lookup(pm, 0.1, 2.0)
    assert low[2] == 1.0 and low[:2] == turbine_lookup(pm, m.speed[0], 2.0)[:2]
    assert turbine_lookup(pm, 0.83, 2.7)[2] == 0.0


# ----------------------------------------------------------------- inversion, surge margin


@pytest.mark.parametrize("name", COMPRESSORS)
def test_beta_from_pr_inverts_lookup(maps, name):
    """compressor_beta_from_pr inverts compressor_lookup and clamps beyond the line ends."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    for n in np.linspace(m.speed[0], m.speed[-1], 29):
        for b in np.linspace(0.0, 1.0, 41):
            pr = compressor_lookup(pm, n, b)[1]
            bb, off = compressor_beta_from_pr(pm, n, pr)
            assert abs(bb - b) < 1e-10, (n, b, bb)
            assert off == 0.0
    n = 0.9
    pr_s = compressor_lookup(pm, n, 1.0)[1]
    pr_c = compressor_lookup(pm, n, 0.0)[1]
    assert compressor_beta_from_pr(pm, n, pr_s * 1.1) == (1.0, 1.0)
    assert compressor_beta_from_pr(pm, n, pr_c * 0.9) == (0.0, 1.0)
    b, off = compressor_beta_from_pr(pm, 0.1, compressor_lookup(pm, 0.1, 0.5)[1])
    assert off == 1.0 and abs(b - 0.5) < 1e-10


@pytest.mark.parametrize("name", COMPRESSORS)
def test_surge_margin(maps, name):
    """Surge margin is zero on the surge line, positive and growing below it."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    for n in np.linspace(0.25, 1.2, 20):
        wc, pr, _, _ = compressor_lookup(pm, n, 1.0)
        assert abs(compressor_surge_margin(pm, n, wc, pr)) < 1e-12
        prev = 0.0
        for b in (0.9, 0.7, 0.5, 0.3, 0.1, 0.0):
            wc, pr, _, _ = compressor_lookup(pm, n, b)
            sm = compressor_surge_margin(pm, n, wc, pr)
            assert sm > prev, (n, b, sm)
            prev = sm
        wc, pr, _, _ = compressor_lookup(pm, n, 1.0)
        assert compressor_surge_margin(pm, n, wc, pr * 1.05) < 0.0


def test_the_kernels_rows_read_as_their_maps(maps):
    """Each row of ``pack_maps`` (zero-padded to the longest) reads as its map's ``pack_map``."""
    names = COMPRESSORS + TURBINES
    rows = pack_maps([maps[n] for n in names])
    assert rows.shape[0] == 5 and rows.shape[1] == max(pack_map(maps[n]).size for n in names)
    for row, name in zip(rows, names):
        m = maps[name]
        lookup, axis = (compressor_lookup, m.beta) if name in COMPRESSORS else (turbine_lookup,
                                                                               m.pr)
        for x in np.linspace(axis[0], axis[-1], 7):
            for n in (m.speed[0], 0.93, m.speed[-1] + 0.1):
                assert lookup(row, n, x) == lookup(pack_map(m), n, x), (name, n, x)


# ----------------------------------------------------------------- coverage of the extended maps

# map lookups at the header's design point before the maps were extended (the engine scales
# each map with these, so they must not change)
DESIGN_LOOKUPS = {"fan": (1.0, 3.7, 0.86525), "cdfs": (1.0, 1.4, 0.87525),
                  "hpc": (1.0, 5.3, 0.8553), "hpt": (1.0000004035019625, 0.8900002293658941),
                  "lpt": (1.000001229491793, 0.9100005217745512)}
# sums of the node values (wc, [pr,] eta) of the region the maps had before they were
# extended: compressors speeds 0.3..1.15 x the main-part betas, turbines 0.4..1.15 x PR >= 1.05
OLD_REGION_SUMS = {"fan": (218.9412969, 747.347755, 211.70985639999998),
                   "cdfs": (223.35811859999998, 345.34443, 214.43985700000002),
                   "hpc": (204.83556199999998, 1007.3477770000001, 204.22370180000001),
                   "hpt": (323.8566957, 291.8529313), "lpt": (322.1693701, 299.1686601)}


def test_design_point_lookups_unchanged(maps):
    """The design point of every map gives the values the engine's scaling was built on."""
    for name in COMPRESSORS:
        m = maps[name]
        pm = pack_map(m)  # what the njit lookups read
        assert compressor_lookup(pm, m.design[0], m.design[1])[:3] == DESIGN_LOOKUPS[name]
    for name in TURBINES:
        m = maps[name]
        pm = pack_map(m)  # what the njit lookups read
        assert turbine_lookup(pm, m.design[0], m.design[1])[:2] == DESIGN_LOOKUPS[name]
    eng = load_engine()
    prs = [3.7, 1.25, 6.3] + list(eng.design.pr[3:])
    for k, name in enumerate(COMPRESSORS + TURBINES):
        look = DESIGN_LOOKUPS[name]
        pr_map = look[1] if name in COMPRESSORS else maps[name].design[1]
        assert eng.scales[k, 1] == pytest.approx((prs[k] - 1.0) / (pr_map - 1.0), rel=1e-12)
        assert eng.scales[k, 4] == 1.0


@pytest.mark.parametrize("name", COMPRESSORS + TURBINES)
def test_old_region_unchanged(maps, name):
    """The nodes of the region the maps covered before they were extended are unchanged."""
    m = maps[name]
    if name in COMPRESSORS:
        rows = (m.speed >= 0.3 - 1e-12) & (m.speed <= 1.15 + 1e-12)
        cols = np.isin(m.beta, main_to_beta(MAIN_BETAS))
        fields = (m.wc, m.pr, m.eta)
    else:
        rows = (m.speed >= 0.4 - 1e-12) & (m.speed <= 1.15 + 1e-12)
        cols = m.pr >= 1.05
        fields = (m.wc, m.eta)
    assert rows.sum() == 13 if name in COMPRESSORS else rows.sum() == 11
    for tab, ref in zip(fields, OLD_REGION_SUMS[name]):
        assert tab[np.ix_(rows, cols)].sum() == pytest.approx(ref, rel=1e-13, abs=0.0)


@pytest.mark.parametrize("name", COMPRESSORS)
def test_choke_extension(maps, name):
    """Every speed line runs on at choked flow down to PR <= 1.1, efficiency falling away."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    assert m.speed[0] <= 0.2 and m.speed[-1] >= 1.25
    assert np.all(m.pr[:, 0] > 1.0) and np.all(m.pr[:, 0] <= 1.1)
    j = int(np.searchsorted(m.beta, B_E))  # junction with the main part
    assert m.beta[j] == B_E and j == N_EXT
    rise = m.wc[:, 0] / m.wc[:, j] - 1.0
    assert np.all(rise >= 0.0) and np.all(rise < 0.03)  # nearly vertical: choked
    fast = m.speed >= 0.6
    assert np.all(m.eta[fast, 0] < 0.3 * m.eta[fast, j])
    assert np.all(m.eta > 0.0)
    # lookups on every speed line between the nodes: PR rising, Wc not rising, eta > 0
    for n in np.linspace(m.speed[0], m.speed[-1], 61):
        vals = np.array([compressor_lookup(pm, n, b)[:3] for b in np.linspace(0.0, B_E, 121)])
        assert vals[0, 1] <= 1.1 and np.all(np.diff(vals[:, 1]) > 0.0), n
        assert np.all(np.diff(vals[:, 0]) <= 0.0) and np.all(vals[:, 2] > 0.0), n


@pytest.mark.parametrize("name", TURBINES)
def test_turbine_low_pr_and_speed_range(maps, name):
    """Turbine maps reach PR <= 1.05 with the flow falling towards zero, speeds 0.2..1.3."""
    m = maps[name]
    pm = pack_map(m)  # what the njit lookups read
    assert m.pr[0] <= 1.05 and m.speed[0] <= 0.2 and m.speed[-1] >= 1.3
    assert np.all(m.wc[:, 0] < 0.4 * m.wc[:, -1])
    k = int(np.searchsorted(m.pr, 1.05))
    assert m.pr[k] == 1.05 and np.all(m.eta[:, 0] < 0.7 * m.eta[:, k])
    for n in np.linspace(m.speed[0], m.speed[-1], 27):
        vals = np.array([turbine_lookup(pm, n, p)[:2] for p in np.geomspace(m.pr[0], 1.2, 80)])
        assert np.all(np.diff(vals[:, 0]) > 0.0) and np.all(vals[:, 1] > 0.0), n


def _fuel_step(to, duration_s):
    from vce_ros.engine.solvers.flowpath import AUX
    from vce_ros.engine.solvers.simulation import Simulation
    eng = load_engine()
    sim = Simulation(eng, "nr", 0.001)
    sim.set_command("fuel_flow", to)
    off = [AUX.index("off_" + c) for c in COMPRESSORS + TURBINES]
    failed = off_map = 0
    for _ in range(int(round(duration_s / sim.step_s))):
        sim.advance(1)
        failed += not sim.ok
        off_map += bool(np.any(sim.ax[off] > 0.5))
    return failed, off_map


@pytest.fixture(scope="module")
def fuel_cut():
    """NR at 1 ms, fuel 1.588 -> 0.5 kg/s, 1 s: (non-converged steps, off-map steps)."""
    return _fuel_step(0.5, 1.0)


def test_fuel_cut_stays_on_the_maps(fuel_cut):
    """A fast fuel cut stays on the maps at every step.

    The turbine corrected speeds jump up as Tt4 falls and the HPC moves towards choke; the
    maps before the extension had the turbines off for 87 of these steps.
    """
    assert fuel_cut[1] == 0


def test_fuel_cut_every_step_converges(fuel_cut):
    """NR fuel step 1.588 -> 0.5 kg/s at 1 ms: every step of the first second converges.

    The front mixer chokes 0.15-0.36 s into the cut (first-bypass stream 224 at its inlet's
    capacity); with the mixer exit total pressure an NR unknown and the mixer back-solved,
    NR runs through it (it failed there, a strict xfail, while each stream's static came
    from its flow).
    """
    assert fuel_cut[0] == 0
