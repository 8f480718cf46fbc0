"""Generate the default (synthetic) component maps of the double-bypass VCE.

No public maps of a variable cycle engine exist, so the default maps are built
from smooth parametric shapes in map-relative units: relative corrected speed N
(design 1.0), corrected flow normalised to 1.0 at the map design point.  The
engine scales them onto its design point (PR = s_PR (PR_map - 1) + 1,
Wc = s_Wc Wc_map, eta = s_eta eta_map).  Replace the files in config/maps/ with
real maps in the same format (see vce_ros.engine.maps.tables) if you have them.

Run ``python -m vce_ros.engine.maps.generator OUTDIR [--png PNGDIR]``.

Compressors (fan, CDFS, HPC)
----------------------------
Grid: N = 0.2, 0.3, ..., 0.8, 0.85, ..., 1.25 (16 lines); beta 0 .. 1 in two parts:
the *main* part beta = B_E + (1 - B_E) beta_m (B_E = 0.3, beta_m = 0, 0.05, ..., 1; the
speed lines of the shapes below) and the *choke extension* beta = B_E s (s = 0, 1/8, ..,
7/8) that carries every speed line on at choked flow down to a pressure ratio near 1.
The design point is beta_m = 0.55, i.e. beta = 0.685.

Surge line (beta = 1)::

    Wc_s(N)     = N^p exp(-sig (N^2 - 1))       (relative to Wc_s(1); the exp
                                                 term saturates the flow at high N)
    PR_s(N) - 1 = (PR_s1 - 1) * Wc_s(N)^a       (PR rises with flow, a ~ 1.6-1.9)

Choke end of the main part (beta_m = 0), flow range shrinking with speed and choke PR::

    Wc_c(N)     = Wc_s(N) * (1 + r1 * N^-q)     (choke flow grows with N, p > q)
    PR_c(N) - 1 = (c0 + c1 N^2) * (PR_s(N) - 1)

Along the main part (beta_m from 0 to surge 1), with e = 0.1::

    G(beta_m) = (1 - e) beta_m^k(N) + e beta_m,  k(N) = k0 + k1 N^2
    H(beta_m) = (1 - e) (1 - (1 - beta_m)^2) + e beta_m
    Wc = Wc_c - (Wc_c - Wc_s) G(beta_m)           (strictly falling with beta)
    PR = PR_c + (PR_s - PR_c) H(beta_m)           (strictly rising with beta)

G'(0) = e is small, so near choke the line is nearly vertical (more so at high
speed where k is larger); H'(1) = e is small, so the line flattens toward surge.
PR_s1 is chosen so that PR(1, beta_d) equals the design pressure ratio and the
flow is divided by Wc(1, beta_d).

Choke extension (s = beta / B_E from 0 to 1, s = 1 is beta_m = 0): the line goes on
from (Wc_c, PR_c) with the slope dWc/dPR it has there (so nearly vertical: choked; the
secant of the first main-part cell, so the table stays monotone between nodes) down
to PR_0 at beta = 0 (just above the 1.0005 floor the NR puts on pressure ratios), while
the work per unit flow falls by at most c_w::

    PR_0 - 1 = a0 (x / (x + a0))^2,  x = PR_c - 1, a0 = 0.003  (PR_0 1.0007 .. 1.003)
    PR  = PR_0 + (PR_c - PR_0) phi(s)
    Wc  = Wc_c + m_w (PR_c - PR),    m_w = -(dWc/dPR of the main part's first cell)
    eta = eta_c (PR^g - 1) / (PR_c^g - 1) / (1 - c_w y),  y = (PR_c - PR) / (PR_c - 1)

with g = 0.4/1.4, c_w = 0.3 and eta_c the efficiency at beta_m = 0: the isentropic work
goes to zero with PR - 1 while the actual work falls only by the factor 1 - c_w y, so
eta falls below 1 % at high speed (the rear stages windmill). phi is the cubic with
phi(0) = 0, phi(1) = 1, phi'(1) = m1 = min(3, B_E S / (PR_c - PR_0)), where
S = 1.9 (PR_s - PR_c) / (1 - B_E) is the slope dPR/dbeta of the main part at its choke
end, and phi'(0) = max(2 - m1, 0.1): monotone (Fritsch-Carlson) and close to
slope-continuous with the main part.

Efficiency islands of the main part around a ridge beta_r(N) = br0 + br1 (1 - N)::

    eta = eta_pk - kN (N - N_pk)^2 - kb(N) (beta_m - beta_r)^2
    kN  = kN_lo for N < N_pk, kN_hi above        (C1 at N_pk)
    kb  = kb_surge on the surge side, kb_choke (1 + N^2) on the choke side

Turbines (HPT, LPT)
-------------------
Grid: N = 0.2, 0.3, ..., 0.9, 0.95, ..., 1.4 (18 lines), PR = 1.01, 1.015, 1.0224,
1.0334 and then geometric from 1.05 to PR_max (32 points).  Flow (ellipse law / nozzle
flow function shape, choked at high PR, falling to zero as PR -> 1, mild speed
dependence)::

    Wc = C * (1 - s (N - 1)) * sqrt(1 - PR^-b(N)),  b(N) = b0 (1 + kb (1 - N))

with C chosen so that Wc(1, PR_d) = 1.  Efficiency is parabolic in the log of the
velocity ratio u/c0 relative to its design value, where
c0 ~ sqrt(2 cp T (1 - PR^-g)), g = (k - 1)/k with k = 1.33 (T corrected, so only
the pressure ratio matters)::

    x   = (u/c0) / (u/c0)_d = N * sqrt((1 - PR_d^-g) / (1 - PR^-g))
    D   = ln(x)^2
    eta = eta_pk * (1 - A D / (1 + A D / Dmax) - B ln(PR / PR_d)^2 - kn (N - 1)^2)
          * (1 - c_l z^2),   z = max(0, ln(1.05 / PR) / ln(1.05))

The saturation keeps eta above eta_pk (1 - Dmax - ...) at very low PR / high
speed (where a real turbine windmills); eta peaks at the design point.  Below
PR = 1.05 the last factor (c_l = 0.8, C1 at 1.05) takes eta further down towards
the windmilling end.

Length: the docstring is the specification of the map shapes; the plotting helper and
the command line sit with the generator they draw.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.maps.tables import (CompressorMap, TurbineMap, compressor_lookup, pack_map,
                                        read_map, turbine_lookup, write_map)

COMPRESSOR_SPEEDS = np.array(
    [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25])
B_E = 0.3  # beta share of the choke extension
N_EXT = 8  # intervals of the choke extension
MAIN_BETAS = np.round(np.linspace(0.0, 1.0, 21), 12)  # beta_m of the main part


def main_to_beta(beta_m):
    """Map beta of the main part (0 choke end .. 1 surge) to the file's beta axis."""
    return np.round(B_E + (1.0 - B_E) * np.asarray(beta_m, dtype=np.float64), 12)


COMPRESSOR_BETAS = np.concatenate([np.round(np.linspace(0.0, B_E, N_EXT + 1)[:-1], 12),
                                   main_to_beta(MAIN_BETAS)])
TURBINE_SPEEDS = np.array([0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1,
                           1.15, 1.2, 1.25, 1.3, 1.35, 1.4])
TURBINE_LOW_PRS = np.array([1.01, 1.015, 1.0224, 1.0334])  # below the 1.05 .. PR_max axis

_E = 0.1  # linear share of the beta shape functions


@dataclass(frozen=True)
class CompressorSpec:
    """Parameters of a synthetic compressor map (see module docstring)."""

    name: str
    pr_design: float
    eta_peak: float
    beta_design: float = 0.55
    p: float = 1.3
    sig: float = 0.3
    a: float = 1.8
    r1: float = 0.15
    q: float = 1.0
    c0: float = 0.05
    c1: float = 0.45
    k0: float = 1.3
    k1: float = 1.2
    n_peak: float = 0.95
    kn_lo: float = 0.6
    kn_hi: float = 1.5
    br0: float = 0.6
    br1: float = 0.05
    kb_surge: float = 0.25
    kb_choke: float = 0.2
    stages: str = ""


@dataclass(frozen=True)
class TurbineSpec:
    """Parameters of a synthetic turbine map (see module docstring)."""

    name: str
    pr_design: float
    eta_peak: float
    pr_max: float
    b0: float = 4.0
    kb: float = 0.3
    s: float = 0.03
    a: float = 0.25
    dmax: float = 0.6
    bp: float = 0.01
    kn: float = 0.15
    gamma: float = 1.33
    n_pr: int = 32
    stages: str = ""


FAN = CompressorSpec("fan", 3.7, 0.87, p=1.3, a=1.8, r1=0.16, q=1.0, c0=0.05, c1=0.45,
                     k0=1.3, k1=1.2, stages="3-stage transonic fan")
CDFS = CompressorSpec("cdfs", 1.4, 0.88, p=1.2, a=1.7, r1=0.2, q=0.9, c0=0.09, c1=0.4,
                      k0=1.2, k1=1.0, stages="single-stage core-driven fan stage")
HPC = CompressorSpec("hpc", 5.3, 0.86, p=1.7, a=1.6, r1=0.1, q=1.2, c0=0.05, c1=0.5,
                     k0=1.4, k1=1.6, n_peak=0.96, kn_hi=2.0, kb_choke=0.3,
                     stages="6-stage high-pressure compressor")
HPT = TurbineSpec("hpt", 3.8, 0.89, 7.0, b0=3.0, kb=0.3, s=0.02,
                  stages="single-stage cooled high-pressure turbine")
LPT = TurbineSpec("lpt", 2.8, 0.91, 5.0, b0=2.8, kb=0.3, s=0.04,
                  stages="2-stage low-pressure turbine")
SPECS = {"fan": FAN, "cdfs": CDFS, "hpc": HPC, "hpt": HPT, "lpt": LPT}


def _sig(a, digits=7):
    """Round to ``digits`` significant digits (readable files, exact round trip)."""
    a = np.asarray(a, dtype=np.float64)
    return np.array([float(f"{v:.{digits}g}") for v in a.ravel()]).reshape(a.shape)


def _compressor_raw(s, n, beta, prs1):
    """Unnormalised (wc, pr) of compressor spec s at speeds n (col) and betas (row)."""
    n = np.asarray(n, dtype=np.float64)[:, None]
    b = np.asarray(beta, dtype=np.float64)[None, :]
    wcs = n ** s.p * np.exp(-s.sig * (n ** 2 - 1.0))
    prs = 1.0 + (prs1 - 1.0) * wcs ** s.a
    wcc = wcs * (1.0 + s.r1 * n ** (-s.q))
    prc = 1.0 + (s.c0 + s.c1 * n ** 2) * (prs - 1.0)
    k = s.k0 + s.k1 * n ** 2
    g = (1.0 - _E) * b ** k + _E * b
    h = (1.0 - _E) * (1.0 - (1.0 - b) ** 2) + _E * b
    wc = wcc - (wcc - wcs) * g
    pr = prc + (prs - prc) * h
    return wc, pr


def _compressor_eta(s, n, beta):
    n = np.asarray(n, dtype=np.float64)[:, None]
    b = np.asarray(beta, dtype=np.float64)[None, :]
    dn = n - s.n_peak
    kn = np.where(dn < 0.0, s.kn_lo, s.kn_hi)
    br = s.br0 + s.br1 * (1.0 - n)
    db = b - br
    kb = np.where(db > 0.0, s.kb_surge, s.kb_choke * (1.0 + n ** 2))
    return s.eta_peak - kn * dn ** 2 - kb * db ** 2


_G_AIR = 0.4 / 1.4  # (k - 1)/k of cold air, isentropic work on the choke extension
_C_W = 0.3  # largest fall of the work per unit flow on the choke extension
_A0 = 0.003  # PR_0 - 1 -> _A0 for a high choke PR


def _choke_extension(pc, ps, wc_c, pr_1, wc_1, eta_c, s):
    """(wc, pr, eta) on the choke extension at s (row) of the lines (col).

    pc, ps: PR at the choke and surge ends of the main part; wc_c, eta_c: Wc and eta at
    its choke end; pr_1, wc_1: PR and Wc at its first node beta_m = 0.05.
    """
    pc, ps, wc_c, pr_1, wc_1, eta_c = (np.asarray(v, dtype=np.float64)[:, None]
                                       for v in (pc, ps, wc_c, pr_1, wc_1, eta_c))
    s = np.asarray(s, dtype=np.float64)[None, :]
    x = pc - 1.0
    p0 = 1.0 + _A0 * (x / (x + _A0)) ** 2
    drop = pc - p0
    h1 = 2.0 * (1.0 - _E) + _E  # H'(0)
    slope = h1 * (ps - pc) / (1.0 - B_E)  # dPR/dbeta of the main part at its choke end
    m1 = np.minimum(3.0, B_E * slope / drop)
    m0 = np.maximum(2.0 - m1, 0.1)
    phi = m0 * s + (3.0 - 2.0 * m0 - m1) * s ** 2 + (m0 + m1 - 2.0) * s ** 3
    pr = p0 + drop * phi
    wc = wc_c + (wc_c - wc_1) / (pr_1 - pc) * (pc - pr)
    y = (pc - pr) / x
    eta = eta_c * (pr ** _G_AIR - 1.0) / (pc ** _G_AIR - 1.0) / (1.0 - _C_W * y)
    return wc, pr, eta


def make_compressor_map(s, speed=COMPRESSOR_SPEEDS):
    """Build the CompressorMap of spec ``s`` (values rounded to 7 significant digits).

    The main part is tabulated at ``MAIN_BETAS``, the choke extension at the first
    ``N_EXT`` points of ``COMPRESSOR_BETAS``.
    """
    bd = s.beta_design
    h = (1.0 - _E) * (1.0 - (1.0 - bd) ** 2) + _E * bd
    c = s.c0 + s.c1
    prs1 = 1.0 + (s.pr_design - 1.0) / (c + (1.0 - c) * h)
    wcd, prd = _compressor_raw(s, [1.0], [bd], prs1)
    assert abs(prd[0, 0] - s.pr_design) < 1e-12
    wc, pr = _compressor_raw(s, speed, MAIN_BETAS, prs1)
    eta = _compressor_eta(s, speed, MAIN_BETAS)
    ext = np.linspace(0.0, 1.0, N_EXT + 1)[:-1]
    wce, pre, etae = _choke_extension(pr[:, 0], pr[:, -1], wc[:, 0], pr[:, 1], wc[:, 1],
                                      eta[:, 0], ext)
    wc, pr, eta = (np.hstack([a, b]) for a, b in ((wce, wc), (pre, pr), (etae, eta)))
    design = np.array([1.0, float(main_to_beta(bd))])
    assert design[1] in COMPRESSOR_BETAS  # the design point is a node: exact lookups
    return CompressorMap(
        np.array(speed, dtype=np.float64), COMPRESSOR_BETAS.copy(),
        _sig(wc / wcd[0, 0]), _sig(pr), _sig(eta), design)


_C_L = 0.8  # efficiency fall factor below PR = 1.05


def _turbine_raw(s, n, pr):
    n = np.asarray(n, dtype=np.float64)[:, None]
    p = np.asarray(pr, dtype=np.float64)[None, :]
    b = s.b0 * (1.0 + s.kb * (1.0 - n))
    wc = (1.0 - s.s * (n - 1.0)) * np.sqrt(1.0 - p ** (-b))
    g = (s.gamma - 1.0) / s.gamma
    x = n * np.sqrt((1.0 - s.pr_design ** (-g)) / (1.0 - p ** (-g)))
    d = s.a * np.log(x) ** 2
    eta = s.eta_peak * (1.0 - d / (1.0 + d / s.dmax) - s.bp * np.log(p / s.pr_design) ** 2
                        - s.kn * (n - 1.0) ** 2)
    z = np.maximum(0.0, np.log(1.05 / p) / np.log(1.05))
    eta = np.where(z > 0.0, eta * (1.0 - _C_L * z * z), eta)
    return wc, eta


def turbine_pr_axis(s):
    """Expansion-ratio axis: ``TURBINE_LOW_PRS``, then geometric 1.05 .. pr_max of ``s``."""
    return np.concatenate([TURBINE_LOW_PRS, _sig(np.geomspace(1.05, s.pr_max, s.n_pr), 6)])


def make_turbine_map(s, speed=TURBINE_SPEEDS, pr=None):
    """Build the TurbineMap of spec ``s`` (values rounded to 7 significant digits)."""
    pr = turbine_pr_axis(s) if pr is None else np.asarray(pr, dtype=np.float64)
    wcd, _ = _turbine_raw(s, [1.0], [s.pr_design])
    wc, eta = _turbine_raw(s, speed, pr)
    return TurbineMap(np.array(speed, dtype=np.float64), np.array(pr, dtype=np.float64),
                      _sig(wc / wcd[0, 0]), _sig(eta), np.array([1.0, s.pr_design]))


def default_maps():
    """Return {name: map} for the five default maps (fan, cdfs, hpc, hpt, lpt)."""
    out = {}
    for name, s in SPECS.items():
        out[name] = make_compressor_map(s) if isinstance(s, CompressorSpec) \
            else make_turbine_map(s)
    return out


def _comment(name, s):
    kind = "compressor" if isinstance(s, CompressorSpec) else "turbine"
    return (f"vce_ros default {kind} map '{name}' ({s.stages}), synthetic, map-relative units.\n"
            f"Generated by vce_ros.engine.maps.generator (parametric shapes, see its docstring).\n"
            f"Design: relative speed 1.0, design PR {s.pr_design}, peak efficiency "
            f"{s.eta_peak}; corrected flow = 1 at the design point.\n"
            "The engine scales it: PR = s_PR (PR_map - 1) + 1, Wc = s_Wc Wc_map, "
            "eta = s_eta eta_map.\n"
            "Replace with a real map in the same format if available.")


def generate(outdir):
    """Write fan/cdfs/hpc/hpt/lpt ``.map`` files into ``outdir``; returns the paths."""
    os.makedirs(outdir, exist_ok=True)
    paths = []
    for name, m in default_maps().items():
        path = os.path.join(outdir, f"{name}.map")
        write_map(path, m, name, _comment(name, SPECS[name]))
        read_map(path)  # validate what was written
        paths.append(path)
    return paths


def plot_maps(outdir, map_dir=None):
    """Draw every map (speed lines, surge line, efficiency contours) as PNGs in ``outdir``.

    Maps are read from ``map_dir`` (``*.map`` files) if given, else the defaults are
    generated in memory.  Returns the list of PNG paths.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if map_dir is None:
        maps = default_maps()
    else:
        maps = {}
        for fn in sorted(os.listdir(map_dir)):
            if fn.endswith(".map"):
                maps[fn[:-4]] = read_map(os.path.join(map_dir, fn))
    os.makedirs(outdir, exist_ok=True)
    paths = []
    for name, m in maps.items():
        packed = pack_map(m)
        if isinstance(m, CompressorMap):
            fig, ax = plt.subplots(figsize=(8, 6.5))
            nf = np.linspace(m.speed[0], m.speed[-1], 120)
            bf = np.linspace(0.0, 1.0, 120)
            W = np.empty((nf.size, bf.size))
            P = np.empty_like(W)
            E = np.empty_like(W)
            for i, n in enumerate(nf):
                for j, b in enumerate(bf):
                    W[i, j], P[i, j], E[i, j], _ = compressor_lookup(packed, n, b)
            emax = float(m.eta.max())
            levels = np.round(emax - np.array([0.30, 0.2, 0.12, 0.08, 0.05, 0.03, 0.015,
                                               0.005]), 3)
            cs = ax.contour(W, P, E, levels=levels, colors="tab:green", linewidths=0.8)
            ax.clabel(cs, fmt="%.3f", fontsize=7)
            for j in range(0, m.beta.size, 4):
                ax.plot(m.wc[:, j], m.pr[:, j], color="0.75", lw=0.6, ls="--")
            for i, n in enumerate(m.speed):
                bl = np.linspace(0.0, 1.0, 60)
                w = [compressor_lookup(packed, n, b)[0] for b in bl]
                p = [compressor_lookup(packed, n, b)[1] for b in bl]
                ax.plot(w, p, color="tab:blue", lw=1.0)
                ax.plot(m.wc[i], m.pr[i], ".", color="tab:blue", ms=2)
                ax.annotate(f"{n:g}", (m.wc[i, -1], m.pr[i, -1]), fontsize=7,
                            xytext=(-14, 3), textcoords="offset points")
            ax.plot(m.wc[:, -1], m.pr[:, -1], color="tab:red", lw=2.0, label="surge line")
            wd, pd, ed, _ = compressor_lookup(packed, m.design[0], m.design[1])
            ax.plot([wd], [pd], "k*", ms=12, label=f"design (eta {ed:.3f})")
            ax.set_xlabel("corrected flow (map-relative)")
            ax.set_ylabel("total pressure ratio")
            ax.set_title(f"{name}: speed lines {m.speed[0]:g}..{m.speed[-1]:g}, beta lines "
                         "(grey), efficiency (green)")
            ax.legend(loc="upper left")
            ax.margins(0.04)
            ax.grid(alpha=0.3)
        else:
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
            pf = np.geomspace(m.pr[0], m.pr[-1], 200)
            for n in m.speed:
                w = [turbine_lookup(packed, n, p)[0] for p in pf]
                e = [turbine_lookup(packed, n, p)[1] for p in pf]
                ax1.plot(pf - 1.0, w, lw=1.0, label=f"{n:g}")
                ax2.plot(pf - 1.0, e, lw=1.0, label=f"{n:g}")
            wd, ed, _ = turbine_lookup(packed, m.design[0], m.design[1])
            ax1.plot([m.design[1] - 1.0], [wd], "k*", ms=12)
            ax2.plot([m.design[1] - 1.0], [ed], "k*", ms=12)
            ticks = [t for t in (1.01, 1.05, 1.2, 1.5, 2.0, 3.0, 5.0, 7.0)
                     if m.pr[0] <= t <= m.pr[-1]]
            for a in (ax1, ax2):
                a.set_xscale("log")
                a.set_xticks([t - 1.0 for t in ticks], [f"{t:g}" for t in ticks])
                a.minorticks_off()
            ax1.set_xlabel("expansion ratio (log scale of PR - 1)")
            ax1.set_ylabel("corrected flow (map-relative)")
            ax2.set_xlabel("expansion ratio (log scale of PR - 1)")
            ax2.set_ylabel("isentropic efficiency")
            ax2.set_ylim(max(0.0, float(m.eta.min()) - 0.02), 1.0)
            ax1.set_title(f"{name}: flow per speed line")
            ax2.set_title(f"{name}: efficiency per speed line")
            ax2.legend(fontsize=7, ncol=2)
            ax1.grid(alpha=0.3)
            ax2.grid(alpha=0.3)
        fig.tight_layout()
        path = os.path.join(outdir, f"{name}.png")
        fig.savefig(path, dpi=72)
        plt.close(fig)
        paths.append(path)
    return paths


def main(argv=None):
    """Command line: ``python -m vce_ros.engine.maps.generator OUTDIR [--png PNGDIR]``."""
    ap = argparse.ArgumentParser(description="Write the default vce_ros component maps.")
    ap.add_argument("outdir", help="directory for fan/cdfs/hpc/hpt/lpt .map files")
    ap.add_argument("--png", default=None, help="also plot the written maps into this dir")
    args = ap.parse_args(argv)
    for p in generate(args.outdir):
        print(p)
    if args.png:
        for p in plot_maps(args.png, args.outdir):
            print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
