"""check-bag's check of ``~/reference_velocity`` and ``~/velocity_command``: the velocities.

Each value (m/s) is the velocity of its own tick's set-point, paired run of the node by run
as :mod:`lift_kinematics.bags.pairing` says: by its order among the values and against the
set-points by log time, never by which neighbour it matches. A value of a tick whose
set-point the recorder lost lies within the reference's velocity between the set-points
around it (:class:`~lift_kinematics.bags.reference.RunReference`); one beyond the first or
last set-point of its run is counted, not checked. With ``final_zero`` (``~/velocity_command``:
the node sends 0 when it shuts down or switches the output off), a 0 that is the last value
of a run, logged after the run's last set-point and not paired with it (the last tick's
value is another), is that zero, counted apart.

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

import numpy as np

from lift_kinematics.bags.pairing import (
    AMBIGUOUS, delivered_apart, EXACT, LOST, pair_values, Points, UNCHECKED)
from lift_kinematics.bags.read import num
from lift_kinematics.bags.ticks import lost_tick_room, tick_periods

ORDER = 'order'  # a value delivered apart, paired by order only (see the module docstring)


def _points(stream, first, end, reference):
    """Return the :class:`~lift_kinematics.bags.pairing.Points` of set-points first..end-1.

    The least log rate is a quarter of the run's median (log time per ns of stamps, over its
    steps): a stretch of ticks reaches the recorder no faster than that.
    """
    stamps, log = stream.stamp_ns[first:end], stream.log_ns[first:end]
    steps = np.diff(stamps)
    rates = np.diff(log)[steps > 0] / steps[steps > 0]
    jerks = [max(motion.limits.jerks) for _, motion in reference.motions.values()
             if motion is not None]
    return Points(log, stamps, stream.values['velocity'][first:end],
                  stream.values['acceleration'][first:end], tick_periods(stamps),
                  max(jerks, default=np.inf),
                  max(float(np.median(rates)) / 4, 0.0) if rates.size else 0.0)


def _problem(stream, topic, log_ns, values, k, pair, first):
    """Describe value ``k``, which differs from the set-point it is paired with."""
    where = f'message #{k} on {topic.name} (log time {log_ns[k]} ns): found {num(values[k])} m/s'
    if pair < 0:
        return f'{where}, but its set-point was lost where the reference has no such velocity'
    point = first + pair
    return (f'{where}, but its set-point has {num(stream.values["velocity"][point])} m/s '
            f'({stream.where(point)})')


def check_velocity_topic(stream, topic, values, restarts, references, tolerance, report,
                         final_zero=False):
    """Check each value of ``topic`` against the velocity of its own set-point (module doc).

    :param stream: the node's set-points (check.py's stream of ~/reference)
    :param values: the value (m/s) of each message of ``topic``, in log-time order
    :param restarts: the index of the first set-point of each restarted run of the node
    :param references: the :class:`~lift_kinematics.bags.reference.RunReference` of each run
    :return: how many values the pairing found are of ticks whose set-point the bag lacks
    """
    log_ns = np.array(topic.log_ns, dtype=np.int64)
    firsts = [0] + list(restarts)
    ends = list(restarts) + [stream.stamp_ns.size]
    runs = np.split(np.arange(values.size), stream.run_splits(restarts, log_ns))
    kinds = collections.Counter()
    problems, lost, lost_ticks = [], 0, 0
    for first, end, run, reference in zip(firsts, ends, runs, references):
        def pair(run, first=first, end=end, reference=reference):
            points = _points(stream, first, end, reference)
            room = lost_tick_room(stream.stamp_ns[first:end])

            def span(t0, t1):
                return reference.span(t0, t1, 'velocity')
            pairing = pair_values(log_ns[run], values[run], points, room, span, tolerance)
            apart = delivered_apart(points.log_ns, log_ns[run])
            if pairing.ok or not apart.any():
                return pairing
            ordered = pair_values(log_ns[run], values[run], points, room, span, tolerance,
                                  apart)
            if not ordered.ok:
                return pairing
            kind = [ORDER if held else k for held, k in zip(apart, ordered.kind)]
            return ordered._replace(kind=kind)
        pairing = pair(run) if run.size else None
        if final_zero and run.size and values[run[-1]] == 0.0 \
                and log_ns[run[-1]] > stream.log_ns[end - 1] \
                and not (pairing.ok and pairing.pair[-1] == end - 1 - first):
            kinds['zero'] += 1  # no tick's value: the last set-point's is another
            run = run[:-1]
            pairing = pair(run) if run.size else None
        if run.size == 0:
            continue
        lost += pairing.lost
        lost_ticks += int(np.sum(pairing.pair < 0))
        if pairing.ok:
            kinds.update(pairing.kind)
        else:
            kinds[EXACT] += run.size
            problems += [_problem(stream, topic, log_ns, values, run[i], pairing.pair[i], first)
                         for i in pairing.failed]
    equal = kinds[EXACT] + kinds[AMBIGUOUS]
    report.info(
        f'  {topic.name}: {equal} of {values.size} values equal the velocity of their own '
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
        report.fail_each(f'{topic.name} values that differ from the velocity of their own '
                         'set-point', problems)
    report.account(topic.name, exact=kinds[EXACT] + kinds['zero'],
                   bounded=kinds[AMBIGUOUS] + kinds[LOST] + kinds[ORDER],
                   unchecked=kinds[UNCHECKED], lost=lost, why=(
                       'equal to each set-point their order leaves possible, or of a lost '
                       "tick within the reference's velocity there"
                       + (', or paired by their order only' if kinds[ORDER] else ''),
                       'of a tick where the bag does not tell the reference',
                       'set-points without their value in the pairing found'))
    return lost_ticks
