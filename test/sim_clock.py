"""/clock from the test process, for nodes under ``use_sim_time``."""

from rosgraph_msgs.msg import Clock
from conftest import stamp_ns, START_TIMEOUT_S

NS = 1_000_000_000
# How long one attempt of :meth:`SimClock.start` waits for the node's tick (s, wall time).
TICK_WAIT_S = 3.0


class SimClock:
    """Publishes /clock from the test process; remembers every time it published (ns)."""

    STEP_NS = 10_000_000  # 10 ms of sim time per /clock message: one tick at 100 Hz

    def __init__(self, probe):
        """Create the /clock publisher."""
        self.probe = probe
        self.publisher = probe.node.create_publisher(Clock, '/clock', 10)
        self.published = []

    def tick(self, t_ns):
        """Publish /clock = ``t_ns``."""
        self.published.append(t_ns)
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(t_ns, NS)
        self.publisher.publish(message)

    def run(self, begin_ns, end_ns):
        """Tick from ``begin_ns`` to ``end_ns`` in STEP_NS steps, spinning the probe between."""
        for t_ns in range(begin_ns, end_ns + 1, self.STEP_NS):
            self.tick(t_ns)
            self.probe.spin_for(0.004)

    def start(self, t_ns, stamped, *others, step_ns=STEP_NS):
        """Start the node's clock at ``t_ns`` (ns); return the sim time of its first tick seen.

        A node's timer fires once when its clock first runs, and not again while the clock
        stands still: a set-point sent before DDS matched the test's subscription is lost for
        good. So this waits until /clock and every inbox are matched with the node, publishes
        ``t_ns`` and, if that tick does not arrive within TICK_WAIT_S, moves the clock on by
        ``step_ns`` (ns) and tries again. It returns the clock's time (ns) once ``stamped``
        (an Inbox of stamped messages, e.g. ~/reference) holds a message stamped with it and
        each of ``others`` (Inboxes) has received a message since that time was published.
        """
        inboxes = (stamped, *others)
        if not self.probe.spin_until(lambda: self.publisher.get_subscription_count() > 0 and all(
                inbox.subscription.get_publisher_count() > 0 for inbox in inboxes),
                START_TIMEOUT_S):
            raise AssertionError('the node did not match /clock and the test\'s subscriptions')
        for attempt in range(round(START_TIMEOUT_S / TICK_WAIT_S)):
            now_ns = t_ns + attempt * step_ns
            counts = [len(inbox) for inbox in others]
            self.tick(now_ns)
            if self.probe.spin_until(lambda: any(
                    stamp_ns(m.header.stamp) == now_ns for m in stamped.messages) and all(
                    len(inbox) > count for inbox, count in zip(others, counts)), TICK_WAIT_S):
                return now_ns
        raise AssertionError(f'the node did not publish at /clock = {t_ns} ns and on')

    def close(self):
        """Destroy the publisher."""
        self.probe.node.destroy_publisher(self.publisher)
