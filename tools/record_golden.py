#!/usr/bin/env python3
"""Re-record the golden bag test/golden/lift_kinematics_golden from a fresh node.

    .venv/bin/python tools/record_golden.py [--domain N]

Starts ``lift_kinematics_node`` (config/lift_kinematics.yaml, default name, so journey ids
from 1 and the car at 0 m) and ``lift-kinematics record`` as subprocesses, on loopback only
(ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) and on ROS domain ``--domain`` (default
$LIFT_TEST_DOMAIN_ID, else 79). It runs the journeys of test/golden/journeys.json back to
back, then the goals of test/golden/goals.json (each re-targeted, canceled or stopped as
it says), each motion recorded to its end plus :data:`REST_AFTER` s of rest, stops the
recorder with SIGINT, checks the new bag with check-bag and only then replaces the golden
bag. Commit the
new bag with the change to the math that made it necessary (see test/golden/README.md).
Exit 0 on success; 1 with a message otherwise (the golden bag is then left as it was).
"""

import argparse
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import types

REPO = pathlib.Path(__file__).resolve().parent.parent
GOLDEN = REPO / 'test' / 'golden' / 'lift_kinematics_golden'
JOURNEYS = REPO / 'test' / 'golden' / 'journeys.json'  # [[d, v, a, j], ...] in SI units
# [{"floor": F}, or with "then": "retarget" (and "to": floor), "cancel" or "stop", done once
# the car moves at "at_speed" m/s or more], at the ratings
GOALS = REPO / 'test' / 'golden' / 'goals.json'
NODE = '/lift_kinematics'
REST_AFTER = 0.05  # s of rest recorded after each journey's arrival
TIMEOUT = 60.0  # s: longest wait for anything another process does


class GoldenError(Exception):
    """A step of the re-recording failed; the message says which."""


def _wait_line(process, start, timeout=TIMEOUT):
    """Read ``process``'s stdout until a line starts with ``start``; return the lines read."""
    deadline = time.monotonic() + timeout
    lines = []
    for line in process.stdout:
        lines.append(line.rstrip('\n'))
        if line.startswith(start):
            return lines
        if time.monotonic() > deadline:
            break
    raise GoldenError(f'no line {start!r} from the recorder:\n' + '\n'.join(lines))


def _until(executor, done, what):
    """Spin ``executor`` until ``done()``; raise GoldenError after TIMEOUT s."""
    deadline = time.monotonic() + TIMEOUT
    while not done():
        if time.monotonic() > deadline:
            raise GoldenError(what)
        executor.spin_once(timeout_sec=0.01)


def _past(latest, journey_id, t):
    """Whether the latest set-point in ``latest`` is of ``journey_id`` at t s or later."""
    return bool(latest) and latest[-1].journey_id == journey_id and (
        latest[-1].time_from_start.sec + latest[-1].time_from_start.nanosec * 1e-9 >= t)


def _drive_goals(node, executor, latest, goals):
    """Run ``goals`` (see GOALS) on the node, each until its last motion ended + REST_AFTER s."""
    from lift_kinematics_interfaces.action import GoToFloor
    from lift_kinematics_interfaces.msg import Journey
    from rclpy.action import ActionClient
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_srvs.srv import Trigger
    announced = []
    node.create_subscription(Journey, f'{NODE}/journey', announced.append, QoSProfile(
        depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    action = ActionClient(node, GoToFloor, f'{NODE}/go_to_floor')
    stop = node.create_client(Trigger, f'{NODE}/stop')
    if not (action.wait_for_server(timeout_sec=TIMEOUT)
            and stop.wait_for_service(timeout_sec=TIMEOUT)):
        raise GoldenError(f'{NODE}/go_to_floor or {NODE}/stop did not appear')

    def done(future, what):
        _until(executor, future.done, what)
        return future.result()

    for step in goals:
        count = len(announced)
        handle = done(action.send_goal_async(GoToFloor.Goal(floor=step['floor'])),
                      f'no answer to the goal to floor {step["floor"]!r}')
        then = step.get('then')
        if then:
            _until(executor, lambda: len(announced) > count and latest and abs(
                latest[-1].velocity) >= step['at_speed'], f'the car did not reach {step}')
            if then == 'retarget':
                handle = done(action.send_goal_async(GoToFloor.Goal(floor=step['to'])),
                              f'no answer to the goal to floor {step["to"]!r}')
            elif then == 'cancel':
                done(handle.cancel_goal_async(), f'no answer to the cancel of {step}')
            else:
                done(stop.call_async(Trigger.Request()), f'no answer from {NODE}/stop')
        done(handle.get_result_async(), f'no result for {step}')
        _until(executor, lambda: len(announced) > count and _past(
            latest, announced[-1].journey_id, announced[-1].journey_time + REST_AFTER),
            f'{step} did not end')
        print(f'record_golden: goal {step} recorded', flush=True)


def _drive(journeys, goals):
    """Run ``journeys``, then ``goals``, on the node, each motion until its end + REST_AFTER s.

    rclpy in this process.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from lift_kinematics_interfaces.msg import LiftReference
    from lift_kinematics_interfaces.srv import PlanJourney
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('record_golden', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    latest = []
    node.create_subscription(LiftReference, f'{NODE}/reference', latest.append, 10)
    client = node.create_client(PlanJourney, f'{NODE}/plan_journey')
    try:
        if not client.wait_for_service(timeout_sec=TIMEOUT):
            raise GoldenError(f'{NODE}/plan_journey did not appear')
        names = node.get_node_names_and_namespaces()
        if names.count((NODE[1:], '/')) != 1:
            raise GoldenError(f'another {NODE} runs on this ROS domain: choose another --domain')
        for d, v, a, j in journeys:
            future = client.call_async(PlanJourney.Request(
                distance=d, max_velocity=v, max_acceleration=a, max_jerk=j, start=True))
            executor.spin_until_future_complete(future, timeout_sec=TIMEOUT)
            response = future.result()
            if response is None or not response.success:
                raise GoldenError(f'journey {d} m was not started: {response}')
            end = response.journey_time + REST_AFTER
            _until(executor, lambda: _past(latest, response.journey_id, end),
                   f'journey {response.journey_id} did not arrive')
            print(f'record_golden: journey {response.journey_id} ({d} m) recorded', flush=True)
        _drive_goals(node, executor, latest, goals)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()


def _ratings_arguments(journeys):
    """Return ROS arguments rating the node for the largest limit of ``journeys`` [(d, v, a, j)].

    No request may exceed the car's ratings, so the node is rated for every journey's limits.
    """
    names = ('max_velocity', 'max_acceleration', 'max_jerk')
    arguments = []
    for index, name in enumerate(names, start=1):
        arguments += ['-p', f'{name}:={max(journey[index] for journey in journeys)!r}']
    return arguments


def record(output, journeys, goals, node_log):
    """Record ``journeys`` then ``goals`` run by a fresh node into bag directory ``output``.

    The recorder stops by itself after TIMEOUT s per step at the latest, so nothing hangs.
    """
    with open(node_log, 'w') as log:
        node = subprocess.Popen(
            [str(pathlib.Path(sys.executable).with_name('lift_kinematics_node')),
             '--ros-args', '--params-file', str(REPO / 'config' / 'lift_kinematics.yaml'),
             *_ratings_arguments(journeys)],
            stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)
    recorder = None
    try:
        recorder = subprocess.Popen(
            [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(output),
             '--duration', str(TIMEOUT * (1 + len(journeys) + len(goals)))],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True)
        _wait_line(recorder, 'record: ready')
        _drive(journeys, goals)
        recorder.send_signal(signal.SIGINT)
        if recorder.wait(timeout=TIMEOUT) != 0:
            raise GoldenError(f'the recorder exited with {recorder.returncode}:\n'
                              + recorder.stdout.read())
    finally:
        for process in (recorder, node):
            if process is not None and process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(timeout=TIMEOUT)
                except subprocess.TimeoutExpired:
                    process.kill()


def main(argv=None):
    """Re-record the golden bag; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--domain', type=int, default=int(os.environ.get(
        'LIFT_TEST_DOMAIN_ID', '79')), help='ROS_DOMAIN_ID for the node (0-101)')
    args = parser.parse_args(argv)
    os.environ.update(ROS_DOMAIN_ID=str(args.domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                      AMENT_PREFIX_PATH=str(REPO / '.venv'))
    from lift_kinematics.bags.check import check_bag
    from lift_kinematics.ros.topics import DEFAULT_JOINT_NAME, DEFAULT_MAX_GAP, DEFAULT_TOLERANCE
    journeys = json.loads(JOURNEYS.read_text())
    goals = json.loads(GOALS.read_text())
    with tempfile.TemporaryDirectory() as scratch:
        output = pathlib.Path(scratch) / GOLDEN.name
        node_log = pathlib.Path(scratch) / 'node.log'
        try:
            record(output, journeys, goals, node_log)
        except GoldenError as error:
            print(f'record_golden: {error}\nthe node wrote:\n{node_log.read_text()}',
                  file=sys.stderr)
            return 1
        report = check_bag(output, types.SimpleNamespace(
            tolerance=DEFAULT_TOLERANCE, max_gap=DEFAULT_MAX_GAP, allow_no_journey=False,
            node=NODE, joint_name=DEFAULT_JOINT_NAME))
        print(report.text())
        if report.problems:
            print('record_golden: the new bag fails check-bag; the golden bag is unchanged',
                  file=sys.stderr)
            return 1
        shutil.rmtree(GOLDEN, ignore_errors=True)
        shutil.copytree(output, GOLDEN)
    size = sum(p.stat().st_size for p in GOLDEN.iterdir())
    print(f'record_golden: replaced {GOLDEN.relative_to(REPO)} ({size} bytes)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
