"""Scenario files: name, duration, ambient, initial mode and piecewise-linear command tables."""
import numpy as np
import yaml

from vce_ros.engine.solvers.steady import check_mode, check_number, command_limits

COMMANDS = ("fuel_flow", "nozzle_area", "lpt_guide_area")


class Scenario:
    """A command time table; ``at(t)`` gives (fuel kg/s, A8 m^2 or None, ALT or None, mode)."""

    def __init__(self, doc, source="<dict>"):
        self.source = source
        self.name = str(doc.get("name", source))
        self.duration = check_number("duration", doc.get("duration_s", 10.0), 0.001, 3600.0,
                                     "s")
        amb = doc.get("ambient", {}) or {}
        self.altitude_m = float(amb.get("altitude_m", 0.0))
        self.mach = float(amb.get("mach", 0.0))
        self.isa_deviation_k = float(amb.get("isa_deviation_k", 0.0))
        self.mode = doc.get("mode", "double_bypass")
        check_mode(self.mode)
        cmds = doc.get("commands", {}) or {}
        self.tables = {}
        for name in COMMANDS:
            if name in cmds:
                tab = np.array(cmds[name], dtype=float)
                if tab.ndim != 2 or tab.shape[1] != 2 or np.any(np.diff(tab[:, 0]) < 0):
                    raise ValueError(f"{source}: commands.{name} must be [[t_s, value], ...] "
                                     "with non-decreasing times")
                self.tables[name] = tab
        if "fuel_flow" not in self.tables:
            raise ValueError(f"{source}: commands.fuel_flow is required")
        self.mode_table = [(float(t), str(m)) for t, m in cmds.get("mode", [])]
        for _, m in self.mode_table:
            check_mode(m)

    @classmethod
    def load(cls, path):
        """Read a scenario YAML file."""
        with open(path, encoding="utf-8") as fh:
            try:
                doc = yaml.safe_load(fh)
            except yaml.YAMLError as exc:
                raise ValueError(f"{path}: not a valid YAML scenario ({exc})") from None
        if not isinstance(doc, dict):
            raise ValueError(f"{path}: a scenario is a YAML mapping (name, duration_s, ...)")
        return cls(doc, source=str(path))

    def value(self, name, t):
        """Command ``name`` at time t (s), linear between table points; None if absent."""
        tab = self.tables.get(name)
        if tab is None:
            return None
        return float(np.interp(t, tab[:, 0], tab[:, 1]))

    def inputs(self, times, engine):
        """Per-step command array (n, 4): fuel kg/s, A8 m^2, ALT m^2, MSV target opening.

        Absent commands hold the engine's design areas; every value is checked against the
        allowed ranges (ValueError naming the command and time otherwise).
        """
        limits = command_limits(engine)
        defaults = (None, engine.prm.a8_design, engine.prm.alt_design)
        out = np.empty((len(times), 4))
        for j, name in enumerate(COMMANDS):
            tab = self.tables.get(name)
            out[:, j] = defaults[j] if tab is None else np.interp(times, tab[:, 0], tab[:, 1])
            low, high, unit = limits[name]
            bad = ~np.isfinite(out[:, j]) | (out[:, j] < low) | (out[:, j] > high)
            if bad.any():
                k = int(np.argmax(bad))
                raise ValueError(f"{self.source}: {name} {out[k, j]!r} {unit} at t = "
                                 f"{times[k]:.4g} s outside the allowed {low:.4g}..{high:.4g}")
        out[:, 3] = [check_mode(self.mode_at(t)) for t in times]
        return out

    def mode_at(self, t):
        """Commanded mode at time t (s)."""
        mode = self.mode
        for t_switch, m in self.mode_table:
            if t >= t_switch:
                mode = m
        return mode
