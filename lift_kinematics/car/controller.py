"""The car's controller: the car's rules made thread-safe, on one clock, saying what changed.

ROS-free: :class:`CarController` holds a :class:`~lift_kinematics.car.rules.Car` and the policy
around it that is not a message (the node, :mod:`lift_kinematics.ros.node`, turns messages
into its calls and its typed results and events into messages); tests drive it in process
with a clock of their own. It holds

- the lock: services, goals and the stream call it from several threads; every call of the
  car is made under it;
- the clock: every instant is read, under the lock, from the clock it is given (the node
  clock, so sim time too): a clock that does not run yet (time 0: sim time before the first
  ``/clock``) refuses journeys and goals, and a clock that went back (a simulator reset)
  re-homes the car (:meth:`Car.clock_went_back`);
- the stream tick (:meth:`tick`): the reference now, the car state on a change and at
  least every CAR_STATE_PERIOD_NS, and one car state at each door transition, stamped with
  its exact instant; a goal's motion that waited for the door is announced at the first
  tick after the door closed, stamped with that instant, before its first set-point;
- journeys (:meth:`plan_journey`): planned, the sample count capped, started, sampled;
- goals: accepted, canceled, followed with feedback paced by the clock, ended with their
  outcome (:meth:`follow_goal`); a canceled goal ends CANCELED only once the caller's
  action layer has confirmed the cancel;
- the stop (:meth:`stop`), which falls back to other limits if its plan fails;
- the settings the node's parameters give (:meth:`set_parameters`): each checked against
  its row of the parameters' table (:mod:`lift_kinematics.car.parameters`: its rules, and
  whether it waits for the car or the door to rest), applied under the lock;
- with Open-RMF (:class:`~lift_kinematics.car.rmf_adapter.RmfAdapter`), the requests of
  fleets (:meth:`rmf_request`) and the lift's state for them, said within
  CAR_STATE_CHECK_NS of a change and at least every CAR_STATE_PERIOD_NS; while a session
  holds the lift, goals, started journeys and ~/door are refused; a stop in a session holds
  the lift in emergency mode until :meth:`resume`.
- with a :class:`~lift_kinematics.car.measured.MeasuredCar` (measured joint states on), the
  measured car (:meth:`measured`) and the rules of :mod:`lift_kinematics.car.measured`: the
  start-up wait, tracking and timeout faults (the shortest stop, the goal aborted, the fault
  said in the car state, a re-home at the measured car once at rest), levelling, resets.

It tells its :class:`Listener` what to publish, under the lock, so the order of events is the
order on the wire: a motion is announced before its first set-point, and a goal's end is said
in the car state before the goal's result goes out. Each event carries what the listener
needs (the door with a set-point, the lift's name and floors with its state), so a listener
never calls back into the controller.

When the clock stands still (sim time paused) everything on it pauses: the stream, the car
state's period, goal feedback, and goals arriving (the reference does not move). Waits for
shutdown run on the steady clock.
"""

from dataclasses import dataclass
import math
import threading
import time
import traceback
from typing import Any, Callable, Hashable, NamedTuple, Optional

from lift_kinematics.car.announcement import Announcement, announce
from lift_kinematics.car.door import CLOSING, OPENING
from lift_kinematics.car.door_motion import AnyDoor, PanelDoor
from lift_kinematics.car.parameters import PARAMETERS
from lift_kinematics.car.rmf_adapter import LiftStatus, Resumed, RmfAdapter, RmfAnswer
from lift_kinematics.car.rmf_session import Request
from lift_kinematics.car.rules import (
    ABORTED, CANCELED, Car, CarStatus, Estimate, Feedback, GoalStatus, Outcome, Reference,
    Refused, Segment, SUCCEEDED)
from lift_kinematics.car.schema import CAR_MOVES, DOOR_MOVES
from lift_kinematics.plan.floors import Floors
from lift_kinematics.plan.journey import plan_journey, RestJourney
from lift_kinematics.car.measured import (
    clamp, MeasuredCar, Measurement, outside_shaft, SETTING_NAMES, START, Verdict)
from lift_kinematics.car.ratings import (FOUR_JERK_NAMES, limit_values, rated_limits,
                                         RATING_NAMES, resolve_limits)

CLOCK_NOT_RUNNING = ('the node clock is not running (time 0: use_sim_time is true and no '
                     '/clock has arrived yet); the node waits for its clock')
CAR_STATE_PERIOD_NS = 1_000_000_000  # longest gap between two car states said (ns)
# How often the tick works out the car state to see whether it changed (ns): a floor passed
# is said within this (and a tick); the car starting or stopping at that tick; a goal,
# cancel, stop, journey start or re-home at the next tick. Working it out at every tick
# would slow the stream (measured: 77 against 49 Hz with 100,000-sample answers).
CAR_STATE_CHECK_NS = 50_000_000
# A goal's feedback: every FEEDBACK_PERIOD_NS of the clock (20 Hz, twice the 10 Hz promised),
# and never twice within FEEDBACK_GAP_S of wall time (at most 25 Hz: a fast sim clock does not
# flood; shorter than the period, so in real time the clock's 20 Hz holds).
FEEDBACK_PERIOD_NS = 50_000_000
FEEDBACK_GAP_S = 0.04
MEASURED_START = ('start_position cannot be set: measured_joint_states is on (the measured '
                  'car decides where the car is)')


class Listener:
    """What the controller says, each called under its lock; the defaults do nothing."""

    def motion_started(self, segment: Segment, announcement: Announcement) -> None:
        """Say that a motion started: its car segment and its :class:`Announcement`."""

    def reference(self, reference: Reference, now_ns: int, door: AnyDoor) -> None:
        """Say the stream's set-point (a :class:`~lift_kinematics.car.rules.Reference`) then.

        :param now_ns: the instant, ns of the node clock
        :param door: the car's :class:`~lift_kinematics.car.door.Door` or
            :class:`~lift_kinematics.car.door_motion.PanelDoor` (immutable: ask it
            ``state(now_ns)`` and ``fraction(now_ns)`` without the lock)
        """

    def door_motion_started(self, door: PanelDoor, car_position: float) -> None:
        """Say that a power door's motion started, the car at rest at ``car_position`` (m).

        ``door.motion`` is the panels' travel from ``door.start_ns``.
        """

    def car_state(self, status: CarStatus, now_ns: int) -> None:
        """Say the car state (:class:`~lift_kinematics.car.rules.CarStatus`) at ``now_ns``."""

    def lift_state(self, status: LiftStatus, now_ns: int) -> None:
        """Say the lift's state for Open-RMF (a :class:`~.rmf_adapter.LiftStatus`) then."""

    def clock_went_back(self, latest_ns: int, now_ns: int, summary: str) -> None:
        """Say that the clock went back from ``latest_ns`` to ``now_ns`` (summary: the re-home)."""

    def error(self, text: str) -> None:
        """Say an unexpected error the controller recovered from (text with the traceback)."""

    def measured_home(self, position: float, now_ns: int) -> None:
        """Say that the first measurement came: the reference rests at ``position`` (m)."""

    def rehomed(self, position: float, now_ns: int, reason: str) -> None:
        """Say a re-home at the measured car (``position`` m): send a trajectory holding it."""

    def fault(self, text: str, now_ns: int) -> None:
        """Say a fault of the measured car (also in the car state until the next motion)."""


class GoalResult(NamedTuple):
    """How a goal ended (a :class:`~lift_kinematics.car.rules.Outcome`) and where the car was."""

    status: GoalStatus
    message: str
    floor: str  # where the car ended, or the nearest floor
    position: float  # the reference, m
    journey_time: float  # s from the goal's acceptance to its end
    measured_position: float  # the measured car at the end (m), NaN if not measured


@dataclass(frozen=True)
class JourneyPlan:
    """A planned (and perhaps started) journey, sampled."""

    journey: RestJourney  # what plan_journey returned
    period: float  # s between samples
    count: int  # number of samples
    samples: Any  # the Journey's Sample at that period
    journey_id: int  # the motion id it streams as, 0 if not started
    start_ns: int  # its start on the clock (ns), 0 if not started
    start_position: float  # the car's position it starts from (m)


def _count_text(count: int) -> str:
    """Return a sample count exactly, or in e-notation if it has more than 12 digits."""
    return str(count) if count < 10 ** 12 else f'{count:.3e}'


class CarController:
    """A car served from many threads on one clock; see the module docstring.

    :param car: the :class:`~lift_kinematics.car.rules.Car`
    :param clock: returns the clock's now in integer ns (the node clock)
    :param listener: a :class:`Listener`
    :param sample_period: default period of a journey's samples (s, > 0)
    :param max_samples: most samples one plan may hold
    :param wall_clock: the steady clock that caps feedback (s; time.monotonic)
    :param rmf: an :class:`~lift_kinematics.car.rmf_adapter.RmfAdapter` to serve Open-RMF's
        requests with, or None (also :attr:`rmf`)
    :param measured: a :class:`~lift_kinematics.car.measured.MeasuredCar` to follow the measured
        car, or None (measured joint states off: the reference is open-loop)
    :param lock: the :attr:`lock` (a threading.Condition), to share with what must publish in
        order with the listener; a new one if None
    """

    def __init__(self, car: Car, clock: Callable[[], int], listener: Listener,
                 sample_period: float, max_samples: int,
                 wall_clock: Callable[[], float] = time.monotonic,
                 rmf: Optional[RmfAdapter] = None,
                 measured: Optional[MeasuredCar] = None,
                 lock: Optional[threading.Condition] = None,
                 rating_values: Optional[dict[str, float]] = None) -> None:
        """Serve ``car``; nothing is said until the first tick.

        ``rating_values``: the rating parameters as given ({name: value} of RATING_NAMES, a
        four-jerk one 0 for "as max_jerk"), which a change of one of them combines with;
        None: read from the car's ratings.
        """
        self.lock = threading.Condition() if lock is None else lock
        self._car = car
        self._rating_values = dict(rating_values) if rating_values is not None else {
            **limit_values(car.ratings), **{name: getattr(car.ratings, name) or 0.0
                                            for name in FOUR_JERK_NAMES}}
        self._clock = clock
        self._wall = wall_clock
        self._listener = listener
        self.sample_period = sample_period
        self.max_samples = max_samples
        self._latest_ns = 0  # the latest clock time seen (ns)
        self._said_ns: Optional[int] = None  # the clock time of the latest set-point said (ns)
        self._announced: Optional[Segment] = None  # the segment announced last
        # The car state said last (velocity 0, position at rest), and when (ns).
        self._said: tuple[Optional[CarStatus], int] = (None, 0)
        self._state_check_ns = 0  # when the tick next works out the car state (ns)
        self._was_moving = False  # whether the car moved at the last tick
        self._following = 0  # goal loops running
        # Outcomes waiting for their goal's loop: a CANCELED one until the cancel is confirmed,
        # the measured car's (a goal level at once, goals ended while levelling).
        self._held: dict[Hashable, Outcome] = {}
        self._closing = False
        self._tick_failed = False  # the latest tick failed (the car stopped at the first)
        self.rmf = rmf
        self._lift_said: tuple[Optional[LiftStatus], int] = (None, 0)  # said last, when (ns)
        self._measured = measured
        if measured is not None:
            measured.segment_changed(car.segment)
            car.door_waits_level = True  # a goal's door opens once the car is level

    @property
    def floors(self) -> Floors:
        """The car's :class:`~lift_kinematics.plan.floors.Floors`."""
        return self._car.floors

    # ------------------------------------------------------------------ clock
    def _now(self) -> int:
        """Return the clock's now (ns), re-homing the car if it went back (lock held)."""
        now_ns = self._clock()
        if now_ns < self._latest_ns:
            self._said_ns = None
            summary = self._car.clock_went_back(self._latest_ns, now_ns)
            self._listener.clock_went_back(self._latest_ns, now_ns, summary)
            if self._measured is not None:
                self._apply(self._measured.clock_went_back(now_ns, self._car.segment), now_ns)
            self._changed()
        self._latest_ns = now_ns
        return now_ns

    def _changed(self) -> None:
        """After a change of the car: announce a new motion, wake goal loops, re-check state."""
        self._state_check_ns = 0
        self.lock.notify_all()
        self._announce()

    def _announce(self) -> None:
        """Announce the car's motion if it is new."""
        segment = self._car.segment
        if self._measured is not None:
            self._measured.segment_changed(segment)
        if segment is not self._announced and segment.motion is not None:
            self._announced = segment
            self._listener.motion_started(segment, announce(
                segment.motion_id, segment.kind, segment.goal_floor, segment.start_ns,
                segment.motion))

    def _say_door(self, now_ns: int) -> None:
        """Say the car state at each door transition up to ``now_ns``, stamped with its instant.

        The other fields are the car's at ``now_ns`` (said within a tick of the transition).
        """
        transitions = self._car.door_transitions(now_ns)
        if not transitions:
            return
        status = self._status(now_ns)
        door = self._car.door
        for transition in transitions:
            panel = getattr(transition, 'panel', None)  # a power door's (PanelTransition)
            said = status._replace(door=transition.state) if panel is None else \
                status._replace(door=transition.state, door_position=panel.position,
                                door_velocity=panel.velocity,
                                door_acceleration=panel.acceleration)
            self._listener.car_state(said, transition.instant_ns)
            if isinstance(door, PanelDoor) and transition.state in (OPENING, CLOSING) and \
                    transition.instant_ns == door.start_ns and door.motion is not None:
                self._listener.door_motion_started(door, self._car.reference(now_ns).position)
        self._said = (self._said_form(status), now_ns)
        self._say_lift(now_ns)  # at this tick too: the next check is CAR_STATE_CHECK_NS on
        self._state_check_ns = now_ns + CAR_STATE_CHECK_NS
        self.lock.notify_all()  # a goal may wait for its door

    def _status(self, now_ns: int) -> CarStatus:
        """Return the car's CarStatus at ``now_ns``, the measured car's fault in it."""
        status = self._car.status(now_ns)
        if self._measured is None:
            return status
        return status._replace(fault=self._measured.fault or self._car.lock_wait(now_ns))

    @staticmethod
    def _said_form(status: CarStatus) -> CarStatus:
        """Return what a car state's change is judged by: velocity 0, position only at rest."""
        return status._replace(velocity=0.0,
                               position=status.position if not status.direction else 0.0)

    def _say_state(self, now_ns: int) -> None:
        """Say the car state if it changed, or if the last was said CAR_STATE_PERIOD_NS ago.

        A change is one of a floor, the motion state, or the position at rest (a re-home).
        """
        self._say_door(now_ns)
        status = self._status(now_ns)
        said = self._said_form(status)
        last, last_ns = self._said
        if said == last and 0 <= now_ns - last_ns < CAR_STATE_PERIOD_NS:
            return
        self._said = (said, now_ns)
        self._listener.car_state(status, now_ns)

    def _say_lift(self, now_ns: int, force: bool = False) -> None:
        """Say the lift's state for RMF if it changed or CAR_STATE_PERIOD_NS passed."""
        if self.rmf is None:
            return
        lift = self.rmf.status(self._car, now_ns)
        last, last_ns = self._lift_said
        if lift == last and 0 <= now_ns - last_ns < CAR_STATE_PERIOD_NS and not force:
            return
        self._lift_said = (lift, now_ns)
        self._listener.lift_state(lift, now_ns)

    # ------------------------------------------------------------------ stream
    def tick(self) -> None:
        """Say the reference at the clock's now, and the car state when it is due.

        A tick at the instant of the latest set-point says nothing: under sim time the
        stream's timer can fire twice at one /clock time (seen: a set-point stamped 0.9 s
        twice, 2 ms apart, with lift_sim_node at real time). The first tick that fails
        unexpectedly after one that did not stops the car (:meth:`stop`, with its fall-back;
        the stop is said to :meth:`Listener.error`); the error propagates, for the caller to
        say.
        """
        with self.lock:
            try:
                self._tick()
            except Exception:  # noqa: B902 - the car stopped, then raised again
                if not self._tick_failed:
                    self._tick_failed = True
                    self._stop_after_failure(self._latest_ns)
                raise
            self._tick_failed = False

    def _tick(self) -> None:
        """Do :meth:`tick`'s work (lock held)."""
        now_ns = self._now()
        if now_ns == 0 or self._closing or now_ns == self._said_ns:
            return  # the clock does not run yet (nothing to stamp), or this instant is said
        m = self._measured
        if m is not None:
            if m.waiting is not START:
                self._supervise(m, now_ns, measurement=False)
            if m.waiting:
                return  # no measured car yet: nothing to rest at
        reference = self._car.reference(now_ns)
        self._announce()  # a motion that waited for its door starts
        self._say_door(now_ns)
        self._listener.reference(reference, now_ns, self._car.door)
        self._said_ns = now_ns
        moving = self._car.moving(now_ns)
        if moving != self._was_moving:  # the car starts or stops: say it at this tick
            self._state_check_ns, self._was_moving = 0, moving
        if self._following:
            self.lock.notify_all()  # goal loops pace their feedback by the clock
        if now_ns >= self._state_check_ns:
            self._say_state(now_ns)
            self._say_lift(now_ns)
            self._state_check_ns = now_ns + CAR_STATE_CHECK_NS
        elif now_ns - self._lift_said[1] >= CAR_STATE_PERIOD_NS:
            self._say_lift(now_ns)  # due off the check's grid (a change moved the grid)

    # ------------------------------------------------------------------ journeys
    def plan_journey(self, distance: float, max_velocity: float = 0.0,
                     max_acceleration: float = 0.0, max_jerk: float = 0.0,
                     sample_period: float = 0.0, start: bool = False,
                     **four_jerks: float) -> JourneyPlan:
        """Plan a journey of ``distance`` m, sample it, and with ``start`` begin streaming it.

        Limits of 0 mean the car's ratings (``four_jerks``: jerk_start .. max_deceleration, as
        :func:`~lift_kinematics.car.ratings.resolve_limits` takes them); a ``sample_period``
        of 0 the default one. The
        journey is checked against the shaft from the car's position now (plan-only too).
        Planning and sampling run outside the lock; a start checks the ratings again under
        it (:meth:`Car.start_journey`), as one may have been lowered meanwhile.

        :raises ValueError: for a bad value (naming field and value), a limit above a rating,
            too many samples, a journey that would leave the shaft, a start while the car
            moves or before the clock runs, a start above a rating lowered while the journey
            was planned (:class:`Refused`, a ValueError)
        """
        with self.lock:
            ratings = self._car.ratings
        limits = resolve_limits(ratings, max_velocity, max_acceleration, max_jerk, **four_jerks)
        journey = plan_journey(distance, limits)
        period = sample_period if sample_period != 0.0 else self.sample_period
        count = journey.sample_count(period)
        if count > self.max_samples:
            raise Refused(
                f'sample_period {period!r} s gives {_count_text(count)} samples over the '
                f'{journey.duration:.6g} s journey, more than max_samples ({self.max_samples})')
        with self.lock:
            now_ns = self._now()
            if start:
                refusal = self._refusal(now_ns)
                if refusal:
                    raise Refused(refusal)
                segment = self._car.start_journey(journey, now_ns)
                self._end_levelling(f'preempted by journey {segment.motion_id}', now_ns)
                self._changed()
                journey_id, start_ns = segment.motion_id, segment.start_ns
                start_position = segment.start.position
            else:
                self._car.check_journey(journey, now_ns)
                journey_id, start_ns = 0, 0
                start_position = self._car.reference(now_ns).position
        return JourneyPlan(journey, period, count, journey.sample_uniform(period), journey_id,
                           start_ns, start_position)

    # ------------------------------------------------------------------ goals
    def position(self) -> float:
        """Return the car's reference position now (m): where a journey would start from."""
        with self.lock:
            return self._car.reference(self._now()).position

    def accept_goal(self, token: Hashable, floor: str, max_velocity: float = 0.0,
                    max_acceleration: float = 0.0, max_jerk: float = 0.0,
                    open_door: bool = False, **four_jerks: float) -> Optional[Outcome]:
        """Give goal ``token`` to the car now; return its Outcome if it ended at once, else None.

        Before the clock runs (or, measured, before a measured car, or while an RMF session
        holds the lift) the goal ends at once, aborted (CLOCK_NOT_RUNNING, ...). With
        ``open_door`` the door opens on arrival and the goal succeeds when it is open.
        Measured, a goal to the floor the measured car is level at (within
        levelling_tolerance) while the reference rests (without ``open_door``) is one for the
        floor the car rests at: it preempts, closes the door, and succeeds once it is closed
        (at once if it is).
        """
        with self.lock:
            now_ns = self._now()
            refusal = self._refusal(now_ns)
            outcome: Optional[Outcome]
            if refusal:
                outcome = self._car.refuse_goal(token, refusal, now_ns)
            else:
                limits = dict(max_velocity=max_velocity, max_acceleration=max_acceleration,
                              max_jerk=max_jerk, **four_jerks)
                outcome = self._level_goal(token, floor, now_ns, limits) if not open_door \
                    else self._car.go_to_floor(token, floor, now_ns, open_door=open_door,
                                               **limits)
                if outcome is None or outcome.status == SUCCEEDED:
                    self._end_levelling(f'preempted by a goal to floor {floor!r}', now_ns)
            self._changed()
            return outcome

    def _refusal(self, now_ns: int, held: bool = True) -> str:
        """Return why no motion (nor a door call) may start at ``now_ns`` ('' if one may).

        Without ``held``, a session holding the lift is no reason (its own requests, a read).
        """
        if now_ns == 0:
            return CLOCK_NOT_RUNNING
        if held and self.rmf is not None and self.rmf.held_by():
            return self.rmf.held_by()
        return self._measured.refusal(now_ns) if self._measured is not None else ''

    def _level_goal(self, token: Hashable, floor: str, now_ns: int,
                    limits: dict[str, float]) -> Optional[Outcome]:
        """Give the car goal ``token`` (door closed); return its Outcome if it ended at once.

        Measured, at the floor the measured car is level at, it is served as a goal for
        the floor the car rests at (:meth:`Car.serve_level`: it preempts and closes the
        door); done at once, its outcome is the measured car's (held). Else the car takes it.
        """
        level, = self._level_outcomes([floor], now_ns, limits)
        if level is None:
            # limits holds only limit names (mypy cannot tell them from open_door).
            return self._car.go_to_floor(token, floor, now_ns, **limits)  # type: ignore[arg-type]
        if self._car.serve_level(token, floor, now_ns) is None:
            return None  # it succeeds once the door is closed
        self._car.goal_outcome(token, now_ns)  # the car's: the measured car's is said
        self._held[token] = level
        return level

    def _level_outcomes(self, floors: list[str], now_ns: int,
                        limits: dict[str, float]) -> list[Optional[Outcome]]:
        """Return per floor the SUCCEEDED outcome of a goal the measured car is level for.

        Only at rest, for a known floor and limits the ratings allow (else None: the car
        answers).
        """
        m = self._measured
        if m is None or self._car.moving(now_ns):
            return [None] * len(floors)
        try:
            resolve_limits(self._car.ratings, **limits)
        except ValueError:
            return [None] * len(floors)
        position = self._car.reference(now_ns).position
        return [m.level_at_once(self.floors, floor, position) for floor in floors]

    def estimate(self, floors: list[str], max_velocity: float = 0.0,
                 max_acceleration: float = 0.0,
                 max_jerk: float = 0.0, **four_jerks: float) -> tuple[int, list[Estimate]]:
        """Estimate goals to each of ``floors`` taken now; return (now_ns, [Estimate]).

        Each :class:`~lift_kinematics.car.rules.Estimate` is what :meth:`accept_goal` would do
        with the goal at this instant (:meth:`Car.estimates`, all floors in one call):
        arrival at the end of its motion (measured: at once at a floor the measured car is
        level at, as a goal there succeeds) and the door OPEN when a goal with ``open_door``
        would succeed (measured: the earliest, the car level at arrival). A read: answered
        while an RMF session holds the lift, whose goals are refused then.

        :raises Refused: before the clock runs, or measured, while motions wait for the
            measured car (every goal would be refused alike)
        """
        with self.lock:
            now_ns = self._now()
            refusal = self._refusal(now_ns, held=False)
            if refusal:
                raise Refused(refusal)
            limits = dict(max_velocity=max_velocity, max_acceleration=max_acceleration,
                          max_jerk=max_jerk, **four_jerks)
            estimates = self._car.estimates(floors, now_ns, **limits)
            return now_ns, [estimate._replace(arrival_ns=now_ns) if level and not estimate.error
                            else estimate for estimate, level in zip(
                                estimates, self._level_outcomes(floors, now_ns, limits))]

    def refuse_goal(self, token: Hashable, reason: str) -> Outcome:
        """End goal ``token`` at once, aborted with ``reason``; the car is not disturbed."""
        with self.lock:
            outcome = self._car.refuse_goal(token, reason, self._now())
            self.lock.notify_all()
            return outcome

    def cancel_goal(self, token: Hashable) -> bool:
        """Cancel goal ``token``: the car heads for its next stoppable floor; True if accepted.

        False once the goal has ended. The goal ends CANCELED when the car is there and the
        cancel is confirmed (:meth:`follow_goal`).
        """
        with self.lock:
            accepted = self._car.cancel(token, self._now())
            self._changed()
            return accepted

    def follow_goal(self, token: Hashable, publish_feedback: Callable[[Feedback], None],
                    cancel_confirmed: Callable[[], bool]) -> GoalResult:
        """Wait for goal ``token`` to end, publishing its feedback; return its GoalResult.

        Feedback (:class:`~lift_kinematics.car.rules.Feedback`) goes to ``publish_feedback``,
        outside the lock, every FEEDBACK_PERIOD_NS of the clock but never twice within
        FEEDBACK_GAP_S of wall time. A CANCELED outcome is returned once
        ``cancel_confirmed()`` is true (an action server marks a goal canceling only after
        its cancel callback returned). Before the outcome is returned the car state is said.
        While the controller closes, the goal ends aborted.
        """
        next_ns, next_wall = 0, 0.0
        with self.lock:
            self._following += 1
        try:
            while True:
                confirmed = cancel_confirmed()  # outside the lock: it takes the action's own
                with self.lock:
                    now_ns = self._now()
                    outcome = self._held.pop(token, None) or self._goal_end(token, now_ns)
                    if outcome is not None and outcome.status == CANCELED and not confirmed:
                        self._held[token], outcome = outcome, None
                    if outcome is not None:
                        if now_ns:
                            self._say_state(now_ns)
                        return self._with_measured(outcome)
                    if self._closing:
                        reference = self._car.reference(now_ns)
                        return self._with_measured(Outcome(
                            ABORTED, 'the node is shutting down',
                            self.floors.nearest(reference.position), reference.position,
                            math.nan))
                    wall = self._wall()
                    feedback = None
                    if now_ns >= next_ns and wall >= next_wall and now_ns:
                        feedback = self._car.feedback(now_ns)
                        # On the clock: on the period's grid (the rate holds), unless a
                        # period behind it (the first, a paused clock); on the wall: a cap.
                        next_ns += FEEDBACK_PERIOD_NS
                        if next_ns <= now_ns:
                            next_ns = now_ns + FEEDBACK_PERIOD_NS
                        next_wall = wall + FEEDBACK_GAP_S
                    else:  # woken by the next tick, a change of the car, or the wall cap
                        self.lock.wait(max(next_wall - wall, 0.0) or FEEDBACK_PERIOD_NS * 1e-9)
                if feedback is not None:
                    publish_feedback(feedback)
        finally:
            with self.lock:
                self._following -= 1
                self.lock.notify_all()

    # ------------------------------------------------------------------ the door
    def set_door(self, open_door: bool) -> str:
        """Open (True) or close (False) the door now; return a summary.

        :raises Refused: while the car moves, a goal is active, the car is between floors,
            or the clock does not run yet
        """
        with self.lock:
            now_ns = self._now()
            refusal = self._refusal(now_ns) or (self._not_level(now_ns) if open_door else '')
            if refusal:
                raise Refused(refusal)
            summary = self._car.set_door(open_door, now_ns)
            self._changed()
            return summary

    def _not_level(self, now_ns: int) -> str:
        """Return why the door may not open (the measured car off the floor), or ''.

        Only following a measured car, with the reference at a floor (else the car says).
        """
        if self._measured is None:
            return ''
        floor = self.floors.at(self._car.reference(now_ns).position)
        if not floor:
            return ''
        return self._measured.not_level(floor, self.floors.height(floor))

    # ------------------------------------------------------------------ Open-RMF
    def rmf_request(self, request: Request) -> RmfAnswer:
        """Serve one of Open-RMF's requests (:class:`~lift_kinematics.car.rmf_session.Request`).

        Before the clock runs (or, measured, while motions wait for the measured car) the
        lift does not hear it; else the adapter carries it out
        (:meth:`~lift_kinematics.car.rmf_adapter.RmfAdapter.request`) and a change is said.
        """
        with self.lock:
            now_ns = self._now()
            if self.rmf is None:
                return RmfAnswer(None, 'RMF is off')
            refusal = self._refusal(now_ns, held=False)
            if refusal:
                return RmfAnswer(None, refusal)
            answer = self.rmf.request(self._car, request, now_ns)
            if answer.changed:
                self._changed()
                self._say_lift(now_ns, force=True)
            return answer

    def resume(self) -> Resumed:
        """Leave the emergency mode a stop put a session in; say whether one was in it."""
        with self.lock:
            now_ns = self._now()
            if self.rmf is None:
                return Resumed(False, 'nothing to resume')
            resumed = self.rmf.resume()
            if resumed.resumed:
                self._say_lift(now_ns, force=True)
            return resumed

    # ------------------------------------------------------------------ stop
    def stop(self) -> str:
        """Stop the car by the shortest jerk-limited stop; return a summary of it.

        If the car's stop cannot be planned (an unexpected error, told to the listener), it
        falls back to the current motion's limits, then to the ratings; only if every plan
        fails does the error propagate.
        """
        with self.lock:
            now_ns = self._now()
            summary = self._stop(now_ns)
            self._end_levelling('stopped by ~/stop', now_ns)
            held = self.rmf.stopped() if self.rmf is not None else ''
            if held:
                summary += f'; {held}'
            self._changed()
            self._say_lift(now_ns, force=True)
            return summary

    def _stop(self, now_ns: int) -> str:
        """Stop the car (lock held), falling back if the plan fails; return a summary."""
        try:
            return self._car.stop(now_ns)
        except Exception as error:  # noqa: B902 - a stop must stop the car even then
            return self._fallback_stop(now_ns, error)

    def _stop_after_failure(self, now_ns: int) -> None:
        """Stop the car after a failed tick (lock held); a stop that fails too is said."""
        try:
            self._listener.error(f'a tick failed: the car stopped: {self._stop(now_ns)}')
        except Exception:  # noqa: B902 - said; the tick's own error propagates
            self._listener.error(f'the stop after the failed tick failed too:\n'
                                 f'{traceback.format_exc()}')

    def _fallback_stop(self, now_ns: int, error: Exception) -> str:
        """Stop under the motion's limits, else the ratings, after ``error``; return a summary."""
        self._listener.error(f'stop failed, falling back:\n{traceback.format_exc()}')
        for limits in (self._car.segment.limits, self._car.ratings):
            if limits is None:
                continue
            try:
                return self._car.stop(now_ns, limits)
            except Exception:  # noqa: B902 - try the next limits
                self._listener.error(f'fallback stop under {limits} failed:\n'
                                     f'{traceback.format_exc()}')
        raise error

    # ------------------------------------------------------------------ the measured car
    def measured(self, position: float, velocity: float, stamp_ns: int,
                 door: Optional[dict[str, float]] = None) -> None:
        """Take a measurement of the car: ``position`` m, ``velocity`` m/s at ``stamp_ns``.

        ``door``: the measured door panels in it ({joint: travel m}), given to the car's
        door lock (:mod:`lift_kinematics.car.door_lock`) if it has one.

        Ignored while the clock does not run. A ``stamp_ns`` of 0 (unstamped) is taken as
        now. The measured car (:class:`~lift_kinematics.car.measured.MeasuredCar`) decides:
        the first re-homes the reference exactly there (one outside the shaft is a fault
        said once, and the wait goes on: :func:`~lift_kinematics.car.measured.outside_shaft`);
        a stamp back by more than measurement_timeout is a simulator reset (the goal ends, the
        reference re-homes at it), one back by less is dropped; others are judged
        against the reference at their stamp (a tracking fault: see the module docstring of
        :mod:`lift_kinematics.car.measured`).

        :raises ValueError: if there is no measured car to follow (measured off), or
            ``position`` is not finite
        """
        m = self._measured
        if m is None:
            raise ValueError('measured joint states are off: there is no measured car')
        if not math.isfinite(position):
            raise ValueError(f'measured position must be finite, got {position!r}')
        with self.lock:
            now_ns = self._now()
            if now_ns == 0 or self._closing:
                return
            lock = self._car.door_lock
            if lock is not None:
                before = lock.locked_since_ns
                self._car.take_door_lock(door or {}, now_ns)
                if lock.locked_since_ns != before:
                    self._state_check_ns = 0  # the car state says the wait, or its end
            if m.waiting is START:
                outside = outside_shaft(self.floors, position, m.settings.levelling_tolerance)
                if outside:
                    if m.outside(outside):
                        self._listener.fault(outside, now_ns)
                    return
            verdict = m.take(Measurement(position, velocity, stamp_ns or now_ns), now_ns,
                             self._car.segment)
            self.lock.notify_all()  # goals levelling
            if verdict is not None:
                self._apply(verdict, now_ns)
            elif m.waiting is None:
                self._supervise(m, now_ns, measurement=True)

    def _supervise(self, m: MeasuredCar, now_ns: int, measurement: bool) -> None:
        """Apply the measured car's rules at a ``measurement`` or a tick, in their order.

        A fault's stop that rests re-homes; the measurement is judged (at a tick: whether
        measurements timed out); a goal's door waiting at its floor opens once the car is
        level there.
        """
        self._apply(m.rested(self._car.moving(now_ns), now_ns), now_ns)
        moving = self._car.moving(now_ns)
        self._apply(m.tracking(moving, now_ns) if measurement else m.timeout(moving, now_ns),
                    now_ns)
        waiting = self._car.door_to_level(now_ns)
        if waiting is not None:
            floor, since_ns = waiting
            self._apply(m.level_door(floor, self.floors.height(floor), since_ns, now_ns),
                        now_ns)

    def _apply(self, verdict: Optional[Verdict], now_ns: int) -> None:
        """Carry out the measured car's ``verdict`` (see :class:`Verdict`) at ``now_ns``."""
        if verdict is None:
            return
        if verdict.fault:
            self._listener.fault(verdict.fault, now_ns)
            if self.rmf is not None:
                self.rmf.stopped()  # in a session: MODE_EMERGENCY until ~/resume
        self._held.update(verdict.aborted)
        if verdict.stop:
            self._car.abort_goal(now_ns, verdict.fault)
            self._stop(now_ns)
        rehome = verdict.rehome
        if rehome is not None:
            position = clamp(self.floors, rehome.position)
            self._car.rest_at(position, now_ns, rehome.reason)
            if rehome.first:
                self._listener.measured_home(position, now_ns)
            else:
                self._listener.rehomed(position, now_ns, rehome.reason)
        if verdict.open_door:
            self._car.open_goal_door(now_ns)
        self._changed()

    def _end_levelling(self, message: str, now_ns: int) -> None:
        """End the goals waiting to be level, aborted with ``message``."""
        if self._measured is not None:
            self._held.update(self._measured.end_levelling(message, now_ns))

    def _goal_end(self, token: Hashable, now_ns: int) -> Optional[Outcome]:
        """Return goal ``token``'s Outcome once it ended (measured: and once level), else None."""
        outcome = self._car.goal_outcome(token, now_ns)
        m = self._measured
        if m is None:
            return outcome
        outcome, verdict = m.goal_end(token, outcome, self.floors, self._car.moving(now_ns),
                                      now_ns)
        self._apply(verdict, now_ns)
        return outcome

    def _with_measured(self, outcome: Outcome) -> GoalResult:
        """Return the :class:`GoalResult` of ``outcome``: the latest measured position too."""
        return GoalResult(*outcome, math.nan if self._measured is None
                          else self._measured.position)

    # ------------------------------------------------------------------ settings
    def set_parameters(self, changes: dict[str, Any]) -> str:
        """Check ``changes`` ({name: value}) and apply them all, or none; return '' or why not.

        Each is checked against its row of the table (its rules, then the car's state its
        ``refused_while`` names). Ratings (the limit names), ``sample_period`` and
        ``max_samples`` apply to the next motion planned; ``start_position`` re-homes the
        car at rest; the door times apply to the door's next move; ``frame_id`` and
        ``joint_name`` are only checked (refused while the car moves). Names not in the
        table pass.
        """
        with self.lock:
            now_ns = self._now()
            for name, value in changes.items():
                reason = self._setting_refusal(name, value, now_ns)
                if reason:
                    return reason
            ratings = self._car.ratings
            given = {name: changes.get(name, self._rating_values[name]) for name in RATING_NAMES}
            if any(name in changes for name in RATING_NAMES):
                try:
                    ratings = rated_limits(given)
                except ValueError as error:
                    return str(error)
            if 'door_open_time' in changes or 'door_close_time' in changes:
                door = self._car.door
                if isinstance(door, PanelDoor):  # nothing to apply: the times are the motion's
                    try:
                        door.drive.check_times(changes.get('door_open_time', door.open_time),
                                               changes.get('door_close_time', door.close_time),
                                               (None, None))
                    except ValueError as error:
                        return str(error)
                self._car.set_door_times(changes.get('door_open_time', door.open_time),
                                         changes.get('door_close_time', door.close_time), now_ns)
            if 'start_position' in changes:
                self._car.rehome(changes['start_position'], now_ns)
                self._changed()
            self._car.ratings, self._rating_values = ratings, given
            self.sample_period = changes.get('sample_period', self.sample_period)
            self.max_samples = changes.get('max_samples', self.max_samples)
            if self._measured is not None:
                for name in SETTING_NAMES:
                    if name in changes:
                        setattr(self._measured.settings, name, changes[name])
            return ''

    def _setting_refusal(self, name, value, now_ns):
        """Return why setting ``name`` to ``value`` is refused now (its row, the car), or ''."""
        spec = PARAMETERS.get(name)
        if spec is None:
            return ''
        reason = spec.refusal(name, value)
        if reason or not spec.refused_while:
            return reason
        if name == 'start_position' and self._measured is not None:
            return MEASURED_START
        try:
            if name == 'start_position':
                self._car.check_rehome(value, now_ns)
            elif spec.refused_while == CAR_MOVES:
                self._car.check_at_rest(now_ns)
            elif spec.refused_while == DOOR_MOVES:
                self._car.check_door_resting(now_ns)
        except Refused as error:
            return f'{name} cannot change now: {error}'
        return ''

    # ------------------------------------------------------------------ shutdown
    def close(self, timeout_s: float = 2.0) -> None:
        """End every goal being followed (aborted) and wait up to ``timeout_s`` (steady clock)."""
        with self.lock:
            self._closing = True
            self.lock.notify_all()
            self.lock.wait_for(lambda: self._following == 0, timeout=timeout_s)
