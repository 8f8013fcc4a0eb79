"""Check a recorded bag of a lift_kinematics node against the closed-form kinematics.

:func:`check_bag` reads a bag (:mod:`lift_kinematics.bags.read`), rebuilds every motion the
stream followed (a journey, goal, re-target, cancel or stop; "journey" below) from its
``~/journey`` announcement with :func:`lift_kinematics.car.announcement.rebuild` (plan_journey,
plan_move or plan_stop from the announced start state, target and limits), and checks

- the announcement itself against the library (target, distance, condition, journey_time,
  switch_times, peaks), and its kind's rules (which kinds name a floor, which start at rest,
  which while the motion before moves); the floors the bag names, with their heights, must
  agree (:mod:`lift_kinematics.bags.floor_table`);
- every ``~/reference`` set-point against the rebuilt motion at its time_from_start
  (t = whole ns * 1e-9): jerk J, acceleration A, velocity V, distance and position (for a
  journey start_position + D(t), else the motion's absolute position), its header.stamp -
  the motion's start equal to its time_from_start to the ns, and that its journey_id names a
  recorded motion; stamps rising strictly; re-homes only where the bag says so;
- continuity: each motion starts from the exact reference of the one before it at its start
  stamp (a re-target mid-motion, or at rest where the previous one ended), and after rest
  set-points (journey_id 0: before the first motion, after a re-home) where the car rested;
- each ``~/reference_velocity`` and ``~/velocity_command`` value against the velocity of
  its own set-point (:mod:`lift_kinematics.bags.check_velocity`; a power door's command,
  the car's and each panel's values, paired once:
  :func:`lift_kinematics.bags.check_panels.check_commands`);
- the other standard outputs, where the bag has them, against those set-points and the
  announced motions (:mod:`lift_kinematics.bags.check_outputs`);
- where the bag has ``~/car_state``, the door: no set-point moves while it is not CLOSED
  (:mod:`lift_kinematics.bags.check_door`), and each state against the reference at its
  instant (:mod:`lift_kinematics.bags.check_state`; the reference at any instant is
  :mod:`lift_kinematics.bags.reference`'s); a power door's motions rebuilt from the car
  states at their start, its panels checked against them, and no set-point moving while
  they are open (:mod:`lift_kinematics.bags.check_panels`);
- the measured car, where the bag has its joint states (``joint_states``, a topic name):
  its tracking error and levelling per motion are reported, and fail only above
  ``max_tracking_error`` if one is given (:mod:`lift_kinematics.bags.check_measured`);
- the stream: time order, rate and gaps, from header stamps and from log (receive) times.

A bag may span a node restart (journey ids start again at 1): each run of the node is
checked on its own. The structure is "rebuild each motion from its announcement (the
``~/journey`` message), then compare every set-point of it with the rebuilt motion".

Topics that are not a lift_kinematics node's are listed and ignored; a bag with none of ours,
or (unless ``allow_no_journey``) with no journey and no set-point checked against one, fails.
The report ends with an account per topic: its messages checked exactly, within bounds, not
checked, and how many of the node's messages the bag lacks there (``Report.account``).
"""

import numpy as np

from lift_kinematics.car.announcement import (
    announce, announced_limits, FROM_REST, JOURNEY, KIND_NAMES, rebuild)
from lift_kinematics.car.ratings import FOUR_JERK_NAMES
from lift_kinematics.car.rules import CANCEL, GOAL, RETARGET, STOP
from lift_kinematics.bags.check_door import check_door
from lift_kinematics.bags.check_panels import car_only, check_commands, check_panels
from lift_kinematics.bags.check_measured import check_measured
from lift_kinematics.bags.check_outputs import check_outputs
from lift_kinematics.bags.check_state import StateCheck
from lift_kinematics.bags.check_velocity import check_velocity_topic, set_point_column
from lift_kinematics.bags.floor_table import FloorTable
from lift_kinematics.bags.read import (
    num as _num, out_of_tolerance as _bad, read_bag, Report, time_ns as _ns)
from lift_kinematics.bags.reference import NodeReference, RunReference
from lift_kinematics.bags.ticks import medians, missing_ticks, NEIGHBOURS, tick_periods
from lift_kinematics.bags.typestore import BagError
from lift_kinematics.plan.motion import CarMotion
from lift_kinematics.plan.move import MotionState
from lift_kinematics.ros.topics import MEASURED_TOPIC

# s: header stamps further than this from their log times (median) are on another clock than
# the recorder's (a node on sim time): their difference is no receive latency.
ONE_CLOCK_S = 3600.0
# Kinds of motion that go to a floor, which their goal_floor names.
TO_A_FLOOR = (GOAL, RETARGET, CANCEL)


class _Journey:
    """A recorded ~/journey announcement and the motion the library rebuilds from it."""

    def __init__(self, message, log_ns):
        self.message = message
        self.log_ns = log_ns
        self.id = int(message.journey_id)
        self.kind = KIND_NAMES.get(message.kind)
        self.start = MotionState(float(message.start_position), float(message.start_velocity),
                                 float(message.start_acceleration))
        self.start_position = self.start.position
        self.stamp_ns = _ns(message.header.stamp)
        self.planned: CarMotion | None = None
        # False once a check of the motion itself fails (its announcement, its set-points,
        # its start): the other topics are then not held against the motion rebuilt from it.
        self.trusted = True

    def key(self):
        """Return every field of the message as a comparable tuple."""
        m = self.message
        return (self.id, self.stamp_ns, m.header.frame_id, m.kind, m.goal_floor, self.start,
                m.target_position, m.distance, m.max_velocity, m.max_acceleration, m.max_jerk,
                m.condition, m.journey_time, m.peak_velocity, m.peak_acceleration,
                tuple(m.switch_times), *_four_jerk_values(m).values())

    def describe(self):
        """Return a short line naming the motion's plan (from the message, not the library)."""
        m = self.message
        what = [f'condition {m.condition}'] if self.kind == JOURNEY else [
            (self.kind or f'kind {m.kind}')
            + (f' to floor {m.goal_floor!r}' if m.goal_floor else '')]
        if m.condition and self.kind != JOURNEY:
            what.append(f'condition {m.condition}')
        moving = (f' at {m.start_velocity:+.6g} m/s, {m.start_acceleration:+.6g} m/s^2'
                  if self.kind not in FROM_REST else '')
        return (f'journey {self.id}: {", ".join(what)}, d = {m.distance:+.6g} m from '
                f'{m.start_position:.6g} m{moving}, v = {m.max_velocity:g} m/s, '
                f'a = {m.max_acceleration:g} m/s^2, j = {m.max_jerk:g} m/s^3, '
                f'{_four_jerk_text(m)}T = {m.journey_time:.6f} s')


def _four_jerk_values(m):
    """Return a Journey message's jerk_start .. max_deceleration (None: its type lacks one)."""
    return {name: getattr(m, name, None) for name in FOUR_JERK_NAMES}


def _four_jerk_text(m):
    """Return 'j1..j4 = ..., b = ... m/s^2, ' of a motion with four jerks, else ''."""
    values = _four_jerk_values(m)
    if None in values.values() or (len(set(list(values.values())[:4]) | {m.max_jerk}) == 1
                                   and values['max_deceleration'] == m.max_acceleration):
        return ''
    jerks = ', '.join(f'{values[name]:g}' for name in FOUR_JERK_NAMES[:4])
    return f'j1..j4 = {jerks} m/s^3, b = {values["max_deceleration"]:g} m/s^2, '


def _check_journey_message(journey, tolerance, report):
    """Rebuild ``journey``'s motion with the library; compare the message's fields with it."""
    m = journey.message
    name = f'journey {journey.id} (~/journey message at log time {journey.log_ns} ns)'
    if journey.kind is None:
        report.fail(f'{name}: unknown kind {m.kind} (known: '
                    + ', '.join(f'{code} {kind.upper()}' for code, kind in KIND_NAMES.items())
                    + ')')
        return
    try:
        limits = announced_limits(m)
        journey.planned = rebuild(journey.kind, journey.start, m.target_position, m.distance,
                                  limits)
    except ValueError as error:
        report.fail(f'{name}: cannot be planned: {error}')
        return
    if journey.kind in (JOURNEY, STOP) and m.goal_floor:
        report.fail(f'{name}: goal_floor {m.goal_floor!r}, but a {journey.kind} goes to no '
                    "floor (its goal_floor is '')")
    elif journey.kind in TO_A_FLOOR and not m.goal_floor:
        report.fail(f"{name}: goal_floor '', but a {journey.kind} goes to a floor")
    expected = announce(journey.id, journey.kind, m.goal_floor, journey.stamp_ns,
                        journey.planned)
    if m.condition != expected.condition:
        report.fail(f'{name}: condition: expected {expected.condition!r}, found '
                    f'{m.condition!r}')
    scalars = (('target_position', m.target_position, expected.target, 'm'),
               ('distance', m.distance, expected.distance, 'm'),
               ('journey_time', m.journey_time, expected.duration, 's'),
               ('peak_velocity', m.peak_velocity, expected.peak_velocity, 'm/s'),
               ('peak_acceleration', m.peak_acceleration, expected.peak_acceleration, 'm/s^2'))
    for field, found, want, unit in scalars:
        if _bad(found - want, tolerance):
            report.fail(f'{name}: {field}: expected {_num(want)} {unit}, found {_num(found)} '
                        f'{unit}')
    found = np.asarray(m.switch_times, dtype=np.float64)
    want = np.asarray(expected.switch_times, dtype=np.float64)
    if found.shape != want.shape or np.any(_bad(found - want, tolerance)):
        report.fail(f'{name}: switch_times: expected {want.tolist()} s, '
                    f'found {found.tolist()} s')


def _journeys(topic, tolerance, report):
    """Return the recorded journeys, each checked against the library.

    They are keyed by (journey_id, start stamp in ns): a restarted node counts from 1 again,
    so an id alone names a journey only within one run of the node.
    """
    journeys = {}
    duplicates = 0
    for message, log_ns in zip(topic.messages, topic.log_ns):
        journey = _Journey(message, log_ns)
        seen = journeys.get((journey.id, journey.stamp_ns))
        if seen is None:
            journeys[journey.id, journey.stamp_ns] = journey
            report.info('  ' + journey.describe())
            before = len(report.problems)
            _check_journey_message(journey, tolerance, report)
            journey.trusted = len(report.problems) == before
        elif seen.key() == journey.key():
            duplicates += 1
        else:
            report.fail(f'journey {journey.id}: two different ~/journey messages (log times '
                        f'{seen.log_ns} and {log_ns} ns): {seen.describe()} / '
                        f'{journey.describe()}')
    if any(journey_id == 0 for journey_id, _ in journeys):
        report.fail('a ~/journey message has journey_id 0, which the node reserves for the '
                    'rest state before any journey')
    if duplicates:
        report.info(f'  {duplicates} repeated identical ~/journey message(s) ignored')
    report.account(topic.name, exact=len(journeys), unchecked=duplicates, lost=0, why=(
        '', 'received again, identical', ''))
    return journeys


class _Stream:
    """The ~/reference set-points of one node as arrays, in log-time order."""

    def __init__(self, topic):
        messages = topic.messages
        self.topic = topic.name
        self.log_ns = np.array(topic.log_ns, dtype=np.int64)
        self.stamp_ns = np.array([_ns(m.header.stamp) for m in messages], dtype=np.int64)
        self.journey_id = np.array([m.journey_id for m in messages], dtype=np.int64)
        self.tfs_ns = np.array([_ns(m.time_from_start) for m in messages], dtype=np.int64)
        self.values = {
            field: np.array([getattr(m, field) for m in messages], dtype=np.float64)
            for field in ('jerk', 'acceleration', 'velocity', 'distance', 'position')
        }

    def run_splits(self, restarts, log_ns):
        """Return where another topic's messages (log times ``log_ns``) part into node runs.

        A message belongs to the run of the set-points around it in log time: the runs part
        in the middle of the gap before each restarted run's first set-point (``restarts``).
        """
        return np.searchsorted(log_ns, [(self.log_ns[i - 1] + self.log_ns[i]) // 2
                                        for i in restarts])

    def where(self, index):
        """Name message ``index`` for a report: its number, topic, log time, time_from_start."""
        return (f'message #{index} on {self.topic} (log time {self.log_ns[index]} ns, '
                f'journey_id {self.journey_id[index]}, time_from_start '
                f'{self.tfs_ns[index] * 1e-9:.9f} s)')


_UNITS = {'jerk': 'm/s^3', 'acceleration': 'm/s^2', 'velocity': 'm/s', 'distance': 'm',
          'position': 'm'}


def _compare(stream, indices, expected, label, tolerance, report):
    """Compare stream values at ``indices`` with ``expected`` arrays; return max errors."""
    errors = {}
    for field, want in expected.items():
        found = stream.values[field][indices]
        error = found - want
        bad = np.flatnonzero(_bad(error, tolerance))
        errors[field] = float(np.max(np.abs(error))) if error.size else 0.0
        if bad.size:
            unit = _UNITS[field]
            worst = bad[np.argmax(np.nan_to_num(np.abs(error[bad]), nan=np.inf))]
            errors[field] = float(np.abs(error[worst]))
            report.fail(f'{label}: {field} out of tolerance in {bad.size} of {indices.size} '
                        f'set-points; worst {stream.where(indices[worst])}: expected '
                        f'{_num(want[worst])} {unit}, found {_num(found[worst])} {unit}')
    return errors


def _check_rest(stream, indices, rehomed, tolerance, report):
    """Check one run of set-points with journey_id 0 (before any journey or after a re-home).

    The car is at rest: J = A = V = D = 0, time_from_start 0, at a finite position that
    changes only where the car is re-homed (start_position set at rest: the stream shows the
    new position from the next set-point on). Each re-home is reported.

    :param rehomed: True if the run follows a journey (so it begins with a re-home)
    """
    zeros = np.zeros(indices.size)
    position = stream.values['position'][indices]
    expected = {'jerk': zeros, 'acceleration': zeros, 'velocity': zeros, 'distance': zeros}
    label = f'rest (journey_id 0) from {stream.where(indices[0])}'
    _compare(stream, indices, expected, label, tolerance, report)
    if not np.all(np.isfinite(position)):
        bad = indices[np.flatnonzero(~np.isfinite(position))]
        report.fail_each(f'{label}: position is not finite', [stream.where(i) for i in bad])
    moved = np.flatnonzero(stream.tfs_ns[indices] != 0)
    if moved.size:
        report.fail(f'{label}: time_from_start is not 0 in {moved.size} set-point(s); first '
                    f'{stream.where(indices[moved[0]])}')
    report.info(f'  rest (journey_id 0): {indices.size} set-points at position '
                f'{_num(position[0])} m')
    moves = np.flatnonzero(position[1:] != position[:-1]) + 1
    for k in ([0] if rehomed else []) + moves.tolist():
        report.info(f'    re-homed to {_num(position[k])} m from {stream.where(indices[k])}')


def _check_rehomes(stream, segments, state_stamps, report):
    """Fail a change of the rest position that the bag does not say is a re-home.

    The node re-homes the car at rest (start_position set, a simulator reset, the measured
    car): the stream's journey_id falls to 0 after a motion, at the new position, or within
    a rest the position changes, and the car then rests there until the next motion or
    re-home. So a re-home within a rest (journey_id 0 on both sides) must show as one: held
    by two set-points or more, or said by a car state stamped while the car rests there (the
    node says one at the re-home's tick), or the position the next motion starts from. A
    single set-point elsewhere between two of the rest (another node's, say) is none.

    :param segments: one run of the node as [(journey_id, indices, journey or None)]
    :param state_stamps: the node's car-state stamps (ns, sorted), empty if none recorded
    """
    unsaid = []
    for k, (journey_id, run, _) in enumerate(segments):
        if journey_id != 0:
            continue
        position = stream.values['position'][run]
        cuts = np.flatnonzero(position[1:] != position[:-1]) + 1
        following = segments[k + 1][2] if k + 1 < len(segments) else None
        for a, b in zip(cuts, np.append(cuts[1:], run.size)):
            first, last = stream.stamp_ns[run[a]], stream.stamp_ns[run[b - 1]]
            said = np.searchsorted(state_stamps, last, side='right') > np.searchsorted(
                state_stamps, first, side='left')
            chained = b == run.size and following is not None and (
                following.kind in FROM_REST and following.start_position == position[a])
            if b - a < 2 and not said and not chained:
                unsaid.append(f'to {_num(position[a])} m at {stream.where(run[a])}')
    if unsaid:
        report.fail_each('re-homes the bag does not say (one set-point at a position, no car '
                         'state while there, no motion from it: another node\'s set-point?)',
                         unsaid)


def _check_journey_samples(stream, indices, journey, tolerance, report):
    """Compare the set-points of one motion with the rebuilt one at their time_from_start."""
    t = stream.tfs_ns[indices] * 1e-9
    expected = dict(zip(('jerk', 'acceleration', 'velocity', 'position', 'distance'),
                        journey.planned.stream_values(t)))
    errors = _compare(stream, indices, expected, f'journey {journey.id}', tolerance, report)
    backwards = np.flatnonzero(np.diff(stream.tfs_ns[indices]) <= 0)
    if backwards.size:
        report.fail_each(f'journey {journey.id}: time_from_start does not increase',
                         [stream.where(indices[i + 1]) for i in backwards])
    # The node stamps a set-point with the tick's instant and sets time_from_start to that
    # instant - the motion's start, in whole ns: equal, to the ns.
    lag = stream.stamp_ns[indices] - journey.stamp_ns - stream.tfs_ns[indices]
    off = np.flatnonzero(lag != 0)
    if off.size:
        worst = off[np.argmax(np.abs(lag[off]))]
        report.fail(f'journey {journey.id}: header.stamp - journey start != time_from_start in '
                    f'{off.size} set-point(s); worst {stream.where(indices[worst])}: differs by '
                    f'{lag[worst]} ns')
    coverage = 'complete' if t[-1] >= journey.planned.duration else 'ends before arrival'
    report.info(f'    {indices.size} set-points, t = {t[0]:.3f} .. {t[-1]:.3f} s of '
                f'{journey.planned.duration:.3f} s ({coverage}); max |error|: '
                + ', '.join(f'{f} {e:.3g} {_UNITS[f]}' for f, e in errors.items()))


def _segments(stream, first, end):
    """Split set-points first..end-1 into runs of one journey_id: [(journey_id, indices)]."""
    if end <= first:
        return []
    ids = stream.journey_id[first:end]
    cuts = np.flatnonzero(np.diff(ids)) + 1
    return [(int(ids[run[0] - first]), run)
            for run in np.split(np.arange(first, end), cuts)]


def _check_order(stream, segments, report):
    """Check that journey ids only grow, and stamps always rise; return the node's restarts.

    Within one run of the node a journey's set-points are one run of its id: once the next
    journey (or a re-home, journey_id 0) starts, the node never streams the old one again.
    A restarted node counts from 1 again: a fall of the id to 1 is a restart, which begins
    at the longest stamp step since the previous journey's last set-point (the node was down
    there). Any other fall of the id fails. The node stamps each set-point with its tick's
    instant and never says one instant twice, so a stamp that repeats the one before it
    fails as one that falls does (a set-point received twice, or another node's).

    :return: the index of the first set-point of each restarted run of the node
    """
    restarts = []
    previous, last = 0, 0
    for journey_id, run in segments:
        if journey_id == 0:
            continue
        if journey_id == 1 and previous:
            restart = last + 1 + int(np.argmax(np.diff(stream.stamp_ns[last:run[0] + 1])))
            restarts.append(restart)
            report.info(f'  node restarted: journey ids start again at 1; the new run begins '
                        f'at {stream.where(restart)}')
        elif journey_id <= previous:
            report.fail(f'journey_id goes from {previous} to {journey_id} at '
                        f'{stream.where(run[0])}; journeys must follow each other in order '
                        '(a restarted node starts again at 1)')
        previous = journey_id if journey_id == 1 else max(previous, journey_id)
        last = run[-1]
    steps = np.diff(stream.stamp_ns)
    back = np.flatnonzero(steps < 0)
    if back.size:
        report.fail_each('header.stamp runs backwards', [stream.where(i + 1) for i in back])
    repeated = np.flatnonzero(steps == 0)
    if repeated.size:
        report.fail_each('header.stamp repeats the set-point before', [
            f'{stream.where(i + 1)}, stamp {stream.stamp_ns[i + 1]} ns' for i in repeated])
    return restarts


def _journey_of(stream, journey_id, run, journeys):
    """Return the recorded journey that set-points ``run`` of ``journey_id`` follow, or None.

    The journey whose start stamp is the first set-point's stamp - time_from_start; if none
    is, the one of that id that started closest to it (its set-points then fail the
    stamp check).
    """
    start_ns = stream.stamp_ns[run[0]] - stream.tfs_ns[run[0]]
    candidates = [j for (i, _), j in journeys.items() if i == journey_id]
    if not candidates:
        return None
    return min(candidates, key=lambda journey: abs(journey.stamp_ns - start_ns))


def _check_chaining(stream, segments, tolerance, report):
    """Check that a journey or goal after rest set-points starts where the car rested.

    The node re-homes only at rest (journey_id 0 at the new position), so the last set-point
    before the first one of a motion that starts at rest gives its start_position. (After a
    motion, :func:`_check_continuity` checks the start against the motion before.)

    :param segments: one run of the node as [(journey_id, indices, journey or None)]
    """
    for (before_id, before, _), (_, _, journey) in zip(segments, segments[1:]):
        if before_id != 0 or journey is None or journey.kind not in FROM_REST:
            continue
        last = before[-1]
        where_car = stream.values['position'][last]
        if _bad(journey.start_position - where_car, tolerance):
            journey.trusted = False
            report.fail(f'journey {journey.id}: start_position {journey.start_position!r} m, '
                        f'but the car was at rest at {_num(where_car)} m just before it '
                        f'({stream.where(last)})')


def _announcement_runs(journeys):
    """Split the announcements (in log order) into runs of the node: ids grow within one."""
    runs = []
    for journey in journeys.values():
        if not runs or journey.id <= runs[-1][-1].id:
            runs.append([])
        runs[-1].append(journey)
    return runs


def _check_continuity(stream, journeys, tolerance, report):
    """Check that each motion starts from the exact reference of the one before it.

    For motions k - 1 and k of one run of the node, both in the bag: k's start state
    (position, velocity, acceleration) must be motion k - 1's at k's start stamp, moving (a
    re-target, a cancel or a stop) or at rest at its end. Where the stream shows rest
    (journey_id 0) between their starts, the car was re-homed: :func:`_check_chaining` checks
    that instead. The kind must fit: a journey or a goal starts with the car at rest (motion
    k - 1 ended, by the node's rule: t * 1e-9 >= its duration), a re-target, a cancel or a
    stop while motion k - 1 still moves.
    """
    rest_ns = stream.stamp_ns[stream.journey_id == 0]
    unchecked = []
    for run in _announcement_runs(journeys):
        for previous, journey in zip(run, run[1:]):
            if journey.id != previous.id + 1 or previous.planned is None:
                unchecked.append(journey.id)
                continue
            t_ns = journey.stamp_ns - previous.stamp_ns
            rested = np.any((rest_ns >= previous.stamp_ns) & (rest_ns < journey.stamp_ns))
            moving = not rested and 0 <= t_ns and t_ns * 1e-9 < previous.planned.duration
            if journey.kind in FROM_REST and moving:
                report.fail(f'journey {journey.id}: a {journey.kind} starts with the car at '
                            f'rest, but journey {previous.id} still moved at its start '
                            f'({t_ns} ns after its own)')
            elif journey.kind in (RETARGET, CANCEL, STOP) and not moving:
                report.fail(f'journey {journey.id}: a {journey.kind} replaces a moving motion, '
                            f'but journey {previous.id} had ended at its start ({t_ns} ns '
                            'after its own)' + (' and the car rested' if rested else ''))
            if t_ns < 0 or rested:
                continue  # the clock went back, or a re-home: the car rested in between
            t = t_ns * 1e-9
            want = previous.planned.state_at(t)
            where = (f'journey {previous.id} at t = {t:.9f} s since its start'
                     + (', at rest after its arrival' if t >= previous.planned.duration
                        else ''))
            for field, unit, found, expected in zip(
                    ('start_position', 'start_velocity', 'start_acceleration'),
                    ('m', 'm/s', 'm/s^2'), journey.start, want):
                if _bad(found - expected, tolerance):
                    journey.trusted = False
                    report.fail(f'journey {journey.id}: {field} {_num(found)} {unit}, but the '
                                f'reference at its start was {_num(expected)} {unit} ({where})')
    if unchecked:
        report.info(f'  continuity not checked (the motion before is not in the bag or cannot '
                    f'be planned): journeys {unchecked}')


def _check_timing(stream, restarts, max_gap, report):
    """Report rate and gaps of the set-point stream; fail on stamp gaps of set-points missing.

    The node publishes at ``publish_rate`` (1 Hz to 1 kHz, changeable at any time), so the
    stream's period around each step is taken from the steps themselves: the larger of the
    medians of the NEIGHBOURS steps before and after it. A step longer than that period +
    ``max_gap`` s is a gap. A gap in the header stamps means set-points were not published
    or not recorded, so it fails. A gap in log times alone means they arrived late (a
    stalled or loaded recorder): it is reported, with the receive latency (where the stamps
    and the log times are on one clock: within :data:`ONE_CLOCK_S` of each other), but does
    not fail the check. The steps into a restarted run of the node are neither.
    """
    if stream.log_ns.size < 2:
        return
    for label, times in (('header stamps', stream.stamp_ns), ('log times', stream.log_ns)):
        steps = np.diff(times) * 1e-9
        steps[np.asarray(restarts, dtype=np.int64) - 1] = np.nan
        span = np.nansum(steps)
        rate = np.sum(~np.isnan(steps)) / span if span > 0 else float('inf')
        report.info(f'  stream by {label}: {rate:.2f} Hz mean, median step '
                    f'{np.nanmedian(steps) * 1e3:.3f} ms, largest gap '
                    f'{np.nanmax(steps) * 1e3:.3f} ms')
        period = np.fmax(medians(steps, -NEIGHBOURS, 0), medians(steps, 1, NEIGHBOURS + 1))
        bound = np.nan_to_num(period) + max_gap
        gaps = [f'{steps[i]:.3f} s (period {period[i]:.3f} s) before {stream.where(i + 1)}'
                for i in np.flatnonzero(steps > bound)]
        if gaps and label == 'header stamps':
            report.fail_each(f'gaps longer than the stream\'s period + {max_gap:g} s in the '
                             '~/reference stream by header stamps (set-points missing)', gaps)
        elif gaps:
            report.info(f'  note: {len(gaps)} delivery stall(s) longer than the period + '
                        f'{max_gap:g} s by log times (set-points arrived late, none missing), '
                        f'first {gaps[0]}')
    latency = (stream.log_ns - stream.stamp_ns) * 1e-9  # s
    if not abs(np.median(latency)) <= ONE_CLOCK_S:
        report.info(f'  receive latency not reported: the log times are '
                    f'{np.median(latency):.3f} s (median) after the header stamps, not one '
                    'clock (the node on sim time, the recorder on the wall clock)')
        return
    report.info(f'  receive latency (log time - header stamp): median '
                f'{np.median(latency) * 1e3:.3f} ms, max {np.max(latency) * 1e3:.3f} ms')


def _say_missing(stream, restarts, lost, report):
    """Say how many ticks the stamps lack, and how many of them the recorder lost.

    ``lost``: the ticks whose value or joint state the bag holds without their set-point
    (the recorder lost those). The others have no message on any topic: the node's timer
    skipped them (a tick late by more than a period skips the ticks it missed: a loaded
    node's own loss), or the recorder lost every topic's message of them (which a bag of
    the lift's host, where none is lost, tells apart).
    """
    bounds = list(zip([0] + list(restarts), list(restarts) + [stream.stamp_ns.size]))
    missing = sum(missing_ticks(stream.stamp_ns[first:end]) for first, end in bounds)
    if not missing:
        return
    periods = np.concatenate([tick_periods(stream.stamp_ns[first:end])
                              for first, end in bounds])
    report.info(f'  {stream.topic}: the stamps lack about {missing} tick(s) between set-points '
                f'(period {np.median(periods) * 1e-6:.3f} ms, the median of the steps per tick): '
                f'{min(lost, missing)} lost by the recorder (their value or joint state is in '
                f'the bag), {max(missing - lost, 0)} with no message on any topic (skipped by '
                "the node's timer, late by more than a period: a loaded node's own loss; or "
                'lost on every topic)')


def _check_stream(stream, journeys, options, report, state_stamps):
    """Check the set-points of one node.

    :param state_stamps: the stamps (ns, sorted) of the node's car states, for re-homes
    :return: (set-points checked against a journey, start index of each restarted run,
        set-points checked at rest)
    """
    segments = _segments(stream, 0, stream.journey_id.size)
    restarts = _check_order(stream, segments, report)
    checked = resting = 0
    followed = set()
    for first, end in zip([0] + restarts, restarts + [stream.journey_id.size]):
        run_of_node = []
        for journey_id, run in _segments(stream, first, end):
            journey = _journey_of(stream, journey_id, run, journeys) if journey_id else None
            run_of_node.append((journey_id, run, journey))
            if journey is not None:
                followed.add((journey.id, journey.stamp_ns))
            if journey_id == 0:
                _check_rest(stream, run, len(run_of_node) > 1, options.tolerance, report)
                resting += run.size
            elif journey is None:
                report.fail(f'journey {journey_id}: no ~/journey message in the bag, so its '
                            f'{run.size} set-point(s) cannot be checked; first '
                            f'{stream.where(run[0])}')
            elif journey.planned is not None:
                report.info(f'  journey {journey.id} set-points:')
                before = len(report.problems)
                _check_journey_samples(stream, run, journey, options.tolerance, report)
                journey.trusted &= len(report.problems) == before
                checked += run.size
        _check_chaining(stream, run_of_node, options.tolerance, report)
        _check_rehomes(stream, run_of_node, state_stamps, report)
    _check_continuity(stream, journeys, options.tolerance, report)
    without = sorted(journey_id for journey_id, _ in set(journeys) - followed)
    if without:
        report.info(f'  journeys with no set-point in the bag (message checked only): {without}')
    _check_timing(stream, restarts, options.max_gap, report)
    return checked, restarts, resting


def _run_references(stream, restarts, journeys):
    """Return the :class:`RunReference` of each run of the node (set-points from ``restarts``).

    A run's motions are those announced (by log time) in it, as its other messages are
    (:meth:`_Stream.run_splits`); one whose own checks failed is there as unknown.
    """
    firsts = [0] + list(restarts)
    ends = list(restarts) + [stream.stamp_ns.size]
    announced = sorted((j for j in journeys.values() if j.planned is not None),
                       key=lambda j: j.log_ns)
    splits = stream.run_splits(restarts, np.array([j.log_ns for j in announced],
                                                  dtype=np.int64))
    references = []
    for (first, end), run in zip(zip(firsts, ends), np.split(np.arange(len(announced)), splits)):
        motions = {announced[k].id: (announced[k].stamp_ns,
                                     announced[k].planned if announced[k].trusted else None)
                   for k in run}
        order = first + np.argsort(stream.stamp_ns[first:end], kind='stable')
        references.append(RunReference(stream.stamp_ns[order], stream.journey_id[order],
                                       stream.values['position'][order], motions))
    return references


def _check_states(stream, topic, restarts, references, table, tolerance, report):
    """Check each car state against its run's reference, once the floors are learned."""
    if topic is None or not topic.messages or not all(
            hasattr(m, 'door_state') for m in topic.messages):
        return
    check = StateCheck(topic, report, tolerance)
    runs = np.split(np.arange(len(topic.messages)),
                    stream.run_splits(restarts, np.array(topic.log_ns, dtype=np.int64)))
    for run, reference in zip(runs, references):
        steps = np.diff(reference.stamps)
        check.add_run(run, reference, int(np.median(steps)) if steps.size else 0)
    check.learn_floors(table)
    check.check(table)


def _check_node(node, topics, measured, options, report):
    """Run every check on the topics of one node; return (set-points checked, journeys).

    :param measured: the measured car's bag_read Topic, or None
    """
    report.info(f'node {node}:')
    journeys = {}
    if 'journey' in topics:
        journeys = _journeys(topics['journey'], options.tolerance, report)
    if not journeys:
        report.info('  no ~/journey message')
    table = FloorTable(report)
    for journey in sorted(journeys.values(), key=lambda j: j.stamp_ns):
        if journey.kind in TO_A_FLOOR and journey.message.goal_floor:
            table.learn(journey.message.goal_floor, journey.message.target_position,
                        f'the goal_floor of journey {journey.id}')
    checked = 0
    if 'reference' in topics and topics['reference'].messages:
        stream = _Stream(topics['reference'])
        states = topics['car_state'].messages if 'car_state' in topics else []
        checked, restarts, resting = _check_stream(
            stream, journeys, options, report,
            np.sort(np.array([_ns(m.header.stamp) for m in states], dtype=np.int64)))
        references = _run_references(stream, restarts, journeys)
        lost_ticks = []  # of each topic that shows ticks whose set-point the bag lacks
        if 'reference_velocity' in topics:
            topic = topics['reference_velocity']
            lost_ticks.append(check_velocity_topic(
                stream, topic, np.array([m.data for m in topic.messages], dtype=np.float64),
                restarts, [set_point_column(stream, topic.name, references)],
                options.tolerance, report))
        outputs = car_only(topics, options.joint_name)
        lost_ticks.append(check_outputs(stream, outputs, options, report, {
            j.stamp_ns: j.planned for j in journeys.values()
            if j.planned is not None and j.trusted}, NodeReference(references)))
        if 'velocity_command' in topics and topics['velocity_command'].messages:
            lost_ticks.append(check_commands(stream, topics, restarts, references,
                                             options.tolerance, report))
        _say_missing(stream, restarts, max(lost_ticks), report)
        report.account(stream.topic, exact=checked + resting,
                       unchecked=stream.journey_id.size - checked - resting,
                       lost=max(lost_ticks), why=(
                           '', 'of a motion with no announcement, or one that cannot be planned',
                           'ticks whose value or joint state the bag holds without their '
                           'set-point, in the pairings found'))
        check_door(stream, topics.get('car_state'), restarts, report)
        check_panels(stream, topics, options, report, restarts)
        _check_states(stream, topics.get('car_state'), restarts, references, table,
                      options.tolerance, report)
    else:
        report.info('  no ~/reference set-point')
    check_measured(journeys, measured, options.joint_name,
                   getattr(options, 'max_tracking_error', None), report)
    return checked, len(journeys)


def check_bag(path, options):
    """Check the bag at ``path``; return a :class:`Report` (it passes when it has no problem).

    A bag whose metadata marks it as cut (rebuilt by ``lift-kinematics reindex``) is checked
    on what it holds, and the report's ``cut`` says so: set-points end before arrival there,
    which is reported, not failed.

    :param options: an object with ``tolerance`` (absolute, SI units), ``max_gap`` (s),
        ``allow_no_journey`` (bool), ``node`` (a node name or None for every node) and
        ``joint_name`` (the joint the node's outputs must name); optionally
        ``joint_states`` (the measured car's topic, default
        :data:`~lift_kinematics.ros.topics.MEASURED_TOPIC`), ``max_tracking_error`` (m, or
        None: the measured car is reported, never failed) and ``allow_cut`` (a bag whose
        metadata and storage disagree is checked as a cut recording instead of failing)
    """
    report = Report()
    try:
        groups, measured = read_bag(path, report, options.node,
                                    getattr(options, 'joint_states', MEASURED_TOPIC),
                                    getattr(options, 'allow_cut', False))
    except BagError as error:
        report.fail(str(error))
        return report
    if not groups:
        wanted = f'node {options.node}' if options.node else 'a lift_kinematics node'
        report.fail(f'no topic of {wanted} in the bag (looked for <node>/reference, '
                    '<node>/reference_velocity and <node>/journey of their types)')
        return report
    checked = journeys = 0
    for node, topics in sorted(groups.items()):
        node_checked, node_journeys = _check_node(node, topics, measured, options, report)
        checked += node_checked
        journeys += node_journeys
    summary = (f'{checked} set-point(s) checked against {journeys} journey(s) at tolerance '
               f'{options.tolerance:g}')
    if not checked and not options.allow_no_journey:
        report.fail(f'nothing was checked against a journey ({summary}); pass '
                    '--allow-no-journey to accept a bag without one')
    for line in report.account_lines():
        report.info(line)
    if report.cut and not report.problems:
        report.info(f'CUT: {report.cut}; every check passed on what the bag holds (exit 3)')
    if not report.problems:
        report.info(f'PASS: {summary}')
    return report
