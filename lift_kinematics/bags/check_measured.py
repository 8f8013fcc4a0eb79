"""check-bag's report of the measured car: its tracking error and levelling, motion by motion.

Where the bag holds the measured car's ``sensor_msgs/JointState`` (a simulator's or
joint_state_broadcaster's ``/joint_states``, recorded with ``lift-kinematics record
--joint-states``), each of its states of the node's joint is judged against the reference of
the motion it falls in, rebuilt from the motion's announcement (:mod:`lift_kinematics.bags.check`),
at the state's own header stamp (the simulator's and the node's clocks are one):

- tracking error: the worst |measured - reference| over the motion, from its start stamp
  until the next motion starts or it arrives (its last instant included);
- levelling: |measured - target| of the last state at rest after it, before the next motion
  starts (a motion the next one cut short has no rest after it).

A simulator reset sends the measured stamps back: each run of non-decreasing stamps is an
epoch of the simulation, and a motion belongs to the epoch in which it was announced (by log
time). Both figures are reported in mm; nothing fails unless a ``max_tracking_error`` is given,
and then a motion whose tracking error exceeds it (or is NaN) fails, as does a bag without
measured states of the joint.
"""

import numpy as np

from lift_kinematics.car.announcement import JOURNEY
from lift_kinematics.bags.read import num, out_of_tolerance, time_ns
from lift_kinematics.plan.knots import NS_PER_S

_MM_PER_M = 1e3


def _mm(metres):
    """Return a report's length in mm to the um (0.033 mm; 5e-11 m shows as 0.000 mm)."""
    return f'{metres * _MM_PER_M:.3f} mm'


def _at(stamp_ns, measured, reference, what='reference'):
    """Return 'at 17.600 s: measured -3.935034 m, reference -3.931783 m' (to the ms, um)."""
    return (f'at {stamp_ns * 1e-9:.3f} s: measured {measured:.6f} m, {what} '
            f'{reference:.6f} m')


def _states(topic, joint_name, report):
    """Return (log ns, stamp ns, position m) arrays of ``joint_name`` in ``topic``'s messages.

    Messages that do not carry the joint's position are counted in the report and skipped.
    """
    rows = []
    for message, log_ns in zip(topic.messages, topic.log_ns):
        names = list(message.name)
        if joint_name in names and len(message.position) == len(names):
            rows.append((log_ns, time_ns(message.header.stamp),
                         float(message.position[names.index(joint_name)])))
    skipped = len(topic.messages) - len(rows)
    if skipped:
        report.info(f'  {topic.name}: {skipped} message(s) without a position of '
                    f'{joint_name!r} skipped')
    if not rows:
        return tuple(np.array([], dtype=dtype) for dtype in (np.int64, np.int64, np.float64))
    log_ns, stamp_ns, position = zip(*rows)
    return (np.array(log_ns, dtype=np.int64), np.array(stamp_ns, dtype=np.int64),
            np.array(position, dtype=np.float64))


def _epochs(log_ns, stamp_ns):
    """Return each state's epoch and the log time (ns) each epoch starts at.

    Epochs count 0, 1, ...: a new one begins where the stamps go back (a simulator reset).
    """
    back = np.flatnonzero(np.diff(stamp_ns) < 0) + 1
    epoch = np.zeros(stamp_ns.size, dtype=np.int64)
    epoch[back] = 1
    return np.cumsum(epoch), log_ns[np.concatenate([[0], back])]


def _name(journey):
    """Name a motion for the report: its id, kind and floor."""
    if journey.kind == JOURNEY:
        return f'journey {journey.id}'
    floor = journey.message.goal_floor
    return (f'journey {journey.id} ({journey.kind}'
            + (f' to floor {floor!r}' if floor else '') + ')')


def _judge(journey, next_ns, stamp_ns, position, max_error, report):
    """Report (and with ``max_error``, check) one motion against its epoch's states.

    :return: (tracking error m, level m), NaN where no state falls in
    """
    start_ns = journey.stamp_ns
    end_ns = start_ns + round(journey.planned.duration * NS_PER_S)
    during = np.flatnonzero((stamp_ns >= start_ns) & (stamp_ns < next_ns)
                            & (stamp_ns <= end_ns))
    after = np.flatnonzero((stamp_ns > end_ns) & (stamp_ns < next_ns))
    name = _name(journey)
    if during.size == 0:
        report.info(f'    {name}: no measured state during it')
        return np.nan, np.nan
    reference = journey.planned.stream_values((stamp_ns[during] - start_ns) / NS_PER_S)[3]
    error = np.abs(position[during] - reference)
    worst = int(np.argmax(np.nan_to_num(error, nan=np.inf)))
    tracking = float(error[worst])
    at = _at(stamp_ns[during[worst]], position[during[worst]], reference[worst])
    instants = np.unique(stamp_ns[during]).size  # a simulator may send a state again
    line = f'    {name}: tracking error {_mm(tracking)} over {instants} instant(s) ({at})'
    level = np.nan
    if after.size:
        target = float(journey.message.target_position)
        last = after[-1]
        level = abs(float(position[last]) - target)
        line += (f'; level {_mm(level)} at rest after ({after.size} state(s), the last '
                 + _at(stamp_ns[last], position[last], target, 'target') + ')')
    elif np.isfinite(next_ns) and next_ns <= end_ns:
        line += '; no rest after (the next motion started before it arrived)'
    else:
        line += '; no measured state at rest after it'
    report.info(line)
    if max_error is not None and out_of_tolerance(tracking, max_error):
        report.fail(f'{name}: the measured car\'s tracking error {num(tracking * _MM_PER_M)} '
                    f'mm exceeds --max-tracking-error {num(max_error * _MM_PER_M)} mm ({at})')
    return tracking, level


def check_measured(journeys, topic, joint_name, max_error, report):
    """Report the measured car's tracking error and levelling for each motion of one node.

    :param journeys: the node's checked journeys, {(id, stamp ns): bag_check's _Journey}
    :param topic: the measured car's bag_read Topic, or None if the bag has none
    :param joint_name: the joint to read in the measured states
    :param max_error: m, or None: a report only
    """
    if topic is None:
        if max_error is not None:
            report.fail('--max-tracking-error is given, but the bag has no measured car\'s '
                        'joint states (--joint-states names their topic)')
        return
    log_ns, stamp_ns, position = _states(topic, joint_name, report)
    if stamp_ns.size == 0:
        report.info(f'  measured car ({topic.name}): no state of {joint_name!r}')
        if max_error is not None:
            report.fail(f'--max-tracking-error is given, but {topic.name} has no state of '
                        f'joint {joint_name!r}')
        return
    epoch, epoch_log_ns = _epochs(log_ns, stamp_ns)
    report.info(f'  measured car ({topic.name}, joint {joint_name!r}): {stamp_ns.size} '
                f'state(s) in {epoch_log_ns.size} epoch(s) of the simulation; per motion, '
                '|measured - reference| and |measured - target| at rest after:')
    planned = [j for j in journeys.values() if j.planned is not None]
    of_epoch = np.clip(np.searchsorted(epoch_log_ns, [j.log_ns for j in planned],
                                       side='right') - 1, 0, None)
    results = []
    for k in range(epoch_log_ns.size):
        mine = sorted((j for j, e in zip(planned, of_epoch) if e == k),
                      key=lambda j: j.stamp_ns)
        inside = epoch == k
        for journey, following in zip(mine, mine[1:] + [None]):
            next_ns = following.stamp_ns if following is not None else np.inf
            results.append((journey, *_judge(journey, next_ns, stamp_ns[inside],
                                             position[inside], max_error, report)))
    for what, index in (('tracking error', 1), ('level at rest', 2)):
        judged = [row for row in results if not np.isnan(row[index])]
        if judged:
            journey, *values = max(judged, key=lambda row: row[index])
            report.info(f'  measured car: worst {what} {_mm(values[index - 1])} '
                        f'({_name(journey)})')
