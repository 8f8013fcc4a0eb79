"""Check a recorded bag of a lift_kinematics node against the closed-form kinematics.

:func:`check_bag` reads a bag (:mod:`lift_kinematics.bag_read`), rebuilds every journey from
its ``~/journey`` message with :func:`plan_journey`, and checks

- the journey message itself (condition, journey_time, switch_times t1..tn, peaks);
- every ``~/reference`` set-point against ``journey.sample(t)`` at its time_from_start
  (t = whole ns * 1e-9): jerk J, acceleration A, velocity V, distance D and
  position = start_position + D, and that its journey_id names a recorded journey;
- the rest state before the first journey (journey_id 0);
- ``~/reference_velocity`` against the reference velocity it was published with;
- the stream: time order, rate and gaps, from header stamps and from log (receive) times.

Topics that are not a lift_kinematics node's are listed and ignored; a bag with none of ours,
or (unless ``allow_no_journey``) with no journey and no set-point checked against one, fails.
"""

import numpy as np

from lift_kinematics.bag_read import read_bag, Report
from lift_kinematics.bag_types import BagError
from lift_kinematics.kinematics import LiftLimits, plan_journey

# Set-points either side searched for a ~/reference_velocity value's pair (seen: DDS delivers
# the first values after a match up to 10 set-points late).
_PAIR_WINDOW = 25
_PAIR_STEPS = 3  # a step between set-points longer than this many median steps is a gap


def _ns(duration):
    """Return the whole nanoseconds of a builtin_interfaces Time or Duration."""
    return int(duration.sec) * 1_000_000_000 + int(duration.nanosec)


def _num(value):
    """Return ``value`` (a Python or numpy float) as its shortest exact repr."""
    return repr(float(value))


def _bad(error, tolerance):
    """Return True where ``error`` exceeds ``tolerance`` or is NaN (NaN never passes)."""
    return ~(np.abs(error) <= tolerance)


class _Journey:
    """A recorded ~/journey message and the journey the library plans from it."""

    def __init__(self, message, log_ns):
        self.message = message
        self.log_ns = log_ns
        self.id = int(message.journey_id)
        self.start_position = float(message.start_position)
        self.stamp_ns = _ns(message.header.stamp)
        self.planned = None

    def key(self):
        """Return every field of the message as a comparable tuple."""
        m = self.message
        return (self.id, self.stamp_ns, m.header.frame_id, m.start_position, m.distance,
                m.max_velocity, m.max_acceleration, m.max_jerk, m.condition, m.journey_time,
                m.peak_velocity, m.peak_acceleration, tuple(m.switch_times))

    def describe(self):
        """Return a short line naming the journey's plan (from the message, not the library)."""
        m = self.message
        return (f'journey {self.id}: condition {m.condition}, d = {m.distance:+.6g} m from '
                f'{m.start_position:.6g} m, v = {m.max_velocity:g} m/s, '
                f'a = {m.max_acceleration:g} m/s^2, j = {m.max_jerk:g} m/s^3, '
                f'T = {m.journey_time:.6f} s')


def _check_journey_message(journey, tolerance, report):
    """Plan ``journey`` with the library and compare the message's own fields with the plan."""
    m = journey.message
    name = f'journey {journey.id} (~/journey message at log time {journey.log_ns} ns)'
    try:
        limits = LiftLimits(max_velocity=m.max_velocity, max_acceleration=m.max_acceleration,
                            max_jerk=m.max_jerk)
        journey.planned = plan_journey(m.distance, limits)
    except ValueError as error:
        report.fail(f'{name}: cannot be planned: {error}')
        return
    planned = journey.planned
    if m.condition != planned.condition:
        report.fail(f'{name}: condition: expected {planned.condition!r}, found {m.condition!r}')
    scalars = (('journey_time', m.journey_time, planned.duration, 's'),
               ('peak_velocity', m.peak_velocity, planned.peak_velocity, 'm/s'),
               ('peak_acceleration', m.peak_acceleration, planned.peak_acceleration, 'm/s^2'))
    for field, found, expected, unit in scalars:
        if _bad(found - expected, tolerance):
            report.fail(f'{name}: {field}: expected {_num(expected)} {unit}, found {_num(found)} '
                        f'{unit}')
    found = np.asarray(m.switch_times, dtype=np.float64)
    expected = planned.switch_times
    if found.shape != expected.shape or np.any(_bad(found - expected, tolerance)):
        report.fail(f'{name}: switch_times: expected {expected.tolist()} s, '
                    f'found {found.tolist()} s')


def _journeys(topic, tolerance, report):
    """Return the recorded journeys by id, each checked against the library."""
    journeys = {}
    duplicates = 0
    for message, log_ns in zip(topic.messages, topic.log_ns):
        journey = _Journey(message, log_ns)
        seen = journeys.get(journey.id)
        if seen is None:
            journeys[journey.id] = journey
            report.info('  ' + journey.describe())
            _check_journey_message(journey, tolerance, report)
        elif seen.key() == journey.key():
            duplicates += 1
        else:
            report.fail(f'journey {journey.id}: two different ~/journey messages (log times '
                        f'{seen.log_ns} and {log_ns} ns): {seen.describe()} / '
                        f'{journey.describe()}')
    if 0 in journeys:
        report.fail('a ~/journey message has journey_id 0, which the node reserves for the '
                    'rest state before any journey')
    if duplicates:
        report.info(f'  {duplicates} repeated identical ~/journey message(s) ignored')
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


def _check_rest(stream, indices, tolerance, report):
    """Check one run of set-points with journey_id 0 (before any journey or after a re-home).

    The car is at rest: J = A = V = D = 0, time_from_start 0, and one constant position.
    """
    zeros = np.zeros(indices.size)
    position = stream.values['position'][indices]
    expected = {'jerk': zeros, 'acceleration': zeros, 'velocity': zeros, 'distance': zeros,
                'position': np.full(indices.size, position[0])}
    label = f'rest (journey_id 0) from {stream.where(indices[0])}'
    _compare(stream, indices, expected, label, tolerance, report)
    moved = np.flatnonzero(stream.tfs_ns[indices] != 0)
    if moved.size:
        report.fail(f'{label}: time_from_start is not 0 in {moved.size} set-point(s); first '
                    f'{stream.where(indices[moved[0]])}')
    report.info(f'  rest (journey_id 0): {indices.size} set-points at position '
                f'{_num(position[0])} m')


def _check_journey_samples(stream, indices, journey, tolerance, report):
    """Compare the set-points of one journey with journey.sample(t) at their time_from_start."""
    t = stream.tfs_ns[indices] * 1e-9
    sample = journey.planned.sample(t)
    expected = {'jerk': sample.jerk, 'acceleration': sample.acceleration,
                'velocity': sample.velocity, 'distance': sample.position,
                'position': journey.start_position + sample.position}
    errors = _compare(stream, indices, expected, f'journey {journey.id}', tolerance, report)
    backwards = np.flatnonzero(np.diff(stream.tfs_ns[indices]) <= 0)
    if backwards.size:
        report.fail_each(f'journey {journey.id}: time_from_start does not increase',
                         [stream.where(indices[i + 1]) for i in backwards])
    lag = stream.stamp_ns[indices] - journey.stamp_ns - stream.tfs_ns[indices]
    off = np.flatnonzero(_bad(lag * 1e-9, tolerance))
    if off.size:
        worst = off[np.argmax(np.abs(lag[off]))]
        report.fail(f'journey {journey.id}: header.stamp - journey start != time_from_start in '
                    f'{off.size} set-point(s); worst {stream.where(indices[worst])}: differs by '
                    f'{lag[worst] * 1e-9:.9f} s')
    coverage = 'complete' if t[-1] >= journey.planned.duration else 'ends before arrival'
    report.info(f'    {indices.size} set-points, t = {t[0]:.3f} .. {t[-1]:.3f} s of '
                f'{journey.planned.duration:.3f} s ({coverage}); max |error|: '
                + ', '.join(f'{f} {e:.3g} {_UNITS[f]}' for f, e in errors.items()))


def _segments(stream):
    """Split the stream into runs of one journey_id: a list of (journey_id, index array)."""
    if stream.journey_id.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(stream.journey_id)) + 1
    return [(int(stream.journey_id[run[0]]), run)
            for run in np.split(np.arange(stream.journey_id.size), cuts)]


def _check_order(stream, segments, report):
    """Check that journey ids only grow (0, a re-home, may come between) and stamps do not fall.

    A journey's set-points must be one run: once the next journey (or a re-home) starts, the
    node never streams the old one again.
    """
    previous = 0
    for journey_id, run in segments:
        if journey_id == 0:
            continue
        if journey_id <= previous:
            report.fail(f'journey_id goes from {previous} to {journey_id} at '
                        f'{stream.where(run[0])}; journeys must follow each other in order')
        previous = max(previous, journey_id)
    back = np.flatnonzero(np.diff(stream.stamp_ns) < 0)
    if back.size:
        report.fail_each('header.stamp runs backwards', [stream.where(i + 1) for i in back])


def _check_chaining(stream, segments, journeys, tolerance, report):
    """Check that each journey starts where the car was at rest just before it.

    The node chains journeys (each starts at the previous one's end) and re-homes only at
    rest (journey_id 0 at the new position), so the last set-point before a journey's first
    one, when at rest, gives the journey's start_position.
    """
    for (before_id, before), (journey_id, _) in zip(segments, segments[1:]):
        journey = journeys.get(journey_id)
        last = before[-1]
        ended = before_id == 0 or (
            before_id in journeys and journeys[before_id].planned is not None
            and stream.tfs_ns[last] * 1e-9 >= journeys[before_id].planned.duration)
        if journey is None or not ended:
            continue
        where_car = stream.values['position'][last]
        if _bad(journey.start_position - where_car, tolerance):
            report.fail(f'journey {journey_id}: start_position {journey.start_position!r} m, '
                        f'but the car was at rest at {_num(where_car)} m just before it '
                        f'({stream.where(last)})')


def _check_timing(stream, max_gap, report):
    """Report rate and gaps of the set-point stream; fail on stamp gaps over ``max_gap`` s.

    A gap in the header stamps means set-points were not published or not recorded, so it
    fails. A gap in log times alone means they arrived late (a stalled or loaded recorder):
    it is reported, with the receive latency, but does not fail the check.
    """
    if stream.log_ns.size < 2:
        return
    for label, times in (('header stamps', stream.stamp_ns), ('log times', stream.log_ns)):
        steps = np.diff(times) * 1e-9
        span = (times[-1] - times[0]) * 1e-9
        rate = (times.size - 1) / span if span > 0 else float('inf')
        report.info(f'  stream by {label}: {rate:.2f} Hz mean, median step '
                    f'{np.median(steps) * 1e3:.3f} ms, largest gap {np.max(steps) * 1e3:.3f} ms')
        gaps = [f'{steps[i]:.3f} s before {stream.where(i + 1)}'
                for i in np.flatnonzero(steps > max_gap)]
        if gaps and label == 'header stamps':
            report.fail_each(f'gaps longer than {max_gap} s in the ~/reference stream by '
                             'header stamps (set-points missing)', gaps)
        elif gaps:
            report.info(f'  note: {len(gaps)} delivery stall(s) longer than {max_gap} s by log '
                        f'times (set-points arrived late, none missing), first {gaps[0]}')
    latency = (stream.log_ns - stream.stamp_ns) * 1e-6
    report.info(f'  receive latency (log time - header stamp): median {np.median(latency):.3f}'
                f' ms, max {np.max(latency):.3f} ms')


def _check_velocity_topic(stream, topic, tolerance, report):
    """Pair each ~/reference_velocity value with a ~/reference set-point published with it.

    Float64 has no header, so a value's set-point is found by log time: it must equal the
    velocity of one of the _PAIR_WINDOW set-points either side of it in log order (the two
    subscriptions interleave with some jitter, and DDS can deliver the first messages after a
    match in a burst). A value that matches none is a problem, unless its pair is missing
    from the recording: the window reaches an end of it, or the value lies in a gap of the
    set-points (a step over _PAIR_STEPS median steps) that holds two or more values, so that
    set-points were lost there. Such a value is counted as not paired. A gap alone excuses
    nothing: the node publishes both messages in one callback, so a stall delays both and a
    stalled stretch holds at most the one value published with the set-point before it.
    """
    values = np.array([m.data for m in topic.messages], dtype=np.float64)
    log_ns = np.array(topic.log_ns, dtype=np.int64)
    reference = stream.values['velocity']
    count = reference.size
    near = np.searchsorted(stream.log_ns, log_ns)
    low, high = near - _PAIR_WINDOW, near + _PAIR_WINDOW
    window = np.clip(near[:, None] + np.arange(-_PAIR_WINDOW, _PAIR_WINDOW + 1), 0, count - 1)
    paired = np.any(~_bad(reference[window] - values[:, None], tolerance), axis=1)
    steps = np.diff(stream.log_ns)
    gap_after = np.append(steps > _PAIR_STEPS * np.median(steps) if steps.size else [], False)
    slot = np.clip(near - 1, 0, count - 1)  # the set-point before each value (log time)
    in_gap = (near > 0) & gap_after[slot]
    values_in_slot = np.bincount(slot[in_gap], minlength=count)
    lost = in_gap & (values_in_slot[slot] >= 2)
    cut = (low < 0) | (high > count - 1) | lost
    problems = []
    for k in np.flatnonzero(~paired & ~cut):
        closest = min(int(near[k]), count - 1)
        if closest > 0 and log_ns[k] - stream.log_ns[closest - 1] < (
                stream.log_ns[closest] - log_ns[k]):
            closest -= 1
        problems.append(f'message #{k} on {topic.name} (log time {log_ns[k]} ns): found '
                        f'{_num(values[k])} m/s, but no set-point near it has that velocity '
                        f'(nearest: {stream.where(closest)} with {_num(reference[closest])} '
                        'm/s)')
    excused = int(np.sum(~paired & cut))
    report.info(f'  {topic.name}: {int(paired.sum())} of {values.size} values paired with a '
                'set-point of equal velocity' + (
                    f', {excused} not paired (next to an end of the recording or where '
                    'set-points are missing)'
                    if excused else ''))
    if problems:
        report.fail_each(f'{topic.name} values that match no ~/reference velocity', problems)


def _check_stream(stream, journeys, options, report):
    """Check the set-points of one node; return how many were checked against a journey."""
    segments = _segments(stream)
    _check_order(stream, segments, report)
    checked = 0
    for journey_id, run in segments:
        journey = journeys.get(journey_id)
        if journey_id == 0:
            _check_rest(stream, run, options.tolerance, report)
        elif journey is None:
            report.fail(f'journey {journey_id}: no ~/journey message in the bag, so its '
                        f'{run.size} set-point(s) cannot be checked; first '
                        f'{stream.where(run[0])}')
        elif journey.planned is not None:
            report.info(f'  journey {journey.id} set-points:')
            _check_journey_samples(stream, run, journey, options.tolerance, report)
            checked += run.size
    _check_chaining(stream, segments, journeys, options.tolerance, report)
    without = sorted(set(journeys) - {journey_id for journey_id, _ in segments})
    if without:
        report.info(f'  journeys with no set-point in the bag (message checked only): {without}')
    _check_timing(stream, options.max_gap, report)
    return checked


def _check_node(node, topics, options, report):
    """Run every check on the topics of one node; return (set-points checked, journeys)."""
    report.info(f'node {node}:')
    journeys = {}
    if 'journey' in topics:
        journeys = _journeys(topics['journey'], options.tolerance, report)
    if not journeys:
        report.info('  no ~/journey message')
    checked = 0
    if 'reference' in topics and topics['reference'].messages:
        stream = _Stream(topics['reference'])
        checked = _check_stream(stream, journeys, options, report)
        if 'reference_velocity' in topics:
            _check_velocity_topic(stream, topics['reference_velocity'], options.tolerance,
                                  report)
    else:
        report.info('  no ~/reference set-point')
    return checked, len(journeys)


def check_bag(path, options):
    """Check the bag at ``path``; return a :class:`Report` (it passes when it has no problem).

    :param options: an object with ``tolerance`` (absolute, SI units), ``max_gap`` (s),
        ``allow_no_journey`` (bool) and ``node`` (a node name or None for every node)
    """
    report = Report()
    try:
        groups = read_bag(path, report, options.node)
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
        node_checked, node_journeys = _check_node(node, topics, options, report)
        checked += node_checked
        journeys += node_journeys
    summary = (f'{checked} set-point(s) checked against {journeys} journey(s) at tolerance '
               f'{options.tolerance:g}')
    if not checked and not options.allow_no_journey:
        report.fail(f'nothing was checked against a journey ({summary}); pass '
                    '--allow-no-journey to accept a bag without one')
    if not report.problems:
        report.info(f'PASS: {summary}')
    return report
