"""Two of the network-fault scenarios, run once for a test (which asserts) or the benchmark.

``test/e2e/test_network_faults.py`` asserts what they show and ``bench/bench_network.py``
prints it, from the same runs: :func:`simulator_cut_off` (the MuJoCo simulator's host cut
off while the car moves) returns a :class:`CutOff`, and :func:`bags_on_both_hosts` (a goal
under loss recorded on both hosts, then check-bag) a :class:`BothBags`. Each needs a
:class:`support.hosts.Network`; the lift node runs on its ``lift`` host
(:func:`start_node`).
"""

from contextlib import contextmanager
import json
import re
import signal
import time

from lift_kinematics.plan.move import MotionState, plan_stop
from support.bags import check_report, Recording
from support.constants import CONFIG, CONFIG_VALUES, NS, PAPER_LIMITS
from support.nodes import LiftNodeProcess
from support.sim_process import SimProcess

NODE = '/bank/lift'
FLOOR_HEIGHT = dict(zip(CONFIG_VALUES['floor_names'], CONFIG_VALUES['floor_heights']))
START = FLOOR_HEIGHT[CONFIG_VALUES['initial_floor']]
RETRY_TIMEOUT_S = 3.0  # docs/node.md's retry rule: no answer in 3 s, send again ...
# s the simulator's host is cut off: longer than the rest of the journey to CUT_FLOOR (at
# most 4.2 s from its 2 s) and than the fault (0.5 s) and the stop (at most 3.5 s) together.
SIM_CUT_S = 5.0
CUT_FLOOR = '2'  # 8 m from the initial floor: the paper's journey, 6.2 s
MEASURED = '/joint_states'  # the simulator's, in the root namespace
# s: levelling_timeout of the node following the far simulator (shipped: 1 s). On a busy
# machine the simulator (MuJoCo on the wall clock) runs slower than real time: its stamps
# were 0.4 s behind the lift host's clock at the goal back's start and 1.7-4 s at its end.
# The node judges a goal's levelling from the reference's arrival by its own clock: with
# 1 s it aborted the goal back "not level" (at 0.0 m, the reference's) while the simulated
# car was still on its way, its latest measurement stamped before the arrival (3 of 4 runs
# under 2 CPU burners); with 10 s one run waited about 9 s for a level one.
SIM_LEVELLING_TIMEOUT_S = 20.0
# s after acceptance the goal back's client asks for its result: the journey (6.2 s) and
# the levelling's longest wait, with room.
BACK_RESULT_S = 60.0
SIM_TRAJECTORY = 'lift_kinematics/joint_trajectory'  # lift_sim_node's, before the remap
BAG_LOSS = 20  # % of the datagrams lost while bags are recorded on both hosts
HOSTS = ('lift', 'far')
LOG_TAIL = 40  # lines of each process's stderr a failure of simulator_cut_off shows
MOVED = 0.01  # m/s: the simulated car counts as moving (a failure's diagnosis)
LAG_EVERY = 50  # a failure shows the simulator's lag at every LAG_EVERY-th joint state heard
BAG_STREAMS = ('reference', 'reference_velocity', 'velocity_command')


def start_node(network, log_dir, name='lift', **params):
    """Start the lift node (shipped config) in the lift host (its clients wait for it)."""
    return LiftNodeProcess(name, '/bank', params, network['lift'].env['ROS_DOMAIN_ID'],
                           log_dir, config=CONFIG, command_prefix=network['lift'].command([]))


def start_far_sim(network, log_dir):
    """Start lift_sim_node on the far host, on the wall clock, following the lift node."""
    return SimProcess('lift_sim', {'wall_clock': True, 'initial_position': START},
                      network['far'].env['ROS_DOMAIN_ID'], log_dir,
                      extra_args=['-r', f'{SIM_TRAJECTORY}:={NODE}/joint_trajectory'],
                      command_prefix=network['far'].command([]))


class CutOff:
    """The lift host's record of :func:`simulator_cut_off`, and the figures drawn from it.

    ``seen``: the observer's record (net_client observe: ``car_state``, ``joint_states``,
    ``reference``); ``aborted`` and ``back``: the two goals' records; ``accepted``, ``moving``,
    ``cut``, ``healed``: monotonic s; ``stopped``: [(name, StopResult)] of the node and the
    simulator; ``clients``: {name: stderr} of the net_client processes; ``clock_offset``: the
    system clock - the monotonic one (s). The figures (None where the run did not show one):
    ``fault_at``, ``fault``, ``fault_ns`` (the first fault after the cut: monotonic s, its
    text, its stamp), ``said_s`` (the silence it says), ``silence`` (s since the last joint
    state heard), ``speed`` (the reference's just before the cut, m/s), ``stop`` and
    ``expected`` (the stop's set-points and plan_stop's stop), ``rest`` (the stop's first
    set-point at rest), ``after`` (the joint states heard after the heal), ``rehome`` (the
    first set-point after the heal elsewhere than ``rest``), ``level`` (the next goal's
    measured position - its floor's, m), ``lags`` ([(monotonic s, s)]: how far each joint
    state heard was stamped behind the clock, the observer's delay included).
    """

    def __init__(self, **fields):
        self.__dict__.update(fields)
        seen, cut, healed = self.seen, self.cut, self.healed
        self.fault_at = self.fault = self.fault_ns = self.said_s = self.silence = None
        self.stop = self.expected = self.rest = self.rehome = self.level = None
        faults = [(t, fault, stamp) for t, fault, _, _, _, stamp, _ in seen['car_state']
                  if fault and t > cut]
        if faults:
            self.fault_at, self.fault, self.fault_ns = faults[0]
            heard = [j for j in seen['joint_states'] if j[0] < self.fault_at]
            self.silence = self.fault_at - heard[-1][0] if heard else None
            said = self.fault.removeprefix('no measured state for ').split()[0]
            self.said_s = float(said) if self.fault.startswith('no measured') else None
            self.stop, self.expected = self._shortest_stop(self.fault_ns)
            self.rest = next((r for r in self.stop if r[4] == 0.0), None)
        velocity = [r[4] for r in seen['reference'] if cut - 0.1 < r[0] < cut]
        self.speed = abs(velocity[-1]) if velocity else None
        self.after = [j for j in seen['joint_states'] if j[0] > healed]
        self.lags = [(t, t + self.clock_offset - stamp / NS)
                     for t, _, _, stamp in seen['joint_states']]
        if self.rest is not None:
            self.rehome = next((r for r in seen['reference']
                                if r[0] > healed and r[3] != self.rest[3]), None)
        result = self.back.get('result') or {}
        if result.get('measured_position') is not None:
            self.level = result['measured_position'] - START

    def _shortest_stop(self, fault_ns):
        """Return the stop's set-points after a fault at ``fault_ns`` and plan_stop's stop.

        The stop is the first motion after the one cut at ``cut``, stamped from the fault on
        (by the node's clock: a set-point of the cut motion may arrive after the fault's car
        state); from its first set-point on it is plan_stop's shortest stop.
        """
        reference = self.seen['reference']
        cut_id = [r[1] for r in reference if r[0] < self.cut][-1]
        after = [r for r in reference if r[7] >= fault_ns and r[1] != cut_id]
        if not after:
            return [], None
        stop = [r for r in after if r[1] == after[0][1]]
        _, _, _, position, velocity, acceleration, *_ = stop[0]
        return stop, plan_stop(MotionState(position, velocity, acceleration), PAPER_LIMITS)

    def diagnosis(self):
        """Return what a failure needs to be read: the goals, the faults, the logs' tails.

        Each goal's record (its result's status, message, floor, position, measured
        position; its sends, result asks and instants relative to the cut), the faults the
        car state said after the cut, the first joint states heard after the heal, when the
        next motion's set-points and the simulated car started moving, how far behind the
        clock the simulator was (:attr:`lags`), and the last LOG_TAIL lines of the node's,
        the simulator's and each client's stderr.
        """
        cut = self.cut
        lines = [f'instants in s after the cut: healed {self.healed - cut:.3f}, first goal '
                 f'accepted {self.accepted - cut:.3f}, moving {self.moving - cut:.3f}']
        for name, goal in (('first goal', self.aborted), ('goal back', self.back)):
            record = {key: round(value - cut, 3) if key in ('sent', 'accepted_at', 'done_at')
                      else value for key, value in goal.items() if key != 'feedback_times'}
            times = goal.get('feedback_times') or []
            record['feedback'] = (f'{len(times)}, {times[0] - cut:.3f} to {times[-1] - cut:.3f}'
                                  if times else 0)
            lines.append(f'{name}: {json.dumps(record)}')
        faults = [(round(t - cut, 3), fault) for t, fault, *_ in self.seen['car_state']
                  if fault and t > cut]
        said = [f for i, f in enumerate(faults) if not i or f[1] != faults[i - 1][1]]
        lines.append(f'faults said after the cut (s after it, text): {said}')
        lines.append(f'joint states heard after the heal (first 3): {self.after[:3]}')
        # A motion's trajectory late to the simulator shows as its car moving late.
        healed = self.healed
        start = next((r for r in self.seen['reference'] if r[0] > healed and r[4]), None)
        moved = next((j for j in self.after if abs(j[2]) > MOVED), None)
        lines.append(f'after the heal: the first set-point in motion {_since(start, cut)}, '
                     f'the simulated car faster than {MOVED} m/s {_since(moved, cut)}')
        # How far the simulator's time (its stamps) is behind the lift host's clock when heard:
        # the node judges each measurement at its stamp, a goal's levelling by its own clock.
        lines.append('the simulator behind the clock when heard (s after the cut: lag s): '
                     + ', '.join(f'{t - cut:.1f}: {lag:.3f}'
                                 for t, lag in self.lags[::LAG_EVERY]))
        logs = [*((f'{name} stderr', stopped.stderr) for name, stopped in self.stopped),
                *((f'{name} client stderr', text) for name, text in self.clients.items())]
        for name, text in logs:
            tail = text.splitlines()[-LOG_TAIL:]
            lines.append(f'--- {name} (last {len(tail)} lines):\n' + '\n'.join(tail))
        return '\n'.join(lines)

    @contextmanager
    def explained(self):
        """Within it, an AssertionError carries :meth:`diagnosis` after its own message."""
        try:
            yield
        except AssertionError as error:
            raise AssertionError(f'{error}\n{self.diagnosis()}') from error

    def summary(self):
        """Return a line of the run's figures ('-' where the run did not show one)."""
        def f(value, form, scale=1.0):
            return '-' if value is None else format(value * scale, form)
        rest, after, rehome, back = self.rest, self.after, self.rehome, self.back
        stop_s = None if rest is None else (rest[2] - self.stop[0][2]) / NS
        next_s = (back['done_at'] - back['accepted_at']) if back.get('result') else None
        return (f'cut off at {f(self.speed, ".2f")} m/s: fault '
                f'{f(None if self.fault_at is None else self.fault_at - self.cut, ".3f")} s '
                f'after the cut, {f(self.silence, ".3f")} s after the last joint state heard '
                f'(said {f(self.said_s, ".3f")} s); the stop at rest {f(stop_s, ".2f")} s after '
                f'its start (planned '
                f'{f(None if self.expected is None else self.expected.duration, ".2f")} s) at '
                f'{f(None if rest is None else rest[3], ".4f")} m; the simulator heard again '
                f'{f(after[0][0] - self.healed if after else None, ".3f")} s after the heal at '
                f'{f(after[0][1] if after else None, ".6f")} m, re-homed '
                f'{f(None if rehome is None else rehome[0] - self.healed, ".3f")} s after the '
                f'heal; the simulator at most '
                f'{f(max((lag for _, lag in self.lags), default=None), ".3f")} s behind the '
                f'clock; the next goal succeeded in {f(next_s, ".2f")} s, level to '
                f'{f(self.level, "+.4f", 1e3)} mm; the first goal sent again '
                f'{self.aborted.get("unmeasured")} times before the node heard the simulator '
                f'({self.moving - self.accepted:.2f} s from acceptance to moving)')


def _since(record, cut):
    """Return 'at T s' for an observer's ``record`` (monotonic s first), T after ``cut``."""
    return 'never' if record is None else f'at {record[0] - cut:.3f} s: {record}'


def simulator_cut_off(network, log_dir):
    """Cut the simulator's host off mid-journey for SIM_CUT_S; return a :class:`CutOff`.

    lift_sim_node (trajectory mode, ``wall_clock``) on the far host, the lift node (following
    it as its measured car) and its clients on the lift host: a goal to CUT_FLOOR, the cut
    2 s after its acceptance, then a goal back to the initial floor.
    """
    clock_offset = time.time() - time.monotonic()  # s: the system clock's, on both hosts
    sim = start_far_sim(network, log_dir)
    node = start_node(network, log_dir, measured_joint_states=MEASURED,
                      levelling_timeout=SIM_LEVELLING_TIMEOUT_S)
    observer = network['lift'].client('observe', NODE, '--topic', MEASURED, '--duration',
                                      3 * BACK_RESULT_S)
    observer.wait_event('ready')
    # The node may not have heard the far simulator yet (it starts MuJoCo, then DDS
    # discovers it): such a goal is aborted at once, and sent again as a client should.
    first = network['lift'].client('goal', NODE, '--floors', CUT_FLOOR, '--timeout',
                                   RETRY_TIMEOUT_S, '--result-timeout', 30.0,
                                   '--unmeasured-tries', 60)
    moving = first.wait_event('moving')
    accepted = float([when for word, when in first.events if word == 'accepted'][-1])
    # The observer must have heard the far simulator before the cut (across hosts, under
    # load, its discovery took longer than the 2 s after acceptance once in CI).
    observer.wait_event('heard', timeout=30.0)
    time.sleep(max(accepted + 2.0 - time.monotonic(), 0))
    network.partition()
    cut = time.monotonic()
    time.sleep(SIM_CUT_S)
    healed = time.monotonic()  # before: the first datagrams pass before heal() returns
    network.heal()
    second = network['lift'].client('goal', NODE, '--floors', CONFIG_VALUES['initial_floor'],
                                    '--timeout', RETRY_TIMEOUT_S, '--result-timeout',
                                    BACK_RESULT_S)
    (aborted,) = first.result(timeout=60.0)['goals']
    (back,) = second.result(timeout=2 * BACK_RESULT_S)['goals']
    observer.process.send_signal(signal.SIGINT)
    seen = observer.result(timeout=30.0)
    return CutOff(seen=seen, aborted=aborted, back=back, accepted=accepted, moving=moving,
                  cut=cut, healed=healed, clock_offset=clock_offset,
                  stopped=[(node.fqn, node.stop()), (sim.fqn, sim.stop())],
                  clients={'first goal': first.stderr(), 'goal back': second.stderr(),
                           'observer': observer.stderr()})


class BothBags:
    """The record of :func:`bags_on_both_hosts`: the goal, and check-bag's report per host.

    ``goal``: the goal client's record; ``checked``: {host: (Report, text)}.
    """

    def __init__(self, goal, checked):
        self.goal, self.checked = goal, checked

    def lost(self):
        """Return {host: {topic: (lost, paired by order only)}} from check-bag's accounts."""
        return {role: {topic: (int(re.search(r'; lost: (\d+)', _account_line(text, topic))
                                   .group(1)), _ordered(text, topic)) for topic in BAG_STREAMS}
                for role, (_, text) in self.checked.items()}

    def median_step_ms(self, role='lift'):
        """Return the median step (ms) of the ~/reference stamps in ``role``'s bag."""
        return float(re.search(r'stream by header stamps: .*?median step ([\d.]+) ms',
                               self.checked[role][1]).group(1))

    def lacks(self, role='lift'):
        """Return check-bag's line of the ticks ``role``'s bag lacks, or 'no tick lacking'."""
        lines = [line.strip().removeprefix(f'{NODE}/reference: ')
                 for line in self.checked[role][1].splitlines()
                 if 'the stamps lack about' in line]
        return lines[0] if lines else 'no tick lacking'

    def summary(self):
        """Return a line: each host's verdict and losses per stream, the node's pace."""
        hosts = '; '.join(
            f'{role} host {"FAILED" if self.checked[role][0].problems else "passed"}: '
            + ', '.join(f'~/{topic} lost {lost}' + (
                f' ({order} paired by order only)' if order else '')
                for topic, (lost, order) in counts.items())
            for role, counts in self.lost().items())
        return (f"{hosts}; the node's median step {self.median_step_ms():.3f} ms; the lift "
                f"host's bag: {self.lacks()}")


def bags_on_both_hosts(network, log_dir):
    """Record a goal to CUT_FLOOR under BAG_LOSS % loss on both hosts; return BothBags.

    The lift node must run on the lift host; ``lift-kinematics record`` runs on each host.
    """
    recordings = {role: Recording(log_dir / f'{role}_bag', '--node', NODE,
                                  command_prefix=network[role].command([]))
                  for role in HOSTS}
    for recording in recordings.values():
        recording.wait_ready()
    network.set_loss(BAG_LOSS)
    goal = network['lift'].client('goal', NODE, '--floors', CUT_FLOOR, '--timeout',
                                  RETRY_TIMEOUT_S, '--result-timeout', 30.0)
    (there,) = goal.result(timeout=60.0)['goals']
    network.set_loss(0)
    # The goal's announcement is reliable and transient local: a far recorder whose copy
    # was lost gets it at a heartbeat's repair (3 s) once the loss ends; stopped before, its
    # bag had no ~/journey and failed (seen once in 8 runs of the network file).
    for recording in recordings.values():
        recording.wait_line('record: journey ')
    for recording in recordings.values():
        assert recording.stop() == 0, recording.output_text()
    return BothBags(there, {role: check_report(recording.output)
                            for role, recording in recordings.items()})


def _account_line(text, topic):
    """Return check-bag's per-topic account line of the node's ``~/topic`` in ``text``."""
    return next(line for line in text.splitlines()
                if line.startswith(f'  {NODE}/{topic}: ') and '; lost: ' in line)


def _ordered(text, topic):
    """Return how many values of ``~/topic`` check-bag paired by their order only (0: none)."""
    found = re.search(rf'  {NODE}/{topic}: .*?, (\d+) paired by their order only', text)
    return int(found.group(1)) if found else 0
