"""``vce_live_view`` over DDS and the Foxglove WebSocket protocol, and its packaged layout.

A real plant and a real live view process on their own domain; this process is a Foxglove
client (``foxglove_client``: ``websockets`` and the schemas the server advertised): it
subscribes and decodes, follows model time, reads and sets a parameter, publishes a fuel
command that the plant takes, and calls the plant's ``~/reset``.
"""
from __future__ import annotations

import json
import math
import socket

import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from foxglove_client import FoxgloveClient
from ros_helpers import Listener, domain, start, stop, wait_exit
from vce_ros.runs.live_layout import COMPRESSORS, layout_json, layout_path

DOMAIN_ID = domain(111)
NS = "/vce"
TOPICS = (f"{NS}/thrust", f"{NS}/rotor/low_speed", "/diagnostics", "/clock")
CAPABILITIES = {"time", "parameters", "services", "clientPublish"}


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _status(diagnostics, suffix):
    """{key: value} of the status whose name ends in ``suffix`` in a decoded DiagnosticArray."""
    for status in diagnostics.status:
        if status.name.endswith(suffix):
            return {kv.key: kv.value for kv in status.values}
    return {}


def _held_fuel(client):
    arrays = client.decoded("/diagnostics")
    return float(_status(arrays[-1], ": commands").get("fuel_flow_held", "nan")) \
        if arrays else math.nan


@pytest.fixture(scope="module")
def view(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("live_view")
    port = _free_port()
    plant = start(tmp, "plant", "vce_plant", DOMAIN_ID,
                  params=("clock:=sim", "real_time_factor:=2.0", "publish_rate:=20.0",
                          "diagnostics_period:=0.25"))
    live = start(tmp, "live_view", "vce_live_view", DOMAIN_ID, params=(f"port:={port}",))
    client = None
    try:
        client = FoxgloveClient(port)
        client.wait(lambda: set(TOPICS) <= set(client.channels)
                    and f"{NS}/vce_plant/reset" in client.services, 60.0,
                    "the plant's channels and services")
        client.subscribe(TOPICS)
        client.wait(lambda: all(len(client.messages.get(t, [])) >= 3 for t in TOPICS), 30.0,
                    "messages on every subscribed channel")
        yield client, plant, live
    finally:
        if client is not None:
            client.close()
        stop(live)
        stop(plant)


def test_the_server_offers_time_parameters_services_and_client_publishing(view):
    client, _, _ = view
    assert CAPABILITIES <= set(client.info["capabilities"])
    assert "cdr" in client.info["supportedEncodings"]
    for topic in TOPICS:
        channel = client.channels[topic]
        assert channel["encoding"] == "cdr" and channel["schemaEncoding"] == "ros2msg"
    assert client.channels[f"{NS}/thrust"]["schemaName"] == "geometry_msgs/msg/WrenchStamped"
    assert f"{NS}/vce_plant/pause" in client.services


def test_messages_decode_with_the_advertised_schemas_on_model_time(view):
    client, plant, _ = view
    client.wait(lambda: len(client.messages[f"{NS}/thrust"]) >= 20, 30.0, "20 thrust messages")
    thrust = client.decoded(f"{NS}/thrust")
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in thrust]
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]  # 20 Hz of model time, in order
    assert all(t % 50_000_000 == 0 for t in stamps) and min(gaps) == 50_000_000, stamps
    assert gaps.count(50_000_000) >= 0.9 * len(gaps), gaps  # a starved view may miss one
    assert all(40_000 < m.wrench.force.x < 120_000 for m in thrust)
    assert all(m.header.frame_id for m in thrust)
    speeds = client.decoded(f"{NS}/rotor/low_speed")
    assert all(500 < m.velocity[0] < 1500 for m in speeds)  # rad/s
    # the time capability: the plant's /clock, which is also the messages' log time. The
    # channels arrive in no set order (a thrust message may come before the /clock of its
    # time), so the times and log times are compared up to the last /clock the client holds
    times, thrust = list(client.times), list(client.messages[f"{NS}/thrust"][5:])
    clocks = {m.clock.sec * 10**9 + m.clock.nanosec for m in client.decoded("/clock")}
    last = max(clocks)
    seen = f"/clock: {len(clocks)} stamps, the last {sorted(clocks)[-5:]}"
    timed = [t for t in times if t <= last]
    assert len(timed) >= 5 and set(timed[-5:]) <= clocks, (times[-5:], seen)
    assert all(b >= a for a, b in zip(times, times[1:])), times
    logged = {t for t, _ in thrust if t <= last}
    assert len(logged) >= 10 and logged <= clocks, (sorted(logged - clocks)[:5], seen)
    model = _status(client.decoded("/diagnostics")[-1], ": model")
    assert {f"surge_margin_{c}" for c in COMPRESSORS} <= set(model)  # the layout's script
    assert plant.poll() is None


def test_the_sampled_topics_come_through_the_plant_s_live_frame(view):
    client, plant, live = view
    lis = Listener(DOMAIN_ID, {}, name="graph_reader")
    frame_topic = f"{NS}/vce_plant/live_frame"
    try:  # one subscription, the live frame's, carries thrust and the rotor speed
        lis.spin_until(lambda: lis.node.count_subscribers(frame_topic) == 1
                       and lis.node.count_subscribers(f"{NS}/thrust") == 0
                       and lis.node.count_subscribers(f"{NS}/rotor/low_speed") == 0, 20.0,
                       "the view on the live frame alone", procs=(plant, live))
        before = len(client.messages[f"{NS}/thrust"])
        client.wait(lambda: len(client.messages[f"{NS}/thrust"]) >= before + 10, 20.0,
                    "thrust through the live frame")
    finally:
        lis.close()
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
              for m in client.decoded(f"{NS}/thrust")]
    assert len(set(stamps)) == len(stamps)  # no message twice, in the change of route


def test_parameters_are_read_and_set_through_the_protocol(view):
    client, _, _ = view
    client.send_json({"op": "getParameters", "id": "get1",
                      "parameterNames": ["publish_rate", "solver", "real_time_factor",
                                         "no_such_parameter"]})
    client.wait(lambda: any(m.get("id") == "get1" for m in client.json), 20.0, "the values")
    values = {p["name"]: p["value"] for m in client.json if m.get("id") == "get1"
              for p in m["parameters"]}
    # every named one the plant has, whether or not the view's copy was loaded yet
    assert values == {"publish_rate": 20.0, "solver": "improved", "real_time_factor": 2.0}
    client.send_json({"op": "setParameters", "id": "set1", "parameters": [
        {"name": "real_time_factor", "value": 3.0, "type": "float64"},
        {"name": "solver", "value": "nr"}]})
    client.wait(lambda: any(m.get("id") == "set1" for m in client.json), 20.0, "set result")
    after = {p["name"]: p["value"] for m in client.json if m.get("id") == "set1"
             for p in m["parameters"]}
    assert after["solver"] == "improved"  # read-only: refused by the plant


def test_a_command_published_from_the_client_drives_the_plant_and_reset_undoes_it(view):
    client, plant, live = view
    topic = f"{NS}/cmd/fuel_flow"
    client.advertise(7, topic, "std_msgs/msg/Float64")
    payload = serialize_message(Float64(data=1.3))
    for _ in range(20):  # a first message may go before the DDS publisher has matched
        client.publish(7, payload)
        client.pump(1.0)
        if _held_fuel(client) == pytest.approx(1.3):
            break
    assert _held_fuel(client) == pytest.approx(1.3), plant.log_path.read_text()[-2000:]
    service = client.services[f"{NS}/vce_plant/reset"]
    client.register(service["response"]["schemaName"], service["response"]["schema"])
    client.call_service(f"{NS}/vce_plant/reset", 11, serialize_message(Trigger.Request()))
    client.wait(lambda: 11 in client.responses, 30.0, "the reset response")
    reply = client.decode(service["response"]["schemaName"], client.responses[11])
    assert reply.success, reply.message
    client.wait(lambda: _held_fuel(client) == pytest.approx(1.588), 20.0, "the initial fuel")
    assert "Traceback" not in live.log_path.read_text()


def test_the_packaged_layout_is_the_generated_one():
    assert layout_path().read_text() == layout_json()
    layout = json.loads(layout_path().read_text())
    text = json.dumps(layout)
    for path in ("/vce/rotor/low_speed.velocity[0]", "/vce/thrust.wrench.force.x",
                 "/vce/sfc.vector.x", "/vce/stations/s4/total_temperature.temperature",
                 "/vce/stations/s3/total_pressure.fluid_pressure", "/vce/cmd/fuel_flow",
                 "/diagnostics"):
        assert path in text, path


def test_a_port_in_use_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        live = start(tmp_path, "taken", "vce_live_view", DOMAIN_ID, params=(f"port:={port}",))
        try:
            assert wait_exit(live, 30.0) == 2
        finally:
            stop(live)
    log = live.log_path.read_text().strip().splitlines()
    assert len(log) == 1 and f"port {port}" in log[0] and "port 0: any free one" in log[0]
