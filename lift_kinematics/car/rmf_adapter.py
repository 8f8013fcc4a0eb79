"""Open-RMF's lift adapter on the car's side: the lift's state from the car, requests done.

ROS-free, beside :mod:`lift_kinematics.car.rmf_session` (who holds the lift and what it
serves): :class:`RmfAdapter` says the lift's state in plain values (:class:`LiftStatus`: the
fields of rmf_lift_msgs' LiftState but its stamp) and carries out on the car what the session
decides for each request (:meth:`RmfAdapter.request`). Not thread-safe: the controller
(:class:`lift_kinematics.car.controller.CarController`) calls it under its lock and says its
states when due; the node only converts messages.

The state, as RMF's simulated lifts say it: ``current_floor`` the floor the car rests at, else
the nearest (also while moving); ``door_state`` DOOR_OPEN or DOOR_CLOSED only when the door is,
DOOR_MOVING while it opens or closes; ``destination_floor`` the floor of the request the car
has taken, else the floor of the goal the car serves; ``current_mode`` the session's
(MODE_EMERGENCY after a stop or a measured car's fault in a session). A request counts as
served only once the car has taken it: one the car refused, or whose goal ended other than
succeeded (a fault, a stop, a reset), is tried again at the holder's next request.
"""

from typing import Hashable, NamedTuple, Optional, Sequence

from lift_kinematics.car.door import CLOSED, DoorState, OPEN
from lift_kinematics.car.rmf_session import (
    AVAILABLE_MODES, Decision, DOOR_CLOSED, DOOR_MOVING, DOOR_OPEN, IGNORE, LiftSession,
    RELEASE, Request, SERVE)
from lift_kinematics.car.rules import Car, Direction, Refused, SUCCEEDED

_DOORS: dict[DoorState, int] = {CLOSED: DOOR_CLOSED, OPEN: DOOR_OPEN}  # else DOOR_MOVING
# RMF's MOTION_STOPPED, MOTION_UP, MOTION_DOWN.
_MOTIONS = {Direction.STOPPED: 0, Direction.UP: 1, Direction.DOWN: 2}


class LiftStatus(NamedTuple):
    """What Open-RMF's LiftState says of the lift, but its stamp (``lift_time``)."""

    lift_name: str
    available_floors: tuple[str, ...]  # the building's floors, lowest first
    current_floor: str  # where the car rests, else the nearest floor
    destination_floor: str  # where the session or goal sends the car, '' if none
    door_state: int  # DOOR_CLOSED, DOOR_MOVING (opening or closing), DOOR_OPEN
    motion_state: int  # 0 stopped, 1 up, 2 down (RMF's MOTION_STOPPED, _UP, _DOWN)
    available_modes: tuple[int, ...]  # MODE_HUMAN, MODE_AGV
    current_mode: int  # MODE_HUMAN, MODE_AGV or MODE_EMERGENCY
    session_id: str  # the holder, '' when free


class RmfAnswer(NamedTuple):
    """What became of one of Open-RMF's requests."""

    decision: Optional[Decision]  # the session's, None if the lift could not hear it now
    reason: str  # why the car could not do what the session decided (or not hear it), or ''

    @property
    def changed(self) -> bool:
        """Whether the request changed the lift (its state is said at once)."""
        return self.decision is not None and self.decision.action is not IGNORE


class Resumed(NamedTuple):
    """What ~/resume did."""

    resumed: bool  # whether a session left the emergency mode
    message: str  # what to answer


class RmfAdapter:
    """Lift ``lift_name`` of floors ``floor_names`` (lowest first) for Open-RMF's fleets.

    :ivar session: the :class:`~lift_kinematics.car.rmf_session.LiftSession`
    """

    def __init__(self, lift_name: str, floor_names: Sequence[str]) -> None:
        """Start free, in human mode, serving nothing."""
        self.session = LiftSession(lift_name, floor_names)
        self._floor_names = tuple(floor_names)
        self._goal: Optional[Hashable] = None  # the token of the goal a request gave the car
        self._goals = 0  # the goals requests gave the car: each token is unique

    def held_by(self) -> str:
        """Return why a goal, journey or door call is refused while a session holds, or ''."""
        if not self.session.holder:
            return ''
        return f'the lift is held by RMF session {self.session.holder!r}'

    def status(self, car: Car, now_ns: int) -> LiftStatus:
        """Return the lift's :class:`LiftStatus` at ``now_ns`` (see the module docstring)."""
        if self._goal is not None:  # nobody waits for its outcome: drop it once ended
            outcome = car.goal_outcome(self._goal, now_ns)
            if outcome is not None:
                self._goal = None
                if outcome.status is not SUCCEEDED:  # a fault, a stop, a reset: try again
                    self.session.not_taken()
        status, session = car.status(now_ns), self.session
        return LiftStatus(
            lift_name=session.lift_name, available_floors=self._floor_names,
            current_floor=car.floors.at(status.position) or status.current_floor,
            destination_floor=session.destination_floor or car.goal_floor(),
            door_state=_DOORS.get(status.door, DOOR_MOVING),
            motion_state=_MOTIONS[status.direction], available_modes=AVAILABLE_MODES,
            current_mode=session.mode, session_id=session.holder)

    def request(self, car: Car, request: Request, now_ns: int) -> RmfAnswer:
        """Carry out on ``car`` what the session decides for ``request`` at ``now_ns``.

        A request the session serves sends the car to its floor from its exact state now
        (re-targeting a moving car), the door closed first if needed and opened there if
        asked; the end of the session closes the door (at rest at a floor). The answer's
        reason says why the car could not (the goal refused, the door as it was).
        """
        decision = self.session.request(request)
        reason = ''
        if decision.action is SERVE:
            reason = self._serve(car, request.session_id, decision, now_ns)
        elif decision.action is RELEASE:
            if self._goal is not None:
                car.end_goal(self._goal, now_ns, 'the RMF session ended')
                car.goal_outcome(self._goal, now_ns)
                self._goal = None
            try:
                car.set_door(False, now_ns)
            except Refused as error:
                reason = f'the door stays as it is: {error}'
        return RmfAnswer(decision, reason)

    def _serve(self, car: Car, session_id: str, decision: Decision, now_ns: int) -> str:
        """Give ``car`` the goal ``decision`` asks for; return why it could not, or ''.

        Each goal has a token of its own (two decisions may come at one instant). Nobody
        waits for these goals' outcomes: the one it preempted, and its own if it ended at
        once, are collected here, the rest by :meth:`status`.
        """
        self._goals += 1
        token = ('rmf', session_id, now_ns, self._goals)
        outcome = car.go_to_floor(token, decision.floor, now_ns, open_door=decision.open_door)
        if self._goal is not None and not car.goal_active(self._goal):  # preempted, or ended
            car.goal_outcome(self._goal, now_ns)
            self._goal = None
        if outcome is None:
            self._goal = token
            return ''
        car.goal_outcome(token, now_ns)  # refused (the car keeps its goal) or done at once
        if outcome.status is SUCCEEDED:
            return ''
        self.session.not_taken()  # a re-send tries again
        return outcome.message

    def stopped(self) -> str:
        """Take a stop of the car (~/stop); return what it did to the session, or ''.

        In a session, the lift serves nothing until ~/resume (MODE_EMERGENCY).
        """
        if not self.session.holder:
            return ''
        self.session.stopped()
        return f'RMF session {self.session.holder!r} held until ~/resume'

    def resume(self) -> Resumed:
        """Leave the emergency mode a stop put the session in; say whether it was in it."""
        if not self.session.resume():
            return Resumed(False, 'nothing to resume')
        return Resumed(True, f'RMF session {self.session.holder!r} resumed: its next request '
                       'is served from where the car stands')
