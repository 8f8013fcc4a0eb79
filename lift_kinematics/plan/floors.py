"""The floors of a building: names and heights of the landings a lift car serves (no ROS).

A :class:`Floors` table is what the node's ``floor_names`` and ``floor_heights`` parameters
describe. Heights are absolute positions of the car in the shaft frame (m, up positive),
strictly ascending; the lowest and highest floor bound the car's travel (the shaft). An empty
table is a shaft without bounds and without floors.
"""

import bisect
from collections.abc import Iterable
import math

import numpy as np

# Positions this close are the same place (m): the rounding of a position computed as a sum
# (start + distance, a motion sampled at its end) is ~1e-15 of the heights, and a lift's
# levelling accuracy is millimetres. A floor within it of the car counts as reached.
ROUNDING_M = 1e-9
# How far beyond an end of the shaft a motion's extreme may lie, m: halfway between ROUNDING_M
# (an extreme within it is at the end: taken) and 2 * ROUNDING_M (refused), so that the
# extreme's own rounding (~1e-14 m) decides neither. The car (lift_kinematics.car.rules) and the
# arrival times' shaft flags (lift_kinematics.plan.arrival) judge every motion by it.
SHAFT_SLACK_M = 1.5 * ROUNDING_M


class Floors:
    """A validated floor table: ``names[i]`` is the landing at height ``heights[i]`` (m).

    :param names: floor names (non-empty strings, unique), e.g. ``('B1', 'G', '1')``
    :param heights: their heights in m (finite, strictly ascending), as many as names
    :raises ValueError: saying which entry is wrong and why
    """

    def __init__(self, names: Iterable[str] = (), heights: Iterable[float] = ()) -> None:
        """Validate ``names`` and ``heights`` and store them (see the class docstring)."""
        names, heights = tuple(names), tuple(heights)
        if len(names) != len(heights):
            raise ValueError(f'floor_names has {len(names)} entries but floor_heights has '
                             f'{len(heights)}: give one height (m) per floor')
        for index, name in enumerate(names):
            if not isinstance(name, str) or not name:
                raise ValueError(f'floor_names[{index}] must be a non-empty string, got '
                                 f'{name!r} (quote names such as \'1\' in YAML)')
            if name in names[:index]:
                raise ValueError(f'floor_names[{index}] {name!r} repeats floor_names'
                                 f'[{names.index(name)}]: floor names must be unique')
        for index, height in enumerate(heights):
            if (isinstance(height, bool) or not isinstance(height, (int, float))
                    or not math.isfinite(height)):
                raise ValueError(f'floor_heights[{index}] must be a finite number of metres, '
                                 f'got {height!r}')
            if index and not height > heights[index - 1]:
                raise ValueError(
                    f'floor_heights must be strictly ascending: floor {names[index]!r} at '
                    f'{height!r} m is not above floor {names[index - 1]!r} at '
                    f'{heights[index - 1]!r} m')
        self.names = names
        self._heights = tuple(float(h) for h in heights)  # for bisect: 10x numpy's scalar cost
        self.heights = np.array(heights, dtype=np.float64)
        self.heights.flags.writeable = False

    def __len__(self) -> int:
        """Return the number of floors."""
        return len(self.names)

    def __repr__(self) -> str:
        """Return ``Floors(names, heights)``."""
        return f'Floors({self.names!r}, {self.heights.tolist()!r})'

    @property
    def bounds(self) -> tuple[float, float]:
        """Return the shaft's (lowest, highest) car position in m; (-inf, inf) with no floors."""
        if not self.names:
            return -math.inf, math.inf
        return float(self.heights[0]), float(self.heights[-1])

    def height(self, name: str) -> float:
        """Return the height of floor ``name`` in m.

        :raises ValueError: if there is no such floor (the message lists the floors)
        """
        try:
            return float(self.heights[self.names.index(name)])
        except ValueError:
            raise ValueError(f'unknown floor {name!r}; the floors are '
                             f'{", ".join(map(repr, self.names)) or "none"}') from None

    def inside(self, position: float) -> bool:
        """Return whether ``position`` (m) lies in the shaft, up to :data:`ROUNDING_M`."""
        low, high = self.bounds
        return low - ROUNDING_M <= position <= high + ROUNDING_M

    def at(self, position: float) -> str:
        """Return the name of the floor within :data:`ROUNDING_M` of ``position`` (m), or ''."""
        if not self.names:
            return ''
        name = self.nearest(position)
        return name if abs(self._heights[self.names.index(name)] - position) <= ROUNDING_M \
            else ''

    def nearest(self, position: float) -> str:
        """Return the name of the floor nearest to ``position`` (m), the lower on a tie; ''."""
        if not self.names:
            return ''
        above = bisect.bisect_left(self._heights, position)
        if above == len(self._heights) or (
                above and position - self._heights[above - 1] <= self._heights[above] - position):
            above -= 1
        return self.names[above]

    def first_at_or_beyond(self, position: float, direction: int) -> str:
        """Return the first floor at or beyond ``position`` (m) going ``direction`` (+1 or -1).

        A floor within :data:`ROUNDING_M` of ``position`` counts. Past the last floor in that
        direction (only by rounding, for a position in the shaft) it is the last floor; ''
        with no floors.
        """
        if not self.names:
            return ''
        if direction > 0:
            index = bisect.bisect_left(self._heights, position - ROUNDING_M)
            return self.names[min(index, len(self.names) - 1)]
        index = bisect.bisect_right(self._heights, position + ROUNDING_M) - 1
        return self.names[max(index, 0)]
