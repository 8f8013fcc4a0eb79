"""The building's floors as a bag names them: heights learned from the bag, kept consistent.

A bag holds no floor table (the node's parameters are not recorded), but it names floors
with their heights: a GOAL's, RETARGET's or CANCEL's ``goal_floor`` is the floor at its
``target_position``, and a car state's ``destination_floor`` the floor exactly at the end of
the motion in force (:meth:`lift_kinematics.plan.floors.Floors.at`, within
:data:`~lift_kinematics.plan.floors.ROUNDING_M`). :class:`FloorTable` learns each such name
and height, and fails the bag where one name is given two heights or two names one height.

The floors it knows are some of the building's (a floor never named so stays unknown), so a
car state's ``current_floor`` and ``next_stoppable_floor`` are checked for what the known
floors contradict: a floor of known height that is not the nearest to any position the
reference takes, one that lies before the stopping position or behind a known floor that
comes first.
"""

import bisect

from lift_kinematics.plan.floors import ROUNDING_M


class FloorTable:
    """Floors by name, with the height the bag gives each and where it says so."""

    def __init__(self, report):
        """Know no floor yet; conflicts go to ``report`` (a check-bag Report)."""
        self._report = report
        self._floors = {}  # name -> (height m, where the bag says it)
        self._said = set()  # conflicts reported, each once

    def __bool__(self):
        """Whether the bag names any floor."""
        return bool(self._floors)

    def learn(self, name, height, where):
        """Take floor ``name`` at ``height`` m, as ``where`` (a phrase) says; fail a conflict."""
        height = float(height)
        known = self._floors.get(name)
        if known is not None:
            if abs(known[0] - height) > ROUNDING_M:
                self._conflict(f'floor {name!r} is at {known[0]!r} m ({known[1]}) and at '
                               f'{height!r} m ({where})')
            return
        for other, (other_height, other_where) in self._floors.items():
            if abs(other_height - height) <= ROUNDING_M:
                self._conflict(f'floors {other!r} ({other_where}) and {name!r} ({where}) are '
                               f'both at {height!r} m')
                return
        self._floors[name] = (height, where)

    def _conflict(self, text):
        if text not in self._said:
            self._said.add(text)
            self._report.fail(f'the floors the bag names disagree: {text}')

    def height(self, name):
        """Return the height of floor ``name`` (m), or None if the bag does not give it."""
        known = self._floors.get(name)
        return None if known is None else known[0]

    def at(self, position):
        """Return the known floor within ROUNDING_M of ``position`` (m), or ''."""
        for name, (height, _) in self._floors.items():
            if abs(height - position) <= ROUNDING_M:
                return name
        return ''

    def _heights(self):
        return sorted(height for height, _ in self._floors.values())

    def may_be_nearest(self, name, low, high, tolerance):
        """Whether floor ``name`` may be the nearest to a position in [low, high] (m).

        The nearest of the known floors to some such position, the lower on a tie; a floor
        of unknown height may be unless the whole range lies at one known floor.
        """
        height = self.height(name)
        if height is None:
            floor = self.at(low)
            return not floor or floor != self.at(high) or floor == name
        heights = self._heights()
        k = heights.index(height)
        below = (heights[k - 1] + height) / 2 if k else -float('inf')
        above = (height + heights[k + 1]) / 2 if k + 1 < len(heights) else float('inf')
        return low - tolerance <= above and high + tolerance >= below

    def may_be_first_beyond(self, name, stop, way):
        """Whether floor ``name`` may be the first at or beyond ``stop`` (m) going ``way``.

        As :meth:`~lift_kinematics.plan.floors.Floors.first_at_or_beyond`: a floor within
        ROUNDING_M of ``stop`` counts, and past the last floor the way goes it is that one.
        """
        height = self.height(name)
        if height is None:
            return True
        heights = [h * way for h in self._heights()]
        mine, stop = height * way, stop * way
        if mine < stop - ROUNDING_M:  # behind the stop: only as the last floor that way
            return mine == max(heights)
        first = bisect.bisect_left(sorted(heights), stop - ROUNDING_M)
        return sorted(heights)[first] == mine
