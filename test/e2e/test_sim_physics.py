"""The real lift node driving the MuJoCo car over DDS, in sim time, in both command modes.

One simulator (``lift_sim_node``, lockstep: the node's ticks, its ~/velocity_command, pace it
in both modes; as fast as that loop goes) and one lift node (``use_sim_time``,
``measured_joint_states`` = the simulator's /joint_states) per command mode go through the
scenarios, each motion a floor or two long: the start at the measured car; a goal up; a
re-target ahead and one behind (a reversal); a cancel; a stop, then a goal down. Needed once,
in the ``velocity`` mode only (the cheaper): a simulator reset mid-journey; a simulator with
a drive too weak for the car. Each scenario first brings the car to the floor it starts at
(:meth:`Rig.start_at`, on a sound drive), so each runs alone or in any order; in the file's
order each starts where the last ended, which costs no simulated seconds. Each judges the
car from the recorded /joint_states against the node's ~/reference at the same stamp (both
on the 10 ms grid of the lockstep; the set-point is the closed form at its instant), epoch
by epoch (a reset starts the stamps again).

Bounds, from the drive (``lift_kinematics.sim.car``: w = 30 rad/s, dt = 1 ms) and the
ratings, quicker than the config's to cut simulated seconds (the node's parameters
a = 3 m/s^2, j = 10 m/s^3; v = 2.5 m/s as configured; h = 10 ms, the node's tick):

- trajectory: the drive lags a dt / w (semi-implicit Euler's velocity leads the reference by
  a dt / 2 and the damping 2 w turns it into a dt / w; at a = 1 m/s^2 0.033 mm, measured
  exactly in process),
  plus a motion that replaces another mid-way taken up to 2 h late (the lockstep lets the
  simulator run one tick past the node's; jerks differ by at most 2 j: position
  2 j (2h)^3 / 6, velocity 2 j (2h)^2 / 2, which the critically damped loop turns into at
  most 1 / (e w) s of it);
- velocity: each command v(t_k) is held for h, a staircase behind the reference by at most
  h v / 2 (its left Riemann sum), and the PI loop lags a / w^2 more (its impulse response is
  positive, of integral 1 / w^2), plus the same a dt / w.
"""

import math
import time

from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import CarState, Journey, LiftReference
import numpy as np
import pytest
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from support.car_client import DEEP, DEEP_JOURNEYS
from support.constants import CONFIG_VALUES as CONFIG
from support.nodes import report, START_TIMEOUT_S
from support.load_clients import stamp_ns

pytest_plugins = ('support.sim_process',)  # the start_module_sim fixture

MODES = ('trajectory', 'velocity')
HEIGHTS = dict(zip(CONFIG['floor_names'], CONFIG['floor_heights']))
# The node's ratings: v as configured; a and j quicker than configured (1 m/s^2, 2 m/s^3),
# which shortens each motion; the bounds below are derived from these values. The drive's
# rated force (20 kN) exceeds m (g + a) = 12.8 kN.
V, A, J = CONFIG['max_velocity'], 3.0, 10.0
H = 1.0 / CONFIG['publish_rate']  # s: the node's tick, the simulator's command period
W, DT = 30.0, 1e-3  # the drive's natural frequency (rad/s) and physics step (s)
MASS, G = 1000.0, 9.81  # the car of urdf/lift_car.urdf (kg, m/s^2)
DRIVE_LAG = A * DT / W
LATE = 2 * J * (2 * H) ** 3 / 6 + 2 * J * (2 * H) ** 2 / 2 / (math.e * W)
BOUNDS = {'trajectory': DRIVE_LAG + LATE,
          'velocity': H * V / 2 + A / W ** 2 + DRIVE_LAG}
TOLERANCE = CONFIG['levelling_tolerance']
# The simulator's pace where it does not wait for the node (before the node's first tick,
# after a reset): fast, yet within the node's measurement_timeout of the node's clock.
REAL_TIME_FACTOR = 20.0
# A drive too weak for the rated acceleration: it holds the car but lifts it at a / 2 only.
WEAK_FORCE = MASS * (G + A / 2)
# The mode that also runs what is needed only once (the reset, the weak drive): the cheaper.
ONCE = 'velocity'
TIMEOUT_S = 60.0  # wall s: the longest wait for one scenario step
SUCCEEDED, CANCELED, ABORTED = 4, 5, 6  # action_msgs GoalStatus


class Rig:
    """One simulator and one lift node, the test's clients and the recorded streams."""

    def __init__(self, probe, mode, start_sim, node):
        """Start a sound simulator with ``start_sim``; wait for ``node``; start up the car.

        ``node`` is started without waiting: it needs the simulator's clock and car.
        """
        self.probe, self.mode, self.start_sim, self.node = probe, mode, start_sim, node
        self.sim = self.new_sim()
        self.sound = True  # the simulator's drive is rated for the car
        node.wait_ready(probe)
        self.states = probe.subscribe(JointState, '/joint_states', DEEP)
        self.references = probe.subscribe(LiftReference, node.topic('reference'), DEEP,
                                          with_info=True)  # replace_sim: source stamps
        self.journeys = probe.subscribe(Journey, node.topic('journey'), DEEP_JOURNEYS)
        self.car_states = probe.subscribe(CarState, node.topic('car_state'), DEEP)
        self.action = ActionClient(probe.node, GoToFloor, node.topic('go_to_floor'))
        assert self.action.wait_for_server(timeout_sec=START_TIMEOUT_S)
        self.stop_client = probe.client(Trigger, node.topic('stop'))
        self.worst = 0.0  # m: the worst tracking error of the scenarios with a sound drive
        self.levelling = []  # (floor, m) of each goal that moved the car and succeeded
        self.began = time.monotonic()
        self.started = self.start_up()  # the first joint state, the first goal's outcome

    def close(self):
        """Destroy the subscriptions and clients."""
        for inbox in (self.states, self.references, self.journeys, self.car_states):
            inbox.close()
        self.action.destroy()
        self.probe.node.destroy_client(self.stop_client)

    def new_sim(self, **params):
        """Start a simulator of the rig's mode (lockstep), with ``params``; return it."""
        return self.start_sim('lift_sim', command=self.mode, lockstep=True,
                              real_time_factor=REAL_TIME_FACTOR, **params)

    def start_up(self):
        """Return the first joint state and (status, result) of the first goal to G taken.

        A goal is refused until the node has its clock and its first measurement.
        """
        self.wait_car(lambda p, v: True, 'no /joint_states')
        first = self.latest()
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            status, result = self.result(self.send('G'))
            if status == SUCCEEDED or time.monotonic() > deadline:
                return first, (status, result)
            self.probe.spin_for(0.1)

    def replace_sim(self, **params):
        """Replace the simulator by a new one with ``params``: its car at 0 m, its time from 0.

        Return once the node streams on the new simulator's clock at 0 m (the new car's
        position: the node re-homes there if it sees its clock go back) and the new simulator
        takes the node's commands.
        """
        from lift_kinematics.sim.node import PACED_LINE
        self.sim.stop().assert_clean('lift_sim')
        # The node's clock stood still with the old simulator: a set-point it published since
        # this instant (wall ns, the publisher's source timestamp) is a tick on the new one's.
        # Counting set-points received is not enough: those the old run published may still
        # be on their way (seen: they met the count, a goal was taken on the old clock, and
        # the node's clock then leapt past the whole journey to the new simulator's time, the
        # car at 0 m, the goal ending not level instead of in a tracking fault).
        started_ns = time.time_ns()
        self.sim = self.new_sim(**params)
        self.sound = 'force_limit' not in params
        references = self.references
        assert self.probe.spin_until(lambda: len(references) > 10
                                     and references.infos[-11]['source_timestamp'] >= started_ns
                                     and references.messages[-1].position == 0.0,
                                     TIMEOUT_S), 'the node did not stream on the new simulator'
        # The new simulator must take the node's commands before a goal: a per-tick velocity
        # command sent before its subscription matched the node's publisher is lost, and it
        # ran its car on none (seen: the car stood at 0 m while the reference rose). It says
        # when the node's ticks begin to pace it (seeing its subscription in the graph, from
        # the probe, did not tell: the node's publisher may match it later).
        assert self.probe.spin_until(lambda: PACED_LINE in self.sim.stderr(), TIMEOUT_S), \
            f'the new simulator was not paced by the node:\n{self.sim.stderr()}'

    def start_at(self, floor):
        """Bring the car level at ``floor``, at rest, on a sound drive (a new one if need be)."""
        if not self.sound:
            self.replace_sim()
        self.go(floor)

    # ------------------------------------------------------------ the car
    def latest(self):
        """Return the latest /joint_states (position m, velocity m/s), None before any."""
        if not self.states.messages:
            return None
        message = self.states.messages[-1]
        return message.position[0], message.velocity[0]

    def wait_car(self, predicate, what):
        """Spin until ``predicate(position, velocity)`` holds for the latest joint state."""
        assert self.probe.spin_until(lambda: self.latest() is not None and predicate(
            *self.latest()), TIMEOUT_S), f'{self.mode}: {what} (car at {self.latest()})'

    def send(self, floor, **limits):
        """Send a goal; return its handle once accepted."""
        future = self.action.send_goal_async(GoToFloor.Goal(floor=floor, **limits))
        assert self.probe.spin_until(future.done, TIMEOUT_S), 'no goal response'
        handle = future.result()
        assert handle.accepted
        return handle

    def result(self, handle):
        """Spin until the goal ends; return (status, result)."""
        future = handle.get_result_async()
        assert self.probe.spin_until(future.done, TIMEOUT_S), f'{self.mode}: no goal result'
        return future.result().status, future.result().result

    def go(self, floor, **limits):
        """Send a goal and wait for its result: it must succeed, level; return the result."""
        first = len(self.journeys)
        status, result = self.result(self.send(floor, **limits))
        assert status == SUCCEEDED, result.message
        self.check_level(floor, result, first)
        return result

    def retarget(self, first, passing, second):
        """Send a goal to ``first``, then to ``second`` once the car passes ``passing`` m up.

        The first is preempted, the second succeeds level; return its RETARGET announcement.
        """
        goal = self.send(first)
        self.wait_car(lambda p, v: p > passing, f'the car did not pass {passing} m')
        index = len(self.journeys)
        retarget = self.send(second)
        status, result = self.result(goal)
        assert status == ABORTED and 'preempted' in result.message, result.message
        status, result = self.result(retarget)
        assert status == SUCCEEDED, result.message
        announced = self.journeys.messages[index]
        assert announced.kind == Journey.RETARGET
        self.check_level(second, result, index)
        return announced

    def check_level(self, floor, result, first_journey):
        """Assert the result names the measured car the node saw as the goal ended, level."""
        error = result.measured_position - HEIGHTS[floor]
        assert abs(error) <= TOLERANCE, result.message
        # The goal's motion is the first announced since ``first_journey``: once it arrived
        # the node took the latest measurement it had, stamped since, level.
        if len(self.journeys) == first_journey:  # level already: no motion, at once
            arrival_ns = 0
        else:
            self.levelling.append((floor, error))
            motion = self.journeys.messages[first_journey]
            arrival_ns = stamp_ns(motion.header.stamp) + round(motion.journey_time * 1e9)
        assert self.probe.spin_until(lambda: any(
            m.position[0] == result.measured_position and stamp_ns(m.header.stamp) >= arrival_ns
            for m in self.states.messages[-1000:]), TIMEOUT_S), (
            f'{result.measured_position!r} m is no joint state since the arrival')

    def stop(self):
        """Call the node's ~/stop; return its answer."""
        return self.probe.call(self.stop_client, Trigger.Request())

    def wait_rest(self):
        """Spin until the node's reference rests, then let 0.2 s of sim time pass."""
        assert self.probe.spin_until(lambda: self.references.messages[-1].velocity == 0.0
                                     and self.references.messages[-1].acceleration == 0.0,
                                     TIMEOUT_S), f'{self.mode}: the reference did not rest'
        self.settle(0.2)

    def settle(self, seconds):
        """Let ``seconds`` of sim time pass (the node's clock ticks on at rest).

        Counted from the latest joint state, or from the first of a later epoch (a reset
        starts the stamps again, and those from before it may still be arriving: counted
        from one of them, the new epoch's stamps could not reach it for minutes).
        """
        messages, span_ns = self.states.messages, round(seconds * 1e9)
        epoch = {'next': len(messages) - 1, 'first': None, 'last': None}  # stamps, ns

        def passed():
            for message in messages[epoch['next']:]:
                t_ns = stamp_ns(message.header.stamp)
                if epoch['last'] is None or t_ns < epoch['last']:
                    epoch['first'] = t_ns
                epoch['last'] = t_ns
            epoch['next'] = len(messages)
            return epoch['last'] is not None and epoch['last'] - epoch['first'] >= span_ns
        assert self.probe.spin_until(passed, TIMEOUT_S), 'the sim stood still'

    # ------------------------------------------------------------ tracking
    def tracking(self, since):
        """Return stamps (ns), measured and reference positions (m) of states[since:].

        Each joint state is paired with the set-point of the same stamp in the same epoch
        (an epoch ends where a stream's stamps go back: a reset); where the node did not
        stream (waiting for the measured car) there is none.
        """
        def epochs(messages):
            epoch, last, keyed = 0, -1, []
            for message in messages:
                t_ns = stamp_ns(message.header.stamp)
                epoch += t_ns < last
                last = t_ns
                keyed.append((epoch, t_ns))
            return keyed
        reference = {key: m.position for key, m in zip(
            epochs(self.references.messages), self.references.messages)}
        rows = [(t_ns, m.position[0], reference[(epoch, t_ns)]) for (epoch, t_ns), m in list(
            zip(epochs(self.states.messages), self.states.messages))[since:]
            if (epoch, t_ns) in reference]
        return tuple(np.array(column) for column in zip(*rows)) if rows else ((), (), ())

    def check_tracking(self, since, what):
        """Assert the car tracked the reference within the mode's bound since state ``since``."""
        self.probe.spin_for(0.05)  # the node's last set-points
        t_ns, measured, reference = self.tracking(since)
        assert len(t_ns) >= 50, f'{what}: {len(t_ns)} samples paired'
        error = np.abs(measured - reference)
        worst = error.max()
        self.worst = max(self.worst, worst)
        assert worst <= BOUNDS[self.mode], (
            f'{self.mode}, {what}: worst error {worst * 1e3:.4f} mm at t = '
            f'{t_ns[error.argmax()] * 1e-9:.2f} s, bound {BOUNDS[self.mode] * 1e3:.4f} mm')


@pytest.fixture(scope='module', params=MODES)
def rig(request, ros_probe, start_module_sim, start_lift_node):
    """Start the simulator and the lift node of one command mode; yield their Rig."""
    mode = request.param
    # The two start side by side (the node waits for the clock and the measured car).
    node = start_lift_node('lift_kinematics', wait=False, params={
        'use_sim_time': True, 'measured_joint_states': '/joint_states',
        'max_velocity': V, 'max_acceleration': A, 'max_jerk': J,
        'publish_markers': False, 'publish_joint_states': False})
    rig = Rig(ros_probe, mode, start_module_sim, node)
    yield rig
    rig.close()
    node.stop().assert_clean('lift_kinematics')
    if rig.sim.result is None:
        rig.sim.stop().assert_clean('lift_sim')


def test_the_node_rests_at_the_measured_car(rig):
    """At the start (the rig's, kept by its fixture) the node rests at the measured car.

    The simulator's initial position, at rest; a goal to the floor the car is level at, G,
    succeeds at once, naming the measured car.
    """
    first, (status, result) = rig.started
    assert first == (0.0, 0.0)
    assert status == SUCCEEDED, result.message
    assert (result.position, result.measured_position, result.journey_time) == (0.0, 0.0, 0.0)


def test_a_goal_up(rig):
    rig.start_at('G')
    since = len(rig.states)
    rig.go('1')  # 0 m -> 4.5 m
    rig.check_tracking(since, 'a goal up')


def test_a_retarget_ahead(rig):
    rig.start_at('1')
    since = len(rig.states)
    rig.retarget('2', 5.0, '3')  # 4.5 m -> 8 m, then on to 11.5 m
    rig.check_tracking(since, 'a re-target ahead')


def test_a_retarget_behind_reverses(rig):
    rig.start_at('3')
    since = len(rig.states)
    retarget = rig.retarget('4', 12.0, '3')  # 11.5 m -> 15 m, then back to 11.5 m
    assert retarget.start_velocity > 0.0 and retarget.target_position < retarget.start_position
    velocities = [m.velocity[0] for m in rig.states.messages[since:]]
    assert max(velocities) > 1.0 and min(velocities) < -0.5  # it reversed
    rig.check_tracking(since, 'a re-target behind')


def test_a_cancel_stops_at_the_next_stoppable_floor(rig):
    rig.start_at('3')
    since = len(rig.states)
    goal = rig.send('B1')  # 11.5 m -> -4 m
    rig.wait_car(lambda p, v: p < 11.0, 'the car did not pass 11 m')
    future = goal.cancel_goal_async()
    assert rig.probe.spin_until(future.done, TIMEOUT_S)
    status, result = rig.result(goal)
    assert status == CANCELED, result.message
    cancel = next(m for m in rig.journeys.messages[::-1] if m.kind == Journey.CANCEL)
    floor = cancel.goal_floor
    assert HEIGHTS[floor] == cancel.target_position < 11.0
    rig.wait_rest()
    position, velocity = rig.latest()
    assert abs(position - HEIGHTS[floor]) <= TOLERANCE and abs(velocity) < 1e-3
    rig.levelling.append((floor, position - HEIGHTS[floor]))
    rig.check_tracking(since, 'a cancel')


def test_a_stop_rests_the_car_between_floors_and_a_goal_down(rig, capsys):
    rig.start_at('2')
    since = len(rig.states)
    start = rig.latest()[0]
    goal = rig.send('G')
    rig.wait_car(lambda p, v: p < start - 0.5, 'the car did not go down 0.5 m')
    answer = rig.stop()
    assert answer.success, answer.message
    status, result = rig.result(goal)
    assert status == ABORTED and 'stop' in result.message, result.message
    rig.wait_rest()
    rest = rig.references.messages[-1].position
    assert not any(abs(rest - height) <= TOLERANCE for height in HEIGHTS.values())
    position, velocity = rig.latest()
    assert abs(position - rest) <= BOUNDS[rig.mode] and abs(velocity) < 1e-3
    rig.check_tracking(since, 'a stop')
    since = len(rig.states)
    below = max((floor for floor in HEIGHTS if HEIGHTS[floor] < rest), key=HEIGHTS.get)
    rig.go(below)  # on from between floors, down
    rig.check_tracking(since, 'a goal down')
    report(capsys, f'sim physics, {rig.mode} mode: worst tracking error {rig.worst * 1e3:.4f} '
           f'mm (bound {BOUNDS[rig.mode] * 1e3:.4f} mm); levelling '
           + ', '.join(f'{floor} {error * 1e3:+.3f}' for floor, error in rig.levelling)
           + f' mm; {time.monotonic() - rig.began:.1f} wall s')


# Four jerks (issue 24): a gentle start, j1 < j4 < j2 (= J), and b < a; each within the
# bounds' J and A, so the bounds hold.
FOUR_JERKS = {'jerk_start': 3.0, 'jerk_end_accel': J, 'jerk_start_decel': 8.0,
              'jerk_stop': 6.0, 'max_deceleration': 2.5}


def test_four_jerks_track_and_level(rig):
    """Rated with j1 < j4 < j2 and b < a: a goal up (one asking gentler), a reversal, level."""
    rig.start_at('G')
    results = rig.probe.set_parameters(rig.node.fqn, **FOUR_JERKS)
    assert all(r.successful for r in results), [r.reason for r in results]
    try:
        since, first = len(rig.states), len(rig.journeys)
        rig.go('2')  # 0 m -> 8 m under the ratings
        rig.go('1', jerk_stop=4.0, max_deceleration=2.0)  # 8 m -> 4.5 m, gentler still
        retarget = rig.retarget('3', 6.0, '1')  # 4.5 m -> 11.5 m, back to 4.5 m
        assert retarget.start_velocity > 0.0 and retarget.target_position < 6.0
        rig.check_tracking(since, 'four jerks')
        announced = rig.journeys.messages[first:]
        wanted = [FOUR_JERKS, {**FOUR_JERKS, 'jerk_stop': 4.0, 'max_deceleration': 2.0},
                  FOUR_JERKS, FOUR_JERKS]
        assert [{name: getattr(m, name) for name in FOUR_JERKS} for m in announced] == wanted
        jerks = np.diff([m.acceleration for m in rig.references.messages[-2000:]]) / H
        assert np.abs(jerks).max() <= J * (1 + 1e-9)
    finally:
        results = rig.probe.set_parameters(rig.node.fqn, **dict.fromkeys(FOUR_JERKS, 0.0))
        assert all(r.successful for r in results), [r.reason for r in results]


def once(rig):
    """Skip unless ``rig`` is of the mode that runs what is needed only once."""
    if rig.mode != ONCE:
        pytest.skip(f'needed once: run in the {ONCE} mode')


def test_a_reset_mid_journey_rehomes_and_the_stream_goes_on(rig):
    once(rig)
    rig.start_at('1')
    since = len(rig.states)
    start = rig.latest()[0]
    goal = rig.send('G')
    rig.wait_car(lambda p, v: p < start - 0.5, 'the car did not go down 0.5 m')
    references = len(rig.references)
    reset = rig.probe.client(Trigger, rig.sim.topic('reset'))
    answer = rig.probe.call(reset, Trigger.Request())
    rig.probe.node.destroy_client(reset)
    assert answer.success, answer.message
    status, result = rig.result(goal)
    assert status == ABORTED and 'reset' in result.message, result.message
    rig.settle(0.5)
    # The stream after the jump: from the first measurement after it (the simulator's
    # initial position, 0 m, at rest: no command sent before the reset moved it), continuous.
    messages = rig.references.messages
    back = next(i for i in range(references, len(messages))
                if stamp_ns(messages[i].header.stamp) < stamp_ns(messages[i - 1].header.stamp))
    new = messages[back:]
    assert new[0].position == 0.0 and all(m.position == 0.0 for m in new)
    assert np.all(np.diff([stamp_ns(m.header.stamp) for m in new]) >= 0)
    rig.check_tracking(since, 'a reset mid-journey')


def test_a_drive_too_weak_is_a_tracking_fault_and_the_node_serves_on(rig, capsys):
    once(rig)
    rig.start_at('G')  # where the new simulator's car is
    rig.replace_sim(force_limit=WEAK_FORCE)
    faults = len(rig.car_states)
    status, result = rig.result(rig.send('1'))
    assert status == ABORTED and 'tracking error' in result.message, result.message
    assert rig.probe.spin_until(lambda: any(
        'tracking error' in m.fault for m in rig.car_states.messages[faults:]), TIMEOUT_S)
    rig.wait_rest()  # the shortest stop, then the re-home at the measured car
    # The weak drive brings the car to rest after the reference (seen: 2 mm/s 0.2 s on).
    rig.wait_car(lambda p, v: abs(v) < 1e-3, 'the car did not come to rest')
    position, velocity = rig.latest()
    reference = rig.references.messages[-1]
    assert reference.velocity == 0.0 and abs(reference.position - position) <= TOLERANCE
    # Alive and serving: a gentle goal the weak drive can follow succeeds, level.
    rig.go('G', max_acceleration=A / 4)
    # (~/car_state is a topic apart from the goal's result: its clear may come after it.)
    assert rig.probe.spin_until(lambda: rig.car_states.messages[-1].fault == '', TIMEOUT_S), \
        rig.car_states.messages[-1].fault
    report(capsys, f'sim physics, {rig.mode} mode, weak drive ({WEAK_FORCE:.0f} N): '
           f'{result.message}; {time.monotonic() - rig.began:.1f} wall s since the start')
