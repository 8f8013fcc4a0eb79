"""The real node following a measured car over DDS, in sim time (conftest.py, sim_clock.py).

The test owns /clock and plays the car: at each 10 ms step it publishes /clock = t, waits
for the node's ~/reference stamped t, and publishes the measured car on /joint_states-like
topic MEASURED stamped t, at a position a follower chooses from the reference at t (exact,
a few mm off, lagging). In lockstep, so it holds on a loaded machine and runs faster than
real time. One node goes through, in order: the start-up wait and the rest at the measured
position; a levelled goal; a goal the car is not level for; a lagging car (a tracking
fault, the node alive); a simulator reset mid-journey. Other nodes: the node's own
~/joint_states as the measured topic is refused at start-up.
"""

import math
import time

from lift_kinematics.car.controller import (
    CAR_STATE_CHECK_NS, CAR_STATE_PERIOD_NS, CLOCK_NOT_RUNNING)
from lift_kinematics.car.measured import NOT_MEASURED_YET
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import CarState, LiftReference
import pytest
from rclpy.action import ActionClient
from support.car_client import DEEP, DEEP_TRAJECTORIES
from sensor_msgs.msg import JointState
from support.sim_clock import SimClock, stamped_at
from support.planner import Planner
from trajectory_msgs.msg import JointTrajectory
from support.constants import CONFIG_VALUES as CONFIG
from support.nodes import report
from support.load_clients import stamp_ns
from support.constants import NS

STEP_NS = SimClock.STEP_NS
NAMESPACE = '/test_measured'
MEASURED = f'{NAMESPACE}/joint_states'
JOINT = CONFIG['joint_name']
RATINGS = {'max_velocity': 3.0, 'max_acceleration': 2.0, 'max_jerk': 8.0}
MAX_ERROR = CONFIG['max_tracking_error']
TOLERANCE = CONFIG['levelling_tolerance']
LEVELLING_TIMEOUT_S = 0.3
T0 = 1000 * NS
RESET_NS = 400 * NS
WAIT_S = 10.0  # longest wait for the node (wall time)
# Longest wait for the node's set-point at a step (wall time): the node's timer skips the
# first /clock after it went back (seen: the tick at the reset + 10 ms never came).
STEP_WAIT_S = 2.0
START_POSITION = 0.004  # m: the measured car at start-up, 4 mm above G


class Rig:
    """The test's side: /clock, the measured car, the action client, the node's streams."""

    def __init__(self, probe, node):
        self.probe, self.node = probe, node
        self.clock = SimClock(probe)
        self.measured = probe.node.create_publisher(JointState, MEASURED, 10)
        self.references = probe.subscribe(LiftReference, node.topic('reference'), DEEP)
        self.states = probe.subscribe(CarState, node.topic('car_state'), DEEP)
        self.trajectories = probe.subscribe(JointTrajectory, node.topic('joint_trajectory'),
                                            DEEP_TRAJECTORIES)
        self.action = ActionClient(probe.node, GoToFloor, node.topic('go_to_floor'))
        assert probe.spin_until(self.action.server_is_ready, WAIT_S), 'no ~/go_to_floor'
        self.t_ns = T0
        self.follower = None  # (t_ns, reference position) -> measured position, m
        self.sent = []  # (stamp ns, position) of every measurement sent
        self.steps = 0
        assert probe.spin_until(lambda: self.clock.publisher.get_subscription_count() > 0
                                and self.measured.get_subscription_count() > 0
                                and self.references.subscription.get_publisher_count() > 0,
                                WAIT_S), 'the node did not match the test'

    def measure(self, position, stamp_ns):
        """Publish the measured car at ``position`` (m) stamped ``stamp_ns``."""
        message = JointState(name=['other_joint', JOINT], position=[-1.0, position],
                             velocity=[0.0, 0.0])
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, NS)
        self.measured.publish(message)
        self.sent.append((stamp_ns, position))

    def reference_at(self, t_ns):
        """Return the latest ~/reference stamped ``t_ns``, or None."""
        return stamped_at(self.references, t_ns)

    def tick(self):
        """Move /clock on by STEP_NS (no wait)."""
        self.t_ns += STEP_NS
        self.steps += 1
        self.clock.tick(self.t_ns)

    def step(self, wait_s=STEP_WAIT_S, done=None):
        """Move /clock on by STEP_NS; once the node's set-point there came, measure the car.

        Return that set-point, or None if none came within ``wait_s`` or ``done()`` (e.g. a
        goal's result arrived) came first.
        """
        self.tick()
        t_ns = self.t_ns
        if not self.probe.spin_until(lambda: self.reference_at(t_ns) is not None or (
                done is not None and done()), wait_s) or self.reference_at(t_ns) is None:
            return None
        reference = self.reference_at(t_ns)
        if self.follower is not None:
            self.measure(self.follower(t_ns, reference.position), t_ns)
        return reference

    def _send(self, floor):
        """Send a goal to ``floor``; return the future of its result once it was accepted."""
        future = self.action.send_goal_async(GoToFloor.Goal(floor=floor))
        assert self.probe.spin_until(future.done, WAIT_S), 'no goal response'
        return future.result().get_result_async()

    def answer(self, floor):
        """Send a goal that ends at once (the clock standing); return (status, result)."""
        result = self._send(floor)
        assert self.probe.spin_until(result.done, WAIT_S), f'{floor!r} did not end at once'
        return result.result().status, result.result().result

    def goal(self, floor, limit_s=30.0, during=None):
        """Send a goal to ``floor`` and step until it ends; return (status, result).

        Such a goal ends at a tick or a measurement: each step waits for its set-point or
        the result, whichever comes first. ``during(t_ns)`` is called after every step.
        """
        result = self._send(floor)
        for _ in range(round(limit_s * NS / STEP_NS)):
            if result.done():
                break
            self.step(done=result.done)
            if during is not None:
                during(self.t_ns)
        assert self.probe.spin_until(result.done, WAIT_S), f'no result for {floor!r}'
        return result.result().status, result.result().result

    def run(self, seconds):
        """Step for ``seconds`` of sim time."""
        for _ in range(round(seconds * NS / STEP_NS)):
            self.step()

    def states_until(self, t_ns):
        """Step until a ~/car_state stamped ``t_ns`` or later came; return every state so far.

        The node says its state at each change and at least every CAR_STATE_PERIOD_NS (on
        a check every CAR_STATE_CHECK_NS), so one comes within that much sim time; a reliable
        topic delivers in order, so every state said before it has arrived too.
        """
        for _ in range((CAR_STATE_PERIOD_NS + CAR_STATE_CHECK_NS) // STEP_NS + 1):
            if self.states.messages and stamp_ns(self.states.messages[-1].header.stamp) >= t_ns:
                return self.states.messages
            self.step()
        raise AssertionError(f'no car state stamped {t_ns} ns or later')

    def faults_after(self, t_ns):
        """Return the set of faults of every ~/car_state stamped after ``t_ns``, up to now."""
        return {m.fault for m in self.states_until(self.t_ns)
                if stamp_ns(m.header.stamp) > t_ns}


def exact(t_ns, reference):
    """Follow the reference exactly."""
    return reference


def offset(metres):
    """Return a follower ``metres`` off the reference."""
    return lambda t_ns, reference: reference + metres


@pytest.fixture(scope='module')
def rig(ros_probe, start_lift_node):
    node = start_lift_node('lift_kinematics', namespace=NAMESPACE, params={
        'use_sim_time': True, 'measured_joint_states': MEASURED,
        'levelling_timeout': LEVELLING_TIMEOUT_S, **RATINGS})
    rig = Rig(ros_probe, node)
    yield rig
    rig.clock.close()


def test_startup_waits_for_the_measured_car_then_rests_exactly_there(rig, capsys):
    """Nothing streams and goals are refused until the first measurement; then rest there.

    The silence is shown by what comes after it: the first set-point the matched
    subscription gets (a reliable topic delivers in order) is stamped at or after the first
    measurement, though the clock ran before it.
    """
    deadline = time.monotonic() + WAIT_S
    while True:  # until the node's clock runs (a /clock may come before a match)
        rig.tick()
        status, result = rig.answer('1')
        if result.message != CLOCK_NOT_RUNNING or time.monotonic() > deadline:
            break
    assert not result.success and result.message == NOT_MEASURED_YET
    assert math.isnan(result.measured_position)
    for _ in range(5):  # the clock runs on, nothing measured
        rig.tick()
    measured_ns = rig.t_ns
    rig.measure(START_POSITION, measured_ns)
    for _ in range(20):  # the measurement and the next ticks race: a few steps
        first = rig.step(wait_s=0.5)
        if first is not None:
            break
    assert first is not None, 'no set-point after the first measurement'
    assert stamp_ns(rig.references.messages[0].header.stamp) >= measured_ns
    for message in (rig.references.messages[0], first):
        assert (message.journey_id, message.position, message.velocity) == \
            (0, START_POSITION, 0.0)
    rig.follower = exact
    began = time.monotonic(), rig.steps
    status, result = rig.answer('G')  # 4 mm off G: level, at once
    assert result.success and result.measured_position == START_POSITION, result.message
    assert result.message.startswith("the car is at floor 'G', level")
    rig.run(1.0)
    seconds = (rig.steps - began[1]) * STEP_NS / NS
    report(capsys, f'measured car in lockstep: {seconds / (time.monotonic() - began[0]):.1f} '
                   'sim s per wall s (clock, set-point, measurement per 10 ms step)')
    assert rig.faults_after(0) == {''}


def test_a_goal_succeeds_once_the_measured_car_is_level(rig):
    rig.follower = offset(0.003)
    status, result = rig.goal('1')
    assert result.success, result.message
    assert (result.floor, result.position) == ('1', 4.5)
    assert result.measured_position == 4.5 + 0.003
    assert 'level: the measured car +3.00 mm from it' in result.message


def test_a_goal_the_car_is_not_level_for_is_aborted_and_the_reference_rehomes(rig):
    rig.follower = offset(0.015)  # within max_tracking_error, beyond levelling_tolerance
    held = len(rig.trajectories)
    status, result = rig.goal('2')
    assert not result.success
    assert result.message.startswith(
        "not level at floor '2': the measured car is +15.00 mm off (at 8.015 m")
    assert result.measured_position == 8.0 + 0.015
    rig.follower = exact
    rig.run(0.2)
    assert rig.references.messages[-1].position == 8.0 + 0.015
    assert rig.probe.spin_until(lambda: len(rig.trajectories) > held + 1, WAIT_S)
    hold = rig.trajectories.messages[-1]  # after the goal's own
    assert [list(p.positions) for p in hold.points] == [[8.0 + 0.015]]
    assert stamp_ns(hold.header.stamp) == 0  # start now


def test_a_lagging_car_is_a_tracking_fault_and_the_node_keeps_serving(rig):
    lag = 4  # steps: the car is where the reference was 40 ms ago
    positions = {}

    def lagging(t_ns, reference):
        positions[t_ns] = reference
        return positions.get(t_ns - lag * STEP_NS, reference)

    rig.follower = lagging
    status, result = rig.goal('3')
    assert not result.success and result.message.startswith('tracking error -'), \
        result.message
    error_mm = float(result.message.split()[2])
    # Caught at (about) the first step beyond: the error grows < 1 mm a step here.
    assert -1e3 * MAX_ERROR - 2.0 < error_mm < -1e3 * MAX_ERROR
    # Said before the goal's end (its car state is said before its result).
    assert rig.probe.spin_until(lambda: rig.states.messages[-1].fault == result.message,
                                WAIT_S), rig.states.messages[-1]
    faulted = len(rig.states) - 1  # a state of the same stamp may come before it
    rig.follower = exact  # the car stops where it is told
    rig.run(2.0)  # the shortest stop, then the re-home at the measured car
    assert rig.probe.spin_until(lambda: len(rig.trajectories.messages[-1].points) == 1, WAIT_S)
    hold = rig.trajectories.messages[-1]
    assert stamp_ns(hold.header.stamp) == 0
    at_rest = rig.references.messages[-1]
    assert at_rest.velocity == 0.0 and at_rest.position == hold.points[0].positions[0]
    said = rig.states_until(rig.t_ns)[faulted:]
    assert {m.fault for m in said} == {result.message}  # until the next motion
    answer = Planner(rig.probe, rig.node)(distance=1.0)  # alive
    assert answer.success, answer.message
    before = len(rig.references)
    status, result = rig.goal('3')
    assert result.success, result.message
    moving = next(m for m in rig.references.messages[before:] if m.velocity != 0.0)
    started_ns = stamp_ns(moving.header.stamp) - stamp_ns(moving.time_from_start)
    assert rig.faults_after(started_ns) == {''}  # the goal's motion cleared it


def test_a_reset_rehomes_at_the_first_measurement_after_it(rig):
    rig.follower = exact
    moving = []

    def reset_at(t_ns):
        if not moving and rig.references.messages[-1].velocity < -1.0:
            moving.append(len(rig.references))
            rig.t_ns = RESET_NS  # the simulator's time and car go back
            rig.measure(2.0, RESET_NS)

    status, result = rig.goal('B1', during=reset_at)
    assert moving, 'the car did not move down'
    assert not result.success and 'simulator reset' in result.message, result.message
    rig.run(0.1)
    after = [m for m in rig.references.messages[moving[0]:]
             if stamp_ns(m.header.stamp) <= RESET_NS + 10 * NS]
    assert after and all(stamp_ns(m.header.stamp) > RESET_NS for m in after)
    assert {(m.journey_id, m.position, m.velocity) for m in after} == {(0, 2.0, 0.0)}
    status, result = rig.goal('1')
    assert result.success and result.position == 4.5, result.message
    stream = rig.references.messages[moving[0]:]
    steps = [abs(b.position - a.position) for a, b in zip(stream, stream[1:])]
    assert max(steps) <= RATINGS['max_velocity'] * STEP_NS / NS  # continuous from the re-home


# Start-ups that must be refused: name -> (parameters, the remap of its ~/joint_states).
REFUSED_STARTS = {
    'lift_own': ({'measured_joint_states': '~/joint_states'}, None),
    # The remap the README used to advise.
    'lift_own_remapped': ({'measured_joint_states': '/joint_states'}, '/joint_states'),
    'lift_start': ({'measured_joint_states': MEASURED, 'start_position': 1.0,
                    'initial_floor': ''}, None),
}


INITIAL = 'lift_initial'  # the node of the initial floor the measured car is not at
INITIAL_MEASURED = f'{NAMESPACE}/{INITIAL}_measured'


@pytest.fixture(scope='module')
def other_nodes(start_lift_node):
    """Start every REFUSED_STARTS node and INITIAL at once (their start-ups overlap)."""
    nodes = {name: start_lift_node(name, namespace=NAMESPACE, params=params, wait=False,
                                   extra_args=['-r', f'{NAMESPACE}/{name}/joint_states:={remap}']
                                   if remap else [])
             for name, (params, remap) in REFUSED_STARTS.items()}
    nodes[INITIAL] = start_lift_node(INITIAL, namespace=NAMESPACE, params={
        'use_sim_time': True, 'measured_joint_states': INITIAL_MEASURED, 'initial_floor': '1'},
        wait=False)
    return nodes


@pytest.mark.parametrize('name', ['lift_own', 'lift_own_remapped'])
def test_the_nodes_own_joint_states_are_refused(other_nodes, name):
    remap = REFUSED_STARTS[name][1]
    result = other_nodes[name].wait_exit()
    assert result.returncode == 1, result.stderr
    assert f'is {remap or NAMESPACE + "/" + name + "/joint_states"}, where this node ' \
        'publishes its own reference joint states' in result.stderr
    assert 'Traceback' not in result.stderr


def test_start_position_is_refused_with_measured_states(other_nodes):
    result = other_nodes['lift_start'].wait_exit()
    assert result.returncode == 1 and 'start_position is refused with measured_joint_states' \
        in result.stderr, result.stderr


def test_an_initial_floor_the_measured_car_is_not_at_is_ignored_with_a_warning(
        ros_probe, other_nodes):
    node = other_nodes[INITIAL].wait_ready(ros_probe)
    topic = INITIAL_MEASURED
    references = ros_probe.subscribe(LiftReference, node.topic('reference'), DEEP)
    clock = SimClock(ros_probe)
    publisher = ros_probe.node.create_publisher(JointState, topic, 10)
    try:
        assert ros_probe.spin_until(lambda: publisher.get_subscription_count() > 0, WAIT_S)
        for step in range(500):  # until the node streams: its clock ran and it measured
            t_ns = T0 + step * STEP_NS
            clock.tick(t_ns)
            message = JointState(name=[JOINT], position=[0.25])
            message.header.stamp.sec, message.header.stamp.nanosec = divmod(t_ns, NS)
            publisher.publish(message)
            if ros_probe.spin_until(lambda: len(references) > 0, 0.05):
                break
    finally:
        clock.close()
        ros_probe.node.destroy_publisher(publisher)
        references.close()
    assert references.messages[0].position == 0.25
    assert "initial_floor '1' (4.5 m) is ignored: the measured car is at 0.25 m" in \
        node.stderr()
