"""Closed loop in sim time: a simulated car follows the node's velocity command.

The node runs with ``use_sim_time`` and the README's remaps (``~/velocity_command`` to
``/<ns>/velocity_controller/commands``, ``~/joint_trajectory`` to
``/<ns>/joint_trajectory_controller/joint_trajectory``). The test owns /clock: it steps a
simulated car (a velocity-commanded prismatic joint with a first-order lag tau,
tau u' = c - u) at 1 kHz of sim time and, at each of the node's 100 Hz ticks, publishes
/clock, waits for the node's command c and holds it for the tick period h (as a controller
does). (/clock goes out at the ticks only: the node acts at nothing in between.)

Bound on the position error e = X - x (X the closed form, x the car), for a journey from
rest that starts on a tick:

- integrating tau u' = c - u from rest gives ``Xc(t) - x(t) = tau * u(t)`` exactly, with
  Xc the integral of the held command; |u| <= v, so that part is at most tau * v;
- the hold delays the velocity by less than h, and V rises then falls, so
  |X(t) - Xc(t)| <= h * v (each monotone part contributes at most h * v, with opposite signs);

so |e| <= (tau + h) * v. The lag approaches tau * v during the cruise; at rest after the
journey e tends to the hold's quadrature error (V and A are 0 at both ends: tiny). A second
test feeds the published JointTrajectory through the controller's quintic and checks it
lands exactly on each target.
"""

from dataclasses import dataclass, field
import math

from support.jtc_quintic import sample_points
from lift_kinematics.ros.outputs import TRAJECTORY_QOS
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
import numpy as np
import pytest
from support.sim_clock import SimClock
from std_msgs.msg import Float64MultiArray
from support.planner import journey_of, Planner, STREAM_QOS
from trajectory_msgs.msg import JointTrajectory
from support.constants import CONFIG_VALUES as CONFIG, INITIAL_POSITION
from support.nodes import report
from support.load_clients import stamp_ns
from support.constants import NS

STEP_NS = 1_000_000  # the car's integration step: 1 kHz of sim time
TAU = 0.05  # s, the car's velocity lag (a drive's speed loop)
DISTANCES = (8.0, -3.0)  # m: up 8 (condition A), then down 3 (B), chained
SETTLE_S = 0.6  # s of sim time after each journey (12 tau)
NAMESPACE = '/test_loop'
WAIT_S = 10.0  # longest wait for one tick of the node (wall time)


@dataclass
class Car:
    """A prismatic joint whose velocity u follows the command c with lag tau (exact steps)."""

    position: float = 0.0
    velocity: float = 0.0

    def step(self, command, dt):
        """Advance ``dt`` s with ``command`` (m/s) held: the exact solution of tau u' = c - u."""
        decay = math.exp(-dt / TAU)
        self.position += command * dt + (self.velocity - command) * TAU * (1.0 - decay)
        self.velocity = command + (self.velocity - command) * decay


@dataclass
class Loop:
    """What the closed-loop run recorded."""

    times_ns: list = field(default_factory=list)  # sim time of each 1 ms step
    positions: list = field(default_factory=list)  # the car's position there, m
    journeys: list = field(default_factory=list)
    trajectories: list = field(default_factory=list)
    starts_ns: list = field(default_factory=list)


def run_loop(probe, node, clock):
    """Drive the node's clock (a SimClock) and the car through DISTANCES; return a Loop."""
    references = probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    commands = probe.subscribe(Float64MultiArray, f'{NAMESPACE}/velocity_controller/commands',
                               STREAM_QOS)
    journeys = probe.subscribe(JourneyMsg, node.topic('journey'), TRAJECTORY_QOS)
    trajectories = probe.subscribe(
        JointTrajectory, f'{NAMESPACE}/joint_trajectory_controller/joint_trajectory',
        TRAJECTORY_QOS)

    def wait_tick(t_ns, count):
        """Wait for the node's tick at ``t_ns``: its reference and its command."""
        if not probe.spin_until(lambda: len(commands) > count and any(
                stamp_ns(m.header.stamp) == t_ns for m in references.messages[-3:]),
                WAIT_S):
            raise AssertionError(f'no tick of the node at sim time {t_ns} ns')
        assert len(commands) == count + 1, 'more than one command in a tick'
        return commands.messages[-1].data[0]

    period_ns = round(NS / CONFIG['publish_rate'])
    # sim time far from the wall clock, a whole number of ticks
    t_ns = clock.start(1000 * NS, references, commands, step_ns=period_ns)
    car = Car(position=INITIAL_POSITION)
    loop = Loop()
    plan = Planner(probe, node)
    for distance in DISTANCES:
        started = plan(distance=distance, start=True)  # the clock stands still at a tick
        assert started.success, started.message
        loop.starts_ns.append(t_ns)
        command = 0.0  # the tick at t_ns was before the start: rest
        end_ns = t_ns + round((started.journey_time + SETTLE_S) * NS)
        while t_ns < end_ns:
            for _ in range(period_ns // STEP_NS):
                car.step(command, STEP_NS / NS)
                t_ns += STEP_NS
                loop.times_ns.append(t_ns)
                loop.positions.append(car.position)
            clock.tick(t_ns)
            command = wait_tick(t_ns, len(commands))
    probe.wait_for_publisher(journeys, len(DISTANCES))
    probe.wait_for_publisher(trajectories, len(DISTANCES))
    for inbox in (references, commands, journeys, trajectories):
        inbox.close()
    loop.journeys, loop.trajectories = journeys.messages, trajectories.messages
    return loop


@pytest.fixture(scope='module')
def loop(ros_probe, start_lift_node):
    """Run the closed loop once against a sim-time node with the README's remaps."""
    node = start_lift_node('lift_kinematics', namespace=NAMESPACE, params={
        'use_sim_time': True}, extra_args=[
        '-r', f'{NAMESPACE}/lift_kinematics/velocity_command:='
              f'{NAMESPACE}/velocity_controller/commands',
        '-r', f'{NAMESPACE}/lift_kinematics/joint_trajectory:='
              f'{NAMESPACE}/joint_trajectory_controller/joint_trajectory'])
    clock = SimClock(ros_probe)
    try:
        return run_loop(ros_probe, node, clock)
    finally:
        clock.close()


def test_car_follows_velocity_commands_within_lag_bound(loop, capsys):
    """|X - x| <= (tau + h) v throughout; near tau*v in the cruise; at rest on each target."""
    times = np.array(loop.times_ns)
    positions = np.array(loop.positions)
    h = 1.0 / CONFIG['publish_rate']
    worst = 0.0
    for index, announced in enumerate(loop.journeys):
        journey = journey_of(announced)
        start = stamp_ns(announced.header.stamp)
        assert start == loop.starts_ns[index]
        end = loop.starts_ns[index + 1] if index + 1 < len(loop.journeys) else times[-1] + 1
        mine = (times > start) & (times < end)
        exact = announced.start_position + journey.sample((times[mine] - start) * 1e-9).position
        error = np.abs(exact - positions[mine])
        bound = (TAU + h) * journey.peak_velocity
        final = error[-1]
        report(capsys, f'closed loop, journey {announced.journey_id} ({journey.distance:+g} m, '
                       f'v {journey.peak_velocity:g} m/s, tau {TAU} s, h {h} s): max |error| '
                       f'{error.max():.4f} m (tau*v = {TAU * journey.peak_velocity:.4f}, bound '
                       f'(tau+h)*v = {bound:.4f} m); at rest {SETTLE_S} s after the end: '
                       f'{final:.2e} m')
        assert error.max() <= bound
        assert error.max() >= 0.9 * TAU * journey.peak_velocity  # the car really lags
        assert final <= 1e-4 * bound  # settled on the target
        worst = max(worst, error.max())
    assert worst > 0.0


def test_published_trajectory_lands_exactly_on_each_target(loop):
    """The controller's quintic through each JointTrajectory: closed form, then the target."""
    assert len(loop.trajectories) == len(DISTANCES)
    for trajectory, announced in zip(loop.trajectories, loop.journeys):
        journey = journey_of(announced)
        assert stamp_ns(trajectory.header.stamp) == stamp_ns(announced.header.stamp)
        knots = [stamp_ns(p.time_from_start) for p in trajectory.points]
        points = [[getattr(p, f)[0] for p in trajectory.points]
                  for f in ('positions', 'velocities', 'accelerations')]
        t_ns = np.arange(0, knots[-1] + NS, STEP_NS)
        p, v, a = sample_points(knots, *points, t_ns)
        target = announced.start_position + announced.distance
        exact = announced.start_position + journey.sample(t_ns * 1e-9).position
        assert np.max(np.abs(p - exact)) <= 1e-8
        after = t_ns >= knots[-1]
        assert after.sum() >= 1000
        assert set(p[after]) == {target} and set(v[after]) == {0.0} and set(a[after]) == {0.0}
