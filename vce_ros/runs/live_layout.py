"""The Foxglove layout of a live plant (``config/foxglove/vce_plant_layout.json``), ROS-free.

Built with ``foxglove.layouts`` for a plant namespace: spool speeds (rad/s), net thrust (N),
SFC (kg/(N h)), the surge margins (fractions: a user script reads them out of the model
status of ``/diagnostics``, so at its period), the stations' total temperatures (degC) and
pressures (Pa) of the default ``published_stations``, the ``/diagnostics`` summary, the
plant's parameters, a Publish panel on ``cmd/fuel_flow`` and the ``~/reset`` service.
``python -m vce_ros.runs.live_layout`` writes the packaged file again (test_live_view
compares it with this module).
"""
from __future__ import annotations

import json
from pathlib import Path

import foxglove.layouts as fl

from vce_ros.engine.resources import config_path
from vce_ros.engine.vocabulary import station_token
from vce_ros.plant.param_table import DEFAULT_STATIONS

LAYOUT_FILE = ("foxglove", "vce_plant_layout.json")  # under the config folder
SURGE_TOPIC = "/foxglove_script/surge_margins"
COMPRESSORS = ("fan", "cdfs", "hpc")
SURGE_SCRIPT = """// Surge margins (fractions) out of the plant's model status on /diagnostics.
import { Input } from "./types.ts";

type Output = { fan: number; cdfs: number; hpc: number };

export const inputs = ["/diagnostics"];
export const output = "%s";

export default function script(event: Input<"/diagnostics">): Output | undefined {
  for (const status of event.message.status) {
    if (!status.name.endsWith(": model")) continue;
    const value = (key: string) =>
      Number(status.values.find((kv) => kv.key === `surge_margin_${key}`)?.value);
    return { fan: value("fan"), cdfs: value("cdfs"), hpc: value("hpc") };
  }
  return undefined;
}
""" % SURGE_TOPIC


def _plot(title, series):
    """A Plot panel of (message path, label) series against the timeline."""
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=path, label=label, enabled=True) for path, label in series],
        show_legend=True))


def _row(*panels):
    return fl.SplitContainer(direction="row",
                             items=[fl.SplitItem(content=p) for p in panels])


def plant_layout(namespace: str = "/vce") -> fl.Layout:
    """The layout of the plant in ``namespace`` (its topics, parameters, command, services)."""
    ns = namespace.rstrip("/")
    stations = [(label, f"{ns}/stations/{station_token(label)}") for label in DEFAULT_STATIONS]
    return fl.Layout(
        user_scripts={"surge_margins": fl.UserScript(name="surge margins",
                                                      source_code=SURGE_SCRIPT)},
        content=fl.SplitContainer(direction="column", items=[
            fl.SplitItem(content=_row(
                _plot("spool speeds, rad/s", [(f"{ns}/rotor/low_speed.velocity[0]", "nL"),
                                              (f"{ns}/rotor/high_speed.velocity[0]", "nH")]),
                _plot("net thrust, N", [(f"{ns}/thrust.wrench.force.x", "thrust")]),
                _plot("SFC, kg/(N h)", [(f"{ns}/sfc.vector.x", "sfc")]),
                _plot("surge margins", [(f"{SURGE_TOPIC}.{c}", c) for c in COMPRESSORS]))),
            fl.SplitItem(content=_row(
                _plot("total temperatures, degC",
                      [(f"{base}/total_temperature.temperature", label)
                       for label, base in stations]),
                _plot("total pressures, Pa",
                      [(f"{base}/total_pressure.fluid_pressure", label)
                       for label, base in stations]))),
            fl.SplitItem(content=_row(
                fl.DiagnosticsSummaryPanel(title="diagnostics", config=fl.DiagnosticsSummaryConfig(
                    topic_to_render="/diagnostics")),
                fl.ParametersPanel(title="plant parameters"),
                fl.PublishPanel(title="fuel flow command, kg/s", config=fl.PublishConfig(
                    topic_name=f"{ns}/cmd/fuel_flow", datatype="std_msgs/msg/Float64",
                    button_text="command", value='{"data": 1.588}')),
                fl.ServiceCallPanel(title="reset", config=fl.ServiceCallConfig(
                    service_name=f"{ns}/vce_plant/reset", request_payload="{}",
                    button_text="reset to the initial trim")))),
        ]))


def layout_json(namespace: str = "/vce") -> str:
    """The layout as the JSON text Foxglove imports (indented, newline at the end)."""
    return json.dumps(json.loads(plant_layout(namespace).to_json()), indent=2) + "\n"


def layout_path() -> Path:
    """The packaged layout file."""
    return Path(config_path(*LAYOUT_FILE))


if __name__ == "__main__":
    layout_path().parent.mkdir(exist_ok=True)
    layout_path().write_text(layout_json())
