"""check-bag's check of ``~/car_state`` beyond the door: each state against the reference.

The node fills a car state from the car at one instant (:mod:`lift_kinematics.car.rules`,
``Car.status``): ``position`` and ``velocity`` of the reference, ``motion_state`` (STOPPED
unless the motion still runs, then the sign of the velocity, else of the acceleration,
else towards the motion's end), ``current_floor`` (the floor nearest the position, the lower
on a tie), ``destination_floor`` (the floor at the end of the motion in force, '' between
floors) and ``next_stoppable_floor`` (at rest the nearest floor; moving, the first floor at
or beyond where the shortest stop under the motion's limits ends, the way that stop goes).
That instant is the state's stamp when it is said at a tick (the set-point of that stamp
shows it), or at a goal's end; a door transition is stamped with its exact instant and
filled at the tick that says it, the first at or after it. So each state is held against
the reference (:class:`~lift_kinematics.bags.reference.RunReference`) over the instants it
may be of: its stamp where a set-point has it, else from its stamp to the next set-point's.

``destination_floor`` names are learned into the bag's :class:`~lift_kinematics.bags.
floor_table.FloorTable` (with the announcements' goal floors) before the floors are checked,
and the floors are judged by the floors the bag names (see there). A state at an instant
whose reference the bag cannot tell (a re-home between two set-points) is counted, not
checked.
"""

import numpy as np

from lift_kinematics.bags.read import num, time_ns
from lift_kinematics.plan.floors import ROUNDING_M
from lift_kinematics.plan.move import MotionState, stopping_position

_MOTION_CODES = {0: 0, 1: 1, -1: 2}  # direction -> CarState.motion_state
_MOTION_NAMES = ('STOPPED', 'UP', 'DOWN')


def _sign(value):
    return (value > 0.0) - (value < 0.0)


def _instants(stamp, stamps, period_ns):
    """Return the instants (ns) a state stamped ``stamp`` may have been filled at.

    :param stamps: the run's set-point stamps (ns, increasing)
    """
    after = int(np.searchsorted(stamps, stamp, side='left'))
    if after < stamps.size and stamps[after] == stamp:
        return stamp, stamp
    return stamp, int(stamps[after]) if after < stamps.size else stamp + period_ns


class _Moment:
    """The reference at one instant: what a car state filled then says."""

    def __init__(self, held, t_ns):
        self.held = held
        _, acceleration, velocity, position = (float(x[0]) for x in held.values([t_ns]))
        self.position, self.velocity = position, velocity
        self.moving = held.moving(t_ns)
        end = held.end_position()
        self.end = end
        self.direction = 0
        self.stop = position
        self.way = 0
        if self.moving:
            self.direction = _sign(velocity) or _sign(acceleration) or _sign(end - position)
            self.stop = stopping_position(MotionState(position, velocity, acceleration),
                                          held.motion.limits)
            self.way = (_sign(self.stop - position) if abs(self.stop - position) > ROUNDING_M
                        else self.direction)


def _moments(reference, t0, t1):
    """Return the :class:`_Moment` s at ``t0``, ``t1`` and each motion start between, or None."""
    pieces = reference.holds(t0, t1)
    if pieces is None:
        return None
    return [_Moment(held, t) for a, b, held in pieces for t in sorted({a, b})]


class StateCheck:
    """The car states of one node, checked against its runs' references (module docstring)."""

    def __init__(self, topic, report, tolerance):
        """Check ``topic`` (the node's ~/car_state, a bag_read Topic) into ``report``."""
        self.topic = topic
        self.report = report
        self.tolerance = tolerance
        self.problems = []
        self.checked = self.unknown = self.instants = 0
        self._states = []  # (index, message, moments, position span, velocity span)

    def where(self, index):
        """Name car state ``index`` of the topic for a report, with its stamp."""
        return (f'message #{index} on {self.topic.name} (log time {self.topic.log_ns[index]} '
                f'ns, stamp {time_ns(self.topic.messages[index].header.stamp)} ns)')

    def add_run(self, indices, reference, period_ns):
        """Take the run's car states ``indices`` (on the topic) and their reference."""
        for k in indices:
            message = self.topic.messages[k]
            t0, t1 = _instants(time_ns(message.header.stamp), reference.stamps, period_ns)
            moments = _moments(reference, t0, t1)
            if moments is None:
                self.unknown += 1
                continue
            self.instants += t0 == t1 and len(moments) == 1
            self._states.append((k, message, moments, reference.span(t0, t1, 'position'),
                                 reference.span(t0, t1, 'velocity')))

    def learn_floors(self, table):
        """Learn each destination_floor named at one end position into ``table``."""
        for k, message, moments, _, _ in self._states:
            ends = {m.end for m in moments}
            if message.destination_floor and len(ends) == 1:
                table.learn(message.destination_floor, ends.pop(),
                            f'the destination_floor of {self.where(k)}')

    def check(self, table):
        """Check every state taken; report the problems and a summary line."""
        for k, message, moments, position, velocity in self._states:
            self.checked += 1
            found = []
            for field, (low, high), unit in (('position', position, 'm'),
                                             ('velocity', velocity, 'm/s')):
                value = getattr(message, field)
                if not low - self.tolerance <= value <= high + self.tolerance:
                    span = num(low) if low == high else f'{num(low)} .. {num(high)}'
                    found.append(f'{field} {num(value)} {unit}, the reference {span} {unit}')
            found += self._floors_and_motion(message, moments, position, table)
            if found:
                self.problems.append(f'{self.where(k)}: {"; ".join(found)}')
        self.report.info(f'  {self.topic.name}: {self.checked} car states checked against the '
                         'reference at their instant (position, velocity, motion_state, floors)'
                         + (f'; {self.unknown} at an instant whose reference the bag does not '
                            'tell (a re-home between set-points), not checked'
                            if self.unknown else ''))
        if self.problems:
            self.report.fail_each(f'{self.topic.name} messages that differ from the reference '
                                  'at their instant', self.problems)
        self.report.account(self.topic.name, exact=self.instants,
                            bounded=self.checked - self.instants, unchecked=self.unknown,
                            why=('held against the reference over the instants they may be of',
                                 'the bag does not tell the reference there',
                                 'the node says a car state on each change, and at least once '
                                 'a second'))

    def _floors_and_motion(self, message, moments, position, table):
        """Return what motion_state and the floors of ``message`` say wrong (phrases)."""
        found = []
        codes = {_MOTION_CODES[m.direction] for m in moments}
        if message.motion_state not in codes:
            found.append(f'motion_state {message.motion_state}, the reference '
                         + ' or '.join(_MOTION_NAMES[c] for c in sorted(codes)))
        if not table:
            return found
        current = message.current_floor
        if not current or not table.may_be_nearest(current, *position, self.tolerance):
            found.append(f'current_floor {current!r} is not the nearest floor to the reference '
                         f'at {num(position[0])} m')
        destination = message.destination_floor
        if not destination and all(table.at(m.end) for m in moments):
            found.append(f"destination_floor '', but floor {table.at(moments[0].end)!r} is "
                         'where the motion ends')
        following = message.next_stoppable_floor
        if not any(following == current if not m.moving
                   else table.may_be_first_beyond(following, m.stop, m.way) for m in moments):
            found.append(f'next_stoppable_floor {following!r} is not the first floor at or '
                         f'beyond the stop at {num(moments[0].stop)} m')
        return found
