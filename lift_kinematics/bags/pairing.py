"""Which set-point each value of ``~/reference_velocity`` or ``~/velocity_command`` is of.

At each tick the node publishes the set-point, then its velocity on both topics, so the
n-th value of a run of the node is the velocity of its n-th tick. A value carries no stamp:
what identifies its tick is its order, among the values and against the set-points in the
bag (by log time), and the recorder's losses and delays blur both. check-bag pairs them by
what the recorder can and cannot do (a model, stated in docs/bags.md):

- each topic keeps its order, and the recorder may lose any message of any topic (a lost
  set-point leaves a tick whose stamp lies between the stamps around it, in a step with
  room for it: :func:`lift_kinematics.bags.ticks.lost_tick_room`);
- a value is logged after the set-point of its own tick and before the next set-point
  (*settled*), unless a delivery burst delays one topic: then at most :data:`LATENESS`
  set-points away from its own, and the recorder is caught up again within :data:`BURST`
  values (it takes whatever waits whenever it runs).

A pairing is an assignment of the values, in order, to strictly later and later ticks (the
received set-points and the lost ticks between them), within those bounds. A value paired
with a set-point must equal its velocity; one paired with a lost tick must lie within the
reference's velocity between the set-points around it (before the first or after the last
set-point of the run, within the reference's velocity there; not checked where the bag does
not tell the reference). The values pass if some pairing holds them all
(:func:`pair_values`, a dynamic programme over the values); then a value is *exact* if the
received set-points it may be of in such pairings are one (it equals that one's velocity,
whatever lost tick it may be of instead), *ambiguous* if several (each with its velocity:
at rest, say). If none does, the failures reported are the values that differ from their
set-point in the pairing within those bounds where the fewest differ, if at most
:data:`FEW` do (a few wrong values among right ones: each fails alone, whatever burst is
near it); else in the pairing closest to log-time order (the fewest values not settled,
then the fewest that differ): values that lag their set-point by one, or lead it, fail
there, however the neighbours' values happen to match.

A message may carry several values of one tick (a power door's ``~/velocity_command``: the
car's velocity, then each panel's): its values are a row of columns, each column with its
own velocities at the set-points and its own reference between them, and the message is
paired once, all its columns together: a slot holds it when it holds each column. Which
columns differ, and where a lost tick's column is not checked, is told per column.

Topics delivered apart break the second rule: DDS repairs a lost datagram of one topic while
the others flow (a recorder across a lossy network, or one whose socket overflowed), so a
topic comes late by up to the node's and the recorder's histories. :func:`delivered_apart`
finds the values where the log times show it (one topic logged more than :data:`APART`
messages between two of the other's: a recorder that stalls takes neither meanwhile; and
the values within :data:`APART_NS` of such a place); ``pair_values`` with them pairs those
by their order only: any tick within :data:`APART_LATENESS` set-points, before or after in
log time, settled, their lost ticks at any log time.
"""

import bisect
import itertools
from typing import NamedTuple

import numpy as np

LATENESS = 16  # set-points a value may be logged away from its own tick's
BURST = 50  # values after which a delayed topic has caught up again
# Messages one topic may log between two consecutive messages of the other before the two
# count as delivered apart there (a recorder that stalls takes neither meanwhile).
APART = 3
# Set-points a value delivered apart may be away from the one logged before it: more than
# the recorder's history of a stream (100, RECORD_STREAM_QOS) and the node's (10) together,
# so that no topic's message lags another's by more.
APART_LATENESS = 128
# ns: how far in log time around where topics were delivered apart the values count as
# delivered apart too (a repair holds a topic back for up to this; others follow it).
APART_NS = 1_000_000_000
# Values that may differ where the report lists those of a pairing within bounds (else those
# of the pairing nearest log order): a few wrong values among right ones.
FEW = 4
_INF = np.iinfo(np.int64).max // 4
_UNSETTLED = 1 << 20  # the cost of an unsettled value where values may differ (outranks one)

EXACT, AMBIGUOUS, LOST, UNCHECKED = 'exact', 'ambiguous', 'lost', 'unchecked'


class Points(NamedTuple):
    """A run's set-points as the pairing needs them (arrays in order, SI units).

    With values of several columns (a power door's ``~/velocity_command``: the car's, then
    each panel's), ``velocity`` and ``acceleration`` have a column each (shape (n, columns))
    and ``max_jerk`` a value each.
    """

    log_ns: np.ndarray  # log times, ns
    stamp_ns: np.ndarray  # header stamps, ns
    velocity: np.ndarray  # m/s
    acceleration: np.ndarray  # m/s^2
    period_ns: np.ndarray  # the stream's period at each step (ns; ticks.tick_periods)
    max_jerk: object  # the largest jerk limit of the run's motions (m/s^3), inf if none
    log_rate: float  # the least log time a stretch of ticks takes per ns of stamps


def _columns(array):
    """Return ``array`` (one value, or one row of column values, per item) as (n, columns)."""
    return np.atleast_2d(np.asarray(array, dtype=np.float64).T).T


class Slots:
    """The ticks values may be of: blocks of a set-point and the lost ticks after it.

    Block -1 holds the ticks before the first set-point, block b >= 0 set-point b and the
    ticks lost after it (the last block: after the last set-point). A set-point's slot
    takes its velocity. The i-th tick lost after set-point b lies in (s_b + (i - 1) T,
    s_b + (i + 1) T] (T the stream's period: a tick is late by less than one), before the next
    set-point (not so after a tick the node's timer skipped, which delays the ones after
    it; so wide a window let a value off by 0.5 m/s pass as a lost tick's: not taken), and
    is logged no earlier than
    set-point b plus (i - 1) T at the stream's least log rate (:class:`Points`); it takes a
    velocity the reference takes there: between the set-points' where its window is the
    whole gap (the reference is continuous), never further from set-point b's than the
    acceleration allows, and within the reference's exact span there (computed for the
    slots that need it only). Each column of the values has its own bounds (shape
    (slots, columns)): a slot holds a value when it holds each of its columns.
    """

    def __init__(self, points, room, counts, spans, tolerance):
        """Lay the slots out.

        :param points: the run's :class:`Points`
        :param room: ticks that may be lost after each set-point but the last
        :param counts: how many values may be of each block (-1 first): its slots' bound
        :param spans: per column, f(t0, t1) -> (lowest, highest) velocity (m/s) of its
            reference over [t0, t1] (ns), None where the bag does not tell it
        """
        velocity, stamps, log = _columns(points.velocity), points.stamp_ns, points.log_ns
        acceleration = _columns(points.acceleration)
        n = velocity.shape[0]
        self._spans, self._tolerance = spans, tolerance
        room = np.append(np.asarray(room, dtype=np.int64), counts[-1])
        caps = np.array([counts[0]] + [min(r, c) for r, c in zip(room, counts[1:])],
                        dtype=np.int64)
        # Slots: block -1's lost ticks, then each set-point followed by its lost ticks.
        sizes = caps + np.append(0, np.ones(n, dtype=np.int64))
        self.block = np.repeat(np.arange(-1, n), sizes)
        self.first = np.concatenate(([0], np.cumsum(sizes)))
        self.lost = np.ones(self.block.size, dtype=bool)
        self.lost[self.first[1:-1]] = False
        rank = np.arange(self.block.size) - self.first[self.block + 1] + (self.block < 0)
        rank[self.block < 0] = caps[0] + 1 - rank[self.block < 0]  # ticks before s_0
        period = np.concatenate(([points.period_ns[0] if n > 1 else 0], points.period_ns,
                                 [points.period_ns[-1] if n > 1 else 0]))[self.block + 1]
        anchor = np.maximum(self.block, 0)  # the set-point a lost tick is placed from
        sign = np.where(self.block < 0, -1, 1)
        self.t0 = stamps[anchor] + sign * np.where(sign > 0, rank - 1, rank + 1) * period
        self.t1 = stamps[anchor] + sign * np.where(sign > 0, rank + 1, rank - 1) * period
        self.t0 += sign > 0
        self.t1 -= sign < 0
        inside = (self.block >= 0) & (self.block < n - 1)
        following = stamps[np.minimum(self.block + 1, n - 1)] - 1
        self.t1 = np.where(inside, np.minimum(self.t1, following), self.t1)
        whole = (inside & (self.t0 <= stamps[anchor] + 1) & (self.t1 >= following))[:, None]
        own = velocity[anchor]
        other = np.where(whole, np.vstack([velocity[1:], np.full_like(velocity[:1], np.nan)])[
            anchor], own)
        lost = self.lost[:, None]
        self.low = np.where(lost, np.where(whole, np.minimum(own, other), np.inf),
                            own) - tolerance
        self.high = np.where(lost, np.where(whole, np.maximum(own, other), -np.inf),
                             own) + tolerance
        reach = (np.abs(np.where(sign > 0, self.t1, self.t0) - stamps[anchor]) * 1e-9)[:, None]
        slope = (np.abs(acceleration[anchor]) + np.asarray(points.max_jerk) * reach) * reach
        self.outer_low = np.where(lost, own - slope, np.nan) - tolerance
        self.outer_high = np.where(lost, own + slope, np.nan) + tolerance
        self.earliest = np.where(self.lost & (self.block >= 0),
                                 log[anchor] + (rank - 1) * period * points.log_rate, -np.inf)
        self.unknown = lost & np.isinf(slope)  # per slot and column
        self._narrowed = set()  # (slot, column)s whose outer bounds are the exact span already

    def _exact(self, places):
        """Narrow the outer bounds of ``places`` ((slot, column)s) to the exact span there."""
        for k, column in places:
            found = self._spans[column](int(self.t0[k]), int(self.t1[k]))
            if found is not None:
                self.outer_low[k, column] = max(self.outer_low[k, column],
                                                found[0] - self._tolerance)
                self.outer_high[k, column] = min(self.outer_high[k, column],
                                                 found[1] + self._tolerance)
        self._narrowed.update(places)

    def holds(self, slots, values):
        """Return whether each slot of ``slots`` (an array) may take each column of ``values``.

        ``values``: shape ``slots.shape + (columns,)``; so is the answer.
        """
        ok = (self.low[slots] <= values) & (values <= self.high[slots])
        band = ~ok & self.lost[slots][..., None] & (self.outer_low[slots] <= values) & (
            values <= self.outer_high[slots])
        if band.any():
            where = np.nonzero(band)
            places = set(zip(slots[where[:-1]].tolist(), where[-1].tolist()))
            self._exact(sorted(places - self._narrowed))
            ok |= band & (self.outer_low[slots] <= values) & (values <= self.outer_high[slots])
        return ok

    def in_time(self, slots, log_ns):
        """Return whether a value logged at ``log_ns`` may be of each slot of ``slots``."""
        return log_ns >= self.earliest[slots]

    def candidates(self, c, values, log_ns, apart, check=True):
        """Return, per value, its candidate slots and whether each is settled there.

        :param c: per value, the set-point logged before it (-1: none)
        :param log_ns: per value, its log time (ns)
        :param apart: per value, whether it was delivered apart (:func:`delivered_apart`):
            then it may be of any tick within APART_LATENESS, logged before or after it,
            and counts as settled
        :param check: only the slots whose range holds the value (else every slot in reach)
        :return: ([slot lists], [settled lists], [holds lists]), slots increasing; a slot
            holds a value when it holds each of its columns
        """
        top = self.first.size - 2  # the last block, + 1
        lateness = np.where(apart, APART_LATENESS, LATENESS)
        lo = self.first[np.maximum(c - lateness, -1) + 1]
        hi = self.first[np.minimum(c + lateness, top - 1) + 2]
        width = int(np.max(hi - lo)) if c.size else 0
        grid = lo[:, None] + np.arange(width)[None, :]
        inside = grid < hi[:, None]
        grid = np.minimum(grid, max(self.block.size - 1, 0))
        inside &= self.in_time(grid, log_ns[:, None]) | apart[:, None]
        fits = self.holds(grid, np.broadcast_to(values[:, None, :], grid.shape + values.shape[1:])
                          ).all(axis=-1)
        if check:
            inside &= fits
        calm = (self.block[grid] == c[:, None]) | apart[:, None]
        rows = np.split(np.arange(inside.size)[inside.ravel()],
                        np.cumsum(inside.sum(axis=1))[:-1])
        return tuple([flat[r].tolist() for r in rows]
                     for flat in (grid.ravel(), calm.ravel(), fits.ravel()))


def _forward(slots, calm, cap, fits=None, fewer=None):
    """Run the programme forward: per value, the best cost of each candidate slot.

    The cost is the length of the run of unsettled values ending there (at most ``cap``,
    else _INF), over the pairings in which each value fits its slot (``fits``: per value,
    whether each slot holds it; None: every slot does) but, with ``fewer`` (this programme's
    costs where one value fewer may differ), as many values as there plus one; with ``cap``
    None, the number of unsettled values so far and, below that in rank, of values that
    differ from their slot.
    """
    out, previous, prefix, below = [], None, None, None
    for i, (mine, settled) in enumerate(zip(slots, calm)):
        best = []
        for j, (s, quiet) in enumerate(zip(mine, settled)):
            differs = cap is not None and fits is not None and not fits[i][j]
            if differs and fewer is None:
                best.append(_INF)
                continue
            if previous is None:
                before = 0
            else:
                k = bisect.bisect_left(previous, s)  # candidates of the value before, < s
                before = (below if differs else prefix)[k - 1] if k else _INF
            if before >= _INF:
                best.append(_INF)
            elif cap is None:
                best.append(before + _UNSETTLED * (not quiet) + (not fits[i][j]))
            else:
                run = 0 if quiet else before + 1
                best.append(run if run <= cap else _INF)
        out.append(best)
        previous, prefix = mine, list(itertools.accumulate(best, min))
        if fewer is not None:
            below = list(itertools.accumulate(fewer[i], min))
    return out


def _backward(slots, calm, cap):
    """Run the programme backward (:func:`_forward` on the values reversed, slots mirrored)."""
    out = _forward([[-s for s in mine[::-1]] for mine in slots[::-1]],
                   [quiet[::-1] for quiet in calm[::-1]], cap)
    return [best[::-1] for best in out[::-1]]


def _path(slots, layers, lost, fits=None):
    """Return one slot per value along the programme's best path, from the end back.

    ``layers``: the forward costs of the programme (:func:`_forward`), or of those that allow
    0, 1, ... values that differ (``fits``: whether each slot holds each value), the last
    one's path; a value that differs there is followed in the layer before. Of the best
    predecessors, a set-point before a lost tick (a loss is not assumed where none is
    needed), then the latest (the nearest to log order).
    """
    path = [0] * len(slots)
    bound, layer = None, len(layers) - 1
    for i in range(len(slots) - 1, -1, -1):
        choice = min((2 * f + bool(lost[s]), -s, j)
                     for j, (s, f) in enumerate(zip(slots[i], layers[layer][i]))
                     if f < _INF and (bound is None or s < bound))
        path[i] = bound = -choice[1]
        layer -= fits is not None and not fits[i][choice[2]]
    return path


def _fewest_differ(slots, calm, fits):
    """Return the forward layers of the pairings within bounds where the fewest values differ.

    Layer d holds the pairings (within BURST, each value on a slot in reach) where at most
    d values differ from their slot; the layers up to the first that pairs every value, or
    None if more than :data:`FEW` values must differ.
    """
    layers = [_forward(slots, calm, BURST, fits)]
    while min(layers[-1][-1], default=_INF) >= _INF:
        if len(layers) > FEW:
            return None
        layers.append(_forward(slots, calm, BURST, fits, layers[-1]))
    return layers


class Pairing(NamedTuple):
    """What :func:`pair_values` found for the values of one run (see the module docstring)."""

    ok: bool  # whether some pairing holds every value
    # Per column, per value: EXACT (of one received set-point in the pairings that give it
    # one), AMBIGUOUS (of one of several, each with its value), LOST (of a lost tick in every
    # pairing, within the reference there) or UNCHECKED (of a tick where the bag does not
    # tell that column's reference); all EXACT if not ``ok``.
    kind: list
    pair: np.ndarray  # per value, its set-point (index) in the pairing reported, -1: a lost tick
    failed: list  # per column, the values (indices) whose column differs there (if not ``ok``)
    lost: int  # set-points without a value in the pairing reported, between its first and last


def delivered_apart(points_log_ns, log_ns):
    """Return, per value logged at ``log_ns``, whether it was delivered apart from the stream.

    ``points_log_ns``: the set-points' log times; both ns arrays, in order. Apart: logged
    within APART_NS of a place where more than APART values were logged between two
    consecutive set-points (the stream was held back, as by a repair) or more than APART
    set-points between two consecutive values (the values were).
    """
    apart = np.zeros(log_ns.size, dtype=bool)
    if points_log_ns.size < 2 or log_ns.size < 2:
        return apart
    at = np.searchsorted(log_ns, points_log_ns, side='right')
    held = np.flatnonzero(np.diff(at) > APART)  # the stream held back: between set-points
    at = np.searchsorted(points_log_ns, log_ns, side='right')
    late = np.flatnonzero(np.diff(at) > APART)  # the values held back: between values
    for begin, end in [(points_log_ns[k], points_log_ns[k + 1]) for k in held] + [
            (log_ns[k], log_ns[k + 1]) for k in late]:
        apart[np.searchsorted(log_ns, begin - APART_NS):
              np.searchsorted(log_ns, end + APART_NS, side='right')] = True
    return apart


def pair_values(log_ns, values, points, room, spans, tolerance, apart=None):
    """Pair one run's values with its set-points; return a :class:`Pairing`.

    :param log_ns: the values' log times (ns), in order; :param values: their m/s, one
        value or one row of columns (shape (n, columns)) per message: a message's columns
        are of one tick, and a slot holds it when it holds each
    :param points: the run's :class:`Points` (a column each as ``values``)
    :param room: lost ticks that may lie after each set-point but the last
        (:func:`lift_kinematics.bags.ticks.lost_tick_room`)
    :param spans: per column, f(t0, t1) -> (lowest, highest) velocity (m/s) of its reference
        over [t0, t1] (ns), None where the bag does not tell it
    :param apart: per value, whether it was delivered apart from the set-points
        (:func:`delivered_apart`; None: none was)
    """
    values = _columns(values)
    count = values.shape[0]
    apart = np.zeros(count, dtype=bool) if apart is None else apart
    c = np.searchsorted(points.log_ns, log_ns, side='right') - 1  # the set-point logged before
    n = points.stamp_ns.size
    reach = np.zeros(n + 1, dtype=np.int64)  # values that may be of each block (-1 first)
    np.add.at(reach, np.clip(c, -1, n - 1) + 1, 1)
    lateness = APART_LATENESS if apart.any() else LATENESS
    near = np.convolve(reach, np.ones(2 * lateness + 1, dtype=np.int64), mode='same')
    slots = Slots(points, room, near, spans, tolerance)
    candidates, calm, _ = slots.candidates(c, values, log_ns, apart)
    forward = _forward(candidates, calm, BURST)
    ok = bool(count == 0 or min(forward[-1], default=_INF) < _INF)
    columns = range(values.shape[1])
    if ok:
        backward = _backward(candidates, calm, BURST)
        feasible = [[s for s, f, g, quiet in zip(mine, fs, gs, settled)
                     if f < _INF and g < _INF and (quiet or f + g - 1 <= BURST)]
                    for mine, fs, gs, settled in zip(candidates, forward, backward, calm)]
        kind = [[_kind(slots, slot_list, column) for slot_list in feasible]
                for column in columns]
        path = _path(candidates, [forward], slots.lost)
        failed = [[] for _ in columns]
    else:  # the fewest values that differ within bounds, or the pairing nearest log order
        everywhere, quiet, fits = slots.candidates(c, values, log_ns, apart, check=False)
        layers = _fewest_differ(everywhere, quiet, fits)
        path = _path(everywhere, [_forward(everywhere, quiet, None, fits)], slots.lost) \
            if layers is None else _path(everywhere, layers, slots.lost, fits)
        wrong = ~slots.holds(np.array(path, dtype=np.int64), values)
        failed = [np.flatnonzero(wrong[:, column]).tolist() for column in columns]
        kind = [[EXACT] * count for _ in columns]
    pair = np.array([-1 if slots.lost[s] else slots.block[s] for s in path], dtype=np.int64)
    used = pair[pair >= 0]
    lost = int(used.max() - used.min() + 1 - np.unique(used).size) if used.size else 0
    return Pairing(ok, kind, pair, failed, lost)


def _kind(slots, feasible, column):
    """Return the kind of a value that may be at slots ``feasible`` (a list), in ``column``.

    A value that may be a received set-point's equals that set-point's velocity, whatever
    lost tick it may be of instead: EXACT if one set-point, AMBIGUOUS if several.
    """
    blocks = {int(slots.block[s]) for s in feasible if not slots.lost[s]}
    if blocks:
        return EXACT if len(blocks) == 1 else AMBIGUOUS
    return UNCHECKED if any(slots.unknown[s, column] for s in feasible) else LOST
