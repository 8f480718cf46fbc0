"""Component maps: data structures, plain-text reader/writer and njit interpolation.

Maps are stored in *map-relative* units (design point at relative corrected speed
1.0).  The engine scales them onto its own design point elsewhere, the usual way
(as NASA T-MATS does)::

    PR  = s_PR * (PR_map - 1) + 1
    Wc  = s_Wc * Wc_map
    eta = s_eta * eta_map

Data structures
---------------
``CompressorMap(speed, beta, wc, pr, eta, design)``
    ``speed`` (Ns,) ascending relative corrected speed; ``beta`` (Nb,) ascending
    from 0 (choke end) to 1 (surge line); ``wc``, ``pr``, ``eta`` (Ns, Nb) corrected
    flow, total pressure ratio and isentropic efficiency; ``design`` (2,) =
    [speed_d, beta_d], the map point scaled onto the engine design point.
``TurbineMap(speed, pr, wc, eta, design)``
    ``speed`` (Ns,); ``pr`` (Np,) ascending expansion ratio (> 1); ``wc``, ``eta``
    (Ns, Np); ``design`` (2,) = [speed_d, pr_d].

All fields are C-contiguous float64 arrays. The njit lookups read a map *packed* into one
float64 array (``pack_map``: the axis lengths, the axes, then the tables), and the kernels
hold the engine's five maps as the rows of one array (``pack_maps``).

File format (plain text, ``.map``)
----------------------------------
::

    # comment (anything after '#' on any line is ignored)
    kind compressor            # or: kind turbine
    name fan
    design 1.0 0.55            # speed_d beta_d   (turbine: speed_d pr_d)
    speed                      # Ns relative corrected speeds, ascending
    0.3 0.4 ... 1.15
    beta                       # compressor: Nb beta values, 0 (choke) .. 1 (surge)
    0 0.05 ... 1               # turbine instead: 'pr' block, Np expansion ratios > 1
    wc                         # Ns rows (one per speed) of Nb (Np) corrected flows
    ...
    pr                         # compressor only: Ns rows of Nb pressure ratios
    ...
    eta                        # Ns rows of Nb (Np) isentropic efficiencies
    ...

A block is introduced by its keyword on a line of its own (numbers may also follow
the keyword on the same line) and holds whitespace-separated numbers up to the
next keyword.  Blocks may come in any order.  2-D tables are written one row per
speed line; any line wrapping is accepted as long as the total count is Ns*Nb.
``read_map`` validates the data (shapes, strictly ascending axes, finite values,
positive wc and pr, 0 < eta < 1, compressor PR strictly increasing and Wc
non-increasing with beta on every speed line, design point inside the map) and
raises ``InputError`` naming the file, the block and what is allowed.

Interpolation
-------------
Separable bicubic Hermite (Catmull-Rom style): cubic Hermite along each axis with
slopes from the three-point finite difference on the (possibly non-uniform)
grid and one-sided secants at the ends.  It reproduces the grid nodes exactly
and is C1 everywhere inside the table.  Inputs outside the table are clamped to
its edge and flagged (``offmap = 1.0``), never extrapolated.  The njit functions
use ``error_model="numpy"`` (no exceptions, no Python objects, no allocation) and read
the packed map in place by index (no views, whose references numba would count atomically
wherever a branch follows); a lookup costs about 40-80 ns.

Length: one file format with its parser/writer and the numba lookups that read it;
the 64-line docstring is the format's specification.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from vce_ros.engine.inputs import InputError, clip, read_text, shown
from vce_ros.engine.jit import njit


class CompressorMap(NamedTuple):
    """Compressor map in map-relative units (see module docstring)."""

    speed: np.ndarray
    beta: np.ndarray
    wc: np.ndarray
    pr: np.ndarray
    eta: np.ndarray
    design: np.ndarray


class TurbineMap(NamedTuple):
    """Turbine map in map-relative units (see module docstring)."""

    speed: np.ndarray
    pr: np.ndarray
    wc: np.ndarray
    eta: np.ndarray
    design: np.ndarray


_HEADER_KEYS = ("kind", "name", "design")
_COMP_BLOCKS = ("speed", "beta", "wc", "pr", "eta")
_TURB_BLOCKS = ("speed", "pr", "wc", "eta")

FORMAT_HELP = """\
File format (vce_ros component map, plain text):
  '#' starts a comment.  Lines: 'kind compressor|turbine', 'name NAME',
  'design SPEED X' (X = beta for compressors, pressure ratio for turbines).
  Blocks: a keyword line followed by whitespace-separated numbers:
    speed  Ns relative corrected speeds, strictly ascending
    beta   (compressor) Nb values strictly ascending from 0 (choke) to 1 (surge)
    pr     (turbine) Np expansion ratios > 1, strictly ascending
    wc     Ns rows x Nb (Np) corrected flow > 0 (one row per speed)
    pr     (compressor) Ns rows x Nb pressure ratio > 0, rising with beta
    eta    Ns rows x Nb (Np) isentropic efficiency, 0 < eta < 1
  Compressor Wc must not increase with beta along a speed line."""


# --------------------------------------------------------------------------- reader


def _err(path, block, msg, allowed):
    return InputError(f"{clip(path)}: block {shown(block)}: {msg}; allowed: {allowed}")


def _parse(path, text):
    """Split the text into header entries and raw numeric blocks (lists of rows)."""
    header = {}
    blocks = {}
    current = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        first = tokens[0]
        key = first.lower()
        if key in _HEADER_KEYS:
            if key in header:
                raise _err(path, key, f"line {lineno}: given twice", f"one '{key}' line")
            header[key] = (lineno, tokens[1:])
            current = None
            continue
        if key in _COMP_BLOCKS:
            if key in blocks:
                raise _err(path, key, f"line {lineno}: block given twice", "each block once")
            blocks[key] = []
            current = key
            tokens = tokens[1:]
            if not tokens:
                continue
        elif current is None:
            try:
                float(first)
            except ValueError:
                raise _err(  # the line is not quoted: the file may not be a map at all
                    path, "(none)", f"line {lineno}: its first word is not a keyword",
                    ", ".join(_HEADER_KEYS + _COMP_BLOCKS)) from None
            raise _err(path, "(none)", f"line {lineno}: numbers before any block keyword",
                       "numbers only after a block keyword")
        row = []
        for word, tok in enumerate(tokens, start=1):
            try:
                row.append(float(tok))
            except ValueError:
                raise _err(path, current, f"line {lineno}: word {word} is not a number",
                           "whitespace-separated numbers, or a block keyword "
                           + "/".join(_COMP_BLOCKS)) from None
        blocks[current].append(row)
    return header, blocks


def _axis(path, blocks, key, lower=None, lower_strict=True):
    if key not in blocks:
        raise _err(path, key, "missing", f"a '{key}' block")
    vals = np.array([v for row in blocks[key] for v in row], dtype=np.float64)
    if vals.size < 2:
        raise _err(path, key, f"{vals.size} values", "at least 2 values")
    if not np.all(np.isfinite(vals)):
        raise _err(path, key, "non-finite value", "finite numbers")
    if not np.all(np.diff(vals) > 0.0):
        k = int(np.argmin(np.diff(vals) > 0.0))
        raise _err(path, key, f"axis not strictly increasing at index {k + 1} "
                   f"({vals[k]!r} -> {vals[k + 1]!r})", "strictly increasing values")
    if lower is not None:
        bad = vals <= lower if lower_strict else vals < lower
        if np.any(bad):
            op = ">" if lower_strict else ">="
            raise _err(path, key, f"value {vals[bad][0]!r} out of range", f"values {op} {lower}")
    return np.ascontiguousarray(vals)


def _table(path, blocks, key, ns, nx, xname):
    if key not in blocks:
        raise _err(path, key, "missing", f"a '{key}' block")
    rows = blocks[key]
    flat = [v for row in rows for v in row]
    if len(flat) != ns * nx:
        raise _err(path, key, f"{len(flat)} values in {len(rows)} rows",
                   f"{ns} rows (one per speed) of {nx} values (one per {xname}), "
                   f"{ns * nx} in total")
    tab = np.array(flat, dtype=np.float64).reshape(ns, nx)
    if not np.all(np.isfinite(tab)):
        i, j = np.argwhere(~np.isfinite(tab))[0]
        raise _err(path, key, f"non-finite value at row {i + 1}, column {j + 1}",
                   "finite numbers")
    return np.ascontiguousarray(tab)


def _check_range(path, key, tab, lo, hi, allowed):
    bad = ~((tab > lo) & (tab < hi))
    if np.any(bad):
        i, j = np.argwhere(bad)[0]
        raise _err(path, key, f"value {tab[i, j]!r} at row {i + 1}, column {j + 1}", allowed)


def _design(path, header, axis0, axis1, xname):
    if "design" not in header:
        raise _err(path, "design", "missing", f"a line 'design SPEED {xname.upper()}'")
    lineno, toks = header["design"]
    try:
        vals = [float(t) for t in toks]
    except ValueError:
        vals = []
    if len(vals) != 2 or not all(math.isfinite(v) for v in vals):
        raise _err(path, "design", f"line {lineno}: {shown(' '.join(toks))}",
                   f"two numbers: SPEED {xname.upper()}")
    for v, ax, nm in ((vals[0], axis0, "speed"), (vals[1], axis1, xname)):
        if not (ax[0] <= v <= ax[-1]):
            raise _err(path, "design", f"{nm} {v!r} outside the map",
                       f"{ax[0]!r} <= {nm} <= {ax[-1]!r}")
    return np.array(vals, dtype=np.float64)


def parse_map(text, path="<string>"):
    """Parse map text (the ``.map`` format) into a validated CompressorMap or TurbineMap."""
    header, blocks = _parse(path, text)
    if "kind" not in header or len(header["kind"][1]) != 1:
        raise _err(path, "kind", "missing or malformed", "'kind compressor' or 'kind turbine'")
    kind = header["kind"][1][0].lower()
    if kind not in ("compressor", "turbine"):
        raise _err(path, "kind", shown(kind), "'compressor' or 'turbine'")
    allowed = _COMP_BLOCKS if kind == "compressor" else _TURB_BLOCKS
    extra = sorted(set(blocks) - set(allowed))
    if extra:
        raise _err(path, extra[0], f"not used by a {kind} map", "/".join(allowed))
    if kind == "compressor":
        speed = _axis(path, blocks, "speed", lower=0.0)
        beta = _axis(path, blocks, "beta")
        if abs(beta[0]) > 1e-12 or abs(beta[-1] - 1.0) > 1e-12:
            raise _err(path, "beta", f"axis runs {beta[0]!r} .. {beta[-1]!r}",
                       "from 0 (choke end) to 1 (surge line)")
        beta[0], beta[-1] = 0.0, 1.0
        ns, nb = speed.size, beta.size
        wc = _table(path, blocks, "wc", ns, nb, "beta")
        pr = _table(path, blocks, "pr", ns, nb, "beta")
        eta = _table(path, blocks, "eta", ns, nb, "beta")
        _check_range(path, "wc", wc, 0.0, np.inf, "wc > 0")
        _check_range(path, "pr", pr, 0.0, np.inf, "pr > 0")
        _check_range(path, "eta", eta, 0.0, 1.0, "0 < eta < 1")
        dpr = np.diff(pr, axis=1)
        if np.any(dpr <= 0.0):
            i, j = np.argwhere(dpr <= 0.0)[0]
            raise _err(path, "pr", f"speed line {i + 1} (speed {speed[i]!r}): PR does not "
                       f"rise from beta {beta[j]!r} to {beta[j + 1]!r}",
                       "PR strictly increasing with beta along every speed line")
        dwc = np.diff(wc, axis=1)
        if np.any(dwc > 0.0):
            i, j = np.argwhere(dwc > 0.0)[0]
            raise _err(path, "wc", f"speed line {i + 1} (speed {speed[i]!r}): Wc rises "
                       f"from beta {beta[j]!r} to {beta[j + 1]!r}",
                       "Wc non-increasing with beta along every speed line")
        design = _design(path, header, speed, beta, "beta")
        result = CompressorMap(speed, beta, wc, pr, eta, design)
    else:
        speed = _axis(path, blocks, "speed", lower=0.0)
        prax = _axis(path, blocks, "pr", lower=1.0)
        ns, npr = speed.size, prax.size
        wc = _table(path, blocks, "wc", ns, npr, "pr")
        eta = _table(path, blocks, "eta", ns, npr, "pr")
        _check_range(path, "wc", wc, 0.0, np.inf, "wc > 0")
        _check_range(path, "eta", eta, 0.0, 1.0, "0 < eta < 1")
        design = _design(path, header, speed, prax, "pr")
        result = TurbineMap(speed, prax, wc, eta, design)
    return result


def read_map(path):
    """Read and validate a ``.map`` file; returns a CompressorMap or TurbineMap.

    The shared loader of map files: InputError naming the file, the offending block and what
    is allowed.
    """
    return parse_map(read_text(path, "map"), str(path))


def read_map_name(path):
    """Return the ``name`` entry of a ``.map`` file (or '' if absent)."""
    with open(path, encoding="utf-8") as fh:
        header, _ = _parse(str(path), fh.read())
    return " ".join(header["name"][1]) if "name" in header else ""


# --------------------------------------------------------------------------- writer


def _fmt(v):
    return repr(float(v))


def format_map(m, name, comment=""):
    """Return the ``.map`` text for map ``m`` (exact float round trip)."""
    out = []
    for line in comment.splitlines():
        out.append(("# " + line).rstrip())
    if comment:
        out.append("#")
    out.extend(("# " + line).rstrip() for line in FORMAT_HELP.splitlines())
    out.append("")
    if isinstance(m, CompressorMap):
        out.append("kind compressor")
        axes = (("speed", m.speed), ("beta", m.beta))
        tables = (("wc", m.wc), ("pr", m.pr), ("eta", m.eta))
    elif isinstance(m, TurbineMap):
        out.append("kind turbine")
        axes = (("speed", m.speed), ("pr", m.pr))
        tables = (("wc", m.wc), ("eta", m.eta))
    else:
        raise TypeError("format_map expects a CompressorMap or TurbineMap")
    out.append(f"name {name}")
    out.append(f"design {_fmt(m.design[0])} {_fmt(m.design[1])}")
    for key, ax in axes:
        out.append("")
        out.append(key)
        out.append(" ".join(_fmt(v) for v in np.asarray(ax).ravel()))
    for key, tab in tables:
        out.append("")
        out.append(key)
        for row in np.atleast_2d(np.asarray(tab)):
            out.append(" ".join(_fmt(v) for v in row))
    return "\n".join(out) + "\n"


def write_map(path, m, name, comment=""):
    """Write map ``m`` to ``path`` in the ``.map`` text format with a header comment."""
    text = format_map(m, name, comment)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


PACK_HEAD = 2  # a packed map's header: the lengths of its two axes


def pack_map(m):
    """Map ``m`` as the one float64 array the njit lookups read.

    ``[Ns, Nb, speed (Ns), beta (Nb), wc, pr, eta]`` for a compressor, ``[Ns, Np, speed, pr
    (Np), wc, eta]`` for a turbine; each table (Ns, Nb) row by row. One array, not a tuple of
    six: a kernel with a branch increfs every array it holds, so the engine's maps as five
    arrays (``pack_maps``) cost five atomic increments there, not thirty.
    """
    compressor = isinstance(m, CompressorMap)
    axis = m.beta if compressor else m.pr
    tables = (m.wc, m.pr, m.eta) if compressor else (m.wc, m.eta)
    return np.concatenate(([len(m.speed), len(axis)], m.speed, axis,
                           *(np.ravel(t) for t in tables))).astype(np.float64)


def pack_maps(maps):
    """The packed ``maps`` as the rows of one zero-padded 2-D array, in order."""
    rows = [pack_map(m) for m in maps]
    out = np.zeros((len(rows), max(len(r) for r in rows)))
    for k, row in enumerate(rows):
        out[k, :len(row)] = row
    return out


# --------------------------------------------------------------------------- njit core
# A packed map ``p`` (``pack_map``) is read in place: an axis is its first index ``o`` in p
# and its length ``n``, a table its first index and its row length (one row per speed). No
# views: each would be a reference that numba counts wherever a branch follows.


@njit(cache=True, error_model="numpy")
def _layout(p):
    """(Ns, Nb, index of the speed axis, of the second axis, of the first table, table size)."""
    ns = int(p[0])
    nb = int(p[1])
    return ns, nb, PACK_HEAD, PACK_HEAD + ns, PACK_HEAD + ns + nb, ns * nb


@njit(cache=True, error_model="numpy")
def _cell(p, o, n, v):
    """Index i of the cell [x[i], x[i+1]] of axis (o, n) holding v (v already clamped)."""
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if v >= p[o + mid]:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, error_model="numpy")
def _slope_coef(xm, x0, xp, first, last):
    """Coefficients (a, b, c) of the slope at a node x0 on f[k-1], f[k], f[k+1].

    xm, xp are the neighbouring nodes; one-sided secants where first/last is set.
    """
    if first:
        a = 0.0
        c = 1.0 / (xp - x0)
    elif last:
        a = -1.0 / (x0 - xm)
        c = 0.0
    else:
        le = x0 - xm
        r = xp - x0
        s = le + r
        a = -r / (le * s)
        c = le / (r * s)
    return a, -(a + c), c


@njit(cache=True, error_model="numpy")
def _hermite_weights(p, o, n, i, t):
    """Hermite weights on nodes i-1, i, i+1, i+2 at fraction t of cell i of axis (o, n)."""
    im = i - 1 if i > 0 else 0
    ip = i + 2 if i + 2 < n else n - 1
    xm = p[o + im]
    x0 = p[o + i]
    x1 = p[o + i + 1]
    x2 = p[o + ip]
    h = x1 - x0
    t2 = t * t
    t3 = t2 * t
    h00 = 2.0 * t3 - 3.0 * t2 + 1.0
    h10 = (t3 - 2.0 * t2 + t) * h
    h01 = -2.0 * t3 + 3.0 * t2
    h11 = (t3 - t2) * h
    a0, b0, c0 = _slope_coef(xm, x0, x1, i == 0, False)
    a1, b1, c1 = _slope_coef(x0, x1, x2, False, i + 2 >= n)
    wm = h10 * a0
    w0 = h00 + h10 * b0 + h11 * a1
    w1 = h01 + h10 * c0 + h11 * b1
    w2 = h11 * c1
    return wm, w0, w1, w2


@njit(cache=True, error_model="numpy")
def _weights(p, o, n, v):
    """Cell index i and the Hermite weights on nodes i-1, i, i+1, i+2 for position v."""
    i = _cell(p, o, n, v)
    return i, _hermite_weights(p, o, n, i, (v - p[o + i]) / (p[o + i + 1] - p[o + i]))


@njit(cache=True, error_model="numpy")
def _clamp(p, o, n, v):
    """Clamp v to the axis (o, n); returns (v, flag) with flag 1.0 if clamped or NaN."""
    lo = p[o]
    hi = p[o + n - 1]
    flag = 0.0
    if v < lo:
        v = lo
        flag = 1.0
    elif v > hi:
        v = hi
        flag = 1.0
    elif math.isnan(v):
        flag = 1.0
    return v, flag


@njit(cache=True, error_model="numpy")
def _eval(p, o, n0, n1, i, a, j, b):
    """Separable 4x4 weighted sum of the (n0, n1) table at o around cell (i, j).

    Weights ``a`` along speed, ``b`` along the second axis (``_weights``).
    """
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    im = i - 1 if i > 0 else 0
    ip = i + 2 if i + 2 < n0 else n0 - 1
    jm = j - 1 if j > 0 else 0
    jp = j + 2 if j + 2 < n1 else n1 - 1
    rm = o + im * n1
    r0 = o + i * n1
    r1 = r0 + n1
    rp = o + ip * n1
    s0 = b0 * p[rm + jm] + b1 * p[rm + j] + b2 * p[rm + j + 1] + b3 * p[rm + jp]
    s1 = b0 * p[r0 + jm] + b1 * p[r0 + j] + b2 * p[r0 + j + 1] + b3 * p[r0 + jp]
    s2 = b0 * p[r1 + jm] + b1 * p[r1 + j] + b2 * p[r1 + j + 1] + b3 * p[r1 + jp]
    s3 = b0 * p[rp + jm] + b1 * p[rp + j] + b2 * p[rp + j + 1] + b3 * p[rp + jp]
    return a0 * s0 + a1 * s1 + a2 * s2 + a3 * s3


@njit(cache=True, error_model="numpy")
def _col(p, o, n0, n1, i, a, j):
    """Column j of the (n0, n1) table at o interpolated along speed (weights a) at cell i."""
    a0, a1, a2, a3 = a
    im = i - 1 if i > 0 else 0
    ip = i + 2 if i + 2 < n0 else n0 - 1
    return (a0 * p[o + im * n1 + j] + a1 * p[o + i * n1 + j] + a2 * p[o + (i + 1) * n1 + j]
            + a3 * p[o + ip * n1 + j])


@njit(cache=True, error_model="numpy")
def _grid_point(p, nc, x):
    """Where (nc, x), both clamped to the axes, falls in the packed map ``p``.

    Returns the table shape (Ns, Nb), the first table's index, the table size, the speed
    cell and its weights, the second axis's cell and weights, and the offmap flag.
    """
    ns, nb, o_n, o_x, o_t, size = _layout(p)
    nc, f1 = _clamp(p, o_n, ns, nc)
    x, f2 = _clamp(p, o_x, nb, x)
    i, a = _weights(p, o_n, ns, nc)
    j, b = _weights(p, o_x, nb, x)
    return ns, nb, o_t, size, i, a, j, b, max(f1, f2)


@njit(cache=True, error_model="numpy")
def compressor_lookup(p, nc, beta):
    """Compressor map (packed, ``pack_map``) at (nc, beta) -> (wc, pr, eta, offmap).

    ``offmap`` is 0.0 on the map and 1.0 if nc or beta had to be clamped.
    """
    ns, nb, o_wc, size, i, a, j, b, off = _grid_point(p, nc, beta)
    wc = _eval(p, o_wc, ns, nb, i, a, j, b)
    pr = _eval(p, o_wc + size, ns, nb, i, a, j, b)
    eta = _eval(p, o_wc + 2 * size, ns, nb, i, a, j, b)
    return wc, pr, eta, off


@njit(cache=True, error_model="numpy")
def _beta_on_line(p, o_b, o_pr, ns, nb, i, a, pr):
    """Beta cell j, fraction t in it, beta and offmap on the speed line of weights (i, a*).

    ``o_b``, ``o_pr``: where the beta axis and the pressure-ratio table start in ``p``.
    Safeguarded Newton/bisection on the interpolated speed line (tolerance 1e-13 in
    beta). If pr lies above the surge end (below the choke end) beta is clamped to
    1 (0), at t = 1 of the last cell (t = 0 of the first), and offmap is 1.0; a NaN pr
    gives a NaN beta and t.
    """
    g_lo = _col(p, o_pr, ns, nb, i, a, 0)
    g_hi = _col(p, o_pr, ns, nb, i, a, nb - 1)
    side = 0
    q = pr
    if pr > g_hi:
        q = g_hi
        side = 1
    elif pr < g_lo:
        q = g_lo
        side = -1
    elif math.isnan(pr):
        q = g_lo
        side = 2
    # bracket the node cell: g(lo) <= q <= g(hi)
    lo = 0
    hi = nb - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if _col(p, o_pr, ns, nb, i, a, mid) <= q:
            lo = mid
        else:
            hi = mid
    j = lo
    jm = j - 1 if j > 0 else 0
    jp = j + 2 if j + 2 < nb else nb - 1
    gm = _col(p, o_pr, ns, nb, i, a, jm)
    g0 = _col(p, o_pr, ns, nb, i, a, j)
    g1 = _col(p, o_pr, ns, nb, i, a, j + 1)
    g2 = _col(p, o_pr, ns, nb, i, a, jp)
    xm = p[o_b + jm]
    x0 = p[o_b + j]
    x1 = p[o_b + j + 1]
    x2 = p[o_b + jp]
    h = x1 - x0
    ca, cb, cc = _slope_coef(xm, x0, x1, j == 0, False)
    s0 = (ca * gm + cb * g0 + cc * g1) * h
    ca, cb, cc = _slope_coef(x0, x1, x2, False, j + 2 >= nb)
    s1 = (ca * g0 + cb * g1 + cc * g2) * h
    # q(t) = g0 + s0 t + c2 t^2 + c3 t^3 on t in [0, 1]
    c2 = 3.0 * (g1 - g0) - 2.0 * s0 - s1
    c3 = 2.0 * (g0 - g1) + s0 + s1
    tl = 0.0
    th = 1.0
    t = (q - g0) / (g1 - g0)
    t = min(max(t, 0.0), 1.0)
    tol = 1e-13 / h
    for _ in range(100):
        f = g0 - q + t * (s0 + t * (c2 + t * c3))
        if f < 0.0:
            tl = t
        elif f > 0.0:
            th = t
        else:
            break
        df = s0 + t * (2.0 * c2 + 3.0 * t * c3)
        tn = t - f / df if df > 0.0 else -1.0
        if not (tn > tl and tn < th):
            tn = 0.5 * (tl + th)
        step = abs(tn - t)
        t = tn
        if step < tol or th - tl < tol:
            break
    beta = x0 + t * h
    off = 0.0
    if side == 1 or (side == 0 and q == g_hi):
        j = nb - 2
        t = 1.0
        beta = p[o_b + nb - 1]
        off = 1.0 if side == 1 else 0.0
    elif side == -1 or (side == 0 and q == g_lo):
        j = 0
        t = 0.0
        beta = p[o_b]
        off = 1.0 if side == -1 else 0.0
    elif side == 2:
        j = 0
        t = pr
        beta = pr
        off = 1.0
    return j, t, beta, off


@njit(cache=True, error_model="numpy")
def compressor_beta_from_pr(p, nc, pr):
    """Beta on speed line nc of packed map ``p`` whose PR equals pr -> (beta, offmap).

    ``_beta_on_line``'s search; offmap is also 1.0 if nc was clamped.
    """
    ns, nb, o_n, o_b, o_wc, size = _layout(p)
    nc, off = _clamp(p, o_n, ns, nc)
    i, a = _weights(p, o_n, ns, nc)
    _, _, beta, off_line = _beta_on_line(p, o_b, o_wc + size, ns, nb, i, a, pr)
    return beta, max(off, off_line)


@njit(cache=True, error_model="numpy")
def compressor_on_line(p, nc, pr):
    """The packed compressor map ``p`` on speed line nc at ratio pr, its weights found once.

    Returns (beta, wc, pr at beta, eta, wc and pr of the surge end, offmap): beta as
    ``compressor_beta_from_pr`` gives it, the rest as ``compressor_lookup`` at that beta
    (the pr at beta is pr itself on the line, the end's when clamped).
    """
    ns, nb, o_n, o_b, o_wc, size = _layout(p)
    o_pr = o_wc + size
    nc, off = _clamp(p, o_n, ns, nc)
    i, a = _weights(p, o_n, ns, nc)
    j, t, beta, off_line = _beta_on_line(p, o_b, o_pr, ns, nb, i, a, pr)
    b = _hermite_weights(p, o_b, nb, j, t)
    wc = _eval(p, o_wc, ns, nb, i, a, j, b)
    pr_beta = _eval(p, o_pr, ns, nb, i, a, j, b)
    eta = _eval(p, o_pr + size, ns, nb, i, a, j, b)
    wcs = _col(p, o_wc, ns, nb, i, a, nb - 1)
    prs = _col(p, o_pr, ns, nb, i, a, nb - 1)
    return beta, wc, pr_beta, eta, wcs, prs, max(off, off_line)


@njit(cache=True, error_model="numpy")
def surge_margin(wc_surge, pr_surge, wc, pr):
    """Surge margin SM = (PR_surge / Wc_surge) / (pr / wc) - 1."""
    return (pr_surge / wc_surge) * wc / pr - 1.0


@njit(cache=True, error_model="numpy")
def compressor_surge_margin(p, nc, wc, pr):
    """Surge margin SM = (PR_surge / Wc_surge) / (pr / wc) - 1 on speed line nc of map ``p``.

    The surge point is the beta = 1 end of the (clamped) speed line nc; ``p`` packed.
    """
    ns, nb, o_n, _, o_wc, size = _layout(p)
    nc, _ = _clamp(p, o_n, ns, nc)
    i, a = _weights(p, o_n, ns, nc)
    wcs = _col(p, o_wc, ns, nb, i, a, nb - 1)
    prs = _col(p, o_wc + size, ns, nb, i, a, nb - 1)
    return surge_margin(wcs, prs, wc, pr)


@njit(cache=True, error_model="numpy")
def turbine_lookup(p, nc, pr):
    """Turbine map (packed) at (nc, pr) -> (wc, eta, offmap); offmap 1.0 if clamped."""
    ns, npr, o_wc, size, i, a, j, b, off = _grid_point(p, nc, pr)
    wc = _eval(p, o_wc, ns, npr, i, a, j, b)
    eta = _eval(p, o_wc + size, ns, npr, i, a, j, b)
    return wc, eta, off
