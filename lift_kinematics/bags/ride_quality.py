"""``lift-kinematics ride-quality BAG``: the ride-quality report of each run in a bag.

Three sources, one code path (:mod:`lift_kinematics.ride`): the node's reference
(``<node>/reference``: what the plan asks; its acceleration), the measured car (the
``--joint-states`` topic: the joint's velocity differentiated, its position), and an
accelerometer (``--imu TOPIC``, any sensor_msgs/Imu: the specific force, gravity taken from
the rest before each run). Each source's runs are found in its own signal; the report puts
them side by side, run by run (a run of another source is the one that overlaps it), with
the closed form's figures of the run's announced motion (``<node>/journey``) as a column.
Where the bag has ``<node>/car_state``, B0 is 0.5 s before the doors started closing.

The lift node's topics are read with :func:`lift_kinematics.bags.read.read_bag`; the
accelerometer's here (rosbags' typestore of ROS 2 Jazzy, or the bag's own definition).
"""

import math

from lift_kinematics.bags.read import read_bag, Report, time_ns
from lift_kinematics.bags.typestore import BagError, types_from_definition
from lift_kinematics.car.announcement import announced_limits
from lift_kinematics.car.ratings import FOUR_JERK_NAMES
from lift_kinematics.plan.journey import plan_journey
from lift_kinematics.ride import filters
from lift_kinematics.ride.figures import run_figures, speed_up_figures
from lift_kinematics.ride.runs import find_runs
from lift_kinematics.ros.topics import IMU_TYPE
import numpy as np
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

SOURCES = ('closed form', 'reference', 'measured', 'imu')
GAP_PERIODS = 2.5  # a step longer than this many sample periods is a gap in the signal
# s: the longest gap a run's figures are taken across (the filters on the straight line
# bridging it, the figures at the real samples only); a longer one (bridged too, for finding
# the runs) leaves the figures of a run it falls in uncomputed.
MAX_BRIDGE_S = 0.1
MAX_DOOR_LEAD_S = 60.0  # s: a door closing this long before a run is not its own
DOOR_CLOSING = 3  # lift_kinematics_interfaces/msg/CarState DOOR_CLOSING


class Source:
    """One source's signal: uniform times (s), (n, 3) acceleration (m/s^2), position or None.

    Stamps that repeat (a message sent again) are dropped. A gap of lost samples is bridged:
    samples at the signal's period put in it on the straight line between the real samples
    either side (``real`` False there; ``bridged`` lists each gap as (t, length s)), for the
    filters, which need uniform samples. ``problems`` lists what makes a run's figures of
    this source not computable (a gap longer than :data:`MAX_BRIDGE_S`, NaN), as
    (t0, t1, why).
    """

    def __init__(self, name, stamps_ns, acceleration, specific_force, position=None):
        """Sort by stamp, drop repeats, find the rate, bridge gaps, find NaN samples."""
        self.name, self.specific_force = name, specific_force
        stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
        order = np.argsort(stamps_ns, kind='stable')
        keep = np.concatenate(([True], np.diff(stamps_ns[order]) > 0))
        order = order[keep]
        self.t = stamps_ns[order] * 1e-9
        self.acceleration = np.asarray(acceleration, dtype=np.float64)[order]
        self.position = None if position is None else np.asarray(position)[order]
        self.problems, self.bridged = [], []
        steps = np.diff(self.t)
        self.rate = 1.0 / float(np.median(steps)) if steps.size else 0.0
        self.real = np.ones(self.t.size, dtype=bool)
        for k in np.nonzero(steps > GAP_PERIODS / self.rate)[0][::-1] if steps.size else ():
            if steps[k] > MAX_BRIDGE_S:
                self.problems.insert(0, (self.t[k], self.t[k + 1],
                                         f'a gap of {steps[k]:.3f} s in the samples (longer '
                                         f'than the {MAX_BRIDGE_S:g} s figures are taken '
                                         'across)'))
            self.bridged.insert(0, (self.t[k], steps[k]))
            self._bridge(k, round(steps[k] * self.rate))
        bad = ~np.all(np.isfinite(self.acceleration), axis=1)
        if bad.any():
            good = ~bad
            for k in np.nonzero(bad)[0]:
                self.problems.append((self.t[k], self.t[k], 'a NaN sample'))
            for axis in range(3):  # for finding the runs only: the figures are not computed
                self.acceleration[bad, axis] = np.interp(self.t[bad], self.t[good],
                                                         self.acceleration[good, axis])
            self.nan_count = int(bad.sum())
        else:
            self.nan_count = 0

    def _bridge(self, k, periods):
        """Put ``periods`` - 1 samples, evenly spaced, on the line from sample k to k + 1."""
        t0, t1 = self.t[k], self.t[k + 1]
        fraction = np.arange(1, periods) / periods
        line = (lambda x: x[k] + np.multiply.outer(fraction, x[k + 1] - x[k]))
        self.t = np.insert(self.t, k + 1, t0 + fraction * (t1 - t0))
        self.acceleration = np.insert(self.acceleration, k + 1, line(self.acceleration), axis=0)
        if self.position is not None:
            self.position = np.insert(self.position, k + 1, line(self.position))
        self.real = np.insert(self.real, k + 1, np.zeros(fraction.size, dtype=bool))

    def problem_in(self, t0, t1):
        """Return why figures over [t0, t1] (s) cannot be computed, or ''."""
        found = [(a, b, why) for a, b, why in self.problems if b >= t0 and a <= t1]
        if not found:
            return ''
        a, _, why = found[0]
        more = f' (and {len(found) - 1} more)' if len(found) > 1 else ''
        return f'{why} at {a:.3f} s{more}'


def _read_imu(path, topic, report):
    """Return the accelerometer's Source from ``topic`` of the bag, or None (reported)."""
    with Reader(path) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        if not connections:
            imus = sorted(c.topic for c in reader.connections if c.msgtype == IMU_TYPE)
            report.fail(f'--imu {topic}: the bag has no such topic ('
                        + (f'its {IMU_TYPE} topics: {", ".join(imus)})' if imus else
                           f'it has no {IMU_TYPE} topic)'))
            return None
        if any(c.msgtype != IMU_TYPE for c in connections):
            report.fail(f'--imu {topic} has type {connections[0].msgtype}, not {IMU_TYPE}')
            return None
        typestore = get_typestore(Stores.ROS2_JAZZY)
        msgdef = connections[0].msgdef
        if msgdef.format != MessageDefinitionFormat.NONE:
            typestore.register(types_from_definition(msgdef, IMU_TYPE))
        stamps, values = [], []
        for _, _, raw in reader.messages(connections=connections):
            message = typestore.deserialize_cdr(raw, IMU_TYPE)
            acceleration = message.linear_acceleration
            stamps.append(time_ns(message.header.stamp))
            values.append((acceleration.x, acceleration.y, acceleration.z))
    if not stamps:
        report.fail(f'--imu {topic}: no message')
        return None
    return Source('imu', stamps, np.reshape(values, (-1, 3)), specific_force=True)


def _node_sources(topics, measured, joint_name, report):
    """Return (reference Source or None, measured Source or None) of the node's topics."""
    sources = {}
    reference = topics.get('reference')
    if reference is not None and reference.messages:
        messages = reference.messages
        acceleration = np.zeros((len(messages), 3))
        acceleration[:, 2] = [m.acceleration for m in messages]
        sources['reference'] = Source('reference', [time_ns(m.header.stamp) for m in messages],
                                      acceleration, False, [m.position for m in messages])
    if measured is not None:
        states = [m for m in measured.messages if joint_name in m.name]
        if states:
            index = [list(m.name).index(joint_name) for m in states]
            stamps = [time_ns(m.header.stamp) for m in states]
            source = Source('measured', stamps, np.zeros((len(states), 3)), False,
                            [m.position[i] for m, i in zip(states, index)])
            velocity = {time_ns(m.header.stamp): m.velocity[i] for m, i in zip(states, index)}
            real = source.t[source.real]
            v = np.interp(source.t, real, [velocity[round(t * 1e9)] for t in real])
            if source.t.size > 2:
                source.acceleration[:, 2] = np.gradient(v, source.t)
            sources['measured'] = source
        else:
            report.info(f'  {measured.name}: no state of joint {joint_name!r}')
    return sources.get('reference'), sources.get('measured')


def _closed_form(journeys, run):
    """Return the closed form's figures of the one motion announced in ``run``, or None."""
    if run.start is None or run.stop is None:
        return None, None
    inside = [m for m in journeys if run.start - 1.0 <= time_ns(m.header.stamp) * 1e-9
              <= run.stop]
    if not inside:
        return None, None
    target = inside[-1].target_position
    if len(inside) != 1 or not inside[0].condition:
        return None, target
    m = inside[0]
    jerks = [getattr(m, name, m.max_jerk) for name in FOUR_JERK_NAMES[:4]]  # j1..j4
    peaks = (m.peak_acceleration, m.peak_acceleration)
    if getattr(m, 'max_deceleration', m.max_acceleration) != m.max_acceleration \
            or len(set(jerks)) > 1:  # four jerks: the speed-up's and the slow-down's peaks
        journey = plan_journey(m.distance, announced_limits(m))
        peaks = (journey.peak_acceleration, journey.peak_deceleration)
    return {'max_acceleration': peaks[0], 'max_deceleration': peaks[1],
            'max_jerk': max(jerks), 'jerks': jerks,
            'max_velocity': m.peak_velocity, 'distance': abs(m.distance),
            'flight_time': m.journey_time,
            'motion': f'journey {m.journey_id} from {m.start_position:g} m to '
                      f'{m.target_position:g} m'}, target


def _doors_closing(car_states, start):
    """Return the stamp (s) the doors last started closing before ``start``, or None."""
    closing = [time_ns(m.header.stamp) * 1e-9 for m in car_states
               if m.door_state == DOOR_CLOSING]
    before = [t for t in closing if start - MAX_DOOR_LEAD_S <= t <= start]
    return before[-1] if before else None


def _source_figures(source, run, target, doors):
    """Return the figures of ``source``'s ``run`` (cut runs and bad samples: None, said)."""
    if run.start is None or (run.stop is None and run.speed_up_end is None):
        cut = 'its start' if run.start is None else 'the end of its speed-up'
        return {'missing': [f'the run is cut by the end of the recording: no {cut}, no '
                            'figure']}, None
    if run.gravity is None:
        return {'missing': ['no rest before the run to take gravity from']}, None
    end = run.stop + 0.5 if run.stop is not None else run.speed_up_end
    problem = source.problem_in(run.start - 2.5, end)
    if problem:
        return {'missing': [f'{problem} within the run: its figures are not computed']}, None
    if run.stop is None:
        return speed_up_figures(source.t, source.acceleration, source.rate, run,
                                source.real), None
    figures = run_figures(source.t, source.acceleration, source.rate, run, source.position,
                          target, doors, series=True, real=source.real)
    return figures, figures.pop('series')


def ride_quality(path, node=None, joint_states='/joint_states', joint_name='lift_car_joint',
                 imu=None):
    """Return the report of the bag at ``path``: {'runs': [...], 'notes': [...]} and plots.

    :param node: the lift node whose topics to read (None: the only one in the bag)
    :param imu: the accelerometer's topic, or None
    :return: (report dict, plot data: [(run dict, {source: series}), ...], problems)
    :raises BagError: for a bag that cannot be read
    """
    check = Report()
    groups, measured = read_bag(path, check, node, joint_states)
    problems = list(check.problems)
    if len(groups) > 1 and node is None:
        raise BagError(f'the bag holds several lift nodes ({", ".join(sorted(groups))}): '
                       'give --node')
    topics = next(iter(groups.values()), {})
    reference, measured_source = _node_sources(topics, measured, joint_name, check)
    ours = Report()
    imu_source = _read_imu(path, imu, ours) if imu else None
    problems += ours.problems
    sources = {name: s for name, s in (('reference', reference), ('measured', measured_source),
                                       ('imu', imu_source)) if s is not None}
    notes = [line.strip() for line in check.lines if line.startswith('bag ')]
    if not sources:
        problems.append('no source: the bag has no <node>/reference, no measured joint states '
                        f'on {joint_states} and no --imu topic')
    runs = {}
    for name, source in sources.items():
        try:
            filters.check_rate(source.rate, filters.MOTION_MIN_RATE, 'the motion channel')
        except ValueError as error:
            problems.append(f'{name}: {error}: no run found from it')
            continue
        runs[name] = find_runs(source.t, source.acceleration[:, 2], source.rate,
                               source.specific_force)
        notes.append(f'{name}: {int(source.real.sum())} samples at {source.rate:.4g} Hz, '
                     f'{len(runs[name])} run(s)'
                     + (f', {source.nan_count} NaN sample(s)' if source.nan_count else '')
                     + (f', {len(source.bridged)} gap(s) bridged (the longest '
                        f'{max(length for _, length in source.bridged):.3f} s, at '
                        f'{max(source.bridged, key=lambda gap: gap[1])[0]:.3f} s)'
                        if source.bridged else ''))
    primary = next((name for name in ('imu', 'measured', 'reference') if runs.get(name)), None)
    journeys = topics.get('journey').messages if 'journey' in topics else []
    car_states = topics.get('car_state').messages if 'car_state' in topics else []
    result, plots = [], []
    for index, run in enumerate(runs.get(primary, []), 1):
        entry = {'run': index, 'direction': run.direction, 'source': primary,
                 'start': run.start, 'stop': run.stop}
        closed, target = _closed_form(journeys, run)
        doors = _doors_closing(car_states, run.start) if run.start is not None else None
        per_source, series = {}, {}
        for name in runs:
            match = next((r for r in runs[name] if _overlap(r, run)), None)
            if match is None:
                per_source[name] = {'missing': ['no run of this source overlaps it']}
                continue
            per_source[name], series[name] = _source_figures(sources[name], match, target,
                                                             doors)
        entry.update({key: per_source[primary].get(key) for key in FIGURE_KEYS})
        entry['vibration'] = entry['vibration'] or {'x': None, 'y': None, 'z': None}
        entry['closed_form'] = closed
        entry['sources'] = per_source
        result.append(entry)
        plots.append((entry, series))
    return {'runs': result, 'notes': notes, 'problems': problems}, plots


FIGURE_KEYS = ('max_acceleration', 'a95_acceleration', 'max_deceleration', 'a95_deceleration',
               'max_jerk', 'jerks', 'max_velocity', 'v95', 'distance', 'flight_time',
               'levelling', 'vibration', 'boundaries', 'missing')


def _overlap(a, b):
    """Return True if runs ``a`` and ``b`` overlap in time (a missing end: open)."""
    a0, a1 = a.start if a.start is not None else -math.inf, a.stop or math.inf
    b0, b1 = b.start if b.start is not None else -math.inf, b.stop or math.inf
    return a0 <= b1 and b0 <= a1 and a.direction == b.direction
