"""Open-RMF's lift protocol, the lift's side: who holds the lift and what it serves (no ROS).

A fleet adapter asks for the lift with LiftRequests (``rmf_lift_msgs``) and waits on the
lift's LiftStates; the protocol (from RMF's sources, see the project's notes) is:

- a request names the lift, a session (``"<fleet>/<robot>"``), a request type
  (REQUEST_AGV_MODE or REQUEST_HUMAN_MODE to use the lift, REQUEST_END_SESSION to release
  it), a destination floor and a door state (DOOR_OPEN: open the door there);
- the adapter re-sends its request every second and on every LiftState, so a request equal
  to the one being served changes nothing;
- the first session to ask while the lift is free holds it until it ends its session; the
  requests of others are not served meanwhile (they keep re-sending and the first after the
  release wins); END_SESSION from anyone but the holder (Jazzy's supervisor sends it with
  session '' on every LiftState while the lift is free) changes nothing;
- a stop during a session is a safety action that the next re-send must not undo: the lift
  reports MODE_EMERGENCY and serves nothing until an operator resumes it or the holder ends
  its session; after a resume the holder's re-sent request is served again, from where the
  car stands.

:class:`LiftSession` keeps that state and says, for each request, what the car is to do
(:class:`Decision`); the controller carries it out. The codes are RMF's message constants.
"""

from enum import StrEnum
from typing import Iterable, NamedTuple, Optional

# rmf_lift_msgs constants (LiftRequest / LiftState), as RMF defines them.
REQUEST_END_SESSION, REQUEST_AGV_MODE, REQUEST_HUMAN_MODE = 0, 1, 2
DOOR_CLOSED, DOOR_MOVING, DOOR_OPEN = 0, 1, 2
MODE_HUMAN, MODE_AGV, MODE_EMERGENCY = 1, 2, 5
AVAILABLE_MODES = (MODE_HUMAN, MODE_AGV)
_MODE_OF = {REQUEST_AGV_MODE: MODE_AGV, REQUEST_HUMAN_MODE: MODE_HUMAN}


class Action(StrEnum):
    """What a request asks of the car (Decision.action)."""

    IGNORE = 'ignore'  # nothing changes
    SERVE = 'serve'  # take the car to ``floor``; open the door there if ``open_door``
    RELEASE = 'release'  # the session ended: close the door


# The actions as names of this module too (as socket's AF_INET is AddressFamily.AF_INET).
IGNORE, SERVE, RELEASE = Action


class Request(NamedTuple):
    """The fields of a LiftRequest that the lift acts on."""

    lift_name: str
    session_id: str
    request_type: int
    destination_floor: str
    door_state: int


class Decision(NamedTuple):
    """What to do about one request: ``action`` (IGNORE, SERVE, RELEASE) and why."""

    action: Action
    floor: str = ''
    open_door: bool = False
    reason: str = ''  # for the log; '' for the re-sends that are expected
    log: bool = False  # say ``reason`` although nothing changes (once per session and floor)

    @property
    def logged(self) -> bool:
        """Whether the log says ``reason``: a request that changes something, or ``log``."""
        return self.log or self.action is not IGNORE


class LiftSession:
    """The session state of lift ``lift_name`` serving floors ``floor_names``."""

    def __init__(self, lift_name: str, floor_names: Iterable[str]) -> None:
        """Start free, in human mode, serving nothing."""
        self.lift_name = lift_name
        self._floors = frozenset(floor_names)
        self.holder = ''  # the session granted the lift, '' when free
        self._mode = MODE_HUMAN  # the holder's mode
        self.emergency = False  # stopped during a session, until resumed or released
        self._served: Optional[Request] = None  # the request being served
        self._unknown_logged: set[tuple[str, str]] = set()  # (session, floor) said once

    @property
    def mode(self) -> int:
        """The current mode: MODE_EMERGENCY after a stop in a session, else the holder's."""
        if self.emergency:
            return MODE_EMERGENCY
        return self._mode if self.holder else MODE_HUMAN

    @property
    def destination_floor(self) -> str:
        """The floor the session sends the car to, '' if none or after a stop (MODE_EMERGENCY)."""
        return self._served.destination_floor if self._served and not self.emergency else ''

    def request(self, request: Request) -> Decision:
        """Return the :class:`Decision` for ``request`` (a :class:`Request`) and update."""
        if request.lift_name != self.lift_name:
            return Decision(IGNORE)
        if request.request_type == REQUEST_END_SESSION:
            if not self.holder or request.session_id != self.holder:
                return Decision(IGNORE)
            ended = self.holder
            self.holder, self._served, self.emergency = '', None, False
            self._unknown_logged = {key for key in self._unknown_logged if key[0] != ended}
            return Decision(RELEASE, reason=f'session {ended!r} ended')
        if request.request_type not in _MODE_OF:
            return self._once(request, f'request type {request.request_type} unknown')
        if self.holder and request.session_id != self.holder:
            return Decision(IGNORE, reason=f'held by session {self.holder!r}')
        if request.destination_floor not in self._floors:
            return self._once(request, f'unknown floor {request.destination_floor!r}')
        if self.emergency:
            return Decision(IGNORE, reason=f'stopped in session {self.holder!r}: waiting for '
                            '~/resume or the end of the session')
        if request == self._served:
            return Decision(IGNORE)
        self.holder, self._mode, self._served = (
            request.session_id, _MODE_OF[request.request_type], request)
        return Decision(SERVE, request.destination_floor, request.door_state == DOOR_OPEN,
                        f'session {request.session_id!r}: to floor '
                        f'{request.destination_floor!r}, door '
                        f'{"open" if request.door_state == DOOR_OPEN else "closed"}')

    def _once(self, request: Request, reason: str) -> Decision:
        """Ignore ``request``, saying ``reason`` once per session and floor."""
        key = (request.session_id, request.destination_floor)
        first = key not in self._unknown_logged
        self._unknown_logged.add(key)
        return Decision(IGNORE, reason=f'session {request.session_id!r}: {reason}: ignored',
                        log=first)

    def not_taken(self) -> None:
        """Take that the car did not take, or did not finish, the request being served.

        It counts as served no more: the holder's next request, a re-send too, is served
        (tried) again. The session and its mode are kept.
        """
        self._served = None

    def stopped(self) -> None:
        """Take a stop of the car (~/stop): in a session, serve nothing until resumed."""
        if self.holder:
            self.emergency = True

    def resume(self) -> bool:
        """Leave the emergency mode; the holder's next request is served (even a re-send).

        Return whether the lift was in emergency mode; if it was not, nothing changes (the
        request being served is still served: its re-sends change nothing).
        """
        if not self.emergency:
            return False
        self.emergency, self._served = False, None
        return True
