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
Grid: N = 0.3, 0.4, ..., 0.8, 0.85, ..., 1.15 (13 lines), beta = 0, 0.05, ..., 1.

Surge line (beta = 1)::

    Wc_s(N)     = N^p exp(-sig (N^2 - 1))       (relative to Wc_s(1); the exp
                                                 term saturates the flow at high N)
    PR_s(N) - 1 = (PR_s1 - 1) * Wc_s(N)^a       (PR rises with flow, a ~ 1.6-1.9)

Choke end (beta = 0), flow range shrinking with speed and choke PR::

    Wc_c(N)     = Wc_s(N) * (1 + r1 * N^-q)     (choke flow grows with N, p > q)
    PR_c(N) - 1 = (c0 + c1 N^2) * (PR_s(N) - 1) (>= 1.005 at the lowest line)

Along a speed line (beta from choke 0 to surge 1), with e = 0.1::

    G(beta) = (1 - e) beta^k(N) + e beta,  k(N) = k0 + k1 N^2
    H(beta) = (1 - e) (1 - (1 - beta)^2) + e beta
    Wc = Wc_c - (Wc_c - Wc_s) G(beta)           (strictly falling with beta)
    PR = PR_c + (PR_s - PR_c) H(beta)           (strictly rising with beta)

G'(0) = e is small, so near choke the line is nearly vertical (more so at high
speed where k is larger); H'(1) = e is small, so the line flattens toward surge.
PR_s1 is chosen so that PR(1, beta_d) equals the design pressure ratio and the
flow is divided by Wc(1, beta_d).

Efficiency islands around a ridge beta_r(N) = br0 + br1 (1 - N)::

    eta = eta_pk - kN (N - N_pk)^2 - kb(N) (beta - beta_r)^2
    kN  = kN_lo for N < N_pk, kN_hi above        (C1 at N_pk)
    kb  = kb_surge on the surge side, kb_choke (1 + N^2) on the choke side

Turbines (HPT, LPT)
-------------------
Grid: N = 0.4, 0.5, ..., 0.9, 0.95, ..., 1.15 (11 lines), PR geometric from 1.05 to
PR_max (32 points).  Flow (ellipse law / nozzle flow function shape, choked at
high PR, mild speed dependence)::

    Wc = C * (1 - s (N - 1)) * sqrt(1 - PR^-b(N)),  b(N) = b0 (1 + kb (1 - N))

with C chosen so that Wc(1, PR_d) = 1.  Efficiency is parabolic in the log of the
velocity ratio u/c0 relative to its design value, where
c0 ~ sqrt(2 cp T (1 - PR^-g)), g = (k - 1)/k with k = 1.33 (T corrected, so only
the pressure ratio matters)::

    x   = (u/c0) / (u/c0)_d = N * sqrt((1 - PR_d^-g) / (1 - PR^-g))
    D   = ln(x)^2
    eta = eta_pk * (1 - A D / (1 + A D / Dmax) - B ln(PR / PR_d)^2 - kn (N - 1)^2)

The saturation keeps eta above eta_pk (1 - Dmax - ...) at very low PR / high
speed (where a real turbine windmills); eta peaks at the design point.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.maps.tables import (CompressorMap, TurbineMap, compressor_lookup, read_map,
                                        turbine_lookup, write_map)

COMPRESSOR_SPEEDS = np.array(
    [0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15])
COMPRESSOR_BETAS = np.round(np.linspace(0.0, 1.0, 21), 12)
TURBINE_SPEEDS = np.array([0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15])
MAP_NAMES = ("fan", "cdfs", "hpc", "hpt", "lpt")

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


def make_compressor_map(s, speed=COMPRESSOR_SPEEDS, beta=COMPRESSOR_BETAS):
    """Build the CompressorMap of spec ``s`` (values rounded to 7 significant digits)."""
    bd = s.beta_design
    h = (1.0 - _E) * (1.0 - (1.0 - bd) ** 2) + _E * bd
    c = s.c0 + s.c1
    prs1 = 1.0 + (s.pr_design - 1.0) / (c + (1.0 - c) * h)
    wcd, prd = _compressor_raw(s, [1.0], [bd], prs1)
    assert abs(prd[0, 0] - s.pr_design) < 1e-12
    wc, pr = _compressor_raw(s, speed, beta, prs1)
    eta = _compressor_eta(s, speed, beta)
    return CompressorMap(
        np.array(speed, dtype=np.float64), np.array(beta, dtype=np.float64),
        _sig(wc / wcd[0, 0]), _sig(pr), _sig(eta), np.array([1.0, bd]))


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
    return wc, eta


def turbine_pr_axis(s):
    """Geometric expansion-ratio axis 1.05 .. pr_max of spec ``s``."""
    return _sig(np.geomspace(1.05, s.pr_max, s.n_pr), 6)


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
        if isinstance(m, CompressorMap):
            fig, ax = plt.subplots(figsize=(8, 6.5))
            nf = np.linspace(m.speed[0], m.speed[-1], 120)
            bf = np.linspace(0.0, 1.0, 120)
            W = np.empty((nf.size, bf.size))
            P = np.empty_like(W)
            E = np.empty_like(W)
            for i, n in enumerate(nf):
                for j, b in enumerate(bf):
                    W[i, j], P[i, j], E[i, j], _ = compressor_lookup(m, n, b)
            emax = float(m.eta.max())
            levels = np.round(emax - np.array([0.30, 0.2, 0.12, 0.08, 0.05, 0.03, 0.015,
                                               0.005]), 3)
            cs = ax.contour(W, P, E, levels=levels, colors="tab:green", linewidths=0.8)
            ax.clabel(cs, fmt="%.3f", fontsize=7)
            for j in range(0, m.beta.size, 4):
                ax.plot(m.wc[:, j], m.pr[:, j], color="0.75", lw=0.6, ls="--")
            for i, n in enumerate(m.speed):
                bl = np.linspace(0.0, 1.0, 60)
                w = [compressor_lookup(m, n, b)[0] for b in bl]
                p = [compressor_lookup(m, n, b)[1] for b in bl]
                ax.plot(w, p, color="tab:blue", lw=1.0)
                ax.plot(m.wc[i], m.pr[i], ".", color="tab:blue", ms=2)
                ax.annotate(f"{n:g}", (m.wc[i, -1], m.pr[i, -1]), fontsize=7,
                            xytext=(-14, 3), textcoords="offset points")
            ax.plot(m.wc[:, -1], m.pr[:, -1], color="tab:red", lw=2.0, label="surge line")
            wd, pd, ed, _ = compressor_lookup(m, m.design[0], m.design[1])
            ax.plot([wd], [pd], "k*", ms=12, label=f"design (eta {ed:.3f})")
            ax.set_xlabel("corrected flow (map-relative)")
            ax.set_ylabel("total pressure ratio")
            ax.set_title(f"{name}: speed lines 0.3..1.15, beta lines (grey), "
                         "efficiency (green)")
            ax.legend(loc="upper left")
            ax.margins(0.04)
            ax.grid(alpha=0.3)
        else:
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
            pf = np.linspace(m.pr[0], m.pr[-1], 200)
            for n in m.speed:
                w = [turbine_lookup(m, n, p)[0] for p in pf]
                e = [turbine_lookup(m, n, p)[1] for p in pf]
                ax1.plot(pf, w, lw=1.0, label=f"{n:g}")
                ax2.plot(pf, e, lw=1.0, label=f"{n:g}")
            wd, ed, _ = turbine_lookup(m, m.design[0], m.design[1])
            ax1.plot([m.design[1]], [wd], "k*", ms=12)
            ax2.plot([m.design[1]], [ed], "k*", ms=12)
            ax1.set_xlabel("expansion ratio")
            ax1.set_ylabel("corrected flow (map-relative)")
            ax2.set_xlabel("expansion ratio")
            ax2.set_ylabel("isentropic efficiency")
            ax2.set_ylim(max(0.0, float(m.eta.min()) - 0.02), 1.0)
            ax1.set_title(f"{name}: flow per speed line")
            ax2.set_title(f"{name}: efficiency per speed line")
            ax2.legend(fontsize=7, ncol=2)
            ax1.grid(alpha=0.3)
            ax2.grid(alpha=0.3)
        fig.tight_layout()
        path = os.path.join(outdir, f"{name}.png")
        fig.savefig(path, dpi=90)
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
