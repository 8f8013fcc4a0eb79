"""The door lock: the measured door panels gate the car's starts (a power door, measured car).

ROS-free. Following a measured car (``measured_joint_states``) with a power door
(``door_width`` > 0), the node reads the door joints (``lift_car_door_left`` /
``_right``, or ``lift_car_door``) in the measured joint states besides the car's. A
:class:`DoorLock` holds what they say: the door is *locked* when every measured panel is
within ``door_lock_tolerance`` (m) of closed (|travel| <= tolerance, the exact value
included), which is what a door lock's switch says. The car (:class:`~.rules.Car`) starts a
motion only while it is locked: a goal's motion that waits for the door waits on until the
lock, then starts at the instant the lock was taken (the car rests until then, so the
reference is continuous); a journey asked for while it is unlocked is refused, saying why.

A door joint missing from the measured states: **the commanded door is trusted** for it. A
measured state without the door joints (a simulator or drive that does not report its
panels) leaves that panel as it was last measured, and a panel never measured counts as
closed, so a car whose panels are not measured runs on the commanded door alone, as with the
timed door. Once a panel is measured, only a measurement of it closes the lock again.

Positions m (each panel's travel from closed), times integer ns of the node clock.
"""

import math
from typing import Mapping, Optional


class DoorLock:
    """The measured door panels and whether they lock the door (see the module docstring).

    :param joints: the door joints' names, one per panel
    :param tolerance: door_lock_tolerance, m (> 0)
    :raises ValueError: if ``tolerance`` is not a finite number > 0
    """

    def __init__(self, joints: tuple[str, ...], tolerance: float) -> None:
        """Count every panel as closed (none measured yet): locked since the clock's 0."""
        if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) \
                or not math.isfinite(tolerance) or tolerance <= 0.0:
            raise ValueError(f'door_lock_tolerance must be a finite number of m > 0, got '
                             f'{tolerance!r}')
        self.joints = tuple(joints)
        self.tolerance = float(tolerance)
        self._travel = {name: 0.0 for name in self.joints}  # latest measured, m
        self._locked_since_ns: Optional[int] = 0

    @property
    def locked_since_ns(self) -> Optional[int]:
        """The node clock instant (ns) since which the door is locked, None while unlocked."""
        return self._locked_since_ns

    def take(self, travels: Mapping[str, float], now_ns: int) -> None:
        """Take the measured panels ``travels`` ({joint: travel m}, others ignored) at ``now_ns``.

        :raises ValueError: if a door joint's travel is not finite (nothing is taken then)
        """
        given = {name: travels[name] for name in self.joints if name in travels}
        for name, travel in given.items():
            if not math.isfinite(travel):
                raise ValueError(f'measured door joint {name!r} travel must be finite, got '
                                 f'{travel!r}')
        self._travel.update({name: float(travel) for name, travel in given.items()})
        locked = not self._open()
        if not locked:
            self._locked_since_ns = None
        elif self._locked_since_ns is None:
            self._locked_since_ns = now_ns

    def _open(self) -> dict[str, float]:
        """Return the measured panels beyond the tolerance, {joint: travel m}."""
        return {name: travel for name, travel in self._travel.items()
                if abs(travel) > self.tolerance}

    def refusal(self) -> str:
        """Return why the car may not start now ('' while the door is locked)."""
        panels = self._open()
        if not panels:
            return ''
        said = ', '.join(f'{name} {travel * 1e3:.2f} mm' for name, travel in panels.items())
        return (f'the measured door is not locked ({said} from closed; door_lock_tolerance '
                f'{self.tolerance * 1e3:g} mm): the car starts once it is')
