"""``vce_plant_managed`` over DDS: every lifecycle transition through ``lifecycle_msgs``.

A real process on its own domain; this process drives it with ``~/change_state`` and reads
``~/get_state``, the plant's topics and its run file (read back with ``mcap``).
"""
from __future__ import annotations

import time

from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from ros_helpers import Listener, domain, start, stop, wait_exit

DOMAIN_ID = domain(110)
NODE = "/vce/vce_plant"


def _state(lis, plant):
    """The plant's lifecycle state id (a query: asked again every 5 s without an answer)."""
    return lis.call(GetState, f"{NODE}/get_state", GetState.Request(), 60.0, (plant,),
                    resend_s=5.0).current_state.id


def _change(lis, plant, transition):
    reply = lis.call(ChangeState, f"{NODE}/change_state",
                     ChangeState.Request(transition=Transition(id=transition)), 60.0, (plant,))
    return reply.success


def _quiet_for(lis, topic, seconds):
    """True when no message came on ``topic`` for ``seconds`` of wall time."""
    lis.forget(0.3)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        lis.exe.spin_once(timeout_sec=0.05)
        if topic in lis.last:
            return False
    return True


def test_configure_activate_deactivate_cleanup_shutdown(tmp_path):
    record = tmp_path / "managed.mcap"
    plant = start(tmp_path, "managed", "vce_plant_managed", DOMAIN_ID,
                  params=("clock:=sim", "real_time_factor:=2.0", "publish_rate:=20.0",
                          "diagnostics_period:=0.5", f"record:={record}",
                          "record_existing:=overwrite"))  # the second configure: same path
    lis = Listener(DOMAIN_ID, {"/clock": Clock, "/diagnostics": DiagnosticArray,
                               "/vce/thrust": WrenchStamped},
                   publish={"/vce/cmd/fuel_flow": Float64}, name="lifecycle_probe")
    try:
        assert _state(lis, plant) == State.PRIMARY_STATE_UNCONFIGURED
        assert _quiet_for(lis, "/clock", 1.0) and not record.exists()
        assert _change(lis, plant, Transition.TRANSITION_CONFIGURE)
        assert _state(lis, plant) == State.PRIMARY_STATE_INACTIVE
        assert record.exists()  # the run file is open, the model held at its trim
        assert _quiet_for(lis, "/clock", 1.0)

        assert _change(lis, plant, Transition.TRANSITION_ACTIVATE)
        assert _state(lis, plant) == State.PRIMARY_STATE_ACTIVE
        lis.wait_for_plant((plant,))
        lis.send_held("/vce/cmd/fuel_flow", 1.4, (plant,))
        graph_hash = str(lis.node.get_publishers_info_by_topic("/vce/thrust")[0].topic_type_hash)
        lis.wait_model_s(1.0, (plant,))

        assert _change(lis, plant, Transition.TRANSITION_DEACTIVATE)
        assert _state(lis, plant) == State.PRIMARY_STATE_INACTIVE
        lis.spin_until(lambda: True, 1.0)
        held_s = lis.clock_s()
        assert _quiet_for(lis, "/clock", 1.5), "model time went on while inactive"

        assert _change(lis, plant, Transition.TRANSITION_ACTIVATE)
        lis.spin_until(lambda: lis.clock_s() > held_s, 30.0, "model time again", (plant,))
        assert lis.clock_s() < held_s + 2.0  # resumed from where it was held
        assert _change(lis, plant, Transition.TRANSITION_DEACTIVATE)

        assert _change(lis, plant, Transition.TRANSITION_CLEANUP)
        assert _state(lis, plant) == State.PRIMARY_STATE_UNCONFIGURED
        with open(record, "rb") as f:  # closed: summary and footer written
            summary = make_reader(f).get_summary()
        topics = {c.topic for c in summary.channels.values()}
        thrust = next(c for c in summary.channels.values() if c.topic == "/vce/thrust")
        assert thrust.metadata["topic_type_hash"] == graph_hash  # as rmw knows the type
        assert {"/clock", "/diagnostics", "/vce/thrust", "/vce/cmd/fuel_flow"} <= topics
        assert summary.statistics.message_end_time * 1e-9 >= 1.0

        assert _change(lis, plant, Transition.TRANSITION_CONFIGURE)  # again, from the trim
        assert _state(lis, plant) == State.PRIMARY_STATE_INACTIVE
        assert _change(lis, plant, Transition.TRANSITION_INACTIVE_SHUTDOWN)
        assert wait_exit(plant, 30.0) == 0
        log = plant.log_path.read_text()
        assert "Traceback" not in log and "run recorded to" in log
    finally:
        lis.close()
        stop(plant)


def test_a_bad_parameter_fails_configure_and_the_node_stays_unconfigured(tmp_path):
    plant = start(tmp_path, "bad", "vce_plant_managed", DOMAIN_ID,
                  params=("initial_fuel_flow:=0.06", "fuel_flow_min:=0.1"))
    lis = Listener(DOMAIN_ID, {}, name="lifecycle_bad_probe")
    try:
        assert _state(lis, plant) == State.PRIMARY_STATE_UNCONFIGURED
        assert not _change(lis, plant, Transition.TRANSITION_CONFIGURE)
        assert _state(lis, plant) == State.PRIMARY_STATE_UNCONFIGURED
        assert _change(lis, plant, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert wait_exit(plant, 30.0) == 0
        assert "configure failed: initial_fuel_flow 0.06 kg/s is outside" in \
            plant.log_path.read_text()
    finally:
        lis.close()
        stop(plant)
