"""check-bag's checks of the node's standard outputs, against the bag's ~/reference set-points.

:mod:`lift_kinematics.bags.check` checks every ``~/reference`` set-point against the closed
form; the outputs (:mod:`lift_kinematics.ros.outputs`) are checked against those set-points,
so through them against the closed form too:

- ``~/joint_states``: each message has the header.stamp of a set-point (the node stamps both
  with the same tick), ``name == [joint_name]``, and exactly that set-point's position (m)
  and velocity (m/s) (:func:`check_outputs`); one whose set-point the recorder lost has a
  stamp where a tick may lie, and the reference's position and velocity at its stamp;
- ``~/velocity_command``: :func:`command_values` gives each message's values (m/s): one,
  the car's (a power door's node: then one a door panel,
  :func:`lift_kinematics.bags.check_panels.check_commands`); bag_check pairs them with
  their own set-points by publication order, as ``~/reference_velocity``, and accepts the
  zero the node sends at shutdown;
- ``~/joint_trajectory``: each message's header.stamp is the start of a motion in the stream
  (a set-point's stamp - time_from_start), its ``joint_names == [joint_name]``, its points
  carry one position, velocity and acceleration each at time_from_start 0 and then strictly
  increasing, the last point at rest; and the controller's quintic spline through its points
  (:func:`lift_kinematics.plan.knots.interpolate`) at each set-point of that motion (at
  t = set-point stamp - header.stamp) has the set-point's position, to
  :data:`~lift_kinematics.ros.topics.TRAJECTORY_TOLERANCE` (1e-8 m) or 1 ns at the motion's
  peak speed if larger (the knot times are rounded to the ns); and where its motion's
  announcement is in the bag, its points are that motion's knots
  (:func:`lift_kinematics.plan.knots.trajectory_knots`), time_from_start to the ns, so the
  knots beyond the motion's last set-point (a motion cut short, or one with no set-point in
  the bag) are checked too.

A bag without one of these topics (an older recording, or the output switched off) passes
as before; the report says the topic was absent. A motion with set-points but no trajectory
is listed, not failed (the output may have been off, or the trajectory sent before the
recorder matched).
"""

import numpy as np

from lift_kinematics.bags.read import num, out_of_tolerance, time_ns
from lift_kinematics.bags.ticks import lost_tick_room
from lift_kinematics.ros.topics import OUTPUT_TOPICS, TRAJECTORY_TOLERANCE
from lift_kinematics.plan.knots import interpolate, Knots, NS_PER_S, trajectory_knots


def _where(topic, index):
    """Name message ``index`` of ``topic`` (a bag_read Topic) for a report."""
    return f'message #{index} on {topic.name} (log time {topic.log_ns[index]} ns)'


def _one_each(message, fields):
    """Return the single value of each of ``message``'s array ``fields``, or None if not one."""
    arrays = [getattr(message, field) for field in fields]
    if any(len(array) != 1 for array in arrays):
        return None
    return [float(array[0]) for array in arrays]


def command_values(topic, report, columns=1):
    """Return the values (m/s) of each ~/velocity_command message, NaN where not ``columns``.

    Shape (messages, columns). A message with another number of elements fails here (and,
    as NaN, its pairing too).
    """
    values = np.array([m.data if len(m.data) == columns else [np.nan] * columns
                       for m in topic.messages], dtype=np.float64).reshape(-1, columns)
    bad = [f'{_where(topic, k)}: {len(topic.messages[k].data)} elements'
           for k, message in enumerate(topic.messages) if len(message.data) != columns]
    if bad:
        report.fail_each(f'{topic.name} messages with other than '
                         + ('one element' if columns == 1 else
                            f"{columns} elements (the car's, then one a door panel)"), bad)
    return values


def _check_names(topic, names, joint_name, report):
    """Fail the messages of ``topic`` whose joint names (lists) are not [joint_name]."""
    wrong = [f'{_where(topic, k)}: {name!r}' for k, name in enumerate(names)
             if name != [joint_name]]
    if wrong:
        report.fail_each(f'{topic.name} messages not naming [{joint_name!r}] (check-bag '
                         '--joint-name gives the node\'s joint_name)', wrong)


def _pair_by_stamp(stream, topic, stamps, report):
    """Pair each joint state with the set-point of its stamp.

    :return: (the set-point index of each joint state, -1 where none; which of those lie
        beyond an end of the set-points; which where ~/reference lost the set-point)

    The node publishes one joint state a tick, stamped as its set-point. A stamp twice fails.
    A joint state whose stamp no set-point has is of a tick whose set-point the recorder
    lost: beyond an end of the set-points, or between two of them whose stamps leave room
    for lost ticks (:func:`lift_kinematics.bags.ticks.lost_tick_room`), as many as there;
    otherwise its stamp is wrong, and it fails. A decision on stamps alone, never on the
    stream's timing, and losses alone (of set-points, joint states, in any combination)
    never fail it.
    """
    order = np.argsort(stream.stamp_ns, kind='stable')
    known = stream.stamp_ns[order]
    later = np.searchsorted(known, stamps)
    slot = np.minimum(later, known.size - 1)
    found = (later < known.size) & (known[slot] == stamps)
    inside = ~found & (later > 0) & (later < known.size)
    gap = np.maximum(later - 1, 0)  # the gap after set-point known[gap]
    room = np.append(lost_tick_room(known), 0)[gap]
    used = np.zeros(known.size, dtype=np.int64)
    np.add.at(used, gap[inside], 1)
    wrong = inside & ((room == 0) | (used[gap] > room))
    problems = [f'{_where(topic, k)}: stamp {stamps[k]} ns, between set-points of stamps '
                f'{known[later[k] - 1]} and {known[later[k]]} ns, where '
                + ('no tick can lie' if room[k] == 0 else f'at most {room[k]} ticks can lie')
                for k in np.flatnonzero(wrong)]
    if problems:
        report.fail_each(f'{topic.name} messages whose header.stamp is that of no ~/reference '
                         'set-point', problems)
    values, counts = np.unique(stamps, return_counts=True)
    twice = [f'{_where(topic, k)}: stamp {stamps[k]} ns' for k in
             np.flatnonzero(np.isin(stamps, values[counts > 1]))]
    if twice:
        report.fail_each(f'{topic.name} messages that repeat a stamp (one joint state a tick)',
                         twice)
    return np.where(found, order[slot], -1), ~found & ~inside, inside & ~wrong


def _check_lost(stream, topic, found, unpaired, reference, tolerance, report):
    """Check joint states ``unpaired`` (indices) against the reference at their stamp.

    :return: how many were checked (the bag tells the reference there)
    """
    problems, checked = [], 0
    for k in unpaired:
        want = reference.values(time_ns(topic.messages[k].header.stamp))
        if want is None:
            continue
        checked += 1
        errors = [f'{field} {num(found[k, column])} {unit}, the reference {num(want[index])} '
                  f'{unit}' for column, (field, index, unit) in enumerate(
                      (('position', 3, 'm'), ('velocity', 2, 'm/s')))
                  if out_of_tolerance(found[k, column] - want[index], tolerance)]
        if errors:
            problems.append(f'{_where(topic, k)}: ' + '; '.join(errors))
    if problems:
        report.fail_each(f'{topic.name} messages of a lost set-point that differ from the '
                         'reference at their stamp', problems)
    return checked


def _check_joint_states(stream, topic, joint_name, tolerance, report, reference):
    """Check each ~/joint_states message against the set-point of its stamp (module docstring).

    :param stream: the node's set-points (bag_check's stream: ``stamp_ns``, ``values``,
        ``where``)
    :param reference: the node's :class:`~lift_kinematics.bags.reference.NodeReference`: a
        joint state whose set-point is not in the bag is checked against it at its stamp
    :return: how many joint states are of ticks whose set-point the bag lacks
    """
    messages = topic.messages
    _check_names(topic, [list(m.name) for m in messages], joint_name, report)
    values = [_one_each(m, ('position', 'velocity')) for m in messages]
    for k in (k for k, value in enumerate(values) if value is None):
        report.fail(f'{_where(topic, k)}: {len(messages[k].position)} position(s) and '
                    f'{len(messages[k].velocity)} velocity(ies), expected one each')
    found = np.array([value or (np.nan, np.nan) for value in values], dtype=np.float64)
    stamps = np.array([time_ns(m.header.stamp) for m in messages], dtype=np.int64)
    pair, outside, lost = _pair_by_stamp(stream, topic, stamps, report)
    paired = np.flatnonzero(pair >= 0)
    errors = []
    for column, (field, unit) in enumerate((('position', 'm'), ('velocity', 'm/s'))):
        want = stream.values[field][pair[paired]]
        have = found[paired, column]
        error = have - want
        errors.append(f'{field} {np.max(np.abs(error), initial=0.0):.3g} {unit}')
        bad = np.flatnonzero(out_of_tolerance(error, tolerance))
        if bad.size:
            report.fail_each(
                f'{topic.name} {field} differs from that of the set-point of its stamp',
                [f'{_where(topic, paired[b])}: expected {num(want[b])} {unit}, found '
                 f'{num(have[b])} {unit} (the set-point: {stream.where(pair[paired[b]])})'
                 for b in bad])
    unpaired = np.flatnonzero(outside | lost)
    checked = _check_lost(stream, topic, found, unpaired, reference, tolerance, report)
    span = (stream.stamp_ns >= stamps.min()) & (stream.stamp_ns <= stamps.max()) \
        if stamps.size else np.zeros(stream.stamp_ns.size, dtype=bool)
    report.account(topic.name, exact=paired.size + checked, unchecked=unpaired.size - checked,
                   lost=int(np.sum(span & ~np.isin(stream.stamp_ns, stamps))), why=(
                       '', 'of a lost set-point where the bag does not tell the reference',
                       'set-points between the first joint state and the last without theirs'))
    excused = [f'{int(outside.sum())} beyond an end of the set-points'] if outside.any() else []
    excused += [f'{int(lost.sum())} where ~/reference lost its set-point'] if lost.any() else []
    report.info(f'  {topic.name}: {paired.size} of {len(messages)} joint states have the stamp '
                f'of a set-point; max |error| {", ".join(errors)}'
                + (f'; not paired: {", ".join(excused)} ({checked} of them checked against '
                   'the reference at their stamp, the rest where the bag does not tell it)'
                   if excused else ''))
    return int(lost.sum())


def _motions(stream):
    """Return {start stamp (ns): set-point indices} of the motions the stream followed.

    A motion's start is each of its set-points' stamp - time_from_start (journey_id != 0).
    """
    moving = np.flatnonzero(stream.journey_id != 0)
    starts = stream.stamp_ns[moving] - stream.tfs_ns[moving]
    keys, inverse = np.unique(starts, return_inverse=True)
    return {int(key): moving[inverse == k] for k, key in enumerate(keys)}


def _trajectory_knots(topic, k, report):
    """Return the Knots of JointTrajectory message ``k``, or None after failing its shape."""
    message = topic.messages[k]
    rows = [_one_each(point, ('positions', 'velocities', 'accelerations'))
            for point in message.points]
    times = np.array([time_ns(point.time_from_start) for point in message.points],
                     dtype=np.int64)
    where = _where(topic, k)
    if not rows or any(row is None for row in rows):
        report.fail(f'{where}: each point must carry one position, velocity and '
                    f'acceleration ({len(rows)} point(s))')
        return None
    problems = []
    if times[0] != 0:
        problems.append(f'the first point is at time_from_start {times[0]} ns, not 0')
    backwards = np.flatnonzero(np.diff(times) <= 0)
    if backwards.size:
        problems.append(f'time_from_start does not increase strictly at point '
                        f'{backwards[0] + 1} ({times[backwards[0]]} then '
                        f'{times[backwards[0] + 1]} ns)')
    position, velocity, acceleration = np.array(rows, dtype=np.float64).T
    if velocity[-1] != 0.0 or acceleration[-1] != 0.0:
        problems.append(f'the last point is not at rest: velocity {num(velocity[-1])} m/s, '
                        f'acceleration {num(acceleration[-1])} m/s^2')
    if problems:
        report.fail_each(f'{where}: not a trajectory the node sends', problems)
        return None
    return Knots(times, position, velocity, acceleration)


def _knot_problems(knots, planned, tolerance):
    """Return how ``knots`` differ from the library's knots of motion ``planned`` (phrases)."""
    want = trajectory_knots(planned)
    if want.time_ns.size != knots.time_ns.size:
        return [f'{knots.time_ns.size} points, the announced motion has {want.time_ns.size}']
    problems = []
    for field, unit in (('time_ns', 'ns'), ('position', 'm'), ('velocity', 'm/s'),
                        ('acceleration', 'm/s^2')):
        have, expected = getattr(knots, field), getattr(want, field)
        bad = np.flatnonzero(have != expected if field == 'time_ns'
                             else out_of_tolerance(have - expected, tolerance))
        if bad.size:
            b = bad[0]
            problems.append(f'{field} of {bad.size} point(s), first point {b}: {num(have[b])} '
                            f'{unit}, the announced motion\'s {num(expected[b])} {unit}')
    return problems


def _check_trajectories(stream, topic, joint_name, tolerance, report, announced):
    """Check each ~/joint_trajectory message against its motion (module docstring).

    :param tolerance: check-bag's tolerance (m); the spline's bound is the larger of it,
        TRAJECTORY_TOLERANCE and the motion's peak set-point speed times 1 ns
    :param announced: {start ns: planned motion} of the motions rebuilt from their
        announcements: a trajectory of one has exactly its knots
    """
    _check_names(topic, [list(m.joint_names) for m in topic.messages], joint_name, report)
    motions = _motions(stream)
    first_stamp = int(stream.stamp_ns.min())
    seen, good, earlier, worst = set(), 0, 0, 0.0
    for k, message in enumerate(topic.messages):
        stamp = time_ns(message.header.stamp)
        knots = _trajectory_knots(topic, k, report)
        indices = motions.get(stamp)
        if indices is None and stamp in announced and knots is not None:
            problems = _knot_problems(knots, announced[stamp], tolerance)
            if problems:
                report.fail_each(f'{_where(topic, k)}: the knots differ from those of its '
                                 'announced motion (lift_kinematics.plan.knots)', problems)
            else:
                good += 1
            continue
        if indices is None:
            if stamp < first_stamp:
                earlier += 1  # transient local: the latest motion, from before the recording
            else:
                report.fail(f'{_where(topic, k)}: header.stamp {stamp} ns is the start of no '
                            'motion in the ~/reference stream')
            continue
        seen.add(stamp)
        if knots is None:
            continue
        want = stream.values['position'][indices]
        have = interpolate(knots, stream.stamp_ns[indices] - stamp)[0]
        bound = max(tolerance, TRAJECTORY_TOLERANCE,
                    np.max(np.abs(stream.values['velocity'][indices])) / NS_PER_S)
        error = np.abs(have - want)
        bad = np.flatnonzero(out_of_tolerance(error, bound))
        worst = max(worst, float(np.max(error)))
        problems = _knot_problems(knots, announced[stamp], tolerance) if (
            not bad.size and stamp in announced) else []
        if problems:  # the spline meets the set-points, its knots beyond them may not
            report.fail_each(f'{_where(topic, k)}: the knots differ from those of its '
                             'announced motion (lift_kinematics.plan.knots)', problems)
        if not bad.size:
            good += not problems
            continue
        b = bad[np.argmax(np.nan_to_num(error[bad], nan=np.inf))]
        t_ns = int(stream.stamp_ns[indices[b]] - stamp)
        segment = int(np.clip(np.searchsorted(knots.time_ns, t_ns, side='right') - 1, 0,
                              max(knots.time_ns.size - 2, 0)))
        report.fail(f'{_where(topic, k)}: its quintic spline misses the position of the '
                    f'motion\'s set-points by more than {bound:.3g} m in {bad.size} of '
                    f'{indices.size}; worst at t = {t_ns * 1e-9:.9f} s (between points '
                    f'{segment} and {segment + 1}): interpolated {num(have[b])} m, the '
                    f'set-point has {num(want[b])} m ({stream.where(indices[b])})')
    report.info(f'  {topic.name}: {good} of {len(topic.messages)} trajectories follow the '
                f'set-points of their motion (max |position error| {worst:.3g} m)'
                + (f'; {earlier} of a motion before the first set-point (not checked)'
                   if earlier else ''))
    without = sorted({int(stream.journey_id[i[0]]) for s, i in motions.items()
                      if s not in seen})
    report.account(topic.name, exact=len(topic.messages) - earlier, unchecked=earlier,
                   lost=len(without), why=(
                       '', 'of a motion from before the recording, not announced in it',
                       'motions streamed without their trajectory (or the output was off, '
                       'or it was sent before the recorder matched, or d = 0)'))
    if without:
        report.info(f'    motions with no ~/joint_trajectory in the bag (the output off, sent '
                    f'before the recorder matched, or d = 0): journey_id {without}')


def check_outputs(stream, topics, options, report, announced, reference):
    """Check ~/joint_states and ~/joint_trajectory of one node; say which outputs are absent.

    ``~/velocity_command`` is checked by bag_check
    (:func:`lift_kinematics.bags.check_panels.check_commands`).

    :param stream: the node's set-points (bag_check's stream of ~/reference)
    :param topics: the node's topics in the bag, {kind: bag_read Topic}
    :param options: check-bag's options (``tolerance``, ``joint_name``)
    :param announced: {start ns: planned motion} rebuilt from the announcements
    :param reference: the node's :class:`~lift_kinematics.bags.reference.NodeReference`
    :return: how many joint states are of ticks whose set-point the bag lacks
    """
    absent = [kind for kind in OUTPUT_TOPICS
              if kind not in topics or not topics[kind].messages]
    if absent:
        report.info(f'  not in the bag, not checked: {", ".join("~/" + kind for kind in absent)}'
                    ' (an older node\'s recording, an output switched off'
                    + (', or for ~/joint_trajectory no motion started)'
                       if 'joint_trajectory' in absent else ')'))
    lost = 0
    if 'joint_states' not in absent:
        lost = _check_joint_states(stream, topics['joint_states'], options.joint_name,
                                   options.tolerance, report, reference)
    if 'joint_trajectory' not in absent:
        _check_trajectories(stream, topics['joint_trajectory'], options.joint_name,
                            options.tolerance, report, announced)
    return lost
