"""/clock from the test process, for nodes under ``use_sim_time``."""

import math
import threading
import time

from lift_kinematics.ros.stream import stream_node_name
from rosgraph_msgs.msg import Clock
from support.load_clients import stamp_ns
from support.nodes import START_TIMEOUT_S
from support.constants import NS

# How long one attempt of :meth:`SimClock.start` waits for the node's tick (s, wall time).
TICK_WAIT_S = 3.0


def stamped_at(inbox, t_ns):
    """Return the latest of ``inbox``'s last 5 messages stamped ``t_ns`` (ns), or None."""
    for message in reversed(inbox.messages[-5:]):
        if stamp_ns(message.header.stamp) == t_ns:
            return message
    return None


class SimClock:
    """Publishes /clock from the test process; remembers every time it published (ns)."""

    STEP_NS = 10_000_000  # 10 ms of sim time per /clock message: one tick at 100 Hz

    def __init__(self, probe, step_ns=STEP_NS, topic='/clock', tick_wall_s=0.0):
        """Create the /clock publisher.

        :param step_ns: sim time per step of the clock (ns): one tick of the node's stream,
            ``1e9 / publish_rate`` (STEP_NS at the config's 100 Hz)
        :param topic: the clock's topic (a node remapped to a clock of its own)
        :param tick_wall_s: least wall time between two ticks (s). In lockstep the node's
            stream can take ~700 ticks a wall second, and then its other threads (goal loops,
            whose feedback is capped at 25 Hz of wall time) and a recorder's delivery hardly
            get a turn.
        """
        self.probe = probe
        self.step_ns = step_ns
        self.publisher = probe.node.create_publisher(Clock, topic, 10)
        self.published = []
        self.tick_wall_s = tick_wall_s
        self._ticked = -math.inf  # when the last tick was published (monotonic s)

    def tick(self, t_ns):
        """Publish /clock = ``t_ns``, no sooner than ``tick_wall_s`` after the tick before."""
        time.sleep(max(0.0, self._ticked + self.tick_wall_s - time.monotonic()))
        self._ticked = time.monotonic()
        self.published.append(t_ns)
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(t_ns, NS)
        self.publisher.publish(message)

    def run(self, begin_ns, end_ns):
        """Tick from ``begin_ns`` to ``end_ns`` in steps, spinning the probe between."""
        for t_ns in range(begin_ns, end_ns + 1, self.step_ns):
            self.tick(t_ns)
            self.probe.spin_for(0.004)

    def wait_stamped(self, stamped, t_ns=None):
        """Spin until ``stamped`` (an Inbox) holds a message stamped ``t_ns`` (ns).

        By default ``t_ns`` is the last time published: the node's tick at it is the last one
        it can publish while the clock stands still, and a reliable topic delivers in order,
        so everything the node published before it has arrived too.
        """
        t_ns = self.published[-1] if t_ns is None else t_ns
        if not self.probe.spin_until(lambda: stamped_at(stamped, t_ns) is not None,
                                     START_TIMEOUT_S):
            raise AssertionError(f'no message stamped {t_ns} ns on '
                                 f'{stamped.subscription.topic_name}')

    def advance_until(self, predicate, stamped, timeout_s=START_TIMEOUT_S):
        """Tick on in steps until ``predicate()`` holds; return the clock's time (ns).

        In lockstep with the node: each tick is published once the node's message of the tick
        before it arrived on ``stamped`` (an Inbox of stamped messages, e.g. ~/reference), so
        ``predicate`` sees the node's state at each instant of its clock, however slow this
        process or the node runs, and the clock runs as fast as both keep up. The clock must
        have been started (:meth:`start`). Fails after ``timeout_s`` s of sim time.
        """
        deadline_ns = self.published[-1] + round(timeout_s * NS)
        while not predicate():
            t_ns = self.published[-1] + self.step_ns
            if t_ns > deadline_ns:
                raise AssertionError(f'not within {timeout_s} s of sim time')
            self.tick(t_ns)
            self.wait_stamped(stamped, t_ns)
        return self.published[-1]

    def advance(self, seconds, stamped):
        """Tick on for ``seconds`` s of sim time in lockstep (see :meth:`advance_until`)."""
        end_ns = self.published[-1] + round(seconds * NS)
        return self.advance_until(lambda: self.published[-1] >= end_ns, stamped,
                                  seconds + self.step_ns / NS)

    def start(self, t_ns, stamped, *others, step_ns=None):
        """Start the node's clock at ``t_ns`` (ns); return the sim time of its first tick seen.

        A node's timer fires once when its clock first runs, and not again while the clock
        stands still: a set-point sent before DDS matched the test's subscription is lost for
        good. So this waits until /clock and every inbox are matched with the node, publishes
        ``t_ns`` and, if that tick does not arrive within TICK_WAIT_S, moves the clock on by
        ``step_ns`` (ns; by default a step of this clock) and tries again. It returns the
        clock's time (ns) once ``stamped`` (an Inbox of stamped messages, e.g. ~/reference)
        holds a message stamped with it and each of ``others`` (Inboxes) has received a
        message since that time was published.

        The node is the one whose private topic ``stamped`` is (``<node>/reference``): its
        own /clock subscription (its stream node's: see lift_kinematics.ros.stream) must show,
        not only another node's (say an earlier test's under sim time, still running), or the
        first tick is lost and TICK_WAIT_S with it.
        """
        inboxes = (stamped, *others)
        node = stamped.subscription.topic_name.rsplit('/', 1)[0]
        namespace, name = node.rsplit('/', 1)
        reader = f'{namespace}/{stream_node_name(name)}'
        if not self.probe.spin_until(lambda: reader in self._clock_subscribers() and all(
                inbox.subscription.get_publisher_count() > 0 for inbox in inboxes),
                START_TIMEOUT_S):
            raise AssertionError(f'{node} did not match /clock and the test\'s subscriptions')
        for attempt in range(round(START_TIMEOUT_S / TICK_WAIT_S)):
            now_ns = t_ns + attempt * (step_ns or self.step_ns)
            counts = [len(inbox) for inbox in others]
            self.tick(now_ns)
            if self.probe.spin_until(lambda: any(
                    stamp_ns(m.header.stamp) == now_ns for m in stamped.messages) and all(
                    len(inbox) > count for inbox, count in zip(others, counts)), TICK_WAIT_S):
                return now_ns
        raise AssertionError(f'the node did not publish at /clock = {t_ns} ns and on')

    def _clock_subscribers(self):
        """Return the full names of the nodes whose clock subscription this clock matched."""
        if self.publisher.get_subscription_count() == 0:
            return set()
        infos = self.probe.node.get_subscriptions_info_by_topic(self.publisher.topic_name)
        return {f'{info.node_namespace.rstrip("/")}/{info.node_name}' for info in infos}

    def close(self):
        """Destroy the publisher."""
        self.probe.node.destroy_publisher(self.publisher)


class RunningClock:
    """/clock run by a thread of its own, ``speed`` times wall time, while a ``with`` lasts.

    For nodes under ``use_sim_time`` whose journeys are not the subject of a test (the docs'
    examples): the node's timers and goals go ``speed`` times faster than real time, and no
    tick is waited for. The clock starts at ``start_ns`` and steps by ``step_ns`` (one tick of
    the node's stream at 100 Hz); each step is published ``step_ns / speed`` of wall time after
    the one before.
    """

    def __init__(self, context, name, speed, start_ns=NS, step_ns=SimClock.STEP_NS,
                 topic='/clock'):
        """Create the clock's node ``name`` in ``context`` (an rclpy Context)."""
        import rclpy
        self.node = rclpy.create_node(name, context=context)
        self.publisher = self.node.create_publisher(Clock, topic, 10)
        self.now_ns = start_ns
        self.step_ns = step_ns
        self.period_s = step_ns / NS / speed
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def __enter__(self):
        """Start the thread; return this clock."""
        self._thread.start()
        return self

    def __exit__(self, *exc_info):
        """Stop the thread, then destroy the node."""
        self._stop.set()
        self._thread.join()
        self.node.destroy_node()

    def _run(self):
        message = Clock()
        next_s = time.monotonic()
        while not self._stop.is_set():
            message.clock.sec, message.clock.nanosec = divmod(self.now_ns, NS)
            self.publisher.publish(message)
            self.now_ns += self.step_ns
            next_s += self.period_s
            self._stop.wait(max(0.0, next_s - time.monotonic()))
