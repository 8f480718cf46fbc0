"""Main job: the live plant demo (``./scripts/demo.sh``).

Starts ``vce_plant`` (improved model, 1 ms, recording to ``bags/``), plays the paper's E2
fuel cut into it with ``vce_scenario`` (the plant ends the run when its commands are done), then
reads the run file back and prints where it is, the final state and the real-time factor.
The nodes run in a ROS domain of their own (``claim_domain``: ``ROS_DOMAIN_ID`` if set, else
one no other vce_ros demo or test on this host uses), printed first. The player waits for the
plant to be ready (``plant.plant_wait``); a plant that ends first, or a player that gives up,
is one line and exit code 1. ``--offline`` instead prints the E1 sweep and the E2 transient
of CLM_NR as tables.
"""
import argparse
import datetime
import fcntl
import os
import signal
import subprocess
import sys
import tempfile
from collections import Counter

import numpy as np

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.output_files import output_folder
from vce_ros.engine.resources import config_path
from vce_ros.engine.solvers.flowpath import AUX, S4, TT
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import TRACE, run_scenario
from vce_ros.engine.solvers.steady import Conditions, solve_nr_steady
from vce_ros.runs.outputs import is_device_topic
from vce_ros.runs.runlog import decode_message, message_class, read_messages

A = {k: i for i, k in enumerate(AUX)}
DOMAIN_IDS = range(1, 102)  # the ids safe on Linux beside 0 (ROS 2's domain id docs)
MAX_DOMAIN_ID = 232


def e1_table(engine):
    """Print the E1 sweep: fuel 30..100 % of design in 5 % steps (CLM_NR)."""
    print("E1 steady sweep (CLM_NR, SLS ISA, double-bypass)")
    print(f"{'Wf kg/s':>8} {'nL rpm':>8} {'nH rpm':>8} {'Fn kN':>7} {'SFC kg/(N h)':>12} "
          f"{'Tt4 K':>7} {'residual':>9}")
    guess = None
    for frac in np.arange(1.0, 0.2999, -0.05):
        wf = frac * engine.design_fuel_flow
        status, err, x, st, ax = solve_nr_steady(engine, Conditions(engine, wf), guess)
        guess = x.copy()
        flag = "" if status == 0 else "  NOT CONVERGED"
        print(f"{wf:8.4f} {ax[A['nl']]:8.1f} {ax[A['nh']]:8.1f} {ax[A['thrust_net']] / 1e3:7.2f} "
              f"{ax[A['sfc']]:12.5f} {st[S4, TT]:7.1f} {err:9.1e}{flag}")


def e2_table(engine):
    """Print the E2 fuel cut with CLM_NR every 0.25 s."""
    scen = Scenario.load(config_path("scenarios", "e2_fuel_cut.yaml"))
    result = run_scenario(engine, scen, "nr", 0.025)
    rows, wall, failures, step_us = result.rows, result.wall_s, result.failed_steps, result.step_us
    print(f"\nE2 fuel cut (CLM_NR, 25 ms): {len(rows)} steps, {failures} failed, "
          f"median {step_us:.1f} us a step, {wall:.2f} s wall")
    cols = ("t_s", "fuel_flow_kg_s", "nl_rpm", "nh_rpm", "pt3_pa", "pt6_pa", "thrust_n")
    print(" ".join(f"{c:>14}" for c in cols))
    idx = [TRACE.index(c) for c in cols]
    for row in rows[::10]:
        print(" ".join(f"{row[i]:14.6g}" for i in idx))


def lock_domain(domain):
    """An exclusive lock on ``<tmp>/vce_ros_domain_<domain>.lock`` (an open file), or None.

    A vce_ros demo or test holds it while it runs nodes on that domain; None when another
    process holds it.
    """
    lock = open(os.path.join(tempfile.gettempdir(), f"vce_ros_domain_{domain}.lock"), "a")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return lock
    except OSError:
        lock.close()
        return None


def claim_domain(environ):
    """(ROS domain id, lock file or None) for the demo's nodes.

    ``ROS_DOMAIN_ID`` when it is set; else the first id of ``DOMAIN_IDS`` (from one that
    follows the process id) that no other vce_ros demo or test on this host holds
    (``lock_domain``). Domain 0, every ROS user's default, is never picked. InputError for a
    bad ``ROS_DOMAIN_ID``.
    """
    given = environ.get("ROS_DOMAIN_ID", "")
    if given:
        if not (given.isdigit() and int(given) <= MAX_DOMAIN_ID):
            raise InputError(f"ROS_DOMAIN_ID {given!r}: allowed 0..{MAX_DOMAIN_ID}")
        return int(given), None
    first = os.getpid() % len(DOMAIN_IDS)
    for k in range(len(DOMAIN_IDS)):
        domain = DOMAIN_IDS[(first + k) % len(DOMAIN_IDS)]
        lock = lock_domain(domain)
        if lock is not None:
            return domain, lock
    raise InputError(f"every ROS domain id {DOMAIN_IDS[0]}..{DOMAIN_IDS[-1]} is held by "
                     "another vce_ros process; set ROS_DOMAIN_ID")


def _child_env(domain_id):
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


def _wait_both(player, plant, grace_s=5.0):
    """The player's exit code, or None when the plant ended without it (the player stopped).

    A plant that ends its run when the commands are done may exit just before the player
    has taken its last event: the player gets ``grace_s`` to end by itself.
    """
    while True:
        try:
            return player.wait(timeout=0.5)
        except subprocess.TimeoutExpired:
            if plant.poll() is not None:
                try:
                    return player.wait(timeout=grace_s)
                except subprocess.TimeoutExpired:
                    player.terminate()
                    player.wait()
                    return None


def summarise_bag(path):
    """Counts per topic, final thrust and speeds, last real-time factor of a run file."""
    counts, last = Counter(), {}
    for schema, channel, message in read_messages(path):
        counts[channel.topic] += 1
        last[channel.topic] = (schema.name, message.data)
    out = {"messages": sum(counts.values()), "topics": len(counts)}
    for topic, (type_name, data) in last.items():
        if is_device_topic(topic):
            continue
        msg = decode_message(data, message_class(type_name), f"{path}: {topic}")
        if topic.endswith("/thrust"):
            out["thrust_n"] = msg.wrench.force.x
        elif topic.endswith("rotor/low_speed"):
            out["nl_rpm"] = msg.velocity[0] * 30.0 / np.pi
        elif topic.endswith("rotor/high_speed"):
            out["nh_rpm"] = msg.velocity[0] * 30.0 / np.pi
        elif topic == "/diagnostics":
            for status in msg.status:
                for kv in status.values:
                    if kv.key == "real_time_factor":
                        out["real_time_factor"] = float(kv.value)
    return out


def _end(plant, wait_s):
    """Let the plant end its run within ``wait_s`` (``stop_when: commands_end``), else Ctrl-C."""
    try:
        plant.wait(timeout=wait_s)
    except subprocess.TimeoutExpired:
        plant.send_signal(signal.SIGINT)
        plant.wait()


def live_demo(domain_id, bag_dir):
    """Plant + E2 scenario over DDS, recorded; prints the summary. Returns an exit code."""
    output_folder(bag_dir, "demo run files")
    stamp = datetime.datetime.now().strftime("%Y%m%d_%H%M%S")
    bag = os.path.join(bag_dir, f"demo_e2_improved_{stamp}.mcap")
    env = _child_env(domain_id)
    exe = os.path.dirname(sys.executable)
    print(f"ROS_DOMAIN_ID={domain_id} (set ROS_DOMAIN_ID to choose another)", flush=True)
    plant = subprocess.Popen([os.path.join(exe, "vce_plant"), "--ros-args", "--params-file",
                              config_path("plant.yaml"), "-p", f"record:={bag}", "-p",
                              "stop_when:=commands_end"], env=env)
    code = None
    try:
        print(f"vce_plant started (pid {plant.pid}); playing E2 with vce_scenario ...",
              flush=True)
        player = subprocess.Popen([os.path.join(exe, "vce_scenario"),
                                   config_path("scenarios", "e2_fuel_cut.yaml")], env=env)
        code = _wait_both(player, plant)
    finally:
        _end(plant, 30.0 if code == 0 else 0.0)
    if code is None:
        print(f"demo failed: vce_plant exited with code {plant.returncode} before the "
              "scenario was played (its log is above)")
        return 1
    if code != 0 or not os.path.exists(bag):
        print(f"demo failed: vce_scenario exit code {code}, run file present: "
              f"{os.path.exists(bag)}")
        return 1
    s = summarise_bag(bag)
    print(f"\nrun recorded to {bag}: {s['messages']} messages on {s['topics']} topics")
    print(f"final state: nL {s.get('nl_rpm', float('nan')):.1f} rpm, nH "
          f"{s.get('nh_rpm', float('nan')):.1f} rpm, net thrust "
          f"{s.get('thrust_n', float('nan')) / 1e3:.2f} kN")
    print(f"real-time factor (plant's last diagnostics): {s.get('real_time_factor', 'n/a')}")
    print("compare it with the offline run through the same devices:\n"
          "  vce_sim run e2_fuel_cut --solver improved --devices modelled --out out/e2.mcap\n"
          f"  vce_sim compare out/e2.mcap {os.path.relpath(bag)}")
    return 0


def main(argv=None):
    """Run the live demo (default) or the offline NR tables."""
    p = argparse.ArgumentParser(prog="vce_demo", description=__doc__)
    p.add_argument("--offline", action="store_true", help="NR E1/E2 tables, no ROS graph")
    p.add_argument("--bags", default=os.path.join(os.getcwd(), "bags"), help="output folder")
    args = p.parse_args(argv)
    if args.offline:
        engine = load_engine()
        e1_table(engine)
        e2_table(engine)
        return 0
    try:
        domain_id, lock = claim_domain(os.environ)
    except InputError as exc:
        print(f"vce_demo: error: {exc}", file=sys.stderr)
        return 2
    try:
        return live_demo(domain_id, args.bags)
    finally:
        if lock is not None:
            lock.close()


if __name__ == "__main__":
    sys.exit(main())
