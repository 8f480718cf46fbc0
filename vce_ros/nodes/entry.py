"""The console scripts of the nodes and players: a signal is noted from the first moment.

Each entry installs ``SignalFlag`` and only then imports the executable's module. A signal
while it imports ends the process with exit 0 (nothing has started). The spun nodes
(``vce_plant``, ``vce_plant_managed``, ``vce_live_view``, ``vce_speed_controller``) keep the
flag, which ``node_main.spin_node`` reads; the players get the default handlers back, which
their ``rclpy.init`` chains to.
"""
import importlib
import signal

from vce_ros.nodes.signal_flag import SignalFlag


MODULES = {"plant": "vce_ros.nodes.plant_node",
           "plant_managed": "vce_ros.nodes.lifecycle_plant",
           "live_view": "vce_ros.nodes.live_view",
           "speed_controller": "vce_ros.nodes.speed_controller",
           "scenario": "vce_ros.nodes.scenario_player",
           "replay": "vce_ros.nodes.replay_player"}
# keep the flag: node_main.spin_node reads it
SPUN = ("plant", "plant_managed", "live_view", "speed_controller")


def _run(entry: str) -> int:
    """Import the module of ``entry`` under a ``SignalFlag``; its ``main()``'s exit code.

    A closed pipe on the output (``vce_plant --help | head``) ends the process quietly, as
    it ends ``vce_sim``.
    """
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    flag = SignalFlag()
    module = importlib.import_module(MODULES[entry])
    if flag:
        return 0
    if entry not in SPUN:
        flag.restore()
    return module.main()


def _console_script(entry: str):
    """The console-script function of ``entry`` (``vce_<entry>``): ``_run(entry)``."""
    def run() -> int:
        return _run(entry)

    run.__name__ = run.__qualname__ = entry
    run.__doc__ = f"``vce_{entry}``."
    return run


# the functions setup.py's console_scripts name (each a key of MODULES)
plant = _console_script("plant")
plant_managed = _console_script("plant_managed")
live_view = _console_script("live_view")
speed_controller = _console_script("speed_controller")
scenario = _console_script("scenario")
replay = _console_script("replay")
