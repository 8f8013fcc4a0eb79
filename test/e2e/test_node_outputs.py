"""The node's standard outputs (lift_kinematics.ros.outputs) from a real node process.

One node (``/test_outputs``, under the test's sim clock, at RATE_HZ: the lockstep costs per
tick) streams rest, journey 1 (the paper's 8 m) and journey 2 (3 m down, condition B) while
the test subscribes to everything.
Every JointState and velocity command must be the closed form at its tick (paired with
~/reference by stamp or by order), each JointTrajectory the knots of its journey, a late
subscriber must still get the latest trajectory, and a second node (real time) must send a
zero velocity command when it shuts down.
"""

from dataclasses import dataclass
import signal
import time

from lift_kinematics.ros.outputs import (COLOURS, MARKER_PERIOD_S, STATIC_PERIOD_S,
                                         TRAJECTORY_QOS)
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from support.sim_clock import SimClock
from std_msgs.msg import Float64MultiArray
from support.planner import journey_of, Planner, STREAM_QOS
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray
from support.constants import CONFIG_VALUES as CONFIG, INITIAL_POSITION
from support.load_clients import stamp_ns
from support.constants import NS

CLOSED_FORM_ATOL = 1e-12
QUIET_S = 0.5  # s of the node's ticks an output stays switched off
DISTANCES = (8.0, -3.0)  # m: condition A (the paper's example), then B downwards
REST_TICKS = 30  # set-points of rest recorded before the first journey
RATE_HZ = 50.0  # publish_rate of the sim-time node: half the config's, a tick every 20 ms


@dataclass
class Run:
    """What :func:`outputs` recorded, and the module's clock (sim_clock.py) and its ticks."""

    node: object
    references: object
    states: object
    commands: object
    markers: object
    trajectories: object
    late_trajectories: object
    journeys: object
    clock: object
    ticks: object  # an Inbox of ~/reference open for the module: the clock's lockstep


@pytest.fixture(scope='module')
def car_z(start_lift_node):
    """Start (not wait for) the real-time node of the shutdown test, with its own joint."""
    return start_lift_node('car_z', namespace='/test_outputs_stop',
                           params={'joint_name': 'car_z_joint'}, wait=False)


@pytest.fixture(scope='module')
def outputs(ros_probe, start_lift_node, car_z):
    """Record every output of a node over rest, journey 1 and journey 2 (chained).

    ``car_z`` starts first: its start-up overlaps this node's.

    Under sim time, the clock driven in lockstep with the stream (sim_clock.py): as fast as
    the node and this process keep up.
    """
    node = start_lift_node('lift_kinematics', namespace='/test_outputs',
                           params={'use_sim_time': True, 'publish_rate': RATE_HZ})
    plan = Planner(ros_probe, node)
    subscribe = ros_probe.subscribe
    ticks = subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    references = subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    states = subscribe(JointState, node.topic('joint_states'), STREAM_QOS)
    commands = subscribe(Float64MultiArray, node.topic('velocity_command'), STREAM_QOS)
    markers = subscribe(MarkerArray, node.topic('markers'), STREAM_QOS)
    trajectories = subscribe(JointTrajectory, node.topic('joint_trajectory'), TRAJECTORY_QOS)
    journeys = subscribe(JourneyMsg, node.topic('journey'), TRAJECTORY_QOS)
    clock = SimClock(ros_probe, round(NS / RATE_HZ))
    try:
        clock.start(1000 * NS, ticks, references, states, commands, markers)
        clock.advance_until(lambda: len(references) >= REST_TICKS, ticks)
        for index, distance in enumerate(DISTANCES, start=1):
            started = plan(distance=distance, start=True)
            assert started.success and started.journey_id == index, started.message
            clock.advance_until(
                lambda: references.messages[-1].journey_id == index and stamp_ns(
                    references.messages[-1].time_from_start) > (started.journey_time + 0.3) * NS,
                ticks)
        late_trajectories = subscribe(JointTrajectory, node.topic('joint_trajectory'),
                                      TRAJECTORY_QOS)
        ros_probe.wait_for_publisher(late_trajectories, 1)
        ros_probe.wait_for_publisher(trajectories, len(DISTANCES))
        # The clock stands still: every stamped output's last tick is the clock's.
        for inbox in (references, states):
            clock.wait_stamped(inbox)
        for inbox in (references, states, commands, markers, trajectories, journeys,
                      late_trajectories):
            inbox.close()
        yield Run(node, references, states, commands, markers, trajectories,
                  late_trajectories, journeys, clock, ticks)
    finally:
        clock.close()
        ticks.close()


def closed_form(run, references):
    """Return absolute position and velocity of the closed form at each reference's tick."""
    announced = {m.journey_id: m for m in run.journeys.messages}
    position, velocity = [], []
    for message in references:
        if message.journey_id == 0:
            position.append(INITIAL_POSITION)
            velocity.append(0.0)
            continue
        journey = announced[message.journey_id]
        t_ns = stamp_ns(message.header.stamp) - stamp_ns(journey.header.stamp)
        state = journey_of(journey).sample(t_ns * 1e-9)
        position.append(journey.start_position + float(state.position))
        velocity.append(float(state.velocity))
    return np.array(position), np.array(velocity)


def test_joint_states_are_the_closed_form_at_each_tick(outputs):
    """Each JointState has a ~/reference of the same stamp, and is the closed form there."""
    by_stamp = {stamp_ns(m.header.stamp): m for m in outputs.references.messages}
    states = outputs.states.messages
    state_stamps = [stamp_ns(m.header.stamp) for m in states]
    # One of each per tick: between the first and last joint state, the same stamps.
    assert sorted(state_stamps) == state_stamps
    assert state_stamps == [t for t in sorted(by_stamp)
                            if state_stamps[0] <= t <= state_stamps[-1]]
    kept = [(s, by_stamp[t]) for s, t in zip(states, state_stamps)]
    assert len(kept) > 300
    assert {tuple(s.name) for s, _ in kept} == {(CONFIG['joint_name'],)}
    assert all(len(s.effort) == 0 for s, _ in kept)
    position, velocity = closed_form(outputs, [r for _, r in kept])
    np.testing.assert_allclose([s.position[0] for s, _ in kept], position, rtol=0,
                               atol=CLOSED_FORM_ATOL)
    np.testing.assert_allclose([s.velocity[0] for s, _ in kept], velocity, rtol=0,
                               atol=CLOSED_FORM_ATOL)
    journeys = {r.journey_id for _, r in kept}
    assert journeys == {0, 1, 2}
    assert max(abs(v) for v in velocity) == pytest.approx(2.5)  # cruise was seen


def test_velocity_commands_are_the_reference_velocities(outputs):
    """The commands, in order, are the reference velocities of the same ticks."""
    commands = np.array([m.data[0] for m in outputs.commands.messages])
    assert all(len(m.data) == 1 for m in outputs.commands.messages)
    velocities = np.array([m.velocity for m in outputs.references.messages])
    _, exact = closed_form(outputs, outputs.references.messages)
    np.testing.assert_allclose(velocities, exact, rtol=0, atol=CLOSED_FORM_ATOL)
    # Both subscriptions joined within a few ticks of each other: find the offset.
    matches = [k for k in range(-30, 31)
               if _aligned(commands, velocities, k) is not None]
    assert len(matches) == 1, f'offsets that align commands and references: {matches}'
    overlap = _aligned(commands, velocities, matches[0])
    assert overlap > 300 and np.count_nonzero(commands) > 200


def _aligned(commands, velocities, offset):
    """Return the overlap length if commands[i] == velocities[i + offset] on it, else None."""
    first = max(0, -offset)
    last = min(commands.size, velocities.size - offset)
    if last - first < 100:
        return None
    ok = np.array_equal(commands[first:last], velocities[first + offset:last + offset])
    return last - first if ok else None


def test_joint_trajectory_of_each_journey_is_its_knots(outputs):
    """One message per journey: stamped with its start, points = the knots, exactly."""
    assert len(outputs.trajectories) == len(DISTANCES)
    for trajectory, announced in zip(outputs.trajectories.messages, outputs.journeys.messages):
        assert stamp_ns(trajectory.header.stamp) == stamp_ns(announced.header.stamp)
        assert trajectory.header.frame_id == CONFIG['frame_id']
        assert list(trajectory.joint_names) == [CONFIG['joint_name']]
        knots = trajectory_knots(journey_of(announced), announced.start_position)
        points = trajectory.points
        assert [stamp_ns(p.time_from_start) for p in points] == knots.time_ns.tolist()
        for field, want in (('positions', knots.position), ('velocities', knots.velocity),
                            ('accelerations', knots.acceleration)):
            assert [list(getattr(p, field)) for p in points] == [[x] for x in want], field
        assert (points[-1].positions[0], points[-1].velocities[0]) == \
            (announced.start_position + announced.distance, 0.0)


def test_late_subscriber_gets_the_latest_trajectory(outputs):
    """Transient local, depth 1: a controller that starts late gets the current motion."""
    assert len(outputs.late_trajectories) == 1
    (late,) = outputs.late_trajectories.messages
    latest = outputs.trajectories.messages[-1]
    assert stamp_ns(late.header.stamp) == stamp_ns(latest.header.stamp)
    assert [p.positions[0] for p in late.points] == [p.positions[0] for p in latest.points]


def test_markers_show_the_car_at_its_reference(outputs):
    """At the first tick MARKER_PERIOD_S after the last; the car at the reference position.

    The car is coloured by its motion state; the shaft comes again at the first marker time
    STATIC_PERIOD_S after it was last sent (and when it grows). Checked tick by tick, so a
    stalled node cannot fail it.
    """
    by_stamp = {stamp_ns(m.header.stamp): m for m in outputs.references.messages}
    arrays = outputs.markers.messages
    stamps = [stamp_ns(a.markers[0].header.stamp) for a in arrays]
    due, last = [stamps[0]], stamps[0]
    for tick in sorted(t for t in by_stamp if stamps[0] < t <= stamps[-1]):
        if tick - last >= MARKER_PERIOD_S * NS:
            due.append(tick)
            last = tick
    assert stamps == due
    # The floors never change here: no DELETEALL after the node's first array.
    assert all(m.action == Marker.ADD for a in arrays[1:] for m in a.markers)
    seen = set()
    # Before the first shaft we see, the node's last one was at most at stamps[0].
    shaft, shaft_ns = None, stamps[0]
    for array, stamp in zip(arrays, stamps):
        markers = {(m.ns, m.id): m for m in array.markers if m.action == Marker.ADD}
        assert {m.header.frame_id for m in array.markers} == {CONFIG['frame_id']}
        if stamp - shaft_ns >= STATIC_PERIOD_S * NS:
            assert ('shaft', 0) in markers, f'no shaft {stamp - shaft_ns} ns after the last'
        if ('shaft', 0) in markers:
            shaft, shaft_ns = markers[('shaft', 0)], stamp
        car = markers[('car', 0)]
        reference = by_stamp.get(stamp_ns(car.header.stamp))
        if reference is None:
            continue
        assert car.pose.position.z == pytest.approx(reference.position + 0.5 * car.scale.z)
        state = ('up' if reference.velocity > 0 else 'down' if reference.velocity < 0
                 else 'at rest')
        colour = (car.color.r, car.color.g, car.color.b, car.color.a)
        assert colour == pytest.approx(COLOURS[state])
        assert state in markers[('car_label', 0)].text
        if shaft is not None:  # the shaft may come up to STATIC_PERIOD_S after we joined
            assert shaft.pose.position.z - 0.5 * shaft.scale.z <= reference.position
            assert reference.position + car.scale.z <= \
                shaft.pose.position.z + 0.5 * shaft.scale.z
        seen.add(state)
    assert seen == {'up', 'down', 'at rest'}


def test_publishers_use_the_documented_qos(ros_probe, outputs):
    """~/joint_trajectory reliable and transient local; the per-tick outputs as ~/reference."""
    for topic, durability in (('joint_trajectory', TRAJECTORY_QOS.durability),
                              ('joint_states', STREAM_QOS.durability),
                              ('velocity_command', STREAM_QOS.durability),
                              ('markers', STREAM_QOS.durability)):
        (info,) = ros_probe.node.get_publishers_info_by_topic(outputs.node.topic(topic))
        assert info.qos_profile.durability == durability, topic
        assert info.qos_profile.reliability == TRAJECTORY_QOS.reliability, topic


def test_outputs_switch_off_and_on(ros_probe, outputs):
    """publish_* false stops an output (the velocity command with one final 0), true resumes.

    Off for QUIET_S s of the node's ticks (~/reference stays on); nothing is written
    meanwhile (by the messages' source timestamps), and both outputs come back after.
    """
    node, clock, ticks = outputs.node, outputs.clock, outputs.ticks
    states = ros_probe.subscribe(JointState, node.topic('joint_states'), STREAM_QOS,
                                 with_info=True)
    commands = ros_probe.subscribe(Float64MultiArray, node.topic('velocity_command'),
                                   STREAM_QOS, with_info=True)
    clock.advance_until(lambda: len(states) >= 3 and len(commands) >= 3, ticks)
    try:
        results = ros_probe.set_parameters(node.fqn, publish_joint_states=False,
                                           publish_velocity_command=False)
        assert all(r.successful for r in results), results
        off_ns = time.time_ns()  # DDS source timestamps are this machine's system clock
        clock.advance(QUIET_S, ticks)
        on_ns = time.time_ns()
    finally:
        ros_probe.set_parameters(node.fqn, publish_joint_states=True,
                                 publish_velocity_command=True)
    # Both resume: the later messages of the same streams end the quiet time.
    resumed = len(states), len(commands)
    clock.advance_until(lambda: len(states) >= resumed[0] + 5
                        and len(commands) >= resumed[1] + 5, ticks)
    for inbox in (states, commands):
        inbox.close()
    for name, inbox in (('joint_states', states), ('velocity_command', commands)):
        written = [info['source_timestamp'] for info in inbox.infos]
        assert not [t for t in written if off_ns <= t < on_ns], f'{name} sent while off'
        assert any(t >= on_ns for t in written) and any(t < off_ns for t in written), name
    final = [m for m, info in zip(commands.messages, commands.infos)
             if info['source_timestamp'] < off_ns][-1]
    assert final.data[0] == 0.0


@pytest.mark.parametrize('name, value', [('joint_name', ''), ('publish_markers', 1),
                                         ('publish_joint_states', 'yes')])
def test_bad_output_parameter_refused(ros_probe, outputs, name, value):
    """An empty joint name or a switch that is not a bool is refused; the value stays."""
    before = ros_probe.get_parameters(outputs.node.fqn, name)
    (result,) = ros_probe.set_parameters(outputs.node.fqn, **{name: value})
    assert not result.successful
    assert ros_probe.get_parameters(outputs.node.fqn, name) == before


def test_zero_velocity_command_at_shutdown(ros_probe, car_z):
    """SIGINT mid-journey: the last velocity command is a 0, after moving ones; own joint."""
    node = car_z.wait_ready(ros_probe)
    commands = ros_probe.subscribe(Float64MultiArray, node.topic('velocity_command'),
                                   STREAM_QOS)
    states = ros_probe.subscribe(JointState, node.topic('joint_states'), STREAM_QOS)
    ros_probe.wait_for_publisher(commands, 2)
    assert Planner(ros_probe, node)(distance=8.0, start=True).success
    assert ros_probe.spin_until(lambda: commands.messages[-1].data[0] > 1.0, 30.0)
    node.send_signal(signal.SIGINT)
    result = node.wait_exit()
    # The node waited for the zero's acknowledgement before it exited: it has arrived.
    assert ros_probe.spin_until(lambda: commands.messages[-1].data[0] == 0.0, 10.0)
    for inbox in (commands, states):
        inbox.close()
    result.assert_clean(node.fqn)
    assert commands.messages[-1].data[0] == 0.0
    assert commands.messages[-2].data[0] > 1.0  # it was moving: the 0 is the shutdown's
    assert {tuple(m.name) for m in states.messages} == {('car_z_joint',)}
