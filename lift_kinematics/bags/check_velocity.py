"""check-bag's check of ``~/reference_velocity`` and ``~/velocity_command``: the velocities.

Each value (m/s) is the velocity of its own tick's set-point, paired run of the node by run
as :mod:`lift_kinematics.bags.pairing` says: by its order among the values and against the
set-points by log time, never by which neighbour it matches. A value of a tick whose
set-point the recorder lost lies within the reference's velocity between the set-points
around it (:class:`~lift_kinematics.bags.reference.RunReference`); one beyond the first or
last set-point of its run is counted, not checked. With ``final_zero`` (``~/velocity_command``:
the node sends 0 when it shuts down or switches the output off), a 0 (in every column)
that is the last value of a run, logged after the run's last set-point and not paired with
it (the last tick's value is another), is that zero, counted apart.

A message of several values (a power door's ``~/velocity_command``: the car's, then each
panel's, :func:`lift_kinematics.bags.check_panels.check_commands`) is of one tick: it is
paired once, all its columns (a :class:`Column` each) together, and each column is reported
on its own from that pairing: its values, which differ, the set-points left without a value.

A run whose values no pairing within the recorder's bounds holds is paired again with the
values delivered apart from the set-points (:func:`~lift_kinematics.bags.pairing.delivered_apart`:
one topic logged several messages between two of the other's, which a recorder that stalls
does not do, DDS repairing one topic's lost datagram does) paired by their order only: over
a lossy network, or to a recorder whose socket overflowed, each topic is held back apart
and log times no longer place such a value against its set-point. If that pairing holds,
those values are counted as paired by order, within bounds: a value one tick off its
set-point cannot be told there. If not, the failures are those of the first pairing.
"""

import collections
from typing import Callable, NamedTuple

import numpy as np

from lift_kinematics.bags.pairing import (
    AMBIGUOUS, delivered_apart, EXACT, LOST, pair_values, Points, UNCHECKED)
from lift_kinematics.bags.read import num
from lift_kinematics.bags.ticks import lost_tick_room, tick_periods

ORDER = 'order'  # a value delivered apart, paired by order only (see the module docstring)


class Column(NamedTuple):
    """One column of a topic's values: what its value at each tick must be."""

    name: str  # the report's name of the column's values
    velocity: np.ndarray  # per set-point of the stream, the column's velocity there (m/s)
    acceleration: np.ndarray  # per set-point, that velocity's rate of change (m/s^2)
    # Per run of the node, its reference between set-points: ``motions`` {id: (start ns,
    # motion or None)} and ``span(t0_ns, t1_ns, 'velocity')`` ->  (lowest, highest) or None.
    references: list
    where: Callable  # set-point index -> the report's words for it


def set_point_column(stream, name, references):
    """Return the :class:`Column` of the set-points' own velocity, named ``name``."""
    return Column(name, stream.values['velocity'], stream.values['acceleration'], references,
                  stream.where)


def _points(stream, columns, first, end, run):
    """Return the :class:`~lift_kinematics.bags.pairing.Points` of set-points first..end-1.

    A column each of ``columns``, of run ``run``. The least log rate is a quarter of the
    run's median (log time per ns of stamps, over its steps): a stretch of ticks reaches the
    recorder no faster than that.
    """
    stamps, log = stream.stamp_ns[first:end], stream.log_ns[first:end]
    steps = np.diff(stamps)
    rates = np.diff(log)[steps > 0] / steps[steps > 0]
    jerks = [max([max(motion.limits.jerks) for _, motion in
                  column.references[run].motions.values() if motion is not None],
                 default=np.inf) for column in columns]
    return Points(log, stamps,
                  np.column_stack([column.velocity[first:end] for column in columns]),
                  np.column_stack([column.acceleration[first:end] for column in columns]),
                  tick_periods(stamps), np.array(jerks, dtype=np.float64),
                  max(float(np.median(rates)) / 4, 0.0) if rates.size else 0.0)


def _problem(column, log_ns, values, k, pair, first):
    """Describe value ``k`` of ``column``, which differs from the set-point it is paired with."""
    where = (f'message #{k} on {column.name} (log time {log_ns[k]} ns): found {num(values[k])} '
             'm/s')
    if pair < 0:
        return f'{where}, but its set-point was lost where the reference has no such velocity'
    point = first + pair
    return (f'{where}, but its set-point has {num(column.velocity[point])} m/s '
            f'({column.where(point)})')


def check_velocity_topic(stream, topic, values, restarts, columns, tolerance, report,
                         final_zero=False):
    """Check each value of ``topic`` against the velocity of its own set-point (module doc).

    :param stream: the node's set-points (check.py's stream of ~/reference)
    :param values: the value (m/s) of each message of ``topic``, in log-time order: one, or
        one a column of ``columns`` (shape (messages, columns)), each message paired once
    :param restarts: the index of the first set-point of each restarted run of the node
    :param columns: the :class:`Column` of each column of ``values``; each is reported on
        its own (its name), from the one pairing
    :return: how many values the pairing found are of ticks whose set-point the bag lacks
    """
    log_ns = np.array(topic.log_ns, dtype=np.int64)
    values = np.asarray(values, dtype=np.float64).reshape(len(log_ns), len(columns))
    firsts = [0] + list(restarts)
    ends = list(restarts) + [stream.stamp_ns.size]
    runs = np.split(np.arange(len(log_ns)), stream.run_splits(restarts, log_ns))
    kinds = [collections.Counter() for _ in columns]
    problems, lost, lost_ticks = [[] for _ in columns], 0, 0
    for number, (first, end, run) in enumerate(zip(firsts, ends, runs)):
        def pair(run, first=first, end=end, number=number):
            points = _points(stream, columns, first, end, number)
            room = lost_tick_room(stream.stamp_ns[first:end])
            spans = [lambda t0, t1, reference=column.references[number]:
                     reference.span(t0, t1, 'velocity') for column in columns]
            pairing = pair_values(log_ns[run], values[run], points, room, spans, tolerance)
            apart = delivered_apart(points.log_ns, log_ns[run])
            if pairing.ok or not apart.any():
                return pairing
            ordered = pair_values(log_ns[run], values[run], points, room, spans, tolerance,
                                  apart)
            if not ordered.ok:
                return pairing
            kind = [[ORDER if held else k for held, k in zip(apart, column)]
                    for column in ordered.kind]
            return ordered._replace(kind=kind)
        pairing = pair(run) if run.size else None
        if final_zero and run.size and np.all(values[run[-1]] == 0.0) \
                and log_ns[run[-1]] > stream.log_ns[end - 1] \
                and not (pairing.ok and pairing.pair[-1] == end - 1 - first):
            for counter in kinds:
                counter['zero'] += 1  # no tick's value: the last set-point's is another
            run = run[:-1]
            pairing = pair(run) if run.size else None
        if run.size == 0:
            continue
        lost += pairing.lost
        lost_ticks += int(np.sum(pairing.pair < 0))
        for c, column in enumerate(columns):
            if pairing.ok:
                kinds[c].update(pairing.kind[c])
            else:
                kinds[c][EXACT] += run.size
                problems[c] += [_problem(column, log_ns, values[:, c], run[i], pairing.pair[i],
                                         first) for i in pairing.failed[c]]
    for column, counts, failed in zip(columns, kinds, problems):
        _report(column.name, len(log_ns), counts, lost, failed, report)
    return lost_ticks


def _report(name, count, kinds, lost, problems, report):
    """Say what the pairing found of one column, named ``name``, of ``count`` values."""
    equal = kinds[EXACT] + kinds[AMBIGUOUS]
    report.info(
        f'  {name}: {equal} of {count} values equal the velocity of their own '
        'set-point' + (f' ({kinds[AMBIGUOUS]} that of one of the set-points their log times '
                       'leave possible: a delivery burst or a loss nearby)'
                       if kinds[AMBIGUOUS] else '')
        + (f', {kinds["zero"]} the zero at shutdown' if kinds['zero'] else '')
        + (f', {kinds[ORDER]} paired by their order only (delivered apart from the '
           'set-points, as DDS repairs lost datagrams one topic at a time over a lossy '
           'network: log times do not place these values against their set-points, so one '
           'a tick off would pass)' if kinds[ORDER] else '')
        + (f', {kinds[LOST] + kinds[UNCHECKED]} not paired ({kinds[LOST]} of a tick whose '
           f"set-point was lost, within the reference's velocity there; {kinds[UNCHECKED]} "
           'where the bag does not tell the reference, not checked)'
           if kinds[LOST] + kinds[UNCHECKED] else '')
        + (f'; {lost} lost (set-points without their value)' if lost else '')
        + (f'; {len(problems)} differ' if problems else ''))
    if problems:
        report.fail_each(f'{name} values that differ from the velocity of their own '
                         'set-point', problems)
    report.account(name, exact=kinds[EXACT] + kinds['zero'],
                   bounded=kinds[AMBIGUOUS] + kinds[LOST] + kinds[ORDER],
                   unchecked=kinds[UNCHECKED], lost=lost, why=(
                       'equal to each set-point their order leaves possible, or of a lost '
                       "tick within the reference's velocity there"
                       + (', or paired by their order only' if kinds[ORDER] else ''),
                       'of a tick where the bag does not tell the reference',
                       'set-points without their value in the pairing found'))
