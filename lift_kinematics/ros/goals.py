"""The car's token of each ``~/go_to_floor`` goal, from its goal callback on.

rclpy's ActionServer calls ``goal_callback`` with the goal's request alone (no goal id),
sends the "accepted" response, and only then calls ``handle_accepted_callback`` with the
goal's handle. The node gives the goal to the car in ``goal_callback``, so whatever it
answers after the response (~/door, ~/estimate, a cancel, another goal, ~/car_state) sees
the goal; the car knows the goal by a token made there. The handle's ``request`` is the very
message ``goal_callback`` had, so the token is found by that message's identity from then on
(the cancel and execute callbacks).
"""

import itertools
import threading
from typing import Any, Optional


class GoalTokens:
    """Tokens (int) of the goals the node holds, each kept by its request message."""

    def __init__(self) -> None:
        """Hold no goals."""
        self._numbers = itertools.count(1)
        # id(request) -> (request, token): the request is kept, so its id is not reused.
        self._tokens: dict[int, tuple[Any, int]] = {}
        self._lock = threading.Lock()  # goal callbacks run in several threads

    def new(self, request: Any) -> int:
        """Return a new token for goal ``request`` (a GoToFloor.Goal message), kept for it."""
        with self._lock:
            token = next(self._numbers)
            self._tokens[id(request)] = (request, token)
            return token

    def of(self, request: Any) -> Optional[int]:
        """Return the token of goal ``request``, or None if it has none (none made, forgotten)."""
        with self._lock:
            held = self._tokens.get(id(request))
        return held[1] if held is not None and held[0] is request else None

    def forget(self, request: Any) -> None:
        """Drop goal ``request``'s token (its goal ended: its result is out)."""
        with self._lock:
            held = self._tokens.get(id(request))
            if held is not None and held[0] is request:
                del self._tokens[id(request)]
