"""The car's controller in process on a hand-set clock: what the controller tests share.

:class:`Setup` builds a :class:`~lift_kinematics.car.controller.CarController` over the
five-floor building and records what it says; :class:`MeasuredSetup` adds a measured car.
"""

import math
import threading
import time

from lift_kinematics import LiftLimits
from lift_kinematics.car.controller import CarController, Listener
from lift_kinematics.car.measured import MeasuredCar, Settings
from lift_kinematics.car.rules import Car
import numpy as np
from support.constants import FIVE_FLOORS, NS

T0 = 100 * NS


TICK_NS = 10_000_000  # a 100 Hz stream


RATINGS = LiftLimits(2.5, 1.0, 2.0)


SETTLE_TIMEOUT_S = 10.0  # wall s: the longest wait for a goal thread to wait again (a hang)


class Recorder(Listener):
    """Records every event as (kind, payload) in order."""

    def __init__(self):
        self.events = []

    def motion_started(self, segment, announcement):
        self.events.append(('motion', announcement))

    def reference(self, reference, now_ns, door):
        self.events.append(('reference', (now_ns, reference)))

    def car_state(self, status, now_ns):
        self.events.append(('state', (now_ns, status)))

    def clock_went_back(self, latest_ns, now_ns, summary):
        self.events.append(('back', (latest_ns, now_ns, summary)))

    def error(self, text):
        self.events.append(('error', text))

    def of(self, kind):
        return [payload for k, payload in self.events if k == kind]


class Setup:
    """A controller, its car, its clock (``now``, ns) and wall clock (``wall``, s).

    Each thread's latest reads of both clocks are kept (``read``), so a goal thread's
    feedback is matched with the instants it was computed at.
    """

    def __init__(self, position=0.0, now=T0, max_samples=1000):
        self.now, self.wall = now, 0.0
        self.read = threading.local()
        self.threads = []
        self.car = Car(FIVE_FLOORS, RATINGS, position)
        self.listener = Recorder()
        self.controller = CarController(self.car, self._clock, self.listener, 0.01,
                                        max_samples, wall_clock=self._wall_clock)

    def _clock(self):
        self.read.now = self.now
        return self.now

    def _wall_clock(self):
        self.read.wall = self.wall
        return self.wall

    def run(self, seconds, wall_per_tick=TICK_NS * 1e-9):
        """Advance both clocks tick by tick for ``seconds`` of the clock, ticking the stream.

        After each tick it waits until a goal thread being followed waits again (or ended),
        so the goal loop sees every tick, as it does beside a real stream.
        """
        for _ in range(round(seconds * NS / TICK_NS)):
            self.now += TICK_NS
            self.wall += wall_per_tick
            self.controller.tick()
            self.settle()

    def settle(self):
        """Wait until the goal threads followed are all waiting on the lock, or ended.

        A thread woken (by a tick, a change of the car, :meth:`wake`) leaves the lock's
        waiters at once; it is back among them only once it has made a pass of its loop on
        the clocks as they were, and published what that pass gave. So what a followed goal
        has not done once this returns, it did not do on these clocks. Fails after
        SETTLE_TIMEOUT_S of wall time (a hung loop), never returns early.
        """
        deadline = time.monotonic() + SETTLE_TIMEOUT_S
        while any(t.is_alive() for t in self.threads):
            with self.controller.lock:
                if len(self.controller.lock._waiters) == sum(t.is_alive() for t in self.threads):
                    return
            assert time.monotonic() < deadline, 'a goal thread did not wait again'
            time.sleep(0.0001)

    def wake(self):
        """Wake the goal threads followed, as a change of the car does, and :meth:`settle`.

        Each has then made one pass of its loop on the clocks as they are now.
        """
        with self.controller.lock:
            self.controller.lock.notify_all()
        self.settle()

    def follow(self, token, confirmed=lambda: True):
        """Follow goal ``token`` in a thread; return (thread, feedbacks, [outcome])."""
        feedbacks, outcome = [], []

        def publish(feedback):  # in the goal thread, right after it was computed
            feedbacks.append((self.read.now, self.read.wall, feedback))

        thread = threading.Thread(target=lambda: outcome.append(
            self.controller.follow_goal(token, publish, confirmed)), daemon=True)
        self.threads.append(thread)
        thread.start()
        self.settle()
        return thread, feedbacks, outcome

    def run_until(self, done, limit_s=60.0, wall_per_tick=TICK_NS * 1e-9):
        """Tick until ``done()``."""
        for _ in range(round(limit_s * NS / TICK_NS)):
            if done():
                return
            self.run(TICK_NS * 1e-9, wall_per_tick)
        raise AssertionError('not done in time')


SETTINGS = {'max_tracking_error': 0.02, 'levelling_tolerance': 0.01, 'levelling_timeout': 1.0,
            'measurement_timeout': 0.5}


TOLERANCE = SETTINGS['levelling_tolerance']


TIMEOUT_NS = round(SETTINGS['levelling_timeout'] * NS)


def beyond(value):
    """Return the float one ulp further from 0 than ``value``."""
    return float(np.nextafter(value, math.copysign(math.inf, value)))


def exact(now_ns, reference):
    """Follow the reference exactly (a follower)."""
    return reference


class MeasuredRecorder(Recorder):
    def measured_home(self, position, now_ns):
        self.events.append(('home', (now_ns, position)))

    def rehomed(self, position, now_ns, reason):
        self.events.append(('rehomed', (now_ns, position, reason)))

    def fault(self, text, now_ns):
        self.events.append(('fault', (now_ns, text)))


class MeasuredSetup(Setup):
    """Setup's controller with a MeasuredCar; ``follower`` measures the car at each tick."""

    def __init__(self, position=0.0, now=T0):
        super().__init__(position, now)
        self.listener = MeasuredRecorder()
        self.measured = MeasuredCar(Settings(**SETTINGS))
        self.controller = CarController(self.car, self._clock, self.listener, 0.01, 1000,
                                        wall_clock=self._wall_clock, measured=self.measured)
        self.follower = None

    def measure(self, position, stamp_ns=None, velocity=0.0):
        """Give the controller a measurement stamped ``stamp_ns`` (default: now)."""
        self.controller.measured(position, velocity, self.now if stamp_ns is None else stamp_ns)

    def reference(self, now_ns=None):
        with self.controller.lock:
            return self.car.reference(self.now if now_ns is None else now_ns)

    def step(self):
        """One tick: the clock on, the stream's tick, the follower's measurement."""
        self.now += TICK_NS
        self.wall += TICK_NS * 1e-9
        self.controller.tick()
        if self.follower is not None:
            self.measure(self.follower(self.now, self.reference().position))
        self.settle()

    def run(self, seconds, wall_per_tick=None):
        for _ in range(round(seconds * NS / TICK_NS)):
            self.step()

    def faults(self):
        return [text for _, text in self.listener.of('fault')]

    def said_fault(self):
        return self.listener.of('state')[-1][1].fault


def started(position=0.0):
    """Return a MeasuredSetup whose measured car came at ``position`` at T0, then one tick."""
    s = MeasuredSetup()
    s.measure(position)
    s.step()
    return s


def door_log(s, since_ns):
    """Return [(stamp ns, door)] of the car states said since ``since_ns`` that changed it."""
    log, last = [], None
    for ns, status in s.listener.of('state'):
        if status.door != last:
            if ns >= since_ns:
                log.append((ns, status.door))
            last = status.door
    return log
