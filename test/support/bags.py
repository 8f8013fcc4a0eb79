"""Recording a node into a bag and checking it: the helpers of the bag tests.

A :class:`Lift` drives a node (sim time or wall time), a :class:`Recording` runs
``lift-kinematics record`` beside it; :func:`check_report` checks a bag in process;
:func:`copy_bag` writes a changed copy.
"""

import functools
import pathlib
import signal
import subprocess
import sys
import threading
import time
import types
from support.car_client import SIM_START_NS
from lift_kinematics.bags import typestore as bag_types
from lift_kinematics.ros import topics
from lift_kinematics.bags.check import check_bag
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import LiftReference
from lift_kinematics_interfaces.srv import PlanJourney
from rclpy.action import ActionClient
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from support.constants import NS
from support.sim_clock import SimClock


NODE = '/lift_kinematics'


TOPIC_REFERENCE = NODE + '/reference'


TIMEOUT = 60.0  # s: generous deadline for anything that waits on another process


REST_AFTER = 0.05  # s of rest set-points recorded after each journey's arrival


# Set-points of rest recorded before the first journey, once every stream is coming in: the
# velocity pairing's local medians span 50 values, so a journey's values lie beyond the reach
# of the burst in which DDS delivers the first messages after a match.
REST_BEFORE = 60


# The node's ratings here: no request may exceed them, so at least every limit above.
BAG_RATINGS = {'max_velocity': 5.0, 'max_acceleration': 4.0, 'max_jerk': 16.0}


def stamp_s(time):
    """Return a builtin_interfaces Time or Duration in s."""
    return time.sec + time.nanosec * 1e-9


def _options(**overrides):
    """Check-bag options as the command line's defaults, with ``overrides``."""
    values = dict(tolerance=topics.DEFAULT_TOLERANCE, max_gap=topics.DEFAULT_MAX_GAP,
                  allow_no_journey=False, node=None, joint_name=topics.DEFAULT_JOINT_NAME)
    values.update(overrides)
    return types.SimpleNamespace(**values)


def check_report(path, **overrides):
    """Return the check-bag report of ``path`` as text, asserting it ran to a verdict."""
    report = check_bag(path, _options(**overrides))
    text = report.text()
    assert ('PASS:' in text) != bool(report.problems), text
    return report, text


class Lift:
    """A node, driven through conftest's probe: plans journeys, watches the stream.

    With ``clock`` (a SimClock, sim_clock.py) the node runs under ``use_sim_time`` and every
    wait ticks the clock on in lockstep with ~/reference (as car_client.CarClient does): the
    stream runs as fast as the node and this process keep up, however loaded the machine, and
    each wait ends at the first tick at which it holds. Without, the node runs in real time.
    """

    def __init__(self, probe, process, clock=None):
        self.probe = probe
        self.process = process
        self.clock = clock
        self.plan = probe.plan_client(process.topic('plan_journey'), timeout=TIMEOUT)
        self.stream = probe.subscribe(LiftReference, process.topic('reference'), 10)
        if clock is None:
            probe.wait_for_publisher(self.stream, timeout=TIMEOUT)
        else:  # a node started again goes on from the clock's time: stamps never fall
            clock.start(clock.published[-1] + clock.step_ns if clock.published
                        else SIM_START_NS, self.stream, step_ns=clock.step_ns)

    def stop(self, keep_clock=False):
        """Stop the node (exit 0, no traceback) and close the test's side of it.

        :param keep_clock: return the clock open, for a node started again on it (else it
            is closed)
        """
        self.process.stop().assert_clean(self.process.fqn)
        self.stream.close()
        self.probe.node.destroy_client(self.plan)
        clock, self.clock = self.clock, None
        if keep_clock:
            return clock
        if clock is not None:
            clock.close()
        return None

    def start(self, distance, v, a, j):
        """Start a journey; return the response (asserting success)."""
        response = self.probe.call(self.plan, PlanJourney.Request(
            distance=distance, max_velocity=v, max_acceleration=a, max_jerk=j, start=True),
            timeout=TIMEOUT)
        assert response.success, response.message
        return response

    def wait_until(self, predicate, what):
        """Wait until ``predicate()`` holds, the clock ticking on if there is one."""
        if self.clock is None:
            assert self.probe.spin_until(predicate, TIMEOUT), what
            return
        try:
            self.clock.advance_until(predicate, self.stream, TIMEOUT)
        except AssertionError as error:
            raise AssertionError(f'{what}: {error}') from error

    def advance(self, seconds):
        """Let ``seconds`` s of the node's clock pass (needs a clock)."""
        self.clock.advance(seconds, self.stream)

    def progress(self, journey_id):
        """Seconds since the start of journey ``journey_id`` in the latest set-point, or -1."""
        m = self.stream.messages[-1]
        if m.journey_id != journey_id:
            return -1.0
        return stamp_s(m.time_from_start)

    def wait_progress(self, journey_id, t):
        """Wait until the stream shows journey ``journey_id`` at time_from_start >= ``t`` s."""
        self.wait_until(lambda: self.progress(journey_id) >= t,
                        f'journey {journey_id} did not reach t = {t} s')
        del self.stream.messages[:-1]

    def wait_set_points(self, count):
        """Wait until the stream has delivered ``count`` more set-points."""
        target = len(self.stream.messages) + count
        self.wait_until(lambda: len(self.stream.messages) >= target,
                        f'{count} set-points did not arrive')

    def go_to_floor(self, floor, **fields):
        """Send a goal to ``floor`` (and ``fields``); return its result once done."""
        return go_to_floor(self.probe, self.process, floor, self.wait_until, **fields)

    def run(self, journeys):
        """Run ``journeys`` [(d, v, a, j)] one after the other; return their responses."""
        responses = []
        for journey in journeys:
            response = self.start(*journey)
            self.wait_progress(response.journey_id, response.journey_time + REST_AFTER)
            responses.append(response)
        return responses


def go_to_floor(probe, process, floor, wait=None, **fields):
    """Send a goal to ``floor`` (and ``fields``) on ~/go_to_floor; return its result once done.

    :param wait: f(predicate, what) that waits until ``predicate()`` holds (Lift.wait_until),
        or None to spin the probe (a node in real time)
    """
    if wait is None:
        def wait(predicate, what):
            assert probe.spin_until(predicate, TIMEOUT), what
    client = ActionClient(probe.node, GoToFloor, process.topic('go_to_floor'))
    try:
        assert client.wait_for_server(timeout_sec=TIMEOUT), 'no ~/go_to_floor'
        sent = client.send_goal_async(GoToFloor.Goal(floor=floor, **fields))
        assert probe.spin_until(sent.done, TIMEOUT), 'no goal response'
        done = sent.result().get_result_async()
        wait(done.done, f'no result for the goal to {floor!r}')
        return done.result().result
    finally:
        client.destroy()


def fresh_lift(start_lift_node, ros_probe, name, **params):
    """Start a node of its own (journey ids from 1, at rest at start_position) for one test."""
    return Lift(ros_probe, start_lift_node(name, params={**BAG_RATINGS, **params}))


# The outputs a node publishes at each tick (if switched on), as record's first-message lines
# name them.
OUTPUT_STREAMS = ('joint_states', 'velocity_command')


# Wall time between two ticks while a recorder is waited for (s): a node under sim time
# publishes only as its clock runs, and a recorder starting up (seconds) needs only a few.
PACE_S = 0.05


IDLE_LOOK_S = 0.001  # s between two looks at a recorder's threads


# Consecutive idle looks before a recorder of a stream that stands still is stopped: the
# node's other messages of its last tick (published after ~/reference) are in too.
STOP_LOOKS = 10


class Recording:
    """``python -m lift_kinematics.cli record OUTPUT ...`` as a subprocess.

    ``driver``: a Lift or CarClient of the recorded node, or None. If it has a clock (a
    RecordedClock), the clock ticks on, a step each PACE_S of wall time, while the recorder's
    lines are waited for (a node under sim time publishes only as its clock runs), waits for the
    recorder as it runs, and the recorder is stopped once it has taken all the node published.
    """

    def __init__(self, output, *options, driver=None, command_prefix=()):
        """Start the recorder of ``output`` (``command_prefix``: e.g. a host's, see hosts.py)."""
        self.output = output
        self._clock = None  # the RecordedClock of the node, once known
        self.driver = driver
        self._signalled = False
        self.lines = []
        self._changed = threading.Condition()
        self.started = time.monotonic()
        self.process = subprocess.Popen(
            [*command_prefix, sys.executable, '-m', 'lift_kinematics.cli', 'record',
             str(output), *options],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            stdin=subprocess.DEVNULL)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    @property
    def driver(self):
        """The Lift or CarClient of the recorded node (None: waits only)."""
        return self._driver

    @driver.setter
    def driver(self, driver):
        self._driver = driver
        clock = getattr(driver, 'clock', None)
        if clock is not None and self not in clock.recordings:
            clock.recordings.append(self)
            self._clock = clock

    def _read(self):
        for line in self.process.stdout:
            with self._changed:
                self.lines.append(line.rstrip('\n'))
                self._changed.notify_all()

    def _ticking(self):
        return self.driver is not None and self.driver.clock is not None

    def wait_line(self, start, count=1):
        """Wait until the recorder has printed ``count`` lines that start with ``start``."""
        def seen():
            return sum(line.startswith(start) for line in self.lines) >= count
        deadline = time.monotonic() + TIMEOUT
        while True:
            with self._changed:
                found = self._changed.wait_for(seen, PACE_S if self._ticking() else TIMEOUT)
            if found or not self._ticking() or time.monotonic() > deadline:
                break
            self.driver.advance(self.driver.clock.step_ns / NS)  # one tick
        assert found, f'no line {start!r} from the recorder:\n' + self.output_text()

    def wait_ready(self):
        """Wait for ``record: ready``; return the seconds since the recorder was started.

        Ready: both streams coming in, the node's other publishers matched (recorder.py).
        The wait covers the interpreter's start and DDS discovery, on a loaded machine:
        TIMEOUT only stops a hung test (measured: see the [measure] lines).
        """
        self.wait_line('record: ready')
        return time.monotonic() - self.started

    def wait_streams(self, lift, outputs=True):
        """Wait until every stream of ``lift``'s node is recorded, then REST_BEFORE set-points.

        ``record: ready`` waits only for the set-point streams (an output may be switched
        off); a test whose node has them on (``outputs``) waits for their first messages
        here. Then the recorder has added the node's streams to the bag.
        """
        for kind in OUTPUT_STREAMS if outputs else ():
            self.wait_line(f'record: first message on {lift.process.topic(kind)}')
        lift.wait_set_points(REST_BEFORE)

    def idle(self):
        """Return True if every thread of the recorder sleeps (``S`` in /proc/PID/task).

        Then it has taken every message that reached it and waits for more (a thread that
        runs or waits for a core is ``R``).
        """
        for stat in pathlib.Path(f'/proc/{self.process.pid}/task').glob('*/stat'):
            try:
                state = stat.read_text().rsplit(')', 1)[1].split()[0]
            except (OSError, IndexError):  # the thread ended meanwhile
                continue
            if state != 'S':
                return False
        return True

    def wait_idle(self, looks=1):
        """Wait until the recorder is idle in ``looks`` consecutive looks, IDLE_LOOK_S apart."""
        deadline = time.monotonic() + TIMEOUT
        seen = 0
        while True:
            seen = seen + 1 if self.idle() else 0
            if seen >= looks:
                return
            assert time.monotonic() < deadline, 'the recorder never went idle:\n' + (
                self.output_text())
            time.sleep(IDLE_LOOK_S)

    def send(self, sig):
        """Send ``sig`` to the recorder, once (a second SIGTERM would end its shutdown).

        Under sim time the clock stands still meanwhile: first the recorder is let take all
        the node has published (STOP_LOOKS idle looks).
        """
        if self._clock is not None:
            self._clock.recordings.remove(self)
            self._clock = None
            self.wait_idle(STOP_LOOKS)
        if not self._signalled and self.process.poll() is None:
            self.process.send_signal(sig)
            self._signalled = True

    def stop(self, sig=signal.SIGINT):
        """Stop with ``sig`` (if not sent yet); return the exit code once the bag is closed."""
        self.send(sig)
        try:
            self.process.wait(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self._reader.join(TIMEOUT)
        return self.process.returncode

    def output_text(self):
        return '\n'.join(self.lines)


@functools.lru_cache(maxsize=None)
def _decoded(path, version):
    """Return (connections, typestore, [(connection, log_ns, raw, message)]) of a bag.

    Decoded with rosbags' AnyReader once per ``version`` of the bag's files (their names,
    sizes and modification times): the recorded bags are read by many tests. Callers must
    not change what it returns (dataclasses.replace makes changed copies).
    """
    with AnyReader([path]) as reader:  # which empties both when it closes
        return list(reader.connections), reader.typestore, [
            (c, log_ns, raw, reader.deserialize(raw, c.msgtype))
            for c, log_ns, raw in reader.messages()]


def _contents(path):
    """Return :func:`_decoded` of the bag at ``path`` as its files are now."""
    path = pathlib.Path(path)
    version = tuple((p.name, p.stat().st_size, p.stat().st_mtime_ns)
                    for p in sorted(path.iterdir()))
    return _decoded(path, version)


def read_bag(path):
    """Return {topic: [(log_ns, message)]} of a bag, decoded with rosbags' AnyReader.

    The messages are shared with other callers (see :func:`_decoded`): read them only.
    """
    out = {}
    for connection, log_ns, _, message in _contents(path)[2]:
        out.setdefault(connection.topic, []).append((log_ns, message))
    return out


def copy_bag(src, dst, transform=None, storage='mcap', rename=None, extra=()):
    """Copy bag ``src`` to ``dst`` through rosbags, changing messages on the way.

    A message the transform returns unchanged (the same object) is copied as its bytes.

    :param transform: f(topic, index on topic, message) -> message, or None to drop it
    :param rename: f(topic) -> topic of the copy
    :param extra: (topic, msgtype, log_ns, message) to add, typed from the default typestore
    """
    sources, typestore, messages = _contents(src)
    with Writer(dst, version=9, storage_plugin=StoragePlugin[storage.upper()]) as writer:
        connections = {}
        for c in sources:
            connections[c.id] = writer.add_connection(
                (rename or str)(c.topic), c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
                offered_qos_profiles=c.ext.offered_qos_profiles)
        counts = {}
        for c, log_ns, raw, message in messages:
            index = counts[c.topic] = counts.get(c.topic, -1) + 1
            changed = message if transform is None else transform(c.topic, index, message)
            if changed is not None:
                writer.write(connections[c.id], log_ns, raw if changed is message
                             else typestore.serialize_cdr(changed, c.msgtype))
        store = bag_types.installed_typestore()
        added = {}
        for topic, msgtype, log_ns, message in extra:
            if topic not in added:
                added[topic] = writer.add_connection(topic, msgtype, typestore=store)
            writer.write(added[topic], log_ns, store.serialize_cdr(message, msgtype))
    return dst


# Ticks of a RecordedClock between two looks at its recorders: a recorder falls no further
# behind than that, well within the depth of its subscriptions (100) and of DDS's queues.
GATE_TICKS = 10
# Least wall time between two ticks of a RecordedClock (s): 250 ticks a second at most. Run
# as fast as the node keeps up (~1.5 ms a tick), the topics' messages of neighbouring ticks
# reach the recorder in bursts whose order by log time check-bag's pairing of the velocity
# topics cannot rely on (a changed ~/velocity_command value was once excused as "not
# paired"); 4 ms is still 2.5 times real time.
TICK_WALL_S = 0.004


class RecordedClock(SimClock):
    """A SimClock that runs no faster than the recorders of its node take what it publishes.

    It ticks in lockstep with the node's stream (SimClock), and every GATE_TICKS ticks it
    waits, too, until each recorder in ``recordings`` is idle (:meth:`Recording.idle`): a
    recorder is not in the lockstep (it answers nothing), and one outrun by the stream for
    long (a loaded machine) loses messages once its queues are full.
    """

    def __init__(self, probe, topic, step_ns=SimClock.STEP_NS):
        """Create the clock; ``step_ns``: its step, one tick of the node's timer (ns)."""
        super().__init__(probe, step_ns, topic, tick_wall_s=TICK_WALL_S)
        self.recordings = []

    def tick(self, t_ns):
        """Publish /clock = ``t_ns``, once the recorders have kept up (every GATE_TICKS)."""
        if len(self.published) % GATE_TICKS == 0:
            for recording in self.recordings:
                recording.wait_idle()
        super().tick(t_ns)


def record_door_cycle(lift, path, storage):
    """Record a goal to floor 1 that opens the door there, then a goal back to G (it closes)."""
    recording = Recording(path, '--storage', storage)
    try:
        recording.wait_ready()
        recording.wait_streams(lift)
        for floor, open_door in (('1', True), ('G', False)):
            result = go_to_floor(lift.probe, lift.process, floor, open_door=open_door)
            assert result.success and result.floor == floor, result.message
        lift.wait_set_points(5)
    finally:
        assert recording.stop() == 0, recording.output_text()
    return recording.output_text()
