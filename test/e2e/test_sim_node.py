"""lift_sim_node over DDS: trajectory and velocity commands in lockstep, /clock, ~/reset.

The test process plays the lift node (it publishes the paper's journey as a JointTrajectory,
or velocity commands one per paused /clock tick). Each checks the car from the recorded
/joint_states. One simulator at a time: each owns /clock of the domain. The real lift node
driving the simulator: test_sim_physics.py (both modes), test_sim_launch.py (as launched).
"""

import time

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.ros.qos import RECORD_STREAM_QOS, REFERENCE_QOS, TRAJECTORY_QOS
from lift_kinematics.ros.outputs import joint_trajectory
from lift_kinematics.sim.car import SimCar
from lift_kinematics.plan.knots import trajectory_knots
import numpy as np
import pytest
from rclpy.qos import QoSProfile
from support.nodes import CALL_TIMEOUT_S, report, START_TIMEOUT_S
from support.constants import REPO
from support.load_clients import stamp_ns

pytest_plugins = ('support.sim_process',)  # the start_sim fixture

JOINT = 'lift_car_joint'
PAPER = LiftLimits(2.5, 1.0, 2.0)
JOURNEY = plan_journey(8.0, PAPER)
KNOTS = trajectory_knots(JOURNEY)
# Reliable, volatile, deep: the probe keeps every joint state of a run at 10 times real time
# even when it falls a second behind (the simulator's writer keeps 1,000 too). /clock keeps
# RECORD_STREAM_QOS's 100: a deep backlog drained at once would make the pace test's receipt
# times run faster than the simulator.
DEEP = QoSProfile(depth=5000)
PERIOD_NS = 10_000_000  # the simulator's default command period and /clock tick
QUEUED_S = 0.3  # wall s for what queued up as the probe matched to arrive
# wall s: a free-running simulation's steps between its looks at the wall clock (its batches
# of sim.node.BATCH_S, and the scheduler's grain on a busy machine)
PACE_JITTER_S = 0.02
# The in-process bounds (test_sim_car.py): trajectory mode well under 1 mm; velocity mode the
# 10 ms hold's T v / 2 plus the PI loop's a / w^2.
TRAJECTORY_BOUND = 1e-4
VELOCITY_BOUND = PERIOD_NS * 1e-9 * PAPER.max_velocity / 2 + PAPER.max_acceleration / 900.0
LEVELLING = 0.01  # m: lift standards' stopping accuracy


def _up_to_tick(t_ns):
    """Return ``t_ns`` rounded up to a /clock tick (ns)."""
    return -(-t_ns // PERIOD_NS) * PERIOD_NS


@pytest.fixture
def topics(ros_probe):
    """Yield subscriptions of /clock and /joint_states and the command publishers."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory
    node = ros_probe.node
    clock = ros_probe.subscribe(Clock, '/clock', RECORD_STREAM_QOS)  # the latest matters
    states = ros_probe.subscribe(JointState, '/joint_states', DEEP)
    trajectory = node.create_publisher(JointTrajectory, '/lift_kinematics/joint_trajectory',
                                       TRAJECTORY_QOS)
    velocity = node.create_publisher(Float64MultiArray, '/lift_kinematics/velocity_command',
                                     REFERENCE_QOS)
    yield clock, states, trajectory, velocity
    for inbox in (clock, states):
        inbox.close()
    node.destroy_publisher(trajectory)
    node.destroy_publisher(velocity)


def clock_now(clock):
    """Return the latest /clock time received (ns), None before any."""
    return stamp_ns(clock.messages[-1].clock) if clock.messages else None


def wait_waiting(probe, clock, t_ns=None):
    """Spin until the simulator waits for a command; return the /clock time it waits at (ns).

    A lockstep simulator sends its /clock time again (every CLOCK_RESEND_S of wall time)
    only while it waits for a command, so a time received twice in a row is where it stands
    until a command comes, however slowly the machine runs. What arrives from the latest
    message on counts. With ``t_ns`` it must wait there: a ``t_ns`` followed by another
    time fails at once (it ran on); a pair of another time (say from before a reset) is
    passed over.
    """
    probe.wait_for_publisher(clock)
    begin = len(clock.messages) - 1
    found = []

    def waits():
        times = [stamp_ns(m.clock) for m in clock.messages[begin:]]
        for earlier, later in zip(times, times[1:]):
            if earlier == later and t_ns in (None, earlier):
                found.append(earlier)
                return True
            if earlier == t_ns:
                pytest.fail(f'the simulator ran on from {t_ns} ns to {later} ns')
        return False

    if not probe.spin_until(waits, START_TIMEOUT_S):
        pytest.fail(f'the simulator did not wait at {t_ns or "any"} ns (lockstep): /clock at '
                    f'{clock_now(clock)} ns')
    return found[0]


def wait_clock(probe, clock, t_ns):
    """Spin until /clock reaches ``t_ns``."""
    if not probe.spin_until(lambda: (clock_now(clock) or 0) >= t_ns, START_TIMEOUT_S):
        pytest.fail(f'/clock at {clock_now(clock)} ns, not at {t_ns} ns')


def recorded(states, begin_ns, end_ns):
    """Return stamps (ns), positions, velocities of /joint_states in [begin_ns, end_ns].

    Once per stamp: a waiting simulator sends its latest joint state again.
    """
    rows = {}
    for m in states.messages:
        t_ns = stamp_ns(m.header.stamp)
        if m.name[0] == JOINT and begin_ns <= t_ns <= end_ns:
            rows.setdefault(t_ns, (t_ns, m.position[0], m.velocity[0]))
    rows = list(rows.values())
    assert rows, f'no /joint_states between {begin_ns} and {end_ns} ns'
    return tuple(np.array(column) for column in zip(*rows))


def tracking(states, start_ns, end_ns):
    """Return the car minus the journey started at ``start_ns`` (m), up to ``end_ns``."""
    t_ns, position, _ = recorded(states, start_ns, end_ns)
    return position - JOURNEY.sample((t_ns - start_ns) * 1e-9).position


def test_trajectory_lockstep_tracks_then_reset(ros_probe, start_sim, topics, capsys):
    clock, states, trajectory, _ = topics
    began = time.monotonic()
    sim = start_sim('lift_sim', lockstep=True, real_time_factor=10.0)
    start_ns = wait_waiting(ros_probe, clock, PERIOD_NS)  # lockstep: one tick, then it waits
    from builtin_interfaces.msg import Time
    sec, nanosec = divmod(start_ns, 1_000_000_000)
    trajectory.publish(joint_trajectory(KNOTS, JOINT, Time(sec=sec, nanosec=nanosec),
                                        'lift_shaft'))
    pause_ns = _up_to_tick(start_ns + int(KNOTS.time_ns[-1]) + PERIOD_NS)
    wait_waiting(ros_probe, clock, pause_ns)  # it waits again past the end
    # /clock is no proof that /joint_states caught up: wait for the state stamped where the
    # simulator waits, so the whole run is checked and no earlier state arrives after the
    # reset below (each topic keeps its order).
    assert ros_probe.spin_until(lambda: any(
        stamp_ns(m.header.stamp) == pause_ns for m in states.messages), CALL_TIMEOUT_S)
    error = tracking(states, start_ns, pause_ns)
    t_ns, _, _ = recorded(states, start_ns, pause_ns)
    worst = np.abs(error).max()
    report(capsys, f'lift_sim_node trajectory lockstep: worst error {worst * 1e3:.4f} mm, '
           f'levelling {error[-1] * 1e3:.2e} mm, {len(error)} joint_states, '
           f'{(pause_ns - start_ns) * 1e-9:.2f} sim s in {time.monotonic() - began:.2f} wall s '
           'with start-up')
    assert np.all(np.diff(t_ns) == PERIOD_NS)  # 100 Hz of sim time, none lost
    assert worst < TRAJECTORY_BOUND
    assert abs(error[-1]) < LEVELLING

    from std_srvs.srv import Trigger
    reset = ros_probe.client(Trigger, sim.topic('reset'))
    count = len(states)
    answer = ros_probe.call(reset, Trigger.Request())
    assert answer.success, answer.message
    # Back at rest at time 0, then one tick and waiting; nothing is stamped 0 (ROS reads it
    # as unstamped).
    assert ros_probe.spin_until(lambda: any(
        stamp_ns(m.header.stamp) < pause_ns for m in states.messages[count:]), CALL_TIMEOUT_S)
    first = next(m for m in states.messages[count:] if stamp_ns(m.header.stamp) < pause_ns)
    assert stamp_ns(first.header.stamp) == PERIOD_NS
    assert (first.position[0], first.velocity[0]) == (0.0, 0.0)
    wait_waiting(ros_probe, clock, PERIOD_NS)
    sim.stop().assert_clean('lift_sim')


def test_trajectory_lockstep_is_paced_by_the_ticks_once_they_come(ros_probe, start_sim,
                                                                  topics):
    """The lift node's velocity commands pace a trajectory-mode simulator too, from the first.

    Before that it waits at its first tick, sending its latest joint state again for a late
    subscriber (a lift node's best-effort measured states); after a reset it runs freely
    until the next tick sent since.
    """
    from builtin_interfaces.msg import Time
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    clock, states, trajectory, velocity = topics
    sim = start_sim('lift_sim', lockstep=True, real_time_factor=50.0)
    wait_waiting(ros_probe, clock, PERIOD_NS)
    late = ros_probe.subscribe(JointState, '/joint_states', DEEP)
    ros_probe.wait_for_publisher(late)
    assert stamp_ns(late.messages[0].header.stamp) == PERIOD_NS
    late.close()
    assert ros_probe.spin_until(lambda: velocity.get_subscription_count() > 0)
    velocity.publish(Float64MultiArray(data=[0.0]))  # a tick: one period, then it waits
    wait_waiting(ros_probe, clock, 2 * PERIOD_NS)
    sec, nanosec = divmod(2 * PERIOD_NS, 1_000_000_000)
    trajectory.publish(joint_trajectory(KNOTS, JOINT, Time(sec=sec, nanosec=nanosec),
                                        'lift_shaft'))
    for t_ns in range(2 * PERIOD_NS, 50 * PERIOD_NS, PERIOD_NS):
        velocity.publish(Float64MultiArray(data=[0.0]))
        wait_clock(ros_probe, clock, t_ns + PERIOD_NS)
        assert clock_now(clock) == t_ns + PERIOD_NS  # one period per tick
    wait_waiting(ros_probe, clock, 50 * PERIOD_NS)  # and no more
    # The car moved on the trajectory before 50 ticks: the trajectory was taken before the
    # simulator waited there, so it does not run the simulation on to the trajectory's end.
    assert ros_probe.spin_until(lambda: any(
        stamp_ns(m.header.stamp) == 50 * PERIOD_NS for m in states.messages[-5:]))
    _, position, _ = recorded(states, 50 * PERIOD_NS, 50 * PERIOD_NS)
    assert position[0] > JOURNEY.sample(0.48).position / 2  # 48 ticks of the journey
    from std_srvs.srv import Trigger
    reset = ros_probe.client(Trigger, sim.topic('reset'))
    assert ros_probe.call(reset, Trigger.Request()).success
    assert ros_probe.spin_until(lambda: clock_now(clock) > 50 * PERIOD_NS, START_TIMEOUT_S), \
        'the simulator did not run freely after the reset'  # until the next tick
    sim.stop().assert_clean('lift_sim')


def test_velocity_lockstep_one_period_per_command(ros_probe, start_sim, topics, capsys):
    """Each command lets the simulator advance 10 ms, so DDS costs no sim time.

    The car's positions then equal those of the same commands in process, to the bit.
    """
    from std_msgs.msg import Float64MultiArray
    clock, states, _, velocity = topics
    sim = start_sim('lift_sim', command='velocity', lockstep=True, real_time_factor=50.0)
    assert ros_probe.spin_until(lambda: velocity.get_subscription_count() > 0)
    ros_probe.wait_for_publisher(clock)
    velocity.publish(Float64MultiArray(data=[0.0]))  # lockstep from here
    start_ns = wait_waiting(ros_probe, clock)
    end_ns = _up_to_tick(start_ns + int(KNOTS.time_ns[-1])) + 100 * PERIOD_NS
    commands = []
    began = time.monotonic()
    for t_ns in range(start_ns, end_ns, PERIOD_NS):
        command = float(JOURNEY.sample((t_ns - start_ns) * 1e-9).velocity)
        commands.append(command)
        velocity.publish(Float64MultiArray(data=[command]))
        wait_clock(ros_probe, clock, t_ns + PERIOD_NS)
        assert clock_now(clock) == t_ns + PERIOD_NS  # one period per command
    wall = time.monotonic() - began
    wait_waiting(ros_probe, clock, end_ns)  # and no more
    t_ns, position, _ = recorded(states, start_ns, end_ns)
    assert np.all(np.diff(t_ns) == PERIOD_NS)
    # The same in process: at rest until start_ns, then the same commands.
    car = SimCar((REPO / 'urdf' / 'lift_car.urdf').read_text(), command='velocity')
    car.advance(start_ns // car.step_ns)
    expected = [car.position]
    for command in commands:
        car.set_velocity(command)
        car.advance(PERIOD_NS // car.step_ns)
        expected.append(car.position)
    np.testing.assert_array_equal(position, expected)
    error = tracking(states, start_ns, end_ns)
    worst = np.abs(error).max()
    report(capsys, f'lift_sim_node velocity lockstep: worst error {worst * 1e3:.2f} mm '
           f'(bound {VELOCITY_BOUND * 1e3:.2f}), levelling {error[-1] * 1e3:.2e} mm, '
           f'{len(commands)} commands in {wall:.2f} wall s ({len(commands) / wall:.0f} Hz)')
    assert worst <= VELOCITY_BOUND
    assert abs(error[-1]) < LEVELLING
    sim.stop().assert_clean('lift_sim')


def test_free_running_clock_keeps_its_pace(ros_probe, start_sim, topics, capsys):
    from lift_kinematics.sim.node import MAX_LAG_S
    clock, _, _, _ = topics
    rtf = 5.0
    sim = start_sim('lift_sim', real_time_factor=rtf)
    ros_probe.wait_for_publisher(clock, 2)
    ros_probe.spin_for(QUEUED_S)  # what queued up as the probe matched: its receipt times
    first = len(clock)  # would run ahead of the sim
    ros_probe.spin_for(1.0)
    received = np.array(clock.received[first:])  # wall s
    sim_s = np.array([stamp_ns(m.clock) for m in clock.messages[first:]]) * 1e-9
    # The simulation never runs ahead of its pace line (sim time = its anchor's + rtf times
    # the wall time since), and catches up at most MAX_LAG_S of lag behind it. A sample is
    # received after it was published, so how far one lies behind the line is its receipt
    # delay plus the simulation's lag then: measured from the early sample least behind
    # (least receipt - sim / rtf), the simulated time gained is at most rtf times the wall
    # time plus that sample's delay and lag. Slower is allowed: a loaded machine (a run
    # beside five other test suites on 2 cores made 1.3 of the 5).
    early = max(1, received.size // 5)
    k = int(np.argmin(received[:early] - sim_s[:early] / rtf))
    advanced_s, wall = sim_s[-1] - sim_s[k], received[-1] - received[k]
    report(capsys, f'lift_sim_node free-running at real_time_factor {rtf:g}: '
           f'{advanced_s / wall:.2f} sim s per wall s over {wall:.2f} wall s '
           f'({received.size} /clock messages)')
    assert wall >= 0.5 and 0.0 < advanced_s <= rtf * (wall + MAX_LAG_S + PACE_JITTER_S)
    sim.stop().assert_clean('lift_sim')


@pytest.mark.parametrize('params, says', [
    ({'use_sim_time': True}, 'must not use sim time'),
    ({'command': 'effort'}, "command must be one of ('trajectory', 'velocity'), not 'effort'"),
    ({'urdf': '/no/such.urdf'}, 'cannot simulate /no/such.urdf'),
    ({'joint_name': 'world_to_lift_shaft'}, "no joint 'world_to_lift_shaft'"),
])
def test_refused_parameters_end_the_simulator(start_sim, params, says):
    result = start_sim('lift_sim', wait=False, **params).wait_exit()
    assert result.returncode == 1, result.stderr
    assert says in result.stderr and 'Traceback' not in result.stderr
