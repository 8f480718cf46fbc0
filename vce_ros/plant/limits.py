"""Truthful limits of an operating point for ``/diagnostics`` (ROS-free).

``exceedances()`` lists what is wrong with an operating point, each with its value: rotor
overspeed, over-temperature (Tt4), surge margins below the minimum, a point past a surge
line, a fuel-air ratio below the lean limit, an afterburner exit above its Tt7 limit, a
component off its map. ``converged()`` tells
whether the point may be called converged: the step succeeded and the point is a real,
stable one inside the maps (no off-map component, no surge, no overspeed).
"""

from __future__ import annotations

import math

from vce_ros.engine.components.afterburner import TT7_LIMIT_K
from vce_ros.engine.solvers.steady import OVERSPEED_OF_DESIGN
from vce_ros.engine.vocabulary import ERROR, OK, WARN

SPOOLS = (("nl_rpm", "nL", 0), ("nh_rpm", "nH", 1))
# the defaults of the plant's limit parameters (tt4_limit_k, overspeed_limit, surge_margin_min)
TT4_LIMIT_K = 1900.0  # K, combustor exit total temperature
OVERSPEED_LIMIT = OVERSPEED_OF_DESIGN  # rotor speed, fraction of design speed
SURGE_MARGIN_MIN = 0.05  # fraction, below which /diagnostics warns


def overspeed(record: dict, design_speeds_rpm, limit: float) -> list[str]:
    """Spools above ``limit`` x design speed, each with its speed (rpm and % of design)."""
    out = []
    for key, label, i in SPOOLS:
        frac = record[key] / design_speeds_rpm[i]
        if frac > limit:
            out.append(f"{label} {record[key]:.0f} rpm = {100 * frac:.1f} % of design, above "
                       f"{100 * limit:.0f} %")
    return out


def over_temperature(record: dict, tt4_limit_k: float) -> list[str]:
    """Tt4 above its limit, with its value."""
    tt4 = record["stations"]["4"]["tt_k"]
    return [f"Tt4 {tt4:.0f} K above the limit {tt4_limit_k:.0f} K"] if tt4 > tt4_limit_k else []


def exceedances(record: dict, design_speeds_rpm, overspeed_limit: float, tt4_limit_k: float,
                surge_margin_min: float) -> dict[str, list[str]]:
    """Every limit the point exceeds, by kind (empty lists when within limits)."""
    margins = [f"{comp} surge margin {sm:.3f} below {surge_margin_min:g}"
               for comp, sm in record["surge_margins"].items() if sm < surge_margin_min]
    surge, off = record.get("surge", []), record.get("off_map", [])
    return {"overspeed": overspeed(record, design_speeds_rpm, overspeed_limit),
            "over_temperature": over_temperature(record, tt4_limit_k),
            "surge_margin": margins,
            "surge": ["past the surge line: " + ", ".join(surge)] if surge else [],
            "lean_limit": (["combustor fuel-air ratio below its lean limit"]
                           if record.get("lean_limit") else []),
            "tt7_limit": ([f"Tt7 {record['tt7_k']:.0f} K above the afterburner limit "
                           f"{TT7_LIMIT_K:.0f} K"] if record.get("tt7_limit") else []),
            "off_map": ["off map: " + ", ".join(off)] if off else []}


def converged(ok: bool, found: dict[str, list[str]]) -> bool:
    """A step that succeeded at a point inside the maps, not past surge, not overspeed."""
    return ok and not (found["off_map"] or found["surge"] or found["overspeed"])


def model_status(record: dict | None, ok: bool, reason: str, tt4_limit_k: float,
                 design_speeds_rpm: tuple[float, float],
                 overspeed_limit: float = OVERSPEED_LIMIT,
                 surge_margin_min: float = SURGE_MARGIN_MIN, recovering: str = ""
                 ) -> tuple[int, str, list[tuple[str, str]]]:
    """Level, message and key/values of the model for ``/diagnostics``.

    ERROR when the model is not stepping (``ok`` False: outputs hold the last good state),
    WARN while it recovers from a failed step (``recovering``: what happened, empty when
    not recovering; ``Recovery.recovering``) and on any exceedance of
    ``plant.limits.exceedances`` (each with its value), OK otherwise. ``converged`` is False
    off the maps, past a surge line or overspeed.
    """
    if record is None:
        return ERROR, "no operating point", []
    found = exceedances(record, design_speeds_rpm, overspeed_limit, tt4_limit_k,
                               surge_margin_min)
    problems = [text for texts in found.values() for text in texts]
    kv = [("converged", str(converged(ok, found))),
          ("status", "ok" if ok else reason or "failed"),
          ("residual", f"{record.get('residual', math.nan):.3g}"),
          ("tt4_k", f"{record['stations']['4']['tt_k']:.1f}"),
          ("tt4_limit_k", f"{tt4_limit_k:.1f}")]
    for key, label, i in SPOOLS:
        kv.append((f"{label}_pct_design", f"{100 * record[key] / design_speeds_rpm[i]:.2f}"))
    kv += [(f"surge_margin_{comp}", f"{sm:.4f}") for comp, sm in record["surge_margins"].items()]
    kv += [("surge", ",".join(record.get("surge", [])) or "none"),
           ("lean_limit", str(bool(record.get("lean_limit")))),
           ("off_map", ",".join(record.get("off_map", [])) or "none"),
           ("nozzle_choked", str(bool(record.get("nozzle_choked")))),
           ("overspeed", "; ".join(found["overspeed"]) or "none"),
           ("over_temperature", "; ".join(found["over_temperature"]) or "none"),
           ("limit_exceedances", "; ".join(problems) or "none")]
    if not ok:
        return ERROR, f"model step failed: {reason or 'failed'}", kv
    if recovering or problems:
        return WARN, "; ".join(([recovering] if recovering else []) + problems), kv
    return OK, "converged, within limits", kv
