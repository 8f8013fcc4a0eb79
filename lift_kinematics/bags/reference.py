"""The node's reference at any instant of one run of the node, as far as the bag tells it.

The node's reference follows one motion at a time, from its announced start until the next
motion starts, and rests between motions (before the first, after a re-home). check-bag
rebuilds each motion from its ``~/journey`` announcement; this module tells which motion (or
which rest) holds at an instant that may be no set-point's (a tick whose set-point the
recorder lost, a car state's instant, a joint state's stamp), and the reference's values and
extremes there (:class:`RunReference`):

- at a set-point's stamp: that set-point's motion (journey_id 0: rest at its position);
- between two set-points: the latest motion announced at or before the instant if it
  started since the set-point before, else that set-point's; provided the set-point after
  goes on from it (a motion, or rest at the same position): a rest elsewhere after it is a
  re-home at an instant the bag does not say, and the reference there is unknown;
- before the first set-point: the latest motion announced before the instant, else rest
  where the first set-point rests; after the last: as between, with nothing after to
  contradict it (a re-home beyond the ends of a recording cannot be seen).

A motion that starts at an instant exactly is a second possibility there
(:meth:`RunReference.holds`): the set-point of that instant shows the motion before it,
a car state said then may show either.

The extremes of a quantity over an interval (:meth:`RunReference.span`) are exact: within a
phase of constant jerk the acceleration is linear and the velocity quadratic, so the
velocity's extremes lie at the ends, the phase boundaries and the zero of the acceleration,
the position's at the ends, the boundaries and the zeros of the velocity.
"""

import bisect
import math

import numpy as np

QUANTITIES = ('jerk', 'acceleration', 'velocity', 'position')
NS_PER_S = 1_000_000_000


class Hold:
    """What holds over an interval of the reference: a motion from its start, or rest."""

    def __init__(self, motion=None, start_ns=0, position=math.nan, journey_id=0):
        """Hold ``motion`` (a planned motion, started at ``start_ns``) or rest at ``position``."""
        self.motion = motion
        self.start_ns = start_ns
        self.position = position
        self.journey_id = journey_id

    def values(self, t_ns):
        """Return (J, A, V, position) arrays at instants ``t_ns`` (ns, an array)."""
        t_ns = np.asarray(t_ns, dtype=np.int64)
        if self.motion is None:
            zeros = np.zeros(t_ns.shape)
            return zeros, zeros, zeros, np.full(t_ns.shape, self.position)
        return self.motion.stream_values((t_ns - self.start_ns) * 1e-9)[:4]

    def moving(self, t_ns):
        """Whether the motion still runs at ``t_ns`` (the node's rule: the end is rest)."""
        return self.motion is not None and (t_ns - self.start_ns) * 1e-9 < self.motion.duration

    def end_position(self):
        """Where the car rests once this ends (m)."""
        return self.position if self.motion is None else self.motion.end_position

    def span(self, t0_ns, t1_ns, quantity):
        """Return (lowest, highest) of ``quantity`` over [t0_ns, t1_ns] (ns), exactly."""
        if self.motion is None:
            value = self.position if quantity == 'position' else 0.0
            return value, value
        t0, t1 = (t0_ns - self.start_ns) * 1e-9, (t1_ns - self.start_ns) * 1e-9
        times = [t0] + [float(s) for s in self.motion.switch_times if t0 < s < t1] + [t1]
        _, acceleration, velocity, _ = self.motion.stream_values(np.array(times))[:4]
        extra = []  # the extremes inside each phase of constant jerk
        for k, (a, b) in enumerate(zip(times, times[1:])):
            j = float(self.motion.stream_values((a + b) / 2)[0])
            a0, v0 = float(acceleration[k]), float(velocity[k])
            if quantity == 'velocity':
                inside = [a - a0 / j] if j else []
            else:
                inside = [a + r for r in _roots(j / 2, a0, v0)] if quantity == 'position' else []
            extra += [t for t in inside if a < t < b]
        values = self.motion.stream_values(np.array(times + extra))[QUANTITIES.index(quantity)]
        return float(np.min(values)), float(np.max(values))


def _roots(a, b, c):
    """Return the real roots of a t^2 + b t + c (a may be 0)."""
    if a == 0.0:
        return [-c / b] if b else []
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return []
    root = math.sqrt(disc)
    return [(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)]


UNKNOWN = Hold()  # what holds where the motion in force is one the bag cannot be held to


class RunReference:
    """The reference over one run of the node: see the module docstring.

    :param stamps: the run's set-point stamps (ns, int64 array, increasing)
    :param ids: their journey_id
    :param positions: their position (m)
    :param motions: {journey_id: (start ns, planned motion)} of the motions announced in the
        run whose motion could be rebuilt; None for a motion the bag cannot be held to (its
        own checks failed): the reference is unknown while it is in force
    """

    def __init__(self, stamps, ids, positions, motions):
        self.stamps = np.asarray(stamps, dtype=np.int64)
        self.ids = np.asarray(ids, dtype=np.int64)
        self.positions = np.asarray(positions, dtype=np.float64)
        self.motions = motions
        self._starts = sorted((start, journey_id) for journey_id, (start, _) in motions.items())

    def _of(self, index):
        """Return the Hold of set-point ``index``, or None if its motion is not known."""
        journey_id = int(self.ids[index])
        if journey_id == 0:
            return Hold(position=float(self.positions[index]))
        start, motion = self.motions.get(journey_id, (0, None))
        return None if motion is None else Hold(motion, start, journey_id=journey_id)

    def _latest(self, t_ns):
        """Return the Hold of the latest motion announced at or before ``t_ns``, or None."""
        latest = None
        for start, journey_id in self._starts:
            if start <= t_ns:
                latest = journey_id
        if latest is None:
            return None
        start, motion = self.motions[latest]
        return Hold(motion, start, journey_id=latest) if motion is not None else UNKNOWN

    def hold(self, t_ns):
        """Return the :class:`Hold` in force at ``t_ns`` (ns), None where the bag cannot tell."""
        after = int(np.searchsorted(self.stamps, t_ns, side='left'))  # first stamp >= t
        if after < self.stamps.size and self.stamps[after] == t_ns:
            return self._of(after)
        before = after - 1
        latest = self._latest(t_ns)
        if latest is UNKNOWN:
            return None  # the motion in force there is one the bag cannot be held to
        if latest is not None and (before < 0 or latest.start_ns >= self.stamps[before]):
            held = latest  # a motion started since the set-point before
        elif before >= 0:
            held = self._of(before)
        else:  # before the first set-point, no motion announced before it
            return self._of(after) if self.ids[after] == 0 else None
        if held is None or after == self.stamps.size:
            return held
        # The set-point after tells: the same motion or a later one (announced after t) go on
        # from it; rest elsewhere means a re-home at an instant the bag does not say.
        if self.ids[after] != 0 or (held.motion is None
                                    and self.positions[after] == held.position):
            return held
        return None

    def holds(self, t0_ns, t1_ns):
        """Return [(from ns, to ns, Hold)] covering [t0_ns, t1_ns], or None where unknown.

        A motion that starts at ``t0_ns`` exactly is one more piece: at a set-point's stamp the
        set-point shows the motion before it (the tick came first), a car state said at that
        instant may show either.
        """
        cuts = [t0_ns] + [start for start, _ in self._starts if t0_ns < start <= t1_ns]
        pieces = []
        for a, b in zip(cuts, cuts[1:] + [t1_ns]):
            held = self.hold(a)
            if held is None:
                return None
            pieces.append((a, b, held))
        for start, journey_id in self._starts:
            if start == t0_ns and pieces[0][2].journey_id != journey_id:
                motion = self.motions[journey_id][1]
                if motion is None:
                    return None
                pieces.append((t0_ns, pieces[0][1], Hold(motion, start, journey_id=journey_id)))
        return pieces

    def values(self, t_ns):
        """Return (J, A, V, position) at ``t_ns`` as floats, or None where unknown."""
        held = self.hold(t_ns)
        if held is None:
            return None
        return tuple(float(x[0]) for x in held.values(np.array([t_ns])))

    def span(self, t0_ns, t1_ns, quantity):
        """Return (lowest, highest) of ``quantity`` over [t0_ns, t1_ns], or None if unknown."""
        pieces = self.holds(t0_ns, t1_ns)
        if pieces is None:
            return None
        spans = [held.span(a, b, quantity) for a, b, held in pieces]
        return min(s[0] for s in spans), max(s[1] for s in spans)


class NodeReference:
    """The reference over every run of a node: an instant belongs to the latest run begun.

    :param runs: the :class:`RunReference` of each run, in order
    """

    def __init__(self, runs):
        self.runs = runs
        self._begins = [int(r.stamps[0]) if r.stamps.size else 0 for r in runs]

    def run(self, t_ns):
        """Return the RunReference of the run of instant ``t_ns``."""
        return self.runs[max(bisect.bisect_right(self._begins, t_ns) - 1, 0)]

    def values(self, t_ns):
        """Return (J, A, V, position) at ``t_ns`` as floats, or None where unknown."""
        return self.run(t_ns).values(t_ns)
